"""What an amendment says changed (ISO/IEC 17025 §7.8.8.2): the reading sets corrected
since the superseded certificate, with their reasons, and its result against the new."""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.certificates.content.document import CertificateContent
from app.certificates.models import Certificate
from app.reductions.angles import format_arcsec
from app.sessions.models import ReadingSet, Result


def result_text(theta_arcsec: float, u_arcsec: float, verdict: str) -> str:
    """``ϑ = +6.2″ ± 1.9″ (pass)``, as the amendment states old and new."""
    return (
        f"ϑ = {format_arcsec(theta_arcsec, 1)} ± {abs(u_arcsec):.1f}″ ({verdict.replace('_', ' ')})"
    )


def changes_since(
    db: Session, old: Certificate, old_content: CertificateContent, result: Result
) -> list[str]:
    """Each reading set revised since ``old`` was issued, with its reason, and the result
    ``old`` certified against ``result``. Nothing when the result is the one certified
    (an amendment of the customer's or the camera's records alone)."""
    if result.id == old.result_id:
        return []
    revised = db.scalars(
        select(ReadingSet)
        .where(ReadingSet.session_id == old.session_id, ReadingSet.created_at > old.issued_at)
        .order_by(ReadingSet.set_number, ReadingSet.revision)
    )
    changes = [
        f"Reading set {s.set_number} corrected (revision {s.revision}): {s.reason}"
        for s in revised
        if s.replaces_id is not None
    ]
    was = result_text(
        old_content.results.theta_arcsec,
        old_content.results.expanded_uncertainty_arcsec,
        old_content.conformity.verdict,
    )
    now = result_text(
        float(result.detail["theta_arcsec"]),
        float(result.detail["expanded_uncertainty_arcsec"]),
        result.verdict,
    )
    changes.append(f"The result was {was} on {old.number}; it is now {now}.")
    return changes
