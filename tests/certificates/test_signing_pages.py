"""Signing as the browser sees it (SQLite): the reviewer told why an approval is refused
without a key, the admin's dashboard line about the key, and the public verify page
checking an uploaded file's signature."""

from __future__ import annotations

import html
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.auth.roles import Role
from app.signing.queries import list_keys
from app.signing.service import create_key
from tests.api.conftest import Lab, make_lab
from tests.certificates.conftest import approve, submitted_session
from tests.certificates.test_pages import HTML, _csrf, _signed_in, signed_approval
from tests.certificates.test_signed_issuing import issue_as_before_signing
from tests.conftest import ISSUING_KEY_NAME, DatabaseUnderTest
from tests.signing.forms import one_byte_changed

NO_KEY = "No signing key is current, so no certificate can be issued."


@pytest.fixture
def keyless_lab(sqlite_database: DatabaseUnderTest, tmp_path: Path) -> Iterator[Lab]:
    yield from make_lab(sqlite_database, key_dir=tmp_path / "keys")


def test_the_reviewer_is_told_why_an_approval_is_refused_without_a_key(
    keyless_lab: Lab,
) -> None:
    lab = keyless_lab
    session = submitted_session(lab)
    browser = _signed_in(lab, Role.REVIEWER)
    queue = browser.get("/reviews", headers=HTML)
    refused = browser.post(
        f"/reviews/{session['id']}/approve",
        data=signed_approval(lab, session["id"], _csrf(queue.text)),
        headers=HTML,
        follow_redirects=False,
    )
    assert refused.status_code == 409
    assert "The laboratory has no signing key, so no certificate can be issued." in refused.text
    assert "camcal keys create --name NAME" in refused.text
    # Still waiting for review: nothing was issued.
    assert f'action="/reviews/{session["id"]}/approve"' in refused.text
    assert lab.get("/api/v1/certificates").json()["items"] == []


def test_the_admins_dashboard_says_what_stops_signing(keyless_lab: Lab, tmp_path: Path) -> None:
    lab = keyless_lab
    admin = _signed_in(lab, Role.ADMIN)
    reviewer = _signed_in(lab, Role.REVIEWER)
    assert NO_KEY in admin.get("/", headers=HTML).text
    assert NO_KEY not in reviewer.get("/", headers=HTML).text

    # A key in the app's key directory, created while it runs, expiring within the
    # warning period: the line changes to the expiry, without a restart.
    settings = lab.client.app.state.settings  # type: ignore[attr-defined]
    with lab.database.transaction() as db:
        create_key(
            db,
            None,
            name="Short-lived key",
            organisation="Test calibration laboratory",
            country="DE",
            key_dir=settings.key_dir,
            valid_days=10,
        )
    page = admin.get("/", headers=HTML).text
    assert NO_KEY not in page
    assert "Signing key 1 (Short-lived key) expires on" in page


def test_the_dashboard_has_no_signing_line_when_all_is_well(sqlite_lab: Lab) -> None:
    page = _signed_in(sqlite_lab, Role.ADMIN).get("/", headers=HTML).text
    assert 'id="signing-alerts"' not in page


def test_the_verify_page_checks_an_uploaded_files_signature(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    number = approve(lab, submitted_session(lab)["id"])["number"]
    with lab.database.transaction(write=False) as db:
        key_id = next(k.id for k in list_keys(db) if k.name == ISSUING_KEY_NAME)
    pdf = lab.get(f"/api/v1/certificates/{number}/pdf").content
    xml = lab.get(f"/api/v1/certificates/{number}/xml").content
    public = lab.client

    for name, data, form in (("c.pdf", pdf, "PDF"), ("c.xml", xml, "DCC")):
        page = public.post(f"/verify/{number}", files={"file": (name, data)}, headers=HTML)
        assert page.status_code == 200
        text = " ".join(page.text.split())
        assert f"The {form}’s signature is valid" in text
        assert f"laboratory’s key {key_id} ({ISSUING_KEY_NAME})" in text
        assert "That key was current when the certificate was issued." in text

    at = xml.index(f">{number}<".encode()) + 1
    page = public.post(
        f"/verify/{number}", files={"file": ("c.xml", one_byte_changed(xml, at))}, headers=HTML
    )
    text = " ".join(page.text.split())
    assert "Your file does not match." in text
    assert "The DCC’s signature does not hold up." in text
    assert "The document does not match the signature's digest" in html.unescape(text)


def test_the_verify_page_tells_an_unsigned_earlier_certificate_from_a_tampered_one(
    sqlite_lab: Lab,
) -> None:
    lab = sqlite_lab
    number = issue_as_before_signing(lab, submitted_session(lab)["id"])
    pdf = lab.get(f"/api/v1/certificates/{number}/pdf").content
    page = lab.client.post(f"/verify/{number}", files={"file": ("c.pdf", pdf)}, headers=HTML)
    text = " ".join(page.text.split())
    assert "Your file is the issued PDF" in text
    assert "The PDF carries no signature." in text
    assert "this one is the file as issued" in text
    assert "does not hold up" not in text
