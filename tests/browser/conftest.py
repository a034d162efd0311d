"""Browser tests: the real server (uvicorn in a subprocess, on a copy of the migrated
SQLite template) driven by Debian's Chromium through Playwright.

Chromium missing: the tests skip on a developer's machine and fail in CI (CI=true), where
they must run. Every step saves a screenshot under test-artifacts/screenshots/.
"""

from __future__ import annotations

import datetime as dt
import os
import re
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest

from app.auth.roles import Role
from bench.live_server import ServerProcess
from bench.seed import add_user
from tests.api.conftest import PASSWORD, _password_hash
from tests.conftest import IssuingKey

ROOT = Path(__file__).resolve().parents[2]
SCREENSHOTS = ROOT / "test-artifacts" / "screenshots"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
IN_CI = os.environ.get("CI", "").lower() == "true"


@dataclass
class Server:
    """The running service, and an admin's API token to set up records quickly."""

    url: str
    token: str
    _serial: int = 0
    tokens: dict[Role, str] = field(default_factory=dict)

    def api(self, method: str, path: str, json: Any = None) -> Any:
        """Call the API as the admin."""
        return self.as_role(Role.ADMIN, method, path, json)

    def as_role(self, role: Role, method: str, path: str, json: Any = None) -> Any:
        """Call the API with the token of the person of ``role``: a session the
        technician performed, a review only another may make."""
        response = httpx.request(
            method,
            self.url + path,
            json=json,
            headers={"Authorization": f"Bearer {self.tokens.get(role, self.token)}"},
            timeout=30,
        )
        assert response.is_success, response.text
        return response.json()

    def unique(self, prefix: str) -> str:
        self._serial += 1
        return f"{prefix}-{self._serial}"

    def camera(self) -> dict[str, Any]:
        return dict(
            self.api(
                "POST",
                "/api/v1/cameras",
                {
                    "make": "Wild",
                    "model": "RC8",
                    "serial": self.unique("RC8"),
                    "format_width_mm": 230.0,
                    "format_height_mm": 230.0,
                    "fiducial_distance_mm": 226.0,
                },
            )
        )

    def microscope(self, *, overdue: bool = False, name: str = "Microscope") -> dict[str, Any]:
        today = dt.date.today()
        calibrated = today - dt.timedelta(days=400 if overdue else 100)
        due = today - dt.timedelta(days=20) if overdue else today + dt.timedelta(days=265)
        serial = self.unique("M")
        return dict(
            self.api(
                "POST",
                "/api/v1/instruments",
                {
                    "kind": "microscope",
                    "name": f"{name} {serial}",
                    "serial": serial,
                    "certificate_number": f"CAL-{serial}",
                    "calibrated_on": calibrated.isoformat(),
                    "due_on": due.isoformat(),
                    "division_mm": 0.0454,
                    "division_u_mm": 0.00005,
                    "reading_u_div": 0.05,
                },
            )
        )


@pytest.fixture(scope="session")
def server(
    sqlite_template: Path, tmp_path_factory: pytest.TempPathFactory, issuing_key: IssuingKey
) -> Iterator[Server]:
    directory = tmp_path_factory.mktemp("browser-server")
    database = directory / "camcal.db"
    shutil.copyfile(sqlite_template, database)
    database_url = f"sqlite:///{database}"
    # A technician, a reviewer, an admin and a viewer, signing in with PASSWORD; the
    # admin's token sets up records through the API. The lab's key signs what is issued.
    tokens = {
        role: add_user(database_url, role, _password_hash(), f"{role.value}@lab.test")
        for role in (Role.TECHNICIAN, Role.REVIEWER, Role.ADMIN, Role.VIEWER)
    }
    issuing_key.register(database_url)
    env = {
        "CAMCAL_DATABASE_URL": database_url,
        "CAMCAL_LAB_NAME": "Test calibration laboratory",
        "CAMCAL_KEY_DIR": str(issuing_key.directory),
    }
    # One worker process: the tests are one person's browser at a time.
    with ServerProcess(env, directory / "server.log", workers=1) as running:
        yield Server(running.url, tokens[Role.ADMIN], tokens=tokens)


@pytest.fixture(scope="session")
def chromium_path() -> str:
    path = shutil.which("chromium")
    if path is None:
        message = "Debian's chromium is not installed (apt-get install chromium)"
        if IN_CI:
            pytest.fail(message + ": in CI the browser tests must run")
        pytest.skip(message)
    return path


@pytest.fixture(scope="session")
def browser(chromium_path: str) -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=chromium_path, args=CHROMIUM_ARGS)
        try:
            yield launched
        finally:
            launched.close()


class Shots:
    """Numbered screenshots of one test, so the folder reads in the order of the steps."""

    def __init__(self, test_name: str) -> None:
        self.prefix = re.sub(r"[^a-z0-9]+", "-", test_name.lower()).strip("-")
        self.count = 0
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)

    def __call__(self, page: Any, step: str) -> Path:
        self.count += 1
        path = SCREENSHOTS / f"{self.prefix}-{self.count:02d}-{step}.png"
        page.screenshot(path=str(path), full_page=True)
        return path


@pytest.fixture
def shot(request: pytest.FixtureRequest) -> Shots:
    return Shots(request.node.name.removeprefix("test_"))


def new_page(browser: Any, *, javascript: bool = True, width: int = 1280) -> Any:
    context = browser.new_context(
        java_script_enabled=javascript, viewport={"width": width, "height": 900}
    )
    context.set_default_timeout(10_000)
    return context.new_page()


def sign_in(page: Any, server: Server, role: str) -> None:
    page.goto(server.url + "/login")
    page.get_by_label("E-mail").fill(f"{role}@lab.test")
    page.get_by_label("Password").fill(PASSWORD)
    page.get_by_role("button", name="Sign in").click()
    page.wait_for_url(server.url + "/")


def open_lab_menu(page: Any, link: str) -> None:
    """Follow ``link`` in the top bar's "Lab" menu, opening it as a person would."""
    page.locator(".navmenu summary").click()
    page.locator(".navmenu .menu").get_by_role("link", name=link, exact=True).click()


CERTIFICATE_URL = re.compile(r"/certificates/(CAMCAL-\d{4}-\d{4}(?:-R\d+)?)\?issued=1$")


def approve_on_review_page(page: Any, shot: Shots | None = None) -> None:
    """On a session's review page: tick the confirmation, sign with the password, approve,
    and wait for the issued certificate's page."""
    page.get_by_label(re.compile("I reviewed this result")).check()
    page.get_by_label("Your password, to sign the approval").fill(PASSWORD)
    if shot is not None:
        shot(page, "signing")
    page.get_by_role("button", name="Approve and issue").click()
    page.wait_for_url(CERTIFICATE_URL)
