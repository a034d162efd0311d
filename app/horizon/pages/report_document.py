"""A flight report as the customer gets it: its content from the records, as HTML for the
PDF (through the certificate's PDF machinery) and as CSV.

The figures come from one read of the reported result set (app.horizon.queries.series), the
same the flight page and its plot use. A report not yet approved says DRAFT on every page.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from app import __version__, svg
from app.auth.models import User
from app.cameras.models import CameraBody
from app.certificates.formats.pdf import RenderedPdf, render_lab_document
from app.customers.models import Customer
from app.horizon.flight_series import (
    COVERAGE_K,
    FlightSeries,
    FlightSummary,
    over_tolerance,
    summarise,
)
from app.horizon.models.cameras import HorizonMountCalibration
from app.horizon.models.flights import (
    HorizonExposure,
    HorizonFlight,
    HorizonReduction,
    HorizonResult,
    HorizonResultWarning,
)
from app.horizon.models.reviews import HorizonFlightReport
from app.horizon.pages.flight_plot import flight_plot_svg, fmt, summary_lines
from app.horizon.queries.flights import get_flight
from app.horizon.queries.series import load_series
from app.horizon.service.mount_reviews import acceptances
from app.horizon.service.reports import APPROVED, reduction_of
from app.spreadsheet_csv import SpreadsheetWriter
from app.web import templates

TEMPLATE = "horizon/report.html"
STYLESHEETS = ("css/certificate.css", "horizon/report.css")
METHOD_DOCUMENT = "docs/methods/horizon.md"
# Exposures over the tolerance listed in the PDF; all of them are in the CSV.
LISTED_OVER = 400


@dataclass(frozen=True)
class CameraUsed:
    label: str
    revision: int | None
    focal_length_mm: float
    azimuth_deg: float
    elevation_deg: float
    roll_deg: float
    calibration: HorizonMountCalibration | None
    accepted_by: str | None


@dataclass(frozen=True)
class OverTolerance:
    frame: str
    tilt_deg: float
    roll_deg: float
    pitch_deg: float
    warnings: str


@dataclass(frozen=True)
class ReportContent:
    report: HorizonFlightReport
    lab_name: str
    lab_address: str
    flight: HorizonFlight
    camera: CameraBody
    customer: Customer | None
    reduction: HorizonReduction
    cameras: list[CameraUsed]
    summary: FlightSummary
    over: list[OverTolerance]
    plot_svg: str
    imported_by: str
    reduced_by: str
    prepared_by: str
    approved_by: str | None
    software: str

    @property
    def draft(self) -> bool:
        return self.report.status != APPROVED

    @property
    def uncertainty_statement(self) -> str:
        s = self.summary
        k = COVERAGE_K

        def expanded(u: float | None) -> str:
            return fmt(None if u is None else k * u, 1, "″")

        return (
            f"The expanded uncertainty U = k·u of each exposure's roll and pitch is stated "
            f"with the coverage factor k = {k:g}, for a coverage probability of about 95 %. "
            f"Over this flight U(roll) is {expanded(s.roll_u_median_arcsec)} at the median "
            f"and {expanded(s.roll_u_max_arcsec)} at most; U(pitch) is "
            f"{expanded(s.pitch_u_median_arcsec)} at the median and "
            f"{expanded(s.pitch_u_max_arcsec)} at most. The standard uncertainty u is the "
            f"one the reduction gives for each exposure, from the film points' uncertainty "
            f"of {self.reduction.point_u_mm:g} mm and the contributions the method "
            f"document ({METHOD_DOCUMENT}) lists for this algorithm version."
        )


def _name(db: Session, user_id: int | None) -> str | None:
    if user_id is None:
        return None
    user = db.get(User, user_id)
    return None if user is None else user.name


def _cameras(db: Session, reduction: HorizonReduction) -> list[CameraUsed]:
    ids = [c.mount_calibration_id for c in reduction.cameras if c.mount_calibration_id]
    found = {
        c.id: c
        for c in db.scalars(
            select(HorizonMountCalibration).where(HorizonMountCalibration.id.in_(ids))
        )
    }
    accepted = acceptances(db, ids)
    out = []
    for c in reduction.cameras:
        acceptance = accepted.get(c.mount_calibration_id or 0)
        out.append(
            CameraUsed(
                label=c.label,
                revision=c.camera_revision,
                focal_length_mm=c.focal_length_mm,
                azimuth_deg=c.azimuth_deg,
                elevation_deg=c.elevation_deg,
                roll_deg=c.roll_deg,
                calibration=found.get(c.mount_calibration_id or 0),
                accepted_by=None
                if acceptance is None
                else _name(db, acceptance.accepted_by_id) or "(accepted before four eyes)",
            )
        )
    return out


def _warnings_by_frame(
    db: Session, reduction: HorizonReduction, frames: list[str]
) -> dict[str, str]:
    if not frames:
        return {}
    out: dict[str, list[str]] = {}
    for frame, code, camera in db.execute(
        select(
            HorizonExposure.frame_id, HorizonResultWarning.code, HorizonResultWarning.camera_label
        )
        .join(HorizonResult, HorizonResult.id == HorizonResultWarning.result_id)
        .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
        .where(HorizonResult.reduction_id == reduction.id, HorizonExposure.frame_id.in_(frames))
        .order_by(HorizonResultWarning.id)
    ):
        out.setdefault(frame, []).append(f"{code} ({camera})" if camera else code)
    return {k: ", ".join(v) for k, v in out.items()}


def _over(
    db: Session, reduction: HorizonReduction, series: FlightSeries, tolerance: float
) -> list[OverTolerance]:
    index = np.flatnonzero(over_tolerance(series, tolerance))[:LISTED_OVER].tolist()
    frames = [series.frames[i] for i in index]
    warnings = _warnings_by_frame(db, reduction, frames)
    return [
        OverTolerance(
            series.frames[i],
            float(series.tilt_deg[i]),
            float(series.roll_deg[i]),
            float(series.pitch_deg[i]),
            warnings.get(series.frames[i], ""),
        )
        for i in index
    ]


def report_content(
    db: Session, report: HorizonFlightReport, lab_name: str, lab_address: str
) -> ReportContent:
    flight = get_flight(db, report.flight_id)
    reduction = reduction_of(db, report)
    camera = db.get(CameraBody, flight.camera_id)
    assert camera is not None  # a foreign key
    customer = None if camera.customer_id is None else db.get(Customer, camera.customer_id)
    series = load_series(db, reduction, per_camera=True)
    tolerance = report.tilt_tolerance_deg
    return ReportContent(
        report=report,
        lab_name=lab_name,
        lab_address=lab_address,
        flight=flight,
        camera=camera,
        customer=customer,
        reduction=reduction,
        cameras=_cameras(db, reduction),
        summary=summarise(series, tolerance),
        over=_over(db, reduction, series, tolerance),
        plot_svg=flight_plot_svg(series, tolerance, title=f"{flight.reference}: attitude"),
        imported_by=_name(db, flight.created_by_id) or "—",
        reduced_by=_name(db, reduction.created_by_id) or "—",
        prepared_by=_name(db, report.created_by_id) or "—",
        approved_by=_name(db, report.approved_by_id),
        software=f"camcal {__version__}",
    )


def render_html(content: ReportContent) -> str:
    template = templates.env.get_template(TEMPLATE)
    return template.render(
        r=content,
        plot=svg.as_img(content.plot_svg, "Tilt, roll and pitch along the flight", "hr-plot"),
        summary_lines=summary_lines(content.summary),
        fmt=fmt,
    )


def render_pdf(content: ReportContent) -> RenderedPdf:
    return render_lab_document(render_html(content), STYLESHEETS)


def _number(value: float) -> str:
    return "" if not math.isfinite(value) else repr(float(value))


CSV_HEADER = [
    "frame",
    "tilt_deg",
    "roll_deg",
    "pitch_deg",
    f"U_roll_arcsec_k{COVERAGE_K:g}",
    f"U_pitch_arcsec_k{COVERAGE_K:g}",
    "disagreement_deg",
    "over_tolerance",
    "warned",
]


def report_csv(db: Session, report: HorizonFlightReport) -> str:
    """Every exposure of the reported set: the figures the report states, at full
    precision, with whether each is over the report's tolerance."""
    series = load_series(db, reduction_of(db, report))
    over = over_tolerance(series, report.tilt_tolerance_deg)
    buffer = io.StringIO()
    writer = SpreadsheetWriter(buffer, lineterminator="\n")
    writer.writerow(CSV_HEADER)
    for i, frame in enumerate(series.frames):
        writer.writerow(
            [
                frame,
                _number(series.tilt_deg[i]),
                _number(series.roll_deg[i]),
                _number(series.pitch_deg[i]),
                _number(COVERAGE_K * series.roll_u_arcsec[i]),
                _number(COVERAGE_K * series.pitch_u_arcsec[i]),
                _number(series.disagreement_deg[i]),
                "true" if over[i] else "false",
                "true" if series.warned[i] else "false",
            ]
        )
    return buffer.getvalue()


def filename(report: HorizonFlightReport, suffix: str) -> str:
    draft = "" if report.status == APPROVED else "-DRAFT"
    return f"{report.reference}{draft}.{suffix}"
