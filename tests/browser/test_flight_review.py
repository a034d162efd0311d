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
from tests.api.conftest import PASSWORD
from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.horizon.conftest import FORWARD_AFT, flight_csv, stand
from tests.reductions.horizon_simulation import simulate_flight

pytestmark = pytest.mark.browser

# What sticks out sideways: a card that scrolls, a table wider than its card, or a cell
# whose content spills over its neighbours (a card that clips would hide that one).
NO_SIDEWAYS_SCROLL = """
Array.from(document.querySelectorAll('section.card')).flatMap(card => {
  const name = (card.id || card.textContent.trim()).slice(0, 40);
  const right = card.getBoundingClientRect().right;
  const out = [];
  if (card.scrollWidth > card.clientWidth + 1) {
    out.push(`card ${name}: ${card.scrollWidth} > ${card.clientWidth}`);
  }
  card.querySelectorAll('table').forEach(t => {
    if (t.getBoundingClientRect().right > right + 1) out.push(`table in ${name}`);
  });
  card.querySelectorAll('td, th').forEach(c => {
    if (c.scrollWidth > c.clientWidth + 1) {
      out.push(`cell in ${name}: ${c.textContent.trim().slice(0, 40)}`);
    }
  });
  return out;
})
"""


def _with_extra_columns(content: str) -> str:
    """time, strip and photo-number columns around the others, as a logger writes them."""
    out: list[str] = []
    for line in content.splitlines():
        if line.startswith("#"):
            out.append(line)
        elif line.startswith("frame"):
            out.append("time," + line + ",strip,photo no,operator note")
        else:
            i = len(out)
            note = "re-flown after a cloud over the lake" if i % 7 == 0 else ""
            out.append(f"10:{i // 60:02d}:{i % 60:02d},{line},S{1 + i // 10},{100 + i},{note}")
    return "\n".join(out) + "\n"


def _setup(
    server: Server, *, extra_columns: bool = False
) -> tuple[dict[str, Any], list[dict[str, Any]], int]:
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
    content = flight_csv(flight, FORWARD_AFT)
    if extra_columns:
        content = _with_extra_columns(content)
    headers = {"Authorization": f"Bearer {server.token}"}
    response = httpx.post(
        f"{server.url}/api/v1/cameras/{camera['id']}/horizon-flights",
        headers=headers,
        files={"file": ("strip7.csv", content.encode(), "text/csv")},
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
    reviewer.get_by_label("Your password").fill(PASSWORD)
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
    reviewer.get_by_label("Your password").fill(PASSWORD)
    reviewer.get_by_role("button", name=f"Accept calibration {made['id']}").click()
    reviewer.wait_for_url(re.compile(r"saved=1"))
    accepted = reviewer.locator(f"#calibration-{made['id']}").inner_text()
    assert "current" in accepted and "accepted" in accepted
    shot(reviewer, "calibration-accepted")
    assert httpx.get(
        f"{server.url}{base}/{made['id']}",
        headers={"Authorization": f"Bearer {server.tokens[Role.VIEWER]}"},
    ).json()["current"]


def test_every_horizon_table_fits_its_card_at_1280(
    browser: Any, server: Server, shot: Shots
) -> None:
    """The flight (with extra columns and each camera's roll and pitch), the flights
    search, the cameras, one camera's history, a refused import and the reports: no
    card scrolls sideways and no cell spills over at 1280 × 900."""
    camera, cameras, flight_id = _setup(server, extra_columns=True)
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{cameras[0]['id']}"
    server.api(
        "PATCH",
        base,
        {"focal_length_u_mm": 0.005, "reason": "u(f) from the manufacturer's report"},
    )
    page = new_page(browser)
    sign_in(page, server, "technician")

    def fits(path: str, name: str) -> None:
        page.goto(server.url + path)
        assert page.evaluate(NO_SIDEWAYS_SCROLL) == [], path
        shot(page, name)

    fits(f"/horizon/flights/{flight_id}", "flight-with-extra-columns")
    page.locator("#exposures").scroll_into_view_if_needed()
    assert "operator note" in page.locator("#exposures thead").inner_text()
    shot(page, "exposures-table")
    fits(f"/horizon/flights/{flight_id}?cameras=true&warning=residuals_high", "flight-filtered")
    fits("/horizon/flights", "flights-search")
    fits(f"/cameras/{camera['id']}/horizon", "horizon-cameras")
    fits(f"/cameras/{camera['id']}/horizon/cameras/{cameras[0]['id']}", "camera-history")

    page.goto(f"{server.url}/cameras/{camera['id']}/horizon/import")
    page.get_by_label("Flown on").fill("2026-05-15")
    page.get_by_label("Name of the flight").fill("A file of problems")
    bad = "frame,altitude_ft,forward.x1_mm,forward.y1_mm\n" + "".join(
        f"F{k:05d}-{'x' * 30},abc,1;2,\n" for k in range(8)
    )
    page.set_input_files(
        "input[type=file]",
        files=[{"name": "bad.csv", "mimeType": "text/csv", "buffer": bad.encode()}],
    )
    page.get_by_role("button", name=re.compile("Import")).click()
    page.wait_for_url(re.compile(r"/horizon/imports/\d+"))
    page.get_by_text("The file was not imported").wait_for()
    assert page.evaluate(NO_SIDEWAYS_SCROLL) == []
    shot(page, "import-refused")

    page.goto(f"{server.url}/horizon/flights/{flight_id}#reports")
    page.get_by_role("button", name=re.compile(r"Prepare a report of set 1")).click()
    page.wait_for_url(re.compile(r"report=1"))
    assert page.evaluate(NO_SIDEWAYS_SCROLL) == []
    page.locator("#report-1").scroll_into_view_if_needed()
    shot(page, "reports")
