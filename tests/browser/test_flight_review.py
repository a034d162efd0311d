"""Chromium: a flight found from the top bar's Flights search, its page and plot checked
(zoomed, with each camera's traces), the tables inside their cards at 1280 px, a frame
jumped to, a report prepared by a technician and approved by a reviewer, and a mount
calibration accepted by a second person."""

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

NO_SIDEWAYS_SCROLL = (
    "Array.from(document.querySelectorAll('section.card'))"
    ".filter(c => c.scrollWidth > c.clientWidth + 1).map(c => c.id || c.textContent.slice(0, 40))"
)


def _setup(server: Server) -> tuple[dict[str, Any], list[dict[str, Any]], int]:
    customer = server.api("POST", "/api/v1/customers", {"name": server.unique("Aerokart")})
    camera = server.camera()
    server.api("PATCH", f"/api/v1/cameras/{camera['id']}", {"customer_id": customer["id"]})
    cameras = [
        server.api(
            "POST",
            f"/api/v1/cameras/{camera['id']}/horizon-cameras",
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
    rng = np.random.default_rng(4)
    flight = simulate_flight(rng, 400, FORWARD_AFT, points=(2, 4), noise_mm=0.002)
    headers = {"Authorization": f"Bearer {server.token}"}
    response = httpx.post(
        f"{server.url}/api/v1/cameras/{camera['id']}/horizon-flights",
        headers=headers,
        files={"file": ("strip7.csv", flight_csv(flight, FORWARD_AFT).encode(), "text/csv")},
        data={"flown_on": "2026-05-14", "label": "Strip 7"},
        timeout=10,
    )
    assert response.status_code == 202, response.text
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        job = httpx.get(server.url + response.headers["location"], headers=headers).json()
        if job["status"] not in ("queued", "running"):
            assert job["status"] == "succeeded", job
            return {**camera, "customer": customer["name"]}, cameras, int(job["flight_id"])
        time.sleep(0.1)
    raise AssertionError("the import did not finish")


def assert_beside_its_label(page: Any, label: str) -> None:
    """A checkbox sits on its label's line, as every other checkbox of the app does."""
    box = page.get_by_label(label).bounding_box()
    text = page.locator("label", has_text=label).bounding_box()
    assert box is not None and text is not None
    assert box["x"] + box["width"] <= text["x"], (box, text)
    assert text["y"] < box["y"] + box["height"] and box["y"] < text["y"] + text["height"], (
        box,
        text,
    )


def test_find_check_and_report_a_flight(browser: Any, server: Server, shot: Shots) -> None:
    camera, cameras, flight_id = _setup(server)
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.locator("nav[aria-label=Main]").get_by_role("link", name="Flights").click()
    page.wait_for_url(re.compile(r"/horizon/flights$"))
    page.get_by_label("Customer").fill(camera["customer"])
    page.get_by_role("button", name="Search").click()
    page.get_by_role("heading", name="1 flight").wait_for()
    assert_beside_its_label(page, "Only flights with a report awaiting approval")
    shot(page, "flights-search")
    page.get_by_role("link", name=re.compile(r"HF-\d+")).click()
    page.get_by_role("heading", name="Tilt, roll and pitch").wait_for()
    assert page.evaluate(NO_SIDEWAYS_SCROLL) == []
    assert "Largest tilt" in page.locator("#flight-summary").inner_text()
    shot(page, "flight-page")

    page.get_by_label("From exposure").fill("100")
    page.get_by_label("To exposure").fill("180")
    assert_beside_its_label(page, "Each camera's own roll and pitch")
    page.get_by_label("Each camera's own roll and pitch").check()
    page.get_by_role("button", name="Show").first.click()
    page.wait_for_url(re.compile(r"first=100"))
    plot = page.locator("svg.flight-plot")
    assert "(81 of 400 exposures)" in (plot.locator("desc").text_content() or "")
    assert plot.locator(".camera-trace").count() >= 4
    plot.scroll_into_view_if_needed()
    shot(page, "plot-zoomed-with-cameras")

    page.get_by_label("Go to frame").fill("F00250")
    page.get_by_role("button", name="Show").last.click()
    page.locator("tr.target#frame-F00250").wait_for()
    shot(page, "jumped-to-frame")

    page.get_by_label("Tilt tolerance (°)").last.fill("2")
    page.get_by_role("button", name=re.compile(r"Prepare a report of set 1")).click()
    page.wait_for_url(re.compile(r"report=1"))
    row = page.locator("#report-1")
    assert "draft" in row.inner_text()
    assert page.evaluate(NO_SIDEWAYS_SCROLL) == []
    shot(page, "report-draft")

    reviewer = new_page(browser)
    sign_in(reviewer, server, "reviewer")
    reviewer.goto(f"{server.url}/horizon/flights/{flight_id}#reports")
    reviewer.get_by_label("Comment").fill("checked against the films")
    reviewer.get_by_role("button", name=re.compile(r"Approve HR-")).click()
    reviewer.wait_for_url(re.compile(r"approved=1"))
    assert "approved by Reviewer" in reviewer.locator("#report-1").inner_text()
    shot(reviewer, "report-approved")
    pdf = httpx.get(
        f"{server.url}/api/v1/horizon-flights/{flight_id}/reports/1/pdf",
        headers={"Authorization": f"Bearer {server.token}"},
        timeout=30,
    )
    assert pdf.status_code == 200 and pdf.content.startswith(b"%PDF")
    assert "DRAFT" not in pdf.headers["content-disposition"]

    # A mount calibration made by the admin waits for the reviewer's acceptance.
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{cameras[0]['id']}/mount-calibrations"
    made = server.api(
        "POST",
        base,
        {
            "calibrated_on": "2026-06-01",
            "method": "stand",
            "exposures": stand(FORWARD_AFT[0], 8, np.random.default_rng(3)),
        },
    )
    reviewer.goto(f"{server.url}/cameras/{camera['id']}/horizon#calibration-{made['id']}")
    assert "awaiting acceptance" in reviewer.locator(f"#calibration-{made['id']}").inner_text()
    assert reviewer.evaluate(NO_SIDEWAYS_SCROLL) == []
    shot(reviewer, "calibration-awaiting-acceptance")
    reviewer.get_by_role("button", name=f"Accept calibration {made['id']}").click()
    reviewer.wait_for_url(re.compile(r"saved=1"))
    accepted = reviewer.locator(f"#calibration-{made['id']}").inner_text()
    assert "current" in accepted and "accepted" in accepted
    shot(reviewer, "calibration-accepted")
    assert httpx.get(
        f"{server.url}{base}/{made['id']}",
        headers={"Authorization": f"Bearer {server.tokens[Role.VIEWER]}"},
    ).json()["current"]
