"""/docs and /redoc in Chromium with no network but camcal: every request the pages make
goes to the server itself (anything else is refused and recorded), and they render the
operations under a Content-Security-Policy of script-src 'self', with no inline script."""

from __future__ import annotations

from typing import Any

import pytest

from tests.browser.conftest import Server, Shots, new_page

pytestmark = pytest.mark.browser

# The policy the pages must live with: scripts from camcal only, never inline, never eval.
# Styles may be inline: ReDoc writes its own <style> elements.
POLICY = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data:; font-src 'self'; connect-src 'self'; worker-src 'self'; "
    "frame-ancestors 'none'; base-uri 'none'; form-action 'self'"
)


class OfflinePage:
    """A page whose only network is the camcal server, serving its pages under POLICY."""

    def __init__(self, browser: Any, server: Server) -> None:
        self.server = server
        self.page = new_page(browser)
        self.page.set_default_timeout(60_000)
        self.elsewhere: list[str] = []
        self.violations: list[str] = []
        self.page.on("console", self._console)
        self.page.on("pageerror", lambda error: self.violations.append(f"page error: {error}"))
        self.page.context.route("**/*", self._route)

    def _console(self, message: Any) -> None:
        if "Content Security Policy" in message.text or message.type == "error":
            self.violations.append(message.text)

    def _route(self, route: Any) -> None:
        request = route.request
        if not request.url.startswith(self.server.url + "/"):
            self.elsewhere.append(request.url)
            route.abort("internetdisconnected")
            return
        if request.resource_type != "document":
            route.continue_()
            return
        response = route.fetch()
        route.fulfill(
            response=response,
            headers={**response.headers, "content-security-policy": POLICY},
        )


def test_swagger_ui_lists_the_operations_offline(browser: Any, server: Server, shot: Shots) -> None:
    offline = OfflinePage(browser, server)
    page = offline.page
    page.goto(server.url + "/docs")
    page.locator(".opblock").first.wait_for()
    shot(page, "swagger-ui")
    operations = page.locator(".opblock-summary-path")
    paths = {operations.nth(i).get_attribute("data-path") for i in range(operations.count())}
    assert {"/health", "/api/v1/cameras", "/api/v1/sessions/{session_id}/submit"} <= paths
    assert len(paths) > 40
    assert page.locator("text=Failed to load API definition").count() == 0
    # An operation opens, with its parameters, as a reader would use it.
    page.locator('.opblock-summary-path[data-path="/api/v1/cameras/{camera_id}"]').first.click()
    page.locator(".parameters-container").first.wait_for()
    shot(page, "swagger-ui-operation")
    assert offline.elsewhere == []
    assert offline.violations == [], "\n".join(offline.violations)


def test_redoc_lists_the_operations_offline(browser: Any, server: Server, shot: Shots) -> None:
    offline = OfflinePage(browser, server)
    page = offline.page
    page.goto(server.url + "/redoc")
    page.get_by_role("heading", name="camcal").first.wait_for()
    page.locator("[data-section-id^='tag/']").first.wait_for()
    shot(page, "redoc")
    body = page.locator("body").inner_text()
    assert "/api/v1/cameras/{camera_id}" in body
    assert offline.elsewhere == []
    assert offline.violations == [], "\n".join(offline.violations)
