"""Correcting a certified session (ISO/IEC 17025 §7.8.8): a technician opens the
correction with its reason; the readings are revised as new revisions (the ordinary
revision path, ``app.sessions.service.reading_sets.revise_reading_set``); the session is
submitted and reviewed again; its approval amends the certificate
(``amendments.amend_certificate``), which then says what changed and why, and supersedes
the one corrected."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.certificates.models import SessionCorrection
from app.certificates.queries.corrections import valid_certificate_of
from app.errors import Conflict
from app.sessions.queries.records import get_session
from app.sessions.schemas import SessionStatus


def open_correction(
    db: Session, actor: Principal, session_id: int, reason: str
) -> SessionCorrection:
    """Reopen a certified session for correction. Its certificate stays valid until the
    correction is approved; a revoked certificate is not corrected (issue a new one)."""
    session = get_session(db, session_id, for_update=True)
    if session.status != SessionStatus.APPROVED.value:
        raise Conflict(
            f"{session.reference} is {session.status}: only a certified session is reopened "
            "for correction (a session before approval is corrected with revisions)."
        )
    certificate = valid_certificate_of(db, session.id)
    if certificate is None:
        raise Conflict(
            f"{session.reference} has no certificate that stands (it was revoked): there is "
            "nothing to amend."
        )
    correction = SessionCorrection(
        session_id=session.id,
        certificate_id=certificate.id,
        reason=reason,
        opened_by_id=actor.user_id,
    )
    db.add(correction)
    session.status = SessionStatus.CORRECTING.value
    db.flush()
    record_event(
        db,
        actor,
        "open_correction",
        "calibration_session",
        session.id,
        before={"status": SessionStatus.APPROVED.value},
        after={
            "status": session.status,
            "certificate": certificate.number,
            "reason": reason,
            "correction_id": correction.id,
        },
    )
    return correction
