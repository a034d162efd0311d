from __future__ import annotations

import datetime as dt
from enum import StrEnum

from pydantic import BaseModel, Field

from app.reductions.conformity import Verdict
from app.schemas import InputSchema, PageMeta, ReadSchema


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
    comment: str = Field(default="", max_length=2000)


class ReturnRequest(InputSchema):
    comment: str = Field(
        min_length=3, max_length=2000, description="What the technician must correct."
    )


class AmendRequest(InputSchema):
    reason: str = Field(
        min_length=3, max_length=2000, description="Why the certificate is re-issued."
    )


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


class VerificationRead(BaseModel):
    """What anyone holding a certificate may learn: whether it stands, and whether their
    copy is the one issued. Results and the customer are deliberately left out, since
    certificate numbers are sequential and anyone can try them."""

    number: str
    found: bool
    status: CertificateStatus | None = None
    status_reason: str | None = None
    status_changed_on: dt.date | None = None
    superseded_by: str | None = None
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
