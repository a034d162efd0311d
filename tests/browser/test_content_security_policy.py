"""The app's pages in Chromium under the Content-Security-Policy the server sends: no
page, htmx swap or API description trips it (no securitypolicyviolation event, no CSP
message on the console), and htmx still works — the live preview updates as one types."""

from __future__ import annotations

import re
from typing import Any

import pytest

from app.security_headers import API_DOCS_POLICY, CONTENT_SECURITY_POLICY
from tests.browser.conftest import Server, Shots, new_page, sign_in

pytestmark = pytest.mark.browser

# Playwright's init scripts are not subject to the page's policy: this one records every
# violation the policy reports, before any of the page's own scripts run.
RECORD_VIOLATIONS = """
window.cspViolations = [];
document.addEventListener("securitypolicyviolation", (event) => {
  window.cspViolations.push(event.violatedDirective + " " + event.blockedURI);
});
"""
CONTROL = {"N": "15.15", "W": "14.35", "S": "7.10", "E": "7.85"}


class Watched:
    def __init__(self, browser: Any) -> None:
        self.page = new_page(browser)
        self.console: list[str] = []
        self.page.add_init_script(RECORD_VIOLATIONS)
        self.page.on("console", self._console)
        self.page.on("pageerror", lambda error: self.console.append(f"page error: {error}"))

    def _console(self, message: Any) -> None:
        if "Content Security Policy" in message.text or "Content-Security-Policy" in message.text:
            self.console.append(message.text)

    def visit(self, url: str, policy: str = CONTENT_SECURITY_POLICY) -> Any:
        response = self.page.goto(url)
        assert response is not None
        assert response.headers["content-security-policy"] == policy, url
        return response

    def violations(self) -> list[str]:
        recorded: list[str] = self.page.evaluate("window.cspViolations || []")
        return recorded + self.console


def test_the_main_pages_and_the_live_preview_under_the_policy(
    browser: Any, server: Server, shot: Shots
) -> None:
    camera = server.camera()
    microscope = server.microscope()
    watched = Watched(browser)
    page = watched.page
    watched.visit(server.url + "/login")
    sign_in(page, server, "technician")
    seen: list[str] = []
    for path in (
        "/",
        "/sessions",
        "/cameras",
        f"/cameras/{camera['id']}",
        "/instruments",
        "/specifications",
        "/certificates",
        "/account",
        "/verify",
        "/no-such-page",
    ):
        watched.visit(server.url + path)
        seen += watched.violations()
    assert seen == [], "\n".join(seen)

    watched.visit(server.url + "/sessions/new")
    page.get_by_label("Camera body").select_option(str(camera["id"]))
    page.get_by_label("Microscope").select_option(str(microscope["id"]))  # htmx step 2
    page.get_by_label("Negative (flash) plate").fill("NEG-CSP")
    page.get_by_label("Positive (contact) plate").fill("POS-CSP")
    page.get_by_role("button", name="Start the session").click()
    page.wait_for_url(re.compile(r"/sessions/\d+$"))
    page.get_by_role("link", name="Enter the control set").click()
    for mark, value in CONTROL.items():
        page.locator(f"#f-value_{mark}").fill(value)
    # The live preview, an htmx swap, updates as the readings are typed.
    page.locator("#preview").locator(".this-set").get_by_text("−1.0″").wait_for()
    shot(page, "live-preview-under-csp")
    assert watched.violations() == [], "\n".join(watched.violations())


@pytest.mark.parametrize(
    ("path", "ready"), [("/docs", ".opblock"), ("/redoc", "[data-section-id^='tag/']")]
)
def test_the_api_description_under_the_policy(
    browser: Any, server: Server, shot: Shots, path: str, ready: str
) -> None:
    watched = Watched(browser)
    watched.page.set_default_timeout(60_000)
    watched.visit(server.url + path, API_DOCS_POLICY)
    watched.page.locator(ready).first.wait_for()
    if path == "/docs":
        # The document declares the Bearer scheme: Swagger UI offers its Authorize button.
        watched.page.get_by_role("button", name="Authorize").first.wait_for()
    shot(watched.page, path.strip("/"))
    assert watched.violations() == [], "\n".join(watched.violations())


def test_the_certificate_sheet_is_styled_under_the_policy(
    browser: Any, server: Server, shot: Shots
) -> None:
    """The review page's preview and the issued certificate's page show the certificate
    with its own stylesheet, which the policy would block were it inline: the QR code at
    its printed size, the addresses line by line."""
    from tests.browser.conftest import approve_on_review_page
    from tests.browser.test_signed_certificate import _submitted_session

    session_id = _submitted_session(server)
    watched = Watched(browser)
    page = watched.page
    sign_in(page, server, "reviewer")
    watched.visit(f"{server.url}/reviews/{session_id}")
    preview = page.locator("#certificate-preview")
    white_space = preview.locator(".cc-lines").first.evaluate("e => getComputedStyle(e).whiteSpace")
    assert white_space == "pre-line"
    shot(page, "review-preview")
    approve_on_review_page(page)
    watched.visit(page.url)
    sheet = page.locator(".cert-sheet")
    qr = sheet.locator(".cc-qr svg").bounding_box()
    assert qr is not None and qr["width"] < 120, qr  # 23 mm, not the page's width
    lab_block = sheet.locator(".cc-lines").first.inner_text()
    assert "\n" in lab_block.strip(), lab_block
    shot(page, "certificate-page")
    assert watched.violations() == [], "\n".join(watched.violations())
