"""Rendering a certificate's three forms and storing them, byte for byte, with their hashes.

An issued certificate is signed by the lab (``app.signing``) in this order: the DCC XML is
rendered and signed, exactly those bytes are attached to the PDF/A-3, and the PDF is
signed last; the signed bytes are what is stored and hashed.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.certificates import numbering
from app.certificates.content.assembly import LabIdentity, build_content, instruments_used
from app.certificates.content.document import CertificateContent
from app.certificates.formats.csv import render_csv
from app.certificates.formats.dcc.document import DccInvalidError, render_dcc, validate
from app.certificates.formats.pdf import EmbeddedFile, render_pdf
from app.certificates.models import Certificate
from app.db import utcnow
from app.errors import DomainError
from app.laboratory.service import require_ready_for_issuing
from app.records import flush_or_conflict
from app.sessions.models import CalibrationSession, Result
from app.signing.dcc import sign_dcc
from app.signing.keyfiles import KeyRing
from app.signing.pdf import Approval, sign_pdf
from app.signing.signer import LabSigner, lab_signer


class CertificateNotIssuableError(DomainError):
    status = 500
    slug = "certificate-not-issuable"
    title = "The certificate could not be produced"


@dataclass(frozen=True)
class Forms:
    pdf: bytes
    csv: bytes
    xml: bytes
    page_count: int


def sha256_hex(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def associated_files(number: str, csv: bytes, xml: bytes) -> list[EmbeddedFile]:
    """The machine-readable forms, as the PDF/A carries them."""
    return [
        EmbeddedFile(
            f"{number}.xml", xml, "Digital Calibration Certificate (PTB DCC 3.2.0)", "Alternative"
        ),
        EmbeddedFile(f"{number}.csv", csv, "Results, one row per result", "Data"),
    ]


def approval_of(content: CertificateContent, role: str) -> Approval:
    """The approval the PDF's signature names: the authoriser, in the role they acted in."""
    return Approval(
        certificate_number=content.number,
        authoriser_name=content.authorized_by.name,
        authoriser_role=role,
        approved_at=content.issued_at,
    )


@dataclass(frozen=True)
class Signing:
    """Who signs a certificate (the lab's key) and the approval its signature names."""

    signer: LabSigner
    approval: Approval


def render_forms(content: CertificateContent, signing: Signing | None = None) -> Forms:
    """The CSV, the DCC XML (refused unless it validates) and the PDF/A, which carries the
    other two inside it as associated files. With ``signing``, the DCC is signed before it
    is validated and attached, and the PDF is signed last, so each signature covers the
    final bytes (the issuing path always signs)."""
    csv = render_csv(content)
    xml = render_dcc(content)
    if signing is not None:
        xml = sign_dcc(xml, signing.signer, at=content.issued_at)
    try:
        validate(xml)
    except DccInvalidError as exc:
        raise CertificateNotIssuableError(
            f"The DCC XML of {content.number} does not validate against the DCC 3.2.0 "
            f"schema ({exc}); nothing was issued."
        ) from exc
    pdf = render_pdf(content, associated_files(content.number, csv, xml))
    if not pdf.data.startswith(b"%PDF-") or pdf.page_count < 1:
        raise CertificateNotIssuableError(f"The PDF of {content.number} came out empty.")
    data = pdf.data
    if signing is not None:
        data = sign_pdf(data, signing.signer, signing.approval, at=content.issued_at)
    return Forms(pdf=data, csv=csv, xml=xml, page_count=pdf.page_count)


def metadata(certificate: Certificate) -> dict[str, Any]:
    """What the audit trail records of an issued certificate: everything but the bytes,
    which the hashes stand for."""
    return {
        "number": certificate.number,
        "revision": certificate.revision,
        "session_id": certificate.session_id,
        "result_id": certificate.result_id,
        "camera_serial": certificate.camera_serial,
        "supersedes_id": certificate.supersedes_id,
        "amendment_reason": certificate.amendment_reason,
        "page_count": certificate.page_count,
        "pdf_sha256": certificate.pdf_sha256,
        "csv_sha256": certificate.csv_sha256,
        "dcc_sha256": certificate.dcc_sha256,
    }


def store_certificate(
    db: Session,
    actor: Principal,
    content: CertificateContent,
    *,
    session: CalibrationSession,
    result: Result,
    supersedes: Certificate | None,
    signer: LabSigner,
) -> Certificate:
    """Render, sign and store a new certificate. The signer is asked for before anything
    is rendered or numbered (:func:`app.signing.signer.lab_signer`), so a lab without a
    usable key is refused with nothing written."""
    forms = render_forms(content, Signing(signer, approval_of(content, actor.role.value)))
    return store_forms(
        db, actor, content, forms, session=session, result=result, supersedes=supersedes
    )


def store_forms(
    db: Session,
    actor: Principal,
    content: CertificateContent,
    forms: Forms,
    *,
    session: CalibrationSession,
    result: Result,
    supersedes: Certificate | None,
) -> Certificate:
    """Store rendered forms as they are, with their hashes, and audit the issue."""
    certificate = Certificate(
        number=content.number,
        base_number=content.base_number,
        revision=content.revision,
        session_id=session.id,
        result_id=result.id,
        camera_id=session.camera_id,
        camera_serial=content.item.serial,
        supersedes_id=supersedes.id if supersedes else None,
        amendment_reason=content.supersedes.reason if content.supersedes else None,
        calibrated_on=content.calibrated_on,
        issued_at=content.issued_at,
        issued_by_id=actor.user_id,
        performed_by_id=session.performed_by_id,
        page_count=forms.page_count,
        content=content.model_dump(mode="json"),
        pdf=forms.pdf,
        pdf_sha256=sha256_hex(forms.pdf),
        csv=forms.csv,
        csv_sha256=sha256_hex(forms.csv),
        dcc_xml=forms.xml,
        dcc_sha256=sha256_hex(forms.xml),
        verification_code=content.verification_code,
    )
    db.add(certificate)
    flush_or_conflict(
        db, f"Certificate {content.number} was issued by someone else at the same moment."
    )
    record_event(db, actor, "issue", "certificate", certificate.number, after=metadata(certificate))
    return certificate


def require_ready_to_issue(lab: LabIdentity) -> None:
    """Whatever must hold before any certificate (first issue or amendment) is made."""
    require_ready_for_issuing(lab)


def issue_certificate(
    db: Session,
    actor: Principal,
    session: CalibrationSession,
    result: Result,
    lab: LabIdentity,
    ring: KeyRing,
) -> Certificate:
    """The first issue of an approved session's certificate, under a new number, signed
    with the lab's key. Without a key that may sign, :class:`~app.signing.errors.
    NoSigningKey` (409) is raised before a number is drawn."""
    require_ready_to_issue(lab)
    issued_at = utcnow()
    signer = lab_signer(db, ring, issued_at)
    base = numbering.base_number(issued_at.year, numbering.next_sequence(db, issued_at.year))
    content = build_content(
        db,
        session=session,
        result=result,
        authorizer=actor,
        lab=lab,
        number=base,
        base_number=base,
        revision=0,
        issued_at=issued_at,
        instruments=instruments_used(db, session),
        supersedes=None,
    )
    return store_certificate(
        db, actor, content, session=session, result=result, supersedes=None, signer=signer
    )
