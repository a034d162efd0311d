"""REST routes: review decisions on sessions, certificates and their three forms, and the
public verification of a certificate by its number."""

from __future__ import annotations

import base64
import datetime as dt
from collections.abc import Sequence
from typing import Annotated, Any

from fastapi import File, Request, UploadFile, status
from fastapi.responses import Response
from sqlalchemy.orm import Session

from app.auth.dependencies import Public, Reviewer, Technician, Viewer
from app.body_limits import accepts_upload
from app.certificates.content.assembly import LabIdentity
from app.certificates.models import Certificate
from app.certificates.queries import listing, records, reviews, verifications
from app.certificates.schemas import (
    AmendRequest,
    ApproveRequest,
    CertificateForm,
    CertificatePage,
    CertificateRead,
    CorrectionRead,
    CorrectionRequest,
    FormLinks,
    ReturnRequest,
    ReviewRead,
    RevokeRequest,
    SignatureProblemRead,
    SignatureRead,
    VerificationRead,
)
from app.certificates.service import amendments, corrections, decisions, revocation
from app.deps import Db, read_only, short_read
from app.errors import InvalidInput, PermissionDenied
from app.laboratory.service import DEFAULT_COUNTRY, effective_laboratory
from app.pagination import Limit, Offset, PathId, QueryId
from app.reductions.conformity import Verdict
from app.routing import api_router
from app.schemas import IdentifierText
from app.sessions.models import Result
from app.signing.keyfiles import KeyRing
from app.signing.verification import SignatureCheck

MAX_UPLOAD_BYTES = 20 * 1024 * 1024
API = "/api/v1/certificates"

reviews_router = api_router(prefix="/api/v1/sessions", tags=["reviews"])
router = api_router(prefix=API, tags=["certificates"])
# Public by design (the permission walk lists it among the deliberate public routes);
# docs/certificates.md describes it.
verify_router = api_router(prefix="/api/v1/verify", tags=["verification"])


def lab_identity(request: Request, db: Session) -> LabIdentity:
    """The laboratory as its settings stand now, the environment's defaults under them."""
    lab = effective_laboratory(db, request.app.state.settings)
    return LabIdentity(
        lab.name,
        lab.address,
        lab.public_base_url,
        lab.country or DEFAULT_COUNTRY,
        loopback_confirmed=lab.loopback_confirmed,
        accreditation=" ".join(
            part for part in (lab.accreditation_body, lab.accreditation_number) if part
        ),
    )


def key_ring(request: Request) -> KeyRing:
    """The lab's signing keys as this process read them (``create_app``'s lifespan)."""
    ring: KeyRing = request.app.state.key_ring
    return ring


def links(number: str, lab: LabIdentity, code: str | None = None) -> FormLinks:
    return FormLinks(
        pdf=f"{API}/{number}/pdf",
        csv=f"{API}/{number}/csv",
        xml=f"{API}/{number}/xml",
        verify=lab.verify_url(number, code),
    )


def to_read(
    certificate: Certificate, result: Result, numbers: dict[int, str], lab: LabIdentity
) -> CertificateRead:
    change = certificate.status_change
    return CertificateRead(
        number=certificate.number,
        base_number=certificate.base_number,
        revision=certificate.revision,
        status=records.status_of(certificate),
        status_reason=change.reason if change else None,
        status_changed_at=change.changed_at if change else None,
        supersedes=numbers.get(certificate.supersedes_id) if certificate.supersedes_id else None,
        superseded_by=numbers.get(change.superseded_by_id)
        if change and change.superseded_by_id
        else None,
        amendment_reason=certificate.amendment_reason,
        session_id=certificate.session_id,
        result_id=certificate.result_id,
        camera_id=certificate.camera_id,
        camera_serial=certificate.camera_serial,
        calibrated_on=certificate.calibrated_on,
        issued_at=certificate.issued_at,
        issued_by_id=certificate.issued_by_id,
        performed_by_id=certificate.performed_by_id,
        page_count=certificate.page_count,
        theta_rad=result.theta_rad,
        expanded_uncertainty_rad=result.expanded_uncertainty_rad,
        coverage_factor=result.coverage_factor,
        verdict=Verdict(result.verdict),
        pdf_sha256=certificate.pdf_sha256,
        csv_sha256=certificate.csv_sha256,
        dcc_sha256=certificate.dcc_sha256,
        links=links(certificate.number, lab, certificate.verification_code),
    )


def linked_numbers(db: Session, certificates: Sequence[Certificate]) -> dict[int, str]:
    """The numbers of the revisions these certificates supersede or are superseded by, in
    one query."""
    ids: set[int] = set()
    for certificate in certificates:
        if certificate.supersedes_id:
            ids.add(certificate.supersedes_id)
        if certificate.status_change and certificate.status_change.superseded_by_id:
            ids.add(certificate.status_change.superseded_by_id)
    return records.numbers_by_id(db, ids)


def read_one(db: Session, certificate: Certificate, lab: LabIdentity) -> CertificateRead:
    numbers = linked_numbers(db, [certificate])
    return to_read(certificate, records.result_of(db, certificate), numbers, lab)


@reviews_router.post("/{session_id}/approve", status_code=status.HTTP_201_CREATED)
def approve_session(
    session_id: PathId,
    request: Request,
    db: Db,
    actor: Reviewer,
    data: ApproveRequest,
) -> CertificateRead:
    """Approve a submitted session's result ``result_id`` and issue its certificate.
    Refused to whoever performed the session or entered its readings, and refused (409,
    naming the current result) when the session's current result is another one.

    This is the machine path: a token stands for its owner, so no password is asked. A
    browser's signed-in session is refused here (403): in a browser, approval is a
    signature given on the review page, with the reviewer's password."""
    if actor.via == "cookie":
        raise PermissionDenied(
            f"In the browser, approve on the review page (/reviews/{session_id}), which asks "
            "for your password; the API approves with a token."
        )
    lab = lab_identity(request, db)
    certificate = decisions.approve_session(
        db, actor, session_id, data.result_id, data.comment, lab, key_ring(request)
    )
    return read_one(db, certificate, lab)


@reviews_router.post("/{session_id}/return")
def return_session(session_id: PathId, data: ReturnRequest, db: Db, actor: Reviewer) -> ReviewRead:
    """Return a submitted session to its technician, with what to correct. It becomes
    editable again and is resubmitted with the ordinary submit."""
    return ReviewRead.model_validate(decisions.return_session(db, actor, session_id, data.comment))


@reviews_router.post("/{session_id}/corrections", status_code=status.HTTP_201_CREATED)
def open_correction(
    session_id: PathId, data: CorrectionRequest, db: Db, actor: Technician
) -> CorrectionRead:
    """Reopen a certified session to correct its readings (ISO/IEC 17025 §7.8.8). Revise
    its sets, submit it, and its approval issues an amended certificate that supersedes
    the current one and says what changed and why."""
    correction = corrections.open_correction(db, actor, session_id, data.reason)
    certificate = db.get(Certificate, correction.certificate_id)
    assert certificate is not None
    return CorrectionRead(
        id=correction.id,
        session_id=correction.session_id,
        certificate=certificate.number,
        reason=correction.reason,
        opened_by_id=correction.opened_by_id,
        opened_at=correction.opened_at,
    )


@reviews_router.get("/{session_id}/reviews")
def list_reviews(session_id: PathId, db: Db, _: Viewer) -> list[ReviewRead]:
    return [ReviewRead.model_validate(r) for r in reviews.reviews_of(db, session_id)]


@router.get("")
def list_certificates(
    request: Request,
    db: Db,
    _: Viewer,
    camera_serial: IdentifierText | None = None,
    issued_from: dt.date | None = None,
    issued_to: dt.date | None = None,
    session_id: QueryId | None = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> CertificatePage:
    """Certificates by the camera serial they certify and the date range of issue (UTC,
    both ends inclusive), newest first."""
    rows = listing.list_certificates(
        db,
        camera_serial=camera_serial,
        issued_from=issued_from,
        issued_to=issued_to,
        session_id=session_id,
        limit=limit + 1,
        offset=offset,
    )
    lab = lab_identity(request, db)
    numbers = linked_numbers(db, [c for c, _ in rows[:limit]])
    return CertificatePage.of(rows, limit, offset, lambda row: to_read(*row, numbers, lab))


@router.get("/{number}")
def get_certificate(number: IdentifierText, request: Request, db: Db, _: Viewer) -> CertificateRead:
    return read_one(db, records.get_certificate(db, number), lab_identity(request, db))


def form_responses(media_type: str) -> dict[int | str, dict[str, Any]]:
    return {
        200: {
            "description": "The stored bytes, as issued; ETag is their SHA-256.",
            "content": {media_type: {"schema": {"type": "string", "format": "binary"}}},
        },
        304: {"description": "If-None-Match named the issued bytes: the copy is current."},
    }


def download(request: Request, db: Session, number: str, form: CertificateForm) -> Response:
    """The stored bytes, as issued. Their hash is the ETag: a client holding a copy can ask
    whether it is still the issued one, and gets 304 without the body."""
    data, sha = records.form_bytes(db, number, form)
    etag = f'"{sha}"'
    headers = {
        "ETag": etag,
        "Cache-Control": "private, max-age=31536000, immutable",
        "Repr-Digest": f"sha-256=:{base64.b64encode(bytes.fromhex(sha)).decode()}:",
        "Content-Disposition": f'attachment; filename="{number}.{form.value}"',
    }
    if request.headers.get("if-none-match") == etag:
        return Response(status_code=304, headers=headers)
    return Response(data, media_type=records.MEDIA_TYPES[form], headers=headers)


@router.get("/{number}/pdf", response_class=Response, responses=form_responses("application/pdf"))
@short_read
def download_pdf(number: IdentifierText, request: Request, db: Db, _: Viewer) -> Response:
    """The PDF/A-3b document; it carries the CSV and the DCC XML as associated files."""
    return download(request, db, number, CertificateForm.PDF)


@router.get("/{number}/csv", response_class=Response, responses=form_responses("text/csv"))
@short_read
def download_csv(number: IdentifierText, request: Request, db: Db, _: Viewer) -> Response:
    return download(request, db, number, CertificateForm.CSV)


@router.get("/{number}/xml", response_class=Response, responses=form_responses("application/xml"))
@short_read
def download_xml(number: IdentifierText, request: Request, db: Db, _: Viewer) -> Response:
    """The Digital Calibration Certificate (PTB DCC 3.2.0), validated before issue."""
    return download(request, db, number, CertificateForm.XML)


@router.post("/{number}/amend", status_code=status.HTTP_201_CREATED)
def amend_certificate(
    number: IdentifierText, data: AmendRequest, request: Request, db: Db, actor: Reviewer
) -> CertificateRead:
    """Issue the next revision; this one is marked superseded and stays retrievable.

    Like approval, an amendment is a signature: with a token here, and in a browser on the
    certificate's page, which asks for the reviewer's password (a signed-in browser
    session is refused here, 403)."""
    if actor.via == "cookie":
        raise PermissionDenied(
            f"In the browser, amend on the certificate's page (/certificates/{number}), which "
            "asks for your password; the API amends with a token."
        )
    lab = lab_identity(request, db)
    certificate = amendments.amend_certificate(
        db, actor, number, data.reason, lab, key_ring(request)
    )
    return read_one(db, certificate, lab)


@router.post("/{number}/revoke")
def revoke_certificate(
    number: IdentifierText, data: RevokeRequest, request: Request, db: Db, actor: Reviewer
) -> CertificateRead:
    """Withdraw the certificate. With a token here; in a browser on the certificate's
    page, which asks for the reviewer's password (a signed-in browser is refused, 403)."""
    if actor.via == "cookie":
        raise PermissionDenied(
            f"In the browser, revoke on the certificate's page (/certificates/{number}), which "
            "asks for your password; the API revokes with a token."
        )
    certificate = revocation.revoke_certificate(db, actor, number, data.reason)
    return read_one(db, certificate, lab_identity(request, db))


def signature_read(check: SignatureCheck) -> SignatureRead:
    return SignatureRead(
        form=check.form,
        valid=check.valid,
        signer=check.signer_subject,
        key_id=check.key_id,
        key_name=check.key_name,
        certificate_sha256=check.certificate_sha256,
        current_at_issue=check.current_at_issue,
        key_state_at_issue=check.key_state_at_issue.value if check.key_state_at_issue else None,
        problems=[
            SignatureProblemRead(failure=p.failure.value, message=p.message) for p in check.problems
        ],
    )


def verification(
    db: Session,
    number: str,
    checked: str | None,
    data: bytes | None = None,
    *,
    code: str | None = None,
    signed_in: bool = False,
) -> VerificationRead:
    found = verifications.verify(db, number, checked, data, code=code, signed_in=signed_in)
    certificate = found.certificate
    if certificate is None:
        return VerificationRead(number=number, found=False, checked_sha256=found.checked_sha256)
    if not found.disclosed:
        # The number alone: whether it exists and its status, nothing of what it says.
        return VerificationRead(
            number=number,
            found=True,
            status=found.status,
            details_shown=False,
            checked_sha256=found.checked_sha256,
            matches=None if found.checked_sha256 is None else False,
            signature=signature_read(found.signature) if found.signature else None,
        )
    change = certificate.status_change
    return VerificationRead(
        number=number,
        found=True,
        status=found.status,
        details_shown=True,
        status_reason=change.reason if change else None,
        status_changed_on=change.changed_at.date() if change else None,
        superseded_by=found.successor,
        superseded_by_status=found.successor_status,
        superseded_by_reason=found.successor_reason,
        supersedes=found.predecessor,
        issued_on=certificate.issued_at.date(),
        laboratory=found.laboratory,
        item=found.item,
        pdf_sha256=certificate.pdf_sha256,
        checked_sha256=found.checked_sha256,
        matches=None if found.checked_sha256 is None else found.matched_form is not None,
        matched_form=found.matched_form,
        signature=signature_read(found.signature) if found.signature else None,
    )


def upload_bytes(upload: UploadFile) -> bytes:
    """The uploaded file, read in chunks and refused beyond :data:`MAX_UPLOAD_BYTES`."""
    chunks: list[bytes] = []
    size = 0
    while chunk := upload.file.read(1024 * 1024):
        size += len(chunk)
        if size > MAX_UPLOAD_BYTES:
            raise InvalidInput.on("file", "max_size", "a certificate is never this large")
        chunks.append(chunk)
    return b"".join(chunks)


def _checked_digest(sha256: str | None) -> str | None:
    if sha256 is None:
        return None
    text = sha256.strip().lower()
    if len(text) != 64 or any(ch not in "0123456789abcdef" for ch in text):
        raise InvalidInput.on("sha256", "hex_digest", "give the 64 hex digits of a SHA-256")
    return text


@verify_router.get("/{number}", dependencies=[Public])
def verify(
    number: IdentifierText,
    db: Db,
    sha256: str | None = None,
    code: IdentifierText | None = None,
) -> VerificationRead:
    """Whether certificate ``number`` exists and stands. What it certifies (the item, the
    laboratory, dates, reasons) only with the ``code`` printed on it, or with ``sha256``
    of one of its forms as issued: the numbers are sequential, so the number alone must
    not let anyone read the register."""
    return verification(db, number, _checked_digest(sha256), code=code)


@verify_router.post("/{number}", dependencies=[Public])
@read_only
@accepts_upload(MAX_UPLOAD_BYTES)
def verify_upload(
    number: IdentifierText, db: Db, file: Annotated[UploadFile, File()]
) -> VerificationRead:
    """Check an uploaded file against the stored hashes of certificate ``number``, and the
    signature of an uploaded PDF or DCC: which key signed it, whether that key was current
    at issue, and what failed for a file that was changed."""
    data = upload_bytes(file)
    return verification(db, number, verifications.digest_of(data), data)
