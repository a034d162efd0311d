"""The lab's signing keys on a real database (SQLite and PostgreSQL): created and
imported keys, the key directory's permission checks, which key signs, retirement,
expiry, the append-only triggers, the audit trail and the dashboard's alerts."""

from __future__ import annotations

import datetime as dt
import os
from collections.abc import Iterator
from pathlib import Path

import pytest
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric import ec, rsa
from cryptography.hazmat.primitives.serialization import pkcs12
from sqlalchemy import select, text
from sqlalchemy.exc import DBAPIError

from app.audit.models import AuditEvent
from app.db import Database
from app.errors import Conflict, InvalidInput
from app.signing.credentials import Credentials, certificate_pem
from app.signing.errors import NoSigningKey
from app.signing.keyfiles import KeyRing, key_file_name, write_key_file
from app.signing.models import SigningKey
from app.signing.queries import AlertKind, KeyState, key_state, signing_alerts
from app.signing.service import create_key, import_key, retire_key
from app.signing.signer import LabSigner, lab_signer
from tests.conftest import DatabaseUnderTest
from tests.signing.conftest import NOW, CaIssued, ca_issued_credentials
from tests.signing.forms import run, signed_forms, write

LAB = "Aerial Camera Calibration Lab"


@pytest.fixture
def db_handle(database: DatabaseUnderTest) -> Iterator[Database]:
    handle = Database(database.url)
    yield handle
    handle.dispose()


def _create(
    handle: Database,
    key_dir: Path,
    name: str = "Lab key 2026",
    *,
    valid_days: int = 365,
    now: dt.datetime | None = None,
) -> SigningKey:
    with handle.transaction() as db:
        key, _ = create_key(
            db,
            None,
            name=name,
            organisation=LAB,
            country="DE",
            key_dir=key_dir,
            valid_days=valid_days,
            now=now,
        )
        db.expunge(key)
        return key


def _signer(handle: Database, ring: KeyRing, at: dt.datetime | None = None) -> LabSigner:
    with handle.transaction(write=False) as db:
        return lab_signer(db, ring, at or dt.datetime.now(dt.UTC))


def test_a_created_key_signs_and_its_private_key_is_a_file_for_its_owner_alone(
    db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    key = _create(db_handle, key_dir)
    path = key_dir / key_file_name(key.public_key_sha256)
    assert path.stat().st_mode & 0o777 == 0o600
    assert key_dir.stat().st_mode & 0o077 == 0
    assert b"PRIVATE KEY" in path.read_bytes()
    with db_handle.transaction(write=False) as db:
        stored = db.get(SigningKey, key.id)
        assert stored is not None
        # Only the public certificate is in the database.
        assert "PRIVATE" not in stored.certificate_pem + stored.chain_pem
        assert stored.subject == f"C=DE,O={LAB},CN=Lab key 2026"
        event = db.scalars(
            select(AuditEvent).where(
                AuditEvent.entity_type == "signing_key", AuditEvent.entity_id == str(key.id)
            )
        ).one()
    assert (event.action, event.actor_label) == ("create", "command line")
    assert event.after is not None and event.after["certificate_sha256"] == key.certificate_sha256

    signer = _signer(db_handle, KeyRing(key_dir))
    assert signer.key_id == key.id
    forms = signed_forms(signer)
    assert forms.pdf.startswith(b"%PDF-")


@pytest.mark.parametrize("mode", [0o640, 0o604, 0o660, 0o620])
def test_a_key_file_its_group_or_others_may_touch_is_refused(
    mode: int, db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    key = _create(db_handle, key_dir)
    path = key_dir / key_file_name(key.public_key_sha256)
    path.chmod(mode)

    ring = KeyRing(key_dir)
    assert ring.snapshot.keys == {}
    [refused] = ring.snapshot.refused
    assert refused.path == path and "chmod 600" in refused.reason
    with pytest.raises(NoSigningKey, match=f"mode {mode:04o}"):
        _signer(db_handle, ring)

    path.chmod(0o400)  # fixed while the service runs: taken up at the next signature
    assert _signer(db_handle, ring).key_id == key.id


def test_a_key_directory_others_may_write_to_is_refused(
    db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    _create(db_handle, key_dir)
    key_dir.chmod(0o777)
    ring = KeyRing(key_dir)
    assert ring.snapshot.problem is not None and "chmod 700" in ring.snapshot.problem
    with pytest.raises(NoSigningKey, match="written by its group or others"):
        _signer(db_handle, ring)
    with pytest.raises(InvalidInput, match="chmod 700"), db_handle.transaction() as db:
        create_key(
            db, None, name="another", organisation=LAB, country="DE", key_dir=key_dir, valid_days=9
        )


def test_the_newest_current_key_signs_and_a_retired_one_does_not(
    db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    older = _create(db_handle, key_dir, "Lab key 2025")
    newer = _create(db_handle, key_dir, "Lab key 2026")
    ring = KeyRing(key_dir)
    assert _signer(db_handle, ring).key_id == newer.id

    with db_handle.transaction() as db:
        retire_key(db, None, newer.id, "the laptop it was copied to was lost")
    assert _signer(db_handle, ring).key_id == older.id
    with db_handle.transaction() as db:
        retire_key(db, None, older.id, "")
        with pytest.raises(Conflict, match="was retired on"):
            retire_key(db, None, older.id, "again")
    with pytest.raises(NoSigningKey, match="retired on") as refused:
        _signer(db_handle, ring)
    assert "the laptop it was copied to was lost" in refused.value.detail
    assert refused.value.status == 409

    with db_handle.transaction(write=False) as db:
        stored = db.get(SigningKey, newer.id)
        assert stored is not None
        assert key_state(stored, stored.not_before) is KeyState.CURRENT
        assert key_state(stored, dt.datetime.now(dt.UTC)) is KeyState.RETIRED
        actions = db.scalars(
            select(AuditEvent.action).where(AuditEvent.entity_type == "signing_key")
        ).all()
    assert sorted(actions) == ["create", "create", "retire", "retire"]


def test_no_key_means_no_signer_with_a_reason(db_handle: Database, tmp_path: Path) -> None:
    ring = KeyRing(tmp_path / "keys")
    with pytest.raises(NoSigningKey, match="camcal keys create") as refused:
        _signer(db_handle, ring)
    assert refused.value.status == 409 and refused.value.slug == "no-signing-key"


def test_an_expired_key_is_refused(db_handle: Database, tmp_path: Path) -> None:
    key_dir = tmp_path / "keys"
    _create(db_handle, key_dir, now=NOW - dt.timedelta(days=10), valid_days=5)
    with pytest.raises(NoSigningKey, match="expired on"):
        _signer(db_handle, KeyRing(key_dir))


def test_a_key_created_while_the_service_runs_signs_without_a_restart(
    db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    ring = KeyRing(key_dir)  # read at start: the directory is not even there yet
    assert ring.snapshot.problem is not None
    key = _create(db_handle, key_dir)
    assert _signer(db_handle, ring).key_id == key.id


def test_a_missing_key_file_is_named(db_handle: Database, tmp_path: Path) -> None:
    key_dir = tmp_path / "keys"
    key = _create(db_handle, key_dir)
    (key_dir / key_file_name(key.public_key_sha256)).unlink()
    with pytest.raises(NoSigningKey, match=key_file_name(key.public_key_sha256)):
        _signer(db_handle, KeyRing(key_dir))


def test_the_key_tables_are_append_only(db_handle: Database, tmp_path: Path) -> None:
    key = _create(db_handle, tmp_path / "keys")
    with db_handle.transaction() as db:
        retire_key(db, None, key.id, "test")
    for statement in (
        "UPDATE signing_key SET name = 'x'",
        "DELETE FROM signing_key",
        "UPDATE signing_key_retirement SET reason = 'x'",
        "DELETE FROM signing_key_retirement",
    ):
        with pytest.raises(DBAPIError, match="append-only"), db_handle.transaction() as db:
            db.execute(text(statement))


def _p12(ca_issued: CaIssued, passphrase: bytes) -> bytes:
    credentials = ca_issued.credentials
    return pkcs12.serialize_key_and_certificates(
        b"lab",
        credentials.private_key,
        credentials.certificate,
        list(credentials.chain),
        serialization.BestAvailableEncryption(passphrase),
    )


def test_a_pkcs12_key_is_imported_with_its_chain_and_signs(
    db_handle: Database, ca_issued: CaIssued, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    data = _p12(ca_issued, b"correct horse")
    with pytest.raises(InvalidInput, match="passphrase is wrong"), db_handle.transaction() as db:
        import_key(db, None, data=data, passphrase="wrong", key_dir=key_dir)
    assert not key_dir.exists() or not any(key_dir.iterdir())

    with db_handle.transaction() as db:
        key, path = import_key(db, None, data=data, passphrase="correct horse", key_dir=key_dir)
        assert key.name == "Lab document signing (CA-issued)"
        assert key.origin == "imported"
        assert key.chain_pem == certificate_pem(ca_issued.ca)
        assert "Test Calibration CA" in key.issuer
    assert path.stat().st_mode & 0o777 == 0o600
    with pytest.raises(Conflict, match="registered already"), db_handle.transaction() as db:
        import_key(db, None, data=data, passphrase="correct horse", key_dir=key_dir)

    signer = _signer(db_handle, KeyRing(key_dir))
    assert signer.chain == ca_issued.credentials.chain
    forms = signed_forms(signer)
    ca = write(tmp_path, "ca.pem", certificate_pem(ca_issued.ca).encode())
    trusted = run(
        ["xmlsec1", "--verify", "--enabled-key-data", "x509", "--trusted-pem", str(ca)],
        write(tmp_path, "dcc.xml", forms.xml),
    )
    assert trusted.returncode == 0, trusted.stderr
    pdf = run(["pdfsig"], write(tmp_path, "c.pdf", forms.pdf))
    assert "Signature is Valid" in pdf.stdout and "Total document signed" in pdf.stdout


@pytest.mark.parametrize(
    ("kind", "message"),
    [("ecdsa", "not ECDSA"), ("short rsa", "too short"), ("expired", "expired on")],
)
def test_a_pkcs12_key_camcal_cannot_use_is_refused(
    kind: str, message: str, db_handle: Database, tmp_path: Path
) -> None:
    if kind == "expired":
        data = _p12(
            ca_issued_credentials(valid_from=NOW - dt.timedelta(days=10), valid_days=5), b"pw"
        )
    else:
        ca = ca_issued_credentials(bits=1024) if kind == "short rsa" else ca_issued_credentials()
        key = ec.generate_private_key(ec.SECP256R1()) if kind == "ecdsa" else None
        if key is None:
            data = _p12(ca, b"pw")
        else:
            data = pkcs12.serialize_key_and_certificates(
                b"lab", key, None, None, serialization.BestAvailableEncryption(b"pw")
            )
            message = "must hold a private key and its certificate"
    with pytest.raises(InvalidInput, match=message), db_handle.transaction() as db:
        import_key(db, None, data=data, passphrase="pw", key_dir=tmp_path / "keys")


def _pem(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )


def test_a_key_file_that_is_not_an_unencrypted_rsa_key_is_refused(tmp_path: Path) -> None:
    key_dir = tmp_path / "keys"
    key_dir.mkdir(mode=0o700)
    encrypted = rsa.generate_private_key(public_exponent=65537, key_size=2048).private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.BestAvailableEncryption(b"pw"),
    )
    for name, data in (
        ("encrypted.pem", encrypted),
        ("ec.pem", _pem(ec.generate_private_key(ec.SECP256R1()))),
        ("notes.pem", b"not a key"),
    ):
        descriptor = os.open(key_dir / name, os.O_WRONLY | os.O_CREAT, 0o600)
        os.write(descriptor, data)
        os.close(descriptor)
    (key_dir / "ignored.txt").write_text("not a .pem file")
    reasons = {r.path.name: r.reason for r in KeyRing(key_dir).snapshot.refused}
    assert set(reasons) == {"encrypted.pem", "ec.pem", "notes.pem"}
    assert "without a passphrase" in reasons["encrypted.pem"]
    assert "not ECDSA" in reasons["ec.pem"]
    assert "does not hold a PEM private key" in reasons["notes.pem"]


def test_the_dashboard_hears_of_no_key_a_missing_file_and_an_expiry(
    db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    ring = KeyRing(key_dir)

    def kinds() -> list[AlertKind]:
        with db_handle.transaction(write=False) as db:
            now = dt.datetime.now(dt.UTC)
            return [a.kind for a in signing_alerts(db, ring, now, warning_days=60)]

    assert kinds() == [AlertKind.NO_KEY]
    key = _create(db_handle, key_dir, valid_days=30)
    assert kinds() == [AlertKind.EXPIRES_SOON]
    path = key_dir / key_file_name(key.public_key_sha256)
    path.chmod(0o644)
    ring.reload()
    assert kinds() == [
        AlertKind.KEY_FILE_MISSING,
        AlertKind.EXPIRES_SOON,
        AlertKind.KEY_FILE_REFUSED,
    ]
    path.chmod(0o600)
    _create(db_handle, key_dir, "Successor", valid_days=365)
    assert kinds() == []


def test_reading_the_directory_again_parses_only_what_changed(
    lab_credentials: Credentials, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    path = write_key_file(key_dir, lab_credentials.private_key)
    ring = KeyRing(key_dir)
    [first] = ring.snapshot.keys.values()
    assert ring.reload().keys[first.public_key_sha256] is first
    path.chmod(0o640)  # the permissions are checked at every reading all the same
    assert ring.reload().keys == {}
    path.chmod(0o600)
    again = ring.reload().keys[first.public_key_sha256]
    assert again is not first and again.public_key_sha256 == first.public_key_sha256
