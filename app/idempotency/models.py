from __future__ import annotations

import datetime as dt

from sqlalchemy import Integer, LargeBinary, String, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, utcnow


class IdempotencyRecord(Base):
    """One keyed POST. Inserted inside the request's own transaction, so the record exists
    exactly when the request's writes do; the response is added before it is sent."""

    __tablename__ = "idempotency_record"
    __table_args__ = (UniqueConstraint("credential_sha256", "key"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    # Keys are scoped to the credential that sent them, so one client cannot replay
    # (or block) another's.
    credential_sha256: Mapped[str] = mapped_column(String(64))
    key: Mapped[str] = mapped_column(String(200))
    method: Mapped[str] = mapped_column(String(10))
    path: Mapped[str] = mapped_column(String(500))
    body_sha256: Mapped[str] = mapped_column(String(64))
    status_code: Mapped[int | None] = mapped_column(Integer)
    content_type: Mapped[str | None] = mapped_column(String(100))
    response_body: Mapped[bytes | None] = mapped_column(LargeBinary)
    location: Mapped[str | None] = mapped_column(String(2000))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow, index=True)
    completed_at: Mapped[dt.datetime | None]
