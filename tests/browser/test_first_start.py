"""From an empty database to an issued certificate in Chromium: `camcal serve` prints the
setup link, the first admin is made through it and sets the laboratory, and the
certificate a reviewer then issues names that laboratory and points to its public URL."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest

from app.auth.roles import Role
from bench.live_server import STARTUP_S, free_port
from bench.seed import add_user
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING, PASSWORD, _password_hash
from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.certificates.conftest import pdf_text

pytestmark = pytest.mark.browser

LAB_NAME = "Aerotriangulation Calibration Service"
LAB_ADDRESS = "Hangar 3, Flughafenstraße 12, 04435 Schkeuditz"
PUBLIC_URL = "https://calibration.first-start.example"
ADMIN_PASSWORD = "first admin's long password"
SETUP_LINK = re.compile(r"http://127\.0\.0\.1:\d+/setup/[A-Za-z0-9_-]+")


@dataclass
class FreshServer:
    url: str
    database_url: str
    setup_link: str


@pytest.fixture
def fresh_server(sqlite_template: Path, tmp_path: Path) -> Iterator[FreshServer]:
    """`camcal serve` on a migrated database with no user, as a new lab starts it, with
    no laboratory settings in the environment."""
    database = tmp_path / "camcal.db"
    shutil.copyfile(sqlite_template, database)
    database_url = f"sqlite:///{database}"
    port = free_port()
    env = {
        **os.environ,
        "CAMCAL_DATABASE_URL": database_url,
        "CAMCAL_LAB_NAME": "",
        "CAMCAL_LAB_ADDRESS": "",
        "CAMCAL_PUBLIC_BASE_URL": "",
        # No key yet: the admin makes the lab's signing key in the browser.
        "CAMCAL_KEY_DIR": str(tmp_path / "keys"),
    }
    log = tmp_path / "serve.log"
    camcal = Path(sys.executable).with_name("camcal")
    with log.open("wb") as out:
        process = subprocess.Popen(
            [str(camcal), "serve", "--host", "127.0.0.1", "--port", str(port)],
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    try:
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + STARTUP_S
        while time.monotonic() < deadline and process.poll() is None:
            try:
                if httpx.get(f"{url}/health", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.2)
        else:
            pytest.fail(f"camcal serve did not start:\n{log.read_text()[-2000:]}")
        printed = log.read_text()
        link = SETUP_LINK.search(printed)
        assert link, printed
        assert ".venv/bin/camcal" not in printed
        yield FreshServer(url, database_url, link[0])
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGTERM)
            process.wait(timeout=30)


def _api(server: FreshServer, token: str, method: str, path: str, json: Any = None) -> Any:
    response = httpx.request(
        method,
        server.url + path,
        json=json,
        headers={"Authorization": f"Bearer {token}"},
        timeout=10,
    )
    assert response.is_success, response.text
    return response


def _submitted_session(server: FreshServer, records: Server, technician: str) -> int:
    customer = records.api(
        "POST",
        "/api/v1/customers",
        {"name": "Survey Flights GmbH", "address": "Am Flugfeld 1, Leipzig"},
    )
    camera = records.api(
        "POST",
        "/api/v1/cameras",
        {
            "make": "Wild",
            "model": "RC8",
            "serial": "RC8-FIRST",
            "format_width_mm": 230.0,
            "format_height_mm": 230.0,
            "fiducial_distance_mm": 226.0,
            "customer_id": customer["id"],
        },
    )
    microscope = records.microscope()
    specifications = _api(server, technician, "GET", "/api/v1/specifications").json()
    body = {
        "camera_id": camera["id"],
        "method": "superposition",
        "instrument_id": microscope["id"],
        "specification_id": specifications["items"][0]["id"],
        "negative_plate_id": "NEG-1",
        "positive_plate_id": "POS-1",
        "temperature_c": 20.5,
        "humidity_pct": 45.0,
    }
    session_id = int(_api(server, technician, "POST", "/api/v1/sessions", body).json()["id"])
    for reading_set in (PAPER_CONTROL, PAPER_MEASURING):
        _api(server, technician, "POST", f"/api/v1/sessions/{session_id}/reading-sets", reading_set)
    _api(server, technician, "POST", f"/api/v1/sessions/{session_id}/submit", {})
    return session_id


def test_from_an_empty_database_to_a_certificate_of_this_laboratory(
    browser: Any, fresh_server: FreshServer, shot: Shots, tmp_path: Path
) -> None:
    server = fresh_server
    admin = new_page(browser)
    admin.goto(server.setup_link)
    shot(admin, "setup-link")
    admin.get_by_label("Your name").fill("Ada Admin")
    admin.get_by_label("E-mail").fill("ada@first-start.example")
    admin.locator("#f-password").fill(ADMIN_PASSWORD)
    admin.get_by_label("Password again").fill(ADMIN_PASSWORD)
    admin.get_by_role("button", name="Create the admin account").click()
    admin.wait_for_url(re.compile(r"/login\?next=/laboratory$"))
    admin.get_by_label("E-mail").fill("ada@first-start.example")
    admin.get_by_label("Password").fill(ADMIN_PASSWORD)
    admin.get_by_role("button", name="Sign in").click()
    admin.wait_for_url(server.url + "/laboratory")
    admin.locator("#lab-missing").wait_for()
    shot(admin, "laboratory-unset")
    # The link is spent: opened again, it is a page like any missing one.
    assert httpx.get(server.setup_link, timeout=10).status_code == 404

    # The others, and the records of one measurement, come as the tests always make them.
    hashed = _password_hash()
    technician = add_user(server.database_url, Role.TECHNICIAN, hashed, "technician@lab.test")
    add_user(server.database_url, Role.REVIEWER, hashed, "reviewer@lab.test")
    records_token = add_user(server.database_url, Role.ADMIN, hashed, "records@lab.test")
    records = Server(server.url, records_token)
    session_id = _submitted_session(server, records, technician)

    # Before the laboratory is set the reviewer is told why nothing can be issued.
    reviewer = new_page(browser)
    sign_in(reviewer, records, "reviewer")
    reviewer.goto(server.url + f"/reviews/{session_id}")
    reviewer.get_by_label(re.compile("I reviewed this result")).check()
    reviewer.get_by_label("Your password, to sign the approval").fill(PASSWORD)
    reviewer.get_by_role("button", name="Approve and issue").click()
    reviewer.locator("#lab-incomplete").wait_for()
    assert "Ask an admin" in reviewer.locator("#lab-incomplete").inner_text()
    shot(reviewer, "approval-refused")

    admin.goto(server.url + "/")
    admin.locator("#lab-incomplete").get_by_role(
        "link", name="Set them on the Laboratory page"
    ).click()
    admin.wait_for_url(server.url + "/laboratory")
    admin.get_by_label("Laboratory name").fill(LAB_NAME)
    admin.get_by_label("Postal address").fill(LAB_ADDRESS)
    admin.get_by_label("Country").fill("DE")
    admin.get_by_label("Public base URL").fill(PUBLIC_URL)
    admin.get_by_label("Accreditation body").fill("DAkkS")
    admin.get_by_label("Accreditation number").fill("D-K-98765-01-00")
    shot(admin, "laboratory-filled")
    admin.get_by_role("button", name="Save").click()
    admin.wait_for_url(server.url + "/laboratory?saved=1")
    admin.locator("#lab-ready").wait_for()
    assert LAB_NAME in admin.title()
    shot(admin, "laboratory-saved")

    # No certificate without the lab's signing key: the admin makes one in the browser.
    admin.goto(server.url + "/")
    admin.locator("#signing-alerts").get_by_role("link", name="Signing keys").click()
    admin.wait_for_url(server.url + "/signing-keys")
    admin.get_by_label("Name of the key").fill("First-start signing key 2026")
    admin.get_by_role("button", name="Make the key").click()
    admin.get_by_text("is ready: certificates approved from now on are signed with it").wait_for()
    assert LAB_NAME in admin.locator("table").inner_text(), "the key's certificate names the lab"
    shot(admin, "signing-key-made")

    reviewer.goto(server.url + f"/reviews/{session_id}")
    reviewer.get_by_label(re.compile("I reviewed this result")).check()
    reviewer.get_by_label("Your password, to sign the approval").fill(PASSWORD)
    reviewer.get_by_role("button", name="Approve and issue").click()
    # Issuing renders the PDF and the DCC: the first render of a fresh server process
    # takes seconds on a busy machine. The deadline only stops a hang.
    try:
        reviewer.wait_for_url(re.compile(r"/certificates/[^/?]+\?issued=1$"), timeout=60_000)
    finally:
        shot(reviewer, "after-approval")
    shot(reviewer, "certificate-issued")
    number = reviewer.url.split("/certificates/")[1].split("?")[0]
    verify_url = f"{PUBLIC_URL}/verify/{number}"
    # The link prints in pieces, a line each (site, path, code): read it without the tags.
    assert verify_url in re.sub(r"<[^>]+>|\s+", "", reviewer.content())

    pdf = _api(server, records_token, "GET", f"/api/v1/certificates/{number}/pdf").content
    text = pdf_text(pdf, tmp_path)
    assert LAB_NAME in text
    assert "Flughafenstraße 12" in text
    # The QR code's caption is a narrow column: pdftotext breaks the address into lines.
    assert verify_url in re.sub(r"\s+", "", text)
    # The QR link carries the certificate's verification code, which shows its details.
    code = re.search(rf"/verify/{number}\?code=([A-Z0-9]{{12}})", re.sub(r"\s+", "", text))
    assert code, "the verify link on the certificate carries its code"
    verified = httpx.get(
        f"{server.url}/api/v1/verify/{number}", params={"code": code[1]}, timeout=10
    ).json()
    assert verified["laboratory"] == LAB_NAME
    anyone = httpx.get(f"{server.url}/api/v1/verify/{number}", timeout=10).json()
    assert anyone["laboratory"] is None, "the number alone says only that it exists"
    assert session_id in {c["session_id"] for c in _list(server, records_token)}


def _list(server: FreshServer, token: str) -> list[dict[str, Any]]:
    return list(_api(server, token, "GET", "/api/v1/certificates").json()["items"])
