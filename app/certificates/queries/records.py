"""Certificates: issue, amend, revoke, read, list and verify.

An issued certificate is never changed. An amendment is a new revision that names the one
it supersedes and why; the superseded one gets a status row and stays retrievable. A
revocation is a status row too.
"""

from __future__ import annotations

import datetime as dt
import hmac
from dataclasses import dataclass

from sqlalchemy import Select, bindparam, select
from sqlalchemy.orm import InstrumentedAttribute, Session, undefer

from app.audit.service import record_event
from app.auth.principal import Principal
from app.cameras.models import CameraBody
from app.certificates import numbering
from app.certificates.content.assembly import LabIdentity, build_content, instruments_used
from app.certificates.content.changes import changes_since
from app.certificates.content.document import CertificateContent, Supersession
from app.certificates.independence import require_independent
from app.certificates.models import Certificate, CertificateStatusChange
from app.certificates.schemas import CertificateForm, CertificateStatus
from app.certificates.service.issuing import sha256_hex, store_certificate
from app.db import utcnow
from app.errors import Conflict, NotFound
from app.laboratory.service import require_ready_for_issuing
from app.records import flush_or_conflict
from app.sessions.models import CalibrationSession, Result
from app.sessions.queries.records import get_session
from app.sessions.schemas import SessionStatus
from app.signing.keyfiles import KeyRing
from app.signing.signer import lab_signer
from app.signing.verification import SignatureCheck, verify_dcc, verify_pdf

MEDIA_TYPES = {
    CertificateForm.PDF: "application/pdf",
    CertificateForm.CSV: "text/csv; charset=utf-8",
    CertificateForm.XML: "application/xml",
}


def status_of(certificate: Certificate) -> CertificateStatus:
    change = certificate.status_change
    return CertificateStatus(change.status) if change else CertificateStatus.VALID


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


PREVIEW_NUMBER = "(drawn at issue)"


def preview_content(
    db: Session,
    actor: Principal,
    session: CalibrationSession,
    result: Result,
    lab: LabIdentity,
    *,
    corrects: tuple[Certificate, str] | None = None,
) -> CertificateContent:
    """What the certificate of ``result`` would say if ``actor`` approved it now: the
    content the issue assembles (or, for a correction, the amendment of ``corrects``'s
    certificate with its reason), with its number still to be drawn. Writes nothing."""
    issued_at = utcnow()
    instruments = instruments_used(db, session)
    revision, supersedes = 0, None
    if corrects is not None:
        old, reason = corrects
        old_content = CertificateContent.model_validate(
            db.scalar(select(Certificate.content).where(Certificate.id == old.id))
        )
        # As amend_certificate assembles it: the traceability the original stated.
        instruments, revision = old_content.instruments, old.revision + 1
        supersedes = Supersession(
            number=old.number,
            issued_on=old.issued_at.astimezone(dt.UTC).date(),
            pdf_sha256=old.pdf_sha256,
            reason=reason,
            changes=changes_since(db, old, old_content, result),
        )
    return build_content(
        db,
        session=session,
        result=result,
        authorizer=actor,
        lab=lab,
        number=PREVIEW_NUMBER,
        base_number=PREVIEW_NUMBER,
        revision=revision,
        issued_at=issued_at,
        instruments=instruments,
        supersedes=supersedes,
    )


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


def _require_valid(certificate: Certificate, what: str) -> None:
    status = status_of(certificate)
    if status is CertificateStatus.SUPERSEDED:
        raise Conflict(
            f"{certificate.number} is superseded and cannot be {what}: its latest revision can."
        )
    if status is CertificateStatus.REVOKED:
        raise Conflict(f"{certificate.number} is revoked and cannot be {what}.")


def amend_certificate(
    db: Session,
    actor: Principal,
    number: str,
    reason: str,
    lab: LabIdentity,
    ring: KeyRing,
    *,
    reviewed_correction: bool = False,
) -> Certificate:
    """A new revision from the session's current result and today's records of camera
    and customer, keeping the traceability the original stated (the instruments as they
    were calibrated when the measurement was made). The new revision is signed; the one
    it supersedes keeps its stored bytes, signed or not.

    With ``reviewed_correction`` it is the approval of a corrected certified session
    (``app.certificates.service.corrections``): its result may differ from the one certified, and
    the amendment says how. Otherwise (a corrected customer or camera record) the result
    must be the one certified and no correction under way: corrected readings are
    approved on their review page only."""
    require_ready_to_issue(lab)
    old = get_certificate(db, number, for_update=True)
    _require_valid(old, "amended")
    issued_at = utcnow()
    signer = lab_signer(db, ring, issued_at)
    old_content = CertificateContent.model_validate(
        db.scalar(select(Certificate.content).where(Certificate.id == old.id))
    )
    session = get_session(db, old.session_id, for_update=True)
    result = require_independent(db, actor, session)
    if not reviewed_correction and (
        session.status == SessionStatus.CORRECTING.value or result.id != old.result_id
    ):
        raise Conflict(
            f"{session.reference} is being corrected ({session.status}): its amended "
            "certificate is issued when the correction is approved on its review page."
        )
    revision = old.revision + 1
    new_number = numbering.revision_number(old.base_number, revision)
    content = build_content(
        db,
        session=session,
        result=result,
        authorizer=actor,
        lab=lab,
        number=new_number,
        base_number=old.base_number,
        revision=revision,
        issued_at=issued_at,
        instruments=old_content.instruments,
        supersedes=Supersession(
            number=old.number,
            issued_on=old.issued_at.astimezone(dt.UTC).date(),
            pdf_sha256=old.pdf_sha256,
            reason=reason,
            changes=changes_since(db, old, old_content, result),
        ),
    )
    new = store_certificate(
        db, actor, content, session=session, result=result, supersedes=old, signer=signer
    )
    _change_status(db, actor, old, CertificateStatus.SUPERSEDED, reason, superseded_by=new)
    return new


def revoke_certificate(db: Session, actor: Principal, number: str, reason: str) -> Certificate:
    certificate = get_certificate(db, number, for_update=True)
    _require_valid(certificate, "revoked")
    _change_status(db, actor, certificate, CertificateStatus.REVOKED, reason, superseded_by=None)
    return certificate


def _change_status(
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


def list_certificates(
    db: Session,
    *,
    camera_serial: str | None,
    issued_from: dt.date | None,
    issued_to: dt.date | None,
    session_id: int | None = None,
    customer_id: int | None = None,
    limit: int,
    offset: int,
) -> list[tuple[Certificate, Result]]:
    query = select(Certificate, Result).join(Result, Result.id == Certificate.result_id)
    if customer_id is not None:
        # The customer owns the camera now; certificates name the customer of their day.
        query = query.join(
            CalibrationSession, CalibrationSession.id == Certificate.session_id
        ).where(
            CalibrationSession.camera_id.in_(
                select(CameraBody.id).where(CameraBody.customer_id == customer_id)
            )
        )
    if camera_serial:
        query = query.where(Certificate.camera_serial == camera_serial)
    if session_id is not None:
        query = query.where(Certificate.session_id == session_id)
    if issued_from is not None:
        query = query.where(Certificate.issued_at >= _day_start(issued_from))
    if issued_to is not None:
        query = query.where(Certificate.issued_at < _day_start(issued_to + dt.timedelta(days=1)))
    query = query.order_by(Certificate.issued_at.desc(), Certificate.id.desc())
    return [(c, r) for c, r in db.execute(query.limit(limit).offset(offset))]


def _day_start(day: dt.date) -> dt.datetime:
    return dt.datetime.combine(day, dt.time(), tzinfo=dt.UTC)


def result_of(db: Session, certificate: Certificate) -> Result:
    result = db.get(Result, certificate.result_id)
    assert result is not None, "a certificate's result is a foreign key"
    return result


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
