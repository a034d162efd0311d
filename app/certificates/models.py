"""Reviews of submitted sessions, and the certificates issued from approved ones.

Every table here except the number counter is append-only, and the database enforces it
with triggers (migration 0002): an issued certificate's bytes can be neither changed nor
deleted, even by someone with a SQL prompt. What happens to a certificate later — being
superseded by an amendment, or revoked — is a row of its own in
``certificate_status_change``, so the certificate row never needs an UPDATE.
"""

from __future__ import annotations

import datetime as dt
from typing import Any

from sqlalchemy import ForeignKey, Index, LargeBinary, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column, relationship

from app.db import Base, utcnow


class SessionReview(Base):
    """A reviewer's decision on a submitted session: approved, or returned with a comment."""

    __tablename__ = "session_review"

    id: Mapped[int] = mapped_column(primary_key=True)
    session_id: Mapped[int] = mapped_column(ForeignKey("calibration_session.id"), index=True)
    result_id: Mapped[int] = mapped_column(ForeignKey("result.id"))
    decision: Mapped[str] = mapped_column(String(20))
    comment: Mapped[str] = mapped_column(Text, default="")
    reviewer_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)


class CertificateCounter(Base):
    """The last certificate number used in each year.

    Numbers come from an atomic upsert on this row, not from ``max(number) + 1``, so two
    approvals at the same moment on PostgreSQL cannot draw the same number; the counter
    is bumped in the issuing transaction, so a failed issue leaves no gap.
    """

    __tablename__ = "certificate_counter"

    year: Mapped[int] = mapped_column(primary_key=True, autoincrement=False)
    last_sequence: Mapped[int]


class Certificate(Base):
    __tablename__ = "certificate"
    __table_args__ = (
        UniqueConstraint("base_number", "revision"),
        Index("ix_certificate_serial_issued", "camera_serial", "issued_at"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    number: Mapped[str] = mapped_column(String(40), unique=True)
    base_number: Mapped[str] = mapped_column(String(40))
    revision: Mapped[int]
    session_id: Mapped[int] = mapped_column(ForeignKey("calibration_session.id"), index=True)
    result_id: Mapped[int] = mapped_column(ForeignKey("result.id"))
    camera_id: Mapped[int] = mapped_column(ForeignKey("camera_body.id"))
    # The serial as certified: the camera record may be corrected later, the list by
    # serial must still find what the certificate says.
    camera_serial: Mapped[str] = mapped_column(String(100))
    # Unique: a certificate is superseded by at most one amendment, so two amendments of
    # the same revision at the same moment cannot both succeed.
    supersedes_id: Mapped[int | None] = mapped_column(ForeignKey("certificate.id"), unique=True)
    amendment_reason: Mapped[str | None] = mapped_column(Text)
    calibrated_on: Mapped[dt.date]
    issued_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    issued_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    performed_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    page_count: Mapped[int]
    # What the certificate says (CertificateContent as JSON): the browser page renders
    # from it, so it shows what was issued rather than today's records.
    content: Mapped[dict[str, Any]] = mapped_column(deferred=True, deferred_group="content")
    # The three forms, byte for byte as issued. Deferred: lists and metadata never load
    # them; a download loads only the one it serves.
    pdf: Mapped[bytes] = mapped_column(LargeBinary, deferred=True)
    pdf_sha256: Mapped[str] = mapped_column(String(64))
    csv: Mapped[bytes] = mapped_column(LargeBinary, deferred=True)
    csv_sha256: Mapped[str] = mapped_column(String(64))
    dcc_xml: Mapped[bytes] = mapped_column(LargeBinary, deferred=True)
    dcc_sha256: Mapped[str] = mapped_column(String(64))
    # Printed on the certificate and in its QR link: who holds the certificate may see
    # what it certifies on the public verify page; the number alone tells only its status.
    # None for certificates issued before codes existed.
    verification_code: Mapped[str | None] = mapped_column(String(16))

    status_change: Mapped[CertificateStatusChange | None] = relationship(
        foreign_keys="CertificateStatusChange.certificate_id", lazy="selectin", viewonly=True
    )


class CertificateStatusChange(Base):
    """A certificate leaving the valid state: superseded by an amendment, or revoked.

    Unique per certificate: both are final, and the constraint makes a second, concurrent
    change fail instead of silently stacking.
    """

    __tablename__ = "certificate_status_change"

    id: Mapped[int] = mapped_column(primary_key=True)
    certificate_id: Mapped[int] = mapped_column(ForeignKey("certificate.id"), unique=True)
    status: Mapped[str] = mapped_column(String(20))
    reason: Mapped[str] = mapped_column(Text)
    superseded_by_id: Mapped[int | None] = mapped_column(ForeignKey("certificate.id"))
    changed_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    changed_at: Mapped[dt.datetime] = mapped_column(default=utcnow)


class SessionCorrection(Base):
    """The opening of a correction of a certified session (ISO/IEC 17025 §7.8.8): why,
    by whom, and which certificate it corrects. The readings are then revised as new
    revisions; the session is reviewed again, and its approval issues an amendment that
    supersedes ``certificate_id``. Append-only (migration 0013)."""

    __tablename__ = "session_correction"

    id: Mapped[int] = mapped_column(primary_key=True)
    session_id: Mapped[int] = mapped_column(ForeignKey("calibration_session.id"), index=True)
    certificate_id: Mapped[int] = mapped_column(ForeignKey("certificate.id"))
    reason: Mapped[str] = mapped_column(Text)
    opened_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    opened_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
