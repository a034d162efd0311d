"""Reading the signing keys: their state at a moment, which one signs, and what the
dashboard should warn about. Nothing here writes."""

from __future__ import annotations

import datetime as dt
import enum
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.errors import NotFound
from app.signing.keyfiles import KeyRing
from app.signing.models import SigningKey


class KeyState(enum.StrEnum):
    CURRENT = "current"
    RETIRED = "retired"
    EXPIRED = "expired"
    NOT_YET_VALID = "not_yet_valid"


def key_state(key: SigningKey, at: dt.datetime) -> KeyState:
    """What the key was at ``at``: retired (from its retirement on), outside its
    certificate's validity, or current."""
    if key.retirement is not None and key.retirement.retired_at <= at:
        return KeyState.RETIRED
    if at < key.not_before:
        return KeyState.NOT_YET_VALID
    if at >= key.not_after:
        return KeyState.EXPIRED
    return KeyState.CURRENT


def state_text(key: SigningKey, at: dt.datetime) -> str:
    state = key_state(key, at)
    if state is KeyState.RETIRED:
        assert key.retirement is not None
        return f"retired on {key.retirement.retired_at:%Y-%m-%d} ({key.retirement.reason})"
    if state is KeyState.EXPIRED:
        return f"expired on {key.not_after:%Y-%m-%d}"
    if state is KeyState.NOT_YET_VALID:
        return f"valid only from {key.not_before:%Y-%m-%d %H:%M} UTC"
    return f"current, valid until {key.not_after:%Y-%m-%d}"


def list_keys(db: Session) -> list[SigningKey]:
    """Every key ever registered, the newest first."""
    return list(db.scalars(select(SigningKey).order_by(SigningKey.id.desc())))


def get_key(db: Session, key_id: int) -> SigningKey:
    key = db.get(SigningKey, key_id)
    if key is None:
        raise NotFound(f"There is no signing key with id {key_id}.")
    return key


def key_by_certificate(db: Session, certificate_sha256: str) -> SigningKey | None:
    return db.scalar(select(SigningKey).where(SigningKey.certificate_sha256 == certificate_sha256))


def signing_key_at(db: Session, at: dt.datetime) -> SigningKey | None:
    """The key that signs at ``at``: the newest one current then."""
    for key in list_keys(db):
        if key_state(key, at) is KeyState.CURRENT:
            return key
    return None


class AlertKind(enum.StrEnum):
    NO_KEY = "no_signing_key"
    KEY_FILE_MISSING = "signing_key_file_missing"
    EXPIRES_SOON = "signing_key_expires_soon"
    KEY_FILE_REFUSED = "key_file_refused"


@dataclass(frozen=True)
class SigningAlert:
    kind: AlertKind
    message: str


def signing_alerts(
    db: Session, ring: KeyRing, at: dt.datetime, *, warning_days: int
) -> list[SigningAlert]:
    """What an admin must hear about on the dashboard: no key to sign with (so nothing
    can be issued), its file missing or refused, its expiry within ``warning_days``, and
    files of the key directory that were refused."""
    alerts: list[SigningAlert] = []
    key = signing_key_at(db, at)
    if key is None:
        alerts.append(
            SigningAlert(
                AlertKind.NO_KEY,
                "No signing key is current, so no certificate can be issued. Make one or import "
                "the lab's own on the Signing keys page, or with `camcal keys create --name "
                "NAME` / `camcal keys import FILE.p12`.",
            )
        )
    elif ring.key_for(key.public_key_sha256) is None:
        alerts.append(
            SigningAlert(
                AlertKind.KEY_FILE_MISSING,
                f"Signing key {key.id} ({key.name}) cannot sign, so no certificate can be "
                f"issued: {ring.why_missing(key.public_key_sha256)}.",
            )
        )
    if key is not None and key.not_after - at <= dt.timedelta(days=warning_days):
        successor = any(
            k.id != key.id
            and k.not_after > key.not_after
            and key_state(k, at) is not KeyState.RETIRED
            for k in list_keys(db)
        )
        if not successor:
            alerts.append(
                SigningAlert(
                    AlertKind.EXPIRES_SOON,
                    f"Signing key {key.id} ({key.name}) expires on {key.not_after:%Y-%m-%d}; "
                    "after that no certificate can be issued until a new key is created or "
                    "imported.",
                )
            )
    for refused in ring.snapshot.refused:
        alerts.append(
            SigningAlert(AlertKind.KEY_FILE_REFUSED, f"Key file refused: {refused.reason}.")
        )
    return alerts
