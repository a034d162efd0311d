"""Chromium: a horizon camera corrected from the keyboard, with its history; a flight
whose mount was calibrated after the import says so, is reduced again with the button,
and its first result set, still selectable, says a newer one exists."""

from __future__ import annotations

import re
import time
from typing import Any

import httpx
import numpy as np
import pytest

from app.auth.roles import Role
from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.horizon.conftest import FORWARD_AFT, flight_csv, stand
from tests.reductions.horizon_simulation import simulate_flight

pytestmark = pytest.mark.browser


def _register(server: Server, camera_id: int) -> list[dict[str, Any]]:
    return [
        server.api(
            "POST",
            f"/api/v1/cameras/{camera_id}/horizon-cameras",
            {
                "label": c.label,
                "focal_length_mm": c.focal_length_mm,
                "mount_deg": {
                    "azimuth": c.azimuth_deg,
                    "elevation": c.elevation_deg,
                    "roll": c.roll_deg,
                },
            },
        )
        for c in FORWARD_AFT
    ]


def _import(server: Server, camera_id: int, content: str) -> int:
    headers = {"Authorization": f"Bearer {server.token}"}
    response = httpx.post(
        f"{server.url}/api/v1/cameras/{camera_id}/horizon-flights",
        headers=headers,
        files={"file": ("sortie.csv", content.encode(), "text/csv")},
        data={"flown_on": "2026-05-01", "label": "Strip 4"},
        timeout=10,
    )
    assert response.status_code == 202, response.text
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        job = httpx.get(server.url + response.headers["location"], headers=headers).json()
        if job["status"] not in ("queued", "running"):
            assert job["status"] == "succeeded", job
            return int(job["flight_id"])
        time.sleep(0.1)
    raise AssertionError("the import did not finish")


def test_correct_a_camera_and_reduce_a_flight_again(
    browser: Any, server: Server, shot: Shots
) -> None:
    rng = np.random.default_rng(11)
    camera = server.camera()
    forward, _aft = _register(server, camera["id"])
    flight_id = _import(
        server,
        camera["id"],
        flight_csv(simulate_flight(rng, 60, FORWARD_AFT, points=(2, 3)), FORWARD_AFT),
    )
    page = new_page(browser)
    sign_in(page, server, "technician")

    # The camera corrected with the keyboard alone: fields, reason, Tab to the button.
    page.goto(f"{server.url}/cameras/{camera['id']}/horizon")
    link = page.locator(f'a[href="/cameras/{camera["id"]}/horizon/cameras/{forward["id"]}"]')
    assert link.inner_text() == "revision 1 · correct or retire"
    link.focus()
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(rf"/horizon/cameras/{forward['id']}$"))
    page.get_by_label("Serial number").fill("HC-77")
    page.get_by_label("Reason for the correction").fill("serial number left out")
    page.keyboard.press("Tab")
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"\?saved=1$"))
    page.get_by_text("Saved as revision 2").wait_for()
    history = page.locator("table").first
    assert "serial number left out" in history.inner_text()
    shot(page, "camera-history")

    # A mount calibration after the import: the flight page says its set is older.
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{forward['id']}/mount-calibrations"
    made = server.api(
        "POST",
        base,
        {
            "calibrated_on": "2026-06-01",
            "method": "stand",
            "exposures": stand(FORWARD_AFT[0], 8, rng),
        },
    )
    # A second person accepts it: only then is it the camera's mount.
    accepted = httpx.post(
        f"{server.url}{base}/{made['id']}/accept",
        json={},
        headers={"Authorization": f"Bearer {server.tokens[Role.REVIEWER]}"},
        timeout=10,
    )
    assert accepted.status_code == 200, accepted.text
    page.goto(f"{server.url}/horizon/flights/{flight_id}")
    page.get_by_role("heading", name="Result set 1 of 1").wait_for()
    notice = page.locator("#changed-since")
    assert "is newer than this set's" in notice.inner_text()
    shot(page, "older-set-notice")

    page.get_by_label("Why reduce again").fill("forward mount calibrated")
    page.get_by_role("button", name="Reduce again").click()
    # A re-reduction is a job: its page follows it and, once published, links the flight.
    page.wait_for_url(re.compile(r"/horizon/reductions/\d+$"))
    page.get_by_role("link", name="See the flight and its new results").click(timeout=60_000)
    page.wait_for_url(re.compile(r"\?reduced=1$"))
    page.get_by_role("heading", name="Result set 2 of 2").wait_for()
    assert page.locator("#changed-since").count() == 0
    assert "forward mount calibrated" in page.locator("#result-set").inner_text()
    shot(page, "reduced-again")

    page.get_by_role("link", name="set 1").click()
    page.wait_for_url(re.compile(r"\?set=1$"))
    page.get_by_role("heading", name="Result set 1 of 2").wait_for()
    assert "A newer result set exists" in page.locator("#newer-set").inner_text()
    shot(page, "first-set-with-newer-notice")
    page.context.close()
