"""The Laboratory page and the reviewer's refusal in the browser, as a browser without
JavaScript drives them (SQLite)."""

from __future__ import annotations

import re
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.auth.roles import Role
from tests.api.conftest import PASSWORD, Lab, make_lab
from tests.certificates.conftest import approve, pdf_text, submitted_session
from tests.certificates.test_pages import signed_approval
from tests.conftest import DatabaseUnderTest, IssuingKey
from tests.laboratory.conftest import COMPLETE, UNSET, png
from tests.pages.conftest import Browser, sign_in

PNG_1PX = png(1, 1)
SVG = (
    b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
    b'<rect width="10" height="10"/></svg>'
)


@pytest.fixture
def page_lab(sqlite_database: DatabaseUnderTest, issuing_key: IssuingKey) -> Iterator[Lab]:
    yield from make_lab(sqlite_database, issuing_key, **UNSET)


def _form(**overrides: str) -> dict[str, str]:
    return {**COMPLETE, **overrides}


def _error(page: str, field: str) -> str:
    found = re.search(rf'id="err-{field}">([^<]*)<', page)
    assert found, page
    return found[1]


def test_admin_sets_the_laboratory_in_the_browser(page_lab: Lab) -> None:
    admin = sign_in(page_lab, Role.ADMIN)
    home = admin.get("/")
    assert 'href="/laboratory"' in home.text
    assert 'id="lab-incomplete"' in home.text
    assert "<title>Dashboard · camcal</title>" in home.text

    saved = admin.post("/laboratory", _form())

    assert saved.status_code == 303
    assert saved.headers["location"] == "/laboratory?saved=1"
    page = admin.get("/laboratory?saved=1")
    assert 'id="lab-ready"' in page.text
    assert COMPLETE["name"] in page.text
    home = admin.get("/")
    assert 'id="lab-incomplete"' not in home.text
    assert f"<title>Dashboard · {COMPLETE['name']}</title>" in home.text
    assert page_lab.get("/api/v1/laboratory").json()["name"] == COMPLETE["name"]
    # The sign-in page names the laboratory too, not the environment's default.
    login = page_lab.client.get("/login")
    assert f"<title>Sign in · {COMPLETE['name']}</title>" in login.text
    assert f'<p class="muted">{COMPLETE["name"]}</p>' in login.text


def test_bad_fields_come_back_named(page_lab: Lab) -> None:
    admin = sign_in(page_lab, Role.ADMIN)
    refused = admin.post("/laboratory", _form(public_base_url="cal.example.org", country="Germany"))
    assert refused.status_code == 422
    assert "http://" in _error(refused.text, "public_base_url")
    assert _error(refused.text, "country")
    assert 'value="cal.example.org"' in refused.text
    assert page_lab.get("/api/v1/laboratory").json()["sources"]["name"] == "unset"


def test_only_an_admin_sees_the_page(page_lab: Lab) -> None:
    for role in (Role.VIEWER, Role.TECHNICIAN, Role.REVIEWER):
        person = sign_in(page_lab, role)
        assert person.get("/laboratory").status_code == 403
        assert 'href="/laboratory"' not in person.get("/").text
        assert person.post("/laboratory", _form()).status_code == 403


@pytest.mark.parametrize(("data", "media_type"), [(PNG_1PX, "png"), (SVG, "svg")])
def test_a_logo_is_checked_by_its_content(page_lab: Lab, data: bytes, media_type: str) -> None:
    admin = sign_in(page_lab, Role.ADMIN)
    saved = admin.post("/laboratory", _form(), files={"logo": (f"x.{media_type}", data)})
    assert saved.status_code == 303, saved.text
    assert page_lab.get("/api/v1/laboratory").json()["has_logo"] is True
    assert f'src="data:image/{media_type}' in admin.get("/laboratory").text
    removed = admin.post("/laboratory", _form(remove_logo="on"))
    assert removed.status_code == 303
    assert page_lab.get("/api/v1/laboratory").json()["has_logo"] is False


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (b"GIF89a" + b"\0" * 20, "PNG or SVG"),
        (b"<svg><script>alert(1)</script></svg>", "<script"),
        (b'<svg onload="alert(1)"></svg>', "onload"),
        (b'<svg><image href="https://tracker.example/x.png"/></svg>', "href"),
        (PNG_1PX + b"\0" * (256 * 1024), "at most"),
    ],
)
def test_a_bad_logo_is_refused(page_lab: Lab, data: bytes, words: str) -> None:
    admin = sign_in(page_lab, Role.ADMIN)
    refused = admin.post("/laboratory", _form(), files={"logo": ("logo.png", data)})
    assert refused.status_code == 422
    assert words in _error(refused.text, "logo").replace("&lt;", "<").replace("&#39;", "'")
    # Nothing of the form was saved either: it is one change.
    assert page_lab.get("/api/v1/laboratory").json()["sources"]["name"] == "unset"


def _approve(reviewer: Browser, lab: Lab, session_id: int) -> str:
    signed = {**signed_approval(lab, session_id, reviewer.csrf), "comment": ""}
    response = reviewer.post(f"/reviews/{session_id}/approve", signed)
    assert response.status_code == 409, response.text
    return str(response.text)


def test_the_reviewer_is_told_why_and_the_admin_where(page_lab: Lab) -> None:
    session = submitted_session(page_lab)
    page = _approve(sign_in(page_lab, Role.REVIEWER), page_lab, session["id"])
    assert 'id="lab-incomplete"' in page
    assert "the laboratory&#39;s name" in page
    assert "Ask an admin" in page
    assert 'href="/laboratory"' not in page
    page = _approve(sign_in(page_lab, Role.ADMIN), page_lab, session["id"])
    assert '<a href="/laboratory">Set them on the Laboratory page</a>' in page
    assert page_lab.get(f"/api/v1/sessions/{session['id']}").json()["status"] == "submitted"


def test_logo_and_accreditation_are_printed_on_the_certificate(
    page_lab: Lab, tmp_path: Path
) -> None:
    admin = sign_in(page_lab, Role.ADMIN)
    logo = png(40, 20)
    saved = admin.post("/laboratory", _form(), files={"logo": ("logo.png", logo)})
    assert saved.status_code == 303, saved.text

    number = approve(page_lab, submitted_session(page_lab)["id"])["number"]

    pdf = page_lab.get(f"/api/v1/certificates/{number}/pdf").content
    assert "Accredited: DAkkS D-K-12345-01-00" in pdf_text(pdf, tmp_path)
    (tmp_path / "c.pdf").write_bytes(pdf)
    images = subprocess.run(
        ["pdfimages", "-list", str(tmp_path / "c.pdf")], check=True, capture_output=True, text=True
    ).stdout.splitlines()[2:]
    sizes = {tuple(line.split()[3:5]) for line in images}
    assert ("40", "20") in sizes, images


def test_an_amendment_refused_in_the_browser_says_why(page_lab: Lab) -> None:
    admin = sign_in(page_lab, Role.ADMIN)
    assert admin.post("/laboratory", _form()).status_code == 303
    number = approve(page_lab, submitted_session(page_lab)["id"])["number"]
    assert admin.post("/laboratory", _form(public_base_url="")).status_code == 303

    refused = sign_in(page_lab, Role.REVIEWER).post(
        f"/certificates/{number}/amend",
        {"reason": "Customer's address corrected", "password": PASSWORD},
    )

    assert refused.status_code == 409
    assert 'id="lab-incomplete"' in refused.text
    assert "the public base URL" in refused.text
    assert page_lab.get(f"/api/v1/certificates/{number}").json()["status"] == "valid"
