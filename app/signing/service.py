"""Creating, importing and retiring the lab's signing keys. Each writes the public
certificate to the database (append-only) and an audit event; the private key goes to
the key directory as a file, and only there.

The record is flushed before the key file is written, so a certificate registered twice
fails before any file appears; from the moment the file is written it lives exactly as
long as the transaction: if anything after it fails (the audit event, a later write, the
commit) or the transaction is rolled back or closed without a commit, the file is removed
(``_removed_unless_committed``), so no private key outlives its record.
"""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import Any

from sqlalchemy import event
from sqlalchemy.orm import Session, SessionTransaction

from app.audit.service import record_event
from app.auth.principal import Principal
from app.errors import Conflict, InvalidInput
from app.records import flush_or_conflict
from app.signing.credentials import (
    Credentials,
    certificate_pem,
    certificate_sha256,
    chain_pem,
    common_name,
    make_self_signed,
    public_key_sha256,
    read_pkcs12,
    subject_text,
)
from app.signing.keyfiles import write_key_file
from app.signing.models import SigningKey, SigningKeyRetirement
from app.signing.queries import get_key

NAME_MAX = 100
MAX_VALID_DAYS = 30 * 366
# Years of validity asked for are turned into days with the mean Gregorian year.
DAYS_PER_YEAR = 365.25
ENTITY = "signing_key"
COMMAND_LINE = "command line"
AUDIT_ACTION = {"created": "create", "imported": "import"}


def _snapshot(key: SigningKey, key_file: Path | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {
        "id": key.id,
        "name": key.name,
        "origin": key.origin,
        "subject": key.subject,
        "issuer": key.issuer,
        "serial_number": key.serial_number,
        "certificate_sha256": key.certificate_sha256,
        "public_key_sha256": key.public_key_sha256,
        "not_before": key.not_before.isoformat(),
        "not_after": key.not_after.isoformat(),
    }
    if key_file is not None:
        out["key_file"] = str(key_file)
    return out


def _checked_name(name: str) -> str:
    name = name.strip()
    if not name or len(name) > NAME_MAX:
        raise InvalidInput.on("name", "length", f"A key's name has 1 to {NAME_MAX} characters.")
    return name


def key_record(credentials: Credentials, *, name: str, origin: str) -> SigningKey:
    """The database record of a key: its certificate and fingerprints, never the key."""
    certificate = credentials.certificate
    return SigningKey(
        name=name,
        origin=origin,
        certificate_pem=certificate_pem(certificate),
        chain_pem=chain_pem(credentials.chain),
        certificate_sha256=certificate_sha256(certificate),
        public_key_sha256=public_key_sha256(certificate.public_key()),
        subject=subject_text(certificate.subject),
        issuer=subject_text(certificate.issuer),
        serial_number=f"{certificate.serial_number:x}",
        not_before=certificate.not_valid_before_utc,
        not_after=certificate.not_valid_after_utc,
    )


def _removed_unless_committed(db: Session, path: Path) -> None:
    """Remove ``path`` when the transaction now under way ends without committing.

    The outermost transaction is watched: a savepoint's end (a nested write that was
    refused and retried) is not the end of the key's record."""
    root = db.get_transaction()
    state = {"committed": False, "done": False}

    def committed(session: Session) -> None:
        if session.get_transaction() is root and not session.in_nested_transaction():
            state["committed"] = True

    def ended(session: Session, transaction: SessionTransaction) -> None:
        if transaction is not root or state["done"]:
            return
        state["done"] = True
        if not state["committed"]:
            path.unlink(missing_ok=True)

    # Left registered (inert once done): listeners may not be removed while the session
    # dispatches the event, and a session lives for one request or command.
    event.listen(db, "after_commit", committed)
    event.listen(db, "after_transaction_end", ended)


def _register(
    db: Session,
    actor: Principal | None,
    credentials: Credentials,
    *,
    name: str,
    origin: str,
    key_dir: Path,
) -> tuple[SigningKey, Path]:
    key = key_record(credentials, name=name, origin=origin)
    db.add(key)
    flush_or_conflict(db, f"The certificate {key.certificate_sha256} is registered already.")
    path = write_key_file(key_dir, credentials.private_key)
    _removed_unless_committed(db, path)
    record_event(
        db,
        actor,
        AUDIT_ACTION[origin],
        ENTITY,
        key.id,
        after=_snapshot(key, path),
        actor_label=COMMAND_LINE if actor is None else None,
    )
    return key, path


def create_key(
    db: Session,
    actor: Principal | None,
    *,
    name: str,
    organisation: str,
    country: str,
    key_dir: Path,
    valid_days: int,
    now: dt.datetime | None = None,
) -> tuple[SigningKey, Path]:
    """A new key pair with a self-signed certificate (``CN=name, O=organisation``), valid
    from now for ``valid_days``. Returns the record and the key file written."""
    name = _checked_name(name)
    if not 1 <= valid_days <= MAX_VALID_DAYS:
        raise InvalidInput.on(
            "valid_days", "range", f"A key is valid for 1 to {MAX_VALID_DAYS} days."
        )
    credentials = make_self_signed(
        name,
        organisation,
        country,
        valid_from=now or dt.datetime.now(dt.UTC),
        valid_days=valid_days,
    )
    return _register(db, actor, credentials, name=name, origin="created", key_dir=key_dir)


def import_key(
    db: Session,
    actor: Principal | None,
    *,
    data: bytes,
    passphrase: str,
    key_dir: Path,
    name: str | None = None,
    now: dt.datetime | None = None,
) -> tuple[SigningKey, Path]:
    """The key and certificate chain of a PKCS#12 file (a lab with a CA). Named after
    the certificate's common name unless a name is given."""
    credentials = read_pkcs12(data, passphrase, now=now or dt.datetime.now(dt.UTC))
    chosen = _checked_name(name if name is not None else common_name(credentials.certificate))
    key, path = _register(db, actor, credentials, name=chosen, origin="imported", key_dir=key_dir)
    return key, path


def retire_key(
    db: Session,
    actor: Principal | None,
    key_id: int,
    reason: str,
    *,
    now: dt.datetime | None = None,
) -> SigningKey:
    """Take a key out of service for good. Its certificate stays, so what it signed still
    names it; its key file may then be deleted."""
    key = get_key(db, key_id)
    if key.retirement is not None:
        raise Conflict(
            f"Signing key {key.id} ({key.name}) was retired on "
            f"{key.retirement.retired_at:%Y-%m-%d}."
        )
    retirement = SigningKeyRetirement(
        key_id=key.id,
        reason=reason.strip() or "not stated",
        retired_at=now or dt.datetime.now(dt.UTC),
    )
    db.add(retirement)
    flush_or_conflict(db, f"Signing key {key.id} was retired by someone else at the same moment.")
    db.refresh(key)
    record_event(
        db,
        actor,
        "retire",
        ENTITY,
        key.id,
        before={"retired": False},
        after={
            "retired": True,
            "reason": retirement.reason,
            "retired_at": retirement.retired_at.isoformat(),
        },
        actor_label=COMMAND_LINE if actor is None else None,
    )
    return key
