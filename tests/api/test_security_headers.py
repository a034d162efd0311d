"""Every answer carries the security headers: each GET page of the app (walked from its
access rules, signed in as an admin and signed out), the API, errors and static files, on
SQLite and PostgreSQL (a page that reads the database answers from either)."""

from __future__ import annotations

import re

from app.auth.roles import Role
from app.config import Settings
from app.security_headers import API_DOCS_POLICY, CONTENT_SECURITY_POLICY, HSTS
from tests.api.conftest import Lab, make_lab
from tests.conftest import DatabaseUnderTest
from tests.pages.conftest import sign_in

REQUIRED = {"x-content-type-options": "nosniff", "referrer-policy": "same-origin"}


def _check(response: object, policy: str = CONTENT_SECURITY_POLICY) -> None:
    headers = response.headers  # type: ignore[attr-defined]
    where = (response.request.method, str(response.request.url), response.status_code)  # type: ignore[attr-defined]
    assert headers["content-security-policy"] == policy, where
    for name, value in REQUIRED.items():
        assert headers[name] == value, (where, name)
    assert "strict-transport-security" not in headers, where


def test_the_policy_forbids_inline_script_and_other_origins() -> None:
    directives = dict(d.strip().split(" ", 1) for d in CONTENT_SECURITY_POLICY.split(";"))
    assert directives["script-src"] == "'self'"
    assert directives["style-src"] == "'self'"
    assert directives["frame-ancestors"] == "'none'"
    assert directives["object-src"] == "'none'"
    assert "unsafe" not in CONTENT_SECURITY_POLICY and "http" not in CONTENT_SECURITY_POLICY
    assert "script-src 'self';" in API_DOCS_POLICY and "unsafe-eval" not in API_DOCS_POLICY


def test_every_get_page_carries_the_headers(lab: Lab) -> None:
    admin = sign_in(lab, Role.ADMIN)
    pages = sorted(
        {r.path for r in lab.client.app.state.access_rules if r.method == "GET"}  # type: ignore[attr-defined]
    )
    assert len(pages) > 30
    for path in pages:
        concrete = re.sub(r"\{[^}]+\}", "1", path)
        policy = API_DOCS_POLICY if path in ("/docs", "/redoc") else CONTENT_SECURITY_POLICY
        signed_in = admin.get(concrete, follow_redirects=False)
        _check(signed_in, policy)
        assert signed_in.headers["cache-control"] == "no-store", path
        _check(lab.client.get(concrete, follow_redirects=False), policy)


def test_api_answers_and_errors_are_not_cached(lab: Lab) -> None:
    for response in (
        lab.get("/api/v1/cameras"),
        lab.client.get("/api/v1/cameras"),  # 401
        lab.get("/api/v1/cameras/999999"),  # 404
        lab.client.get("/no-such-page", headers={"Accept": "text/html"}),
        lab.post("/api/v1/customers", {"name": ""}, role=Role.VIEWER),  # 403
    ):
        _check(response)
        assert response.headers["cache-control"] == "no-store"


def test_static_files_may_be_cached(lab: Lab) -> None:
    response = lab.client.get("/static/css/camcal.css")
    assert response.status_code == 200
    _check(response)
    assert "cache-control" not in response.headers


def test_hsts_only_when_the_cookies_are_secure(database: DatabaseUnderTest) -> None:
    running = make_lab(database, secure_cookies=True)
    try:
        response = next(running).client.get("/health")
    finally:
        running.close()
    assert response.headers["strict-transport-security"] == HSTS
    assert Settings().secure_cookies is False


RENDERED_TO_PDF = {
    "certificates/document.html",
    "certificates/print.html",
    "horizon/report.html",
}


def test_no_template_has_inline_script_or_handlers() -> None:
    from app.web import TEMPLATES_DIR

    for template in TEMPLATES_DIR.rglob("*.html"):
        text = template.read_text()
        for tag in re.findall(r"<script\b[^>]*>", text):
            assert "src=" in tag, (template, tag)
        assert not re.search(r"<script\b[^>]*>\s*[^<\s]", text), template
        assert not re.search(r"\son[a-z]+\s*=", text), template
        assert "hx-on" not in text and "javascript:" not in text, template
        assert not re.search(r"\sstyle\s*=", text), template
        # A page's <style> element would be refused by the CSP and its rules silently lost;
        # only the documents WeasyPrint renders (no CSP there) carry their own.
        if template.relative_to(TEMPLATES_DIR).as_posix() not in RENDERED_TO_PDF:
            assert "<style" not in text, template
