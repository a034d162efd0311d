from __future__ import annotations

import datetime as dt
from enum import StrEnum

from pydantic import BaseModel, Field

from app.reductions.conformity import Verdict
from app.schemas import InputSchema, PageMeta, ReadSchema, RecordId


class ReviewDecision(StrEnum):
    APPROVED = "approved"
    RETURNED = "returned"


class CertificateStatus(StrEnum):
    VALID = "valid"
    SUPERSEDED = "superseded"
    REVOKED = "revoked"


class CertificateForm(StrEnum):
    PDF = "pdf"
    CSV = "csv"
    XML = "xml"


class ApproveRequest(InputSchema):
    result_id: RecordId = Field(
        description="The result the reviewer reviewed: the approval is refused (409) unless "
        "it is still the session's current result."
    )
    comment: str = Field(default="", max_length=2000)


class ReturnRequest(InputSchema):
    comment: str = Field(
        min_length=3, max_length=2000, description="What the technician must correct."
    )


class AmendRequest(InputSchema):
    reason: str = Field(
        min_length=3, max_length=2000, description="Why the certificate is re-issued."
    )


class CorrectionRequest(InputSchema):
    reason: str = Field(
        min_length=3,
        max_length=2000,
        description="Why the certified session is corrected; the amended certificate states it.",
    )


class CorrectionRead(ReadSchema):
    id: int
    session_id: int
    certificate: str = Field(description="The number of the certificate it will amend.")
    reason: str
    opened_by_id: int
    opened_at: dt.datetime


class RevokeRequest(InputSchema):
    reason: str = Field(min_length=3, max_length=2000)


class ReviewRead(ReadSchema):
    id: int
    session_id: int
    result_id: int
    decision: ReviewDecision
    comment: str
    reviewer_id: int
    created_at: dt.datetime


class FormLinks(BaseModel):
    pdf: str
    csv: str
    xml: str
    verify: str


class CertificateRead(BaseModel):
    number: str
    base_number: str
    revision: int
    status: CertificateStatus
    status_reason: str | None
    status_changed_at: dt.datetime | None
    supersedes: str | None
    superseded_by: str | None
    amendment_reason: str | None
    session_id: int
    result_id: int
    camera_id: int
    camera_serial: str
    calibrated_on: dt.date
    issued_at: dt.datetime
    issued_by_id: int
    performed_by_id: int
    page_count: int
    theta_rad: float
    expanded_uncertainty_rad: float
    coverage_factor: float
    verdict: Verdict
    pdf_sha256: str
    csv_sha256: str
    dcc_sha256: str
    links: FormLinks


class CertificatePage(PageMeta):
    items: list[CertificateRead]


class SignatureProblemRead(BaseModel):
    failure: str = Field(
        description="What failed: unsigned, unreadable, digest, signature_value, "
        "unknown_signer or modified_after_signing."
    )
    message: str


class SignatureRead(BaseModel):
    """The lab's signature on an uploaded PDF or DCC, checked offline from the file and
    the lab's key certificates (which are kept for ever)."""

    form: str = Field(description="pdf or dcc: the form whose signature was checked.")
    valid: bool = Field(description="Intact, covering the whole file, by a key of this lab.")
    signer: str | None = Field(default=None, description="The signing certificate's subject.")
    key_id: int | None = None
    key_name: str | None = None
    certificate_sha256: str | None = Field(
        default=None, description="SHA-256 of the signing certificate (DER)."
    )
    current_at_issue: bool | None = Field(
        default=None, description="Whether the signing key was current when it was issued."
    )
    key_state_at_issue: str | None = Field(
        default=None, description="current, retired, expired or not_yet_valid at issue."
    )
    problems: list[SignatureProblemRead] = []


class VerificationRead(BaseModel):
    """What anyone holding a certificate may learn: whether it stands, and whether their
    copy is the one issued. Results and the customer are deliberately left out, since
    certificate numbers are sequential and anyone can try them."""

    number: str
    found: bool
    status: CertificateStatus | None = None
    details_shown: bool = Field(
        default=False,
        description="Whether the details below are given: only with the certificate's "
        "verification code or a file that is one of its forms as issued.",
    )
    status_reason: str | None = None
    status_changed_on: dt.date | None = None
    superseded_by: str | None = None
    superseded_by_status: CertificateStatus | None = Field(
        default=None, description="Whether the certificate that superseded this one stands."
    )
    superseded_by_reason: str | None = Field(
        default=None, description="Why that successor was revoked or superseded in turn."
    )
    supersedes: str | None = None
    issued_on: dt.date | None = None
    laboratory: str | None = None
    item: str | None = None
    pdf_sha256: str | None = None
    checked_sha256: str | None = Field(
        default=None, description="SHA-256 of the file or digest sent to be checked."
    )
    matches: bool | None = Field(
        default=None, description="Whether the checked file is this certificate as issued."
    )
    matched_form: CertificateForm | None = None
    signature: SignatureRead | None = Field(
        default=None,
        description="The signature of the checked PDF or DCC (none for a CSV or a digest).",
    )
