"""A certificate's status change, as an amendment (superseded) or a revocation writes it:
the check that the certificate still stands, and the status row with its audit event."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.certificates.models import Certificate, CertificateStatusChange
from app.certificates.queries.records import status_of
from app.certificates.schemas import CertificateStatus
from app.errors import Conflict
from app.records import flush_or_conflict


def require_valid(certificate: Certificate, what: str) -> None:
    """Refused (409) unless ``certificate`` stands: neither superseded nor revoked."""
    status = status_of(certificate)
    if status is CertificateStatus.SUPERSEDED:
        raise Conflict(
            f"{certificate.number} is superseded and cannot be {what}: its latest revision can."
        )
    if status is CertificateStatus.REVOKED:
        raise Conflict(f"{certificate.number} is revoked and cannot be {what}.")


def change_status(
    db: Session,
    actor: Principal,
    certificate: Certificate,
    status: CertificateStatus,
    reason: str,
    *,
    superseded_by: Certificate | None,
) -> None:
    change = CertificateStatusChange(
        certificate_id=certificate.id,
        status=status.value,
        reason=reason,
        superseded_by_id=superseded_by.id if superseded_by else None,
        changed_by_id=actor.user_id,
    )
    db.add(change)
    flush_or_conflict(
        db, f"{certificate.number} was amended or revoked by someone else at the same moment."
    )
    db.refresh(certificate, ["status_change"])
    record_event(
        db,
        actor,
        "supersede" if status is CertificateStatus.SUPERSEDED else "revoke",
        "certificate",
        certificate.number,
        before={"status": CertificateStatus.VALID.value},
        after={
            "status": status.value,
            "reason": reason,
            "superseded_by": superseded_by.number if superseded_by else None,
        },
    )
