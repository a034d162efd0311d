"""Issuing a certificate: the first issue of an approved session's result under a new
number, and, for every issue and amendment, storing its rendered forms
(``formats.rendering``) byte for byte, with their hashes and its audit event."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.certificates import numbering
from app.certificates.content.assembly import LabIdentity, build_content, instruments_used
from app.certificates.content.document import CertificateContent
from app.certificates.formats.rendering import Forms, Signing, approval_of, render_forms, sha256_hex
from app.certificates.models import Certificate
from app.db import utcnow
from app.laboratory.service import require_ready_for_issuing
from app.records import flush_or_conflict
from app.sessions.models import CalibrationSession, Result
from app.signing.keyfiles import KeyRing
from app.signing.signer import LabSigner, lab_signer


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
