"""The reads of a certified session's correction: the session's certificate that stands,
and the correction under way with the certificate it will amend."""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.certificates.models import Certificate, SessionCorrection
from app.certificates.queries import records
from app.certificates.schemas import CertificateStatus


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
