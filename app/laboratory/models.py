"""The laboratory's own settings: one row, its blank fields falling back to the
environment's defaults (app.config), so that an unattended deployment needs no browser."""

from __future__ import annotations

import datetime as dt

from sqlalchemy import Boolean, CheckConstraint, LargeBinary, String, Text
from sqlalchemy.orm import Mapped, deferred, mapped_column

from app.db import Base, utcnow

# The one row's id: the table holds the laboratory, not a list of them.
THE_LABORATORY = 1


class Laboratory(Base):
    __tablename__ = "laboratory"
    __table_args__ = (CheckConstraint(f"id = {THE_LABORATORY}", name="single_row"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str | None] = mapped_column(String(200))
    address: Mapped[str | None] = mapped_column(Text)
    country: Mapped[str | None] = mapped_column(String(2))
    public_base_url: Mapped[str | None] = mapped_column(String(500))
    accreditation_body: Mapped[str | None] = mapped_column(String(200))
    accreditation_number: Mapped[str | None] = mapped_column(String(100))
    # The admin's explicit "this lab serves certificates from this machine only": without
    # it a loopback public base URL stops issuing.
    loopback_confirmed: Mapped[bool] = mapped_column(Boolean, default=False)
    logo: Mapped[bytes | None] = deferred(mapped_column(LargeBinary))
    logo_media_type: Mapped[str | None] = mapped_column(String(40))
    logo_sha256: Mapped[str | None] = mapped_column(String(64))
    updated_at: Mapped[dt.datetime] = mapped_column(default=utcnow, onupdate=utcnow)
