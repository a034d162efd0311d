"""``camcal keys``, run as an admin runs it: a real process, a real SQLite file and a
real key directory."""

from __future__ import annotations

import os
import re
import sqlite3
import subprocess
import sys
from pathlib import Path

from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.serialization import pkcs12

from app.signing.credentials import certificate_pem
from tests.signing.conftest import CaIssued

CAMCAL = [sys.executable, "-m", "app.cli"]


def _run(args: list[str], tmp_path: Path, stdin: str = "") -> subprocess.CompletedProcess[str]:
    env = {
        **os.environ,
        "CAMCAL_DATABASE_URL": f"sqlite:///{tmp_path / 'camcal.db'}",
        "CAMCAL_KEY_DIR": str(tmp_path / "keys"),
        "CAMCAL_LAB_NAME": "Aerial Camera Calibration Lab",
        "CAMCAL_LAB_COUNTRY": "DE",
    }
    return subprocess.run(
        [*CAMCAL, *args], input=stdin, capture_output=True, text=True, env=env, timeout=300
    )


def _audit(tmp_path: Path) -> list[tuple[str, str, str]]:
    with sqlite3.connect(tmp_path / "camcal.db") as connection:
        return connection.execute(
            "SELECT action, entity_id, actor_label FROM audit_event "
            "WHERE entity_type = 'signing_key' ORDER BY id"
        ).fetchall()


def test_create_list_export_and_retire(tmp_path: Path) -> None:
    assert _run(["migrate"], tmp_path).returncode == 0
    empty = _run(["keys", "list"], tmp_path)
    assert empty.returncode == 0 and "No signing keys" in empty.stdout

    made = _run(["keys", "create", "--name", "Lab signing key 2026"], tmp_path)
    assert made.returncode == 0, made.stderr
    [path] = (tmp_path / "keys").iterdir()
    assert str(path) in made.stdout
    assert path.stat().st_mode & 0o777 == 0o600
    fingerprint = re.search(r"SHA-256 of the certificate: ([0-9a-f]{64})", made.stdout)
    assert fingerprint is not None

    listed = _run(["keys", "list"], tmp_path)
    assert listed.returncode == 0, listed.stderr
    assert "*   1  Lab signing key 2026  (created; current" in listed.stdout
    assert "C=DE,O=Aerial Camera Calibration Lab,CN=Lab signing key 2026" in listed.stdout
    assert fingerprint.group(1) in listed.stdout and str(path) in listed.stdout

    exported = _run(["keys", "export", "1"], tmp_path)
    assert exported.stdout.startswith("-----BEGIN CERTIFICATE-----")
    assert "PRIVATE" not in exported.stdout

    retired = _run(["keys", "retire", "1", "--reason", "moved to a CA-issued key"], tmp_path)
    assert retired.returncode == 0, retired.stderr
    again = _run(["keys", "retire", "1"], tmp_path)
    assert again.returncode == 2 and "was retired on" in again.stderr
    after = _run(["keys", "list"], tmp_path)
    assert "retired on" in after.stdout and "moved to a CA-issued key" in after.stdout
    assert "No key is current" in after.stdout
    assert _audit(tmp_path) == [
        ("create", "1", "command line"),
        ("retire", "1", "command line"),
    ]


def test_import_a_pkcs12_file_with_the_passphrase_on_stdin(
    ca_issued: CaIssued, tmp_path: Path
) -> None:
    credentials = ca_issued.credentials
    p12 = tmp_path / "lab.p12"
    p12.write_bytes(
        pkcs12.serialize_key_and_certificates(
            b"lab",
            credentials.private_key,
            credentials.certificate,
            list(credentials.chain),
            serialization.BestAvailableEncryption(b"s3cret phrase"),
        )
    )
    assert _run(["migrate"], tmp_path).returncode == 0
    wrong = _run(["keys", "import", str(p12)], tmp_path, "not it\n")
    assert wrong.returncode == 2 and "passphrase is wrong" in wrong.stderr
    assert not (tmp_path / "keys").exists() or not any((tmp_path / "keys").iterdir())

    done = _run(["keys", "import", str(p12)], tmp_path, "s3cret phrase\n")
    assert done.returncode == 0, done.stderr
    assert "Lab document signing (CA-issued)" in done.stdout
    exported = _run(["keys", "export", "1"], tmp_path).stdout
    assert exported == certificate_pem(credentials.certificate) + certificate_pem(ca_issued.ca)
    assert _audit(tmp_path) == [("import", "1", "command line")]

    missing = _run(["keys", "import", str(tmp_path / "nothing.p12")], tmp_path, "x\n")
    assert missing.returncode == 2 and "cannot be read" in missing.stderr


def test_a_loose_key_file_is_reported_by_list(tmp_path: Path) -> None:
    assert _run(["migrate"], tmp_path).returncode == 0
    assert _run(["keys", "create", "--name", "Lab key"], tmp_path).returncode == 0
    [path] = (tmp_path / "keys").iterdir()
    path.chmod(0o644)
    listed = _run(["keys", "list"], tmp_path)
    assert "key file none" in listed.stdout
    assert "warning: refused" in listed.stderr and "mode 0644" in listed.stderr
