"""Revoking a certificate: a status row with its reason; the certificate and its stored
forms stay as issued."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.certificates.models import Certificate
from app.certificates.queries.records import get_certificate
from app.certificates.schemas import CertificateStatus
from app.certificates.service.status import change_status, require_valid


def revoke_certificate(db: Session, actor: Principal, number: str, reason: str) -> Certificate:
    certificate = get_certificate(db, number, for_update=True)
    require_valid(certificate, "revoked")
    change_status(db, actor, certificate, CertificateStatus.REVOKED, reason, superseded_by=None)
    return certificate
