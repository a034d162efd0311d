"""What the result page shows of a session's current result: the figures, the drawings
and every stored result. The session's result page and the reviewer's page (which shows
the same result, and what the certificate will say of it) both render from this."""

from __future__ import annotations

from typing import Any

from markupsafe import Markup
from sqlalchemy.orm import Session

from app.cameras.fiducial_numbering import number_of
from app.certificates.queries.issued import certificates_of
from app.cross import screen_cross_svg, times
from app.reductions.conformity import DecisionRule
from app.reductions.fiducial_record import FiducialRecord, read_record
from app.sessions.pages.charts import fiducial_result_svg, gauge_svg
from app.sessions.queries import records
from app.sessions.queries.records import user_names
from app.sessions.queries.views import SessionView


def result_context(db: Session, view: SessionView) -> dict[str, Any] | None:
    """The result page's template context, or None before the session has a result."""
    results = records.results_of(db, view.session.id)
    if not results:
        return None
    latest = results[-1]
    detail = read_record(latest.detail)
    names = {**view.names, **user_names(db, (r.created_by_id for r in results))}
    return {
        "v": view,
        "result": latest,
        "results": results,
        "r": detail,
        "names": names,
        "cross": Markup(screen_cross_svg(detail.theta_arcsec, detail.first_quadrant_dms)),
        "gauge": Markup(
            gauge_svg(
                detail.theta_arcsec,
                detail.expanded_uncertainty_arcsec,
                detail.tolerance_arcsec,
                detail.decision_rule == DecisionRule.GUARD_BAND,
            )
        ),
        "certificates": certificates_of(db, view.session.id),
        "numbers": number_of(view.camera.fiducial_numbering),
        "fiducial_drawing": fiducial_drawing(detail, view.camera.fiducial_numbering),
    }


def fiducial_drawing(
    detail: FiducialRecord, numbering: dict[str, str] | None
) -> tuple[Markup, str] | None:
    if detail.marks is None or detail.centre_offset_um is None:
        return None
    svg, factor = fiducial_result_svg(
        {m.name: (m.x_mm, m.y_mm) for m in detail.marks},
        detail.fiducial_centre_mm,
        detail.corner_centre_mm,
        detail.principal_point_mm or (0.0, 0.0),
        number_of(numbering),
    )
    return Markup(svg), times(factor)
