"""One certificate and what hangs off it: its status, its stored content, its stored forms
(one at a time, without the others' bytes), its revisions, the result it certifies, the
numbers of the revisions it is linked to."""

from __future__ import annotations

from sqlalchemy import Select, bindparam, select
from sqlalchemy.orm import InstrumentedAttribute, Session, undefer

from app.certificates.content.document import CertificateContent
from app.certificates.models import Certificate
from app.certificates.schemas import CertificateForm, CertificateStatus
from app.errors import NotFound
from app.sessions.models import Result

MEDIA_TYPES = {
    CertificateForm.PDF: "application/pdf",
    CertificateForm.CSV: "text/csv; charset=utf-8",
    CertificateForm.XML: "application/xml",
}


def status_of(certificate: Certificate) -> CertificateStatus:
    change = certificate.status_change
    return CertificateStatus(change.status) if change else CertificateStatus.VALID


def get_certificate(db: Session, number: str, *, for_update: bool = False) -> Certificate:
    certificate = db.scalar(
        select(Certificate).where(Certificate.number == number).with_for_update(of=Certificate)
        if for_update
        else select(Certificate).where(Certificate.number == number)
    )
    if certificate is None:
        raise NotFound(f"There is no certificate {number}.")
    return certificate


def content_of(db: Session, number: str) -> tuple[Certificate, CertificateContent]:
    certificate = db.scalar(
        select(Certificate)
        .where(Certificate.number == number)
        .options(undefer(Certificate.content))
    )
    if certificate is None:
        raise NotFound(f"There is no certificate {number}.")
    return certificate, CertificateContent.model_validate(certificate.content)


def _form_query(
    data: InstrumentedAttribute[bytes], sha256: InstrumentedAttribute[str]
) -> Select[bytes, str]:
    return select(data, sha256).where(Certificate.number == bindparam("number"))


# Built once: downloads are the busiest certificate route, and building the statement (and
# its cache key) cost as much as running it.
_FORM_QUERIES = {
    CertificateForm.PDF: _form_query(Certificate.pdf, Certificate.pdf_sha256),
    CertificateForm.CSV: _form_query(Certificate.csv, Certificate.csv_sha256),
    CertificateForm.XML: _form_query(Certificate.dcc_xml, Certificate.dcc_sha256),
}


def form_bytes(db: Session, number: str, form: CertificateForm) -> tuple[bytes, str]:
    """One stored form and its stored SHA-256, loading no other column's bytes."""
    row = db.execute(_FORM_QUERIES[form], {"number": number}).first()
    if row is None:
        raise NotFound(f"There is no certificate {number}.")
    return bytes(row[0]), str(row[1])


def numbers_by_id(db: Session, ids: set[int]) -> dict[int, str]:
    if not ids:
        return {}
    rows = db.execute(select(Certificate.id, Certificate.number).where(Certificate.id.in_(ids)))
    return {i: n for i, n in rows}


def revisions_of(db: Session, base_number: str) -> list[Certificate]:
    return list(
        db.scalars(
            select(Certificate)
            .where(Certificate.base_number == base_number)
            .order_by(Certificate.revision)
        )
    )


def result_of(db: Session, certificate: Certificate) -> Result:
    result = db.get(Result, certificate.result_id)
    assert result is not None, "a certificate's result is a foreign key"
    return result
