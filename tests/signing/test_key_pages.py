"""The signing keys page: an admin makes, imports and retires the lab's keys in the
browser, and approvals are signed with the key made there, with no terminal involved."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.serialization import pkcs12
from fastapi.testclient import TestClient

from app.auth.roles import Role
from tests.api.conftest import Lab, make_lab, page_csrf, signed_in_browser
from tests.certificates.conftest import approval, submitted_session
from tests.conftest import DatabaseUnderTest
from tests.signing.conftest import CaIssued


@pytest.fixture
def keyless_lab(database: DatabaseUnderTest, tmp_path: Path) -> Iterator[Lab]:
    yield from make_lab(database, key_dir=tmp_path / "keys")


def _admin(lab: Lab) -> tuple[TestClient, str]:
    admin = signed_in_browser(lab, "admin@lab.test")
    return admin, page_csrf(admin, "/signing-keys")


def test_a_key_made_in_the_browser_signs_the_next_approval(keyless_lab: Lab) -> None:
    lab = keyless_lab
    session_id = submitted_session(lab)["id"]
    refused = lab.post(
        f"/api/v1/sessions/{session_id}/approve", approval(lab, session_id), role=Role.REVIEWER
    )
    assert refused.status_code == 409 and "/signing-keys" in refused.json()["detail"]

    admin, csrf = _admin(lab)
    assert "no key that may sign now" in admin.get("/signing-keys").text
    blank = admin.post("/signing-keys", data={"csrf_token": csrf, "name": ""})
    assert blank.status_code == 422
    made = admin.post("/signing-keys", data={"csrf_token": csrf, "name": "Lab key 2026"})
    assert made.status_code == 200 and "is ready" in made.text, made.text
    issued = lab.post(
        f"/api/v1/sessions/{session_id}/approve", approval(lab, session_id), role=Role.REVIEWER
    )
    assert issued.status_code == 201, issued.text

    key_id = re.search(r"/signing-keys/(\d+)/retire", made.text)
    assert key_id is not None
    no_reason = admin.post(f"/signing-keys/{key_id.group(1)}/retire", data={"csrf_token": csrf})
    assert no_reason.status_code == 422
    retired = admin.post(
        f"/signing-keys/{key_id.group(1)}/retire",
        data={"csrf_token": csrf, "reason": "replaced by the CA-issued key"},
        follow_redirects=False,
    )
    assert retired.status_code == 303
    assert "no key that may sign now" in admin.get("/signing-keys").text


def test_the_labs_own_key_is_imported_from_a_pkcs12_file(
    keyless_lab: Lab, ca_issued: CaIssued
) -> None:
    credentials = ca_issued.credentials
    p12 = pkcs12.serialize_key_and_certificates(
        b"lab",
        credentials.private_key,
        credentials.certificate,
        list(credentials.chain),
        serialization.BestAvailableEncryption(b"s3cret phrase"),
    )
    admin, csrf = _admin(keyless_lab)
    files = {"file": ("lab.p12", p12, "application/x-pkcs12")}
    wrong = admin.post(
        "/signing-keys/import", data={"csrf_token": csrf, "passphrase": "not it"}, files=files
    )
    assert wrong.status_code == 422 and "passphrase" in wrong.text
    done = admin.post(
        "/signing-keys/import",
        data={"csrf_token": csrf, "passphrase": "s3cret phrase"},
        files=files,
    )
    assert done.status_code == 200 and "is ready" in done.text, done.text


def test_only_an_admin_sees_the_keys(keyless_lab: Lab) -> None:
    assert keyless_lab.get("/signing-keys", role=Role.REVIEWER).status_code == 403
