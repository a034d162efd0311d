"""Correcting a certified session (ISO/IEC 17025 §7.8.8): a technician opens the
correction with its reason; the readings are revised as new revisions (the ordinary
revision path, ``app.sessions.service.reading_sets.revise_reading_set``); the session is
submitted and reviewed again; its approval amends the certificate
(``amendments.amend_certificate``), which then says what changed and why, and supersedes
the one corrected."""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.certificates.models import Certificate, SessionCorrection
from app.certificates.queries import records
from app.certificates.schemas import CertificateStatus
from app.errors import Conflict
from app.sessions.queries.records import get_session
from app.sessions.schemas import SessionStatus


def valid_certificate_of(db: Session, session_id: int) -> Certificate | None:
    """The session's certificate that stands (its latest revision, unless revoked)."""
    latest = db.scalar(
        select(Certificate)
        .where(Certificate.session_id == session_id)
        .order_by(Certificate.issued_at.desc(), Certificate.id.desc())
        .limit(1)
    )
    if latest is None or records.status_of(latest) is not CertificateStatus.VALID:
        return None
    return latest


def open_correction_of(
    db: Session, session_id: int
) -> tuple[SessionCorrection, Certificate] | None:
    """The correction under way, with the certificate it corrects: the latest one opened,
    while that certificate still stands (its approval supersedes it and so closes it)."""
    correction = db.scalar(
        select(SessionCorrection)
        .where(SessionCorrection.session_id == session_id)
        .order_by(SessionCorrection.id.desc())
        .limit(1)
    )
    if correction is None:
        return None
    certificate = db.get(Certificate, correction.certificate_id)
    assert certificate is not None, "a correction's certificate is a foreign key"
    if records.status_of(certificate) is not CertificateStatus.VALID:
        return None
    return correction, certificate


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
