"""The Laboratory page and the reviewer's refusal in the browser, as a browser without
JavaScript drives them (SQLite)."""

from __future__ import annotations

import re
from collections.abc import Iterator

import pytest

from app.auth.roles import Role
from tests.api.conftest import Lab, make_lab
from tests.certificates.conftest import submitted_session
from tests.conftest import DatabaseUnderTest
from tests.laboratory.conftest import COMPLETE, UNSET
from tests.pages.conftest import Browser, sign_in

PNG_1PX = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
    "1f15c4890000000d49444154789c6360f8cf000000030101007a1d6e1c0000000049454e44ae426082"
)
SVG = (
    b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10">'
    b'<rect width="10" height="10"/></svg>'
)


@pytest.fixture
def page_lab(sqlite_database: DatabaseUnderTest) -> Iterator[Lab]:
    yield from make_lab(sqlite_database, **UNSET)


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


def _approve(reviewer: Browser, session_id: int) -> str:
    response = reviewer.post(f"/reviews/{session_id}/approve", {"comment": ""})
    assert response.status_code == 409, response.text
    return str(response.text)


def test_the_reviewer_is_told_why_and_the_admin_where(page_lab: Lab) -> None:
    session = submitted_session(page_lab)
    page = _approve(sign_in(page_lab, Role.REVIEWER), session["id"])
    assert 'id="lab-incomplete"' in page
    assert "the laboratory&#39;s name" in page
    assert "Ask an admin" in page
    assert 'href="/laboratory"' not in page
    page = _approve(sign_in(page_lab, Role.ADMIN), session["id"])
    assert '<a href="/laboratory">Set them on the Laboratory page</a>' in page
    assert page_lab.get(f"/api/v1/sessions/{session['id']}").json()["status"] == "submitted"
