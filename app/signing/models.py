"""The lab's signing keys, as the database knows them: public certificates only.

A private key never enters the database; it is a file in the key directory
(``app.signing.keyfiles``), matched to its record by the SHA-256 of its public key. The
certificates are kept for ever, so that a signature made with a key retired years ago
still names its signer. Both tables are append-only, enforced by triggers (migration
0004): retiring a key is a row of ``signing_key_retirement``, never an UPDATE.
"""

from __future__ import annotations

import datetime as dt

from sqlalchemy import ForeignKey, String, Text
from sqlalchemy.orm import Mapped, mapped_column, relationship

from app.db import Base, utcnow


class SigningKey(Base):
    __tablename__ = "signing_key"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(100))
    # "created" (a self-signed certificate made by camcal) or "imported" (PKCS#12).
    origin: Mapped[str] = mapped_column(String(20))
    # The signing certificate, and the rest of its chain (issuing CAs), as PEM.
    certificate_pem: Mapped[str] = mapped_column(Text)
    chain_pem: Mapped[str] = mapped_column(Text, default="")
    # SHA-256 of the certificate's DER: how a signature's embedded certificate is found.
    certificate_sha256: Mapped[str] = mapped_column(String(64), unique=True)
    # SHA-256 of the DER SubjectPublicKeyInfo: how a key file is paired with its record.
    public_key_sha256: Mapped[str] = mapped_column(String(64), index=True)
    subject: Mapped[str] = mapped_column(String(500))
    issuer: Mapped[str] = mapped_column(String(500))
    serial_number: Mapped[str] = mapped_column(String(80))
    not_before: Mapped[dt.datetime]
    not_after: Mapped[dt.datetime]
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)

    retirement: Mapped[SigningKeyRetirement | None] = relationship(lazy="selectin", viewonly=True)


class SigningKeyRetirement(Base):
    """A key taken out of service. Unique per key: retiring is final."""

    __tablename__ = "signing_key_retirement"

    id: Mapped[int] = mapped_column(primary_key=True)
    key_id: Mapped[int] = mapped_column(ForeignKey("signing_key.id"), unique=True)
    reason: Mapped[str] = mapped_column(Text)
    retired_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
