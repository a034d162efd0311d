"""Verification of a certificate by its number (public): whether it stands, what it
certifies when that may be shown, and whether a file is one of its forms as issued, with
the lab's signature on it."""

from __future__ import annotations

import datetime as dt
import hmac
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.certificates.formats.rendering import sha256_hex
from app.certificates.models import Certificate
from app.certificates.queries.records import numbers_by_id, status_of
from app.certificates.schemas import CertificateForm, CertificateStatus
from app.signing.verification import SignatureCheck, verify_dcc, verify_pdf


@dataclass(frozen=True)
class Verification:
    certificate: Certificate | None
    status: CertificateStatus | None
    successor: str | None
    predecessor: str | None
    item: str | None
    laboratory: str | None
    checked_sha256: str | None
    matched_form: CertificateForm | None
    signature: SignatureCheck | None = None
    # Whether what the certificate certifies may be shown (app.certificates.api.verify).
    disclosed: bool = False
    # The successor's own standing: a revoked amendment must show on what it superseded.
    successor_status: CertificateStatus | None = None
    successor_reason: str | None = None


def _starts_like_xml(data: bytes) -> bool:
    return data.removeprefix(b"\xef\xbb\xbf").lstrip()[:1] == b"<"


def check_signature(
    db: Session, data: bytes, *, issued_at: dt.datetime | None
) -> SignatureCheck | None:
    """The lab's signature on an uploaded PDF or DCC (told apart by their first bytes);
    None for anything else, such as the CSV, which carries no signature."""
    if data.startswith(b"%PDF-"):
        return verify_pdf(db, data, issued_at=issued_at)
    if _starts_like_xml(data):
        return verify_dcc(db, data, issued_at=issued_at)
    return None


def verify(
    db: Session,
    number: str,
    checked_sha256: str | None,
    data: bytes | None = None,
    *,
    code: str | None = None,
    signed_in: bool = False,
) -> Verification:
    """Whether ``number`` stands, and whether a file with ``checked_sha256`` is one of its
    forms exactly as issued. A file is checked against the stored hashes, never trusted
    for what it says about itself; given its bytes (``data``), its signature is checked
    too, against the lab's key certificates."""
    certificate = db.scalar(select(Certificate).where(Certificate.number == number))
    if certificate is None:
        return Verification(None, None, None, None, None, None, checked_sha256, None)
    change = certificate.status_change
    linked = numbers_by_id(
        db,
        {i for i in (certificate.supersedes_id, change.superseded_by_id if change else None) if i},
    )
    matched = None
    if checked_sha256 is not None:
        for form, stored in (
            (CertificateForm.PDF, certificate.pdf_sha256),
            (CertificateForm.CSV, certificate.csv_sha256),
            (CertificateForm.XML, certificate.dcc_sha256),
        ):
            if hmac.compare_digest(stored, checked_sha256.lower()):
                matched = form
    stored_code = certificate.verification_code
    # In constant time: how long a comparison takes must not tell how much of a guess fits.
    code_fits = bool(
        code
        and stored_code
        and hmac.compare_digest(code.strip().upper().encode(), stored_code.encode())
    )
    disclosed = signed_in or code_fits or matched is not None
    content = db.scalar(select(Certificate.content).where(Certificate.id == certificate.id))
    item = content["item"] if content else {}
    successor = (
        db.get(Certificate, change.superseded_by_id) if change and change.superseded_by_id else None
    )
    return Verification(
        certificate=certificate,
        status=status_of(certificate),
        successor=linked.get(change.superseded_by_id)
        if change and change.superseded_by_id
        else None,
        predecessor=linked.get(certificate.supersedes_id) if certificate.supersedes_id else None,
        item=f"{item.get('description', '')}, serial {item.get('serial', '')}",
        laboratory=content["lab"]["name"] if content else None,
        checked_sha256=checked_sha256.lower() if checked_sha256 else None,
        matched_form=matched,
        signature=check_signature(db, data, issued_at=certificate.issued_at)
        if data is not None
        else None,
        disclosed=disclosed,
        successor_status=status_of(successor) if successor else None,
        successor_reason=successor.status_change.reason
        if successor and successor.status_change
        else None,
    )


def digest_of(data: bytes) -> str:
    return sha256_hex(data)
