"""The certificates issued from a session, read: the session's result page lists them.

A read of certificates, so it lives with them: sessions lie below certificates in the
domain order (certificates import sessions, never back)."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.auth.models import User
from app.certificates.models import Certificate, CertificateStatusChange


@dataclass(frozen=True)
class IssuedCertificate:
    """A certificate issued from a session, and who approved it for issue."""

    number: str
    revision: int
    issued_at: dt.datetime
    approver: str
    status: str


def certificates_of(db: Session, session_id: int) -> list[IssuedCertificate]:
    """The session's certificates, the first one first (amendments after it)."""
    rows = db.execute(
        select(
            Certificate.number,
            Certificate.revision,
            Certificate.issued_at,
            User.name,
            CertificateStatusChange.status,
        )
        .join(User, User.id == Certificate.issued_by_id)
        .outerjoin(
            CertificateStatusChange, CertificateStatusChange.certificate_id == Certificate.id
        )
        .where(Certificate.session_id == session_id)
        .order_by(Certificate.revision, Certificate.id)
    )
    return [
        IssuedCertificate(row.number, row.revision, row.issued_at, row.name, row.status or "valid")
        for row in rows
    ]
