"""u(k), the refraction coefficient's uncertainty, stated in Chromium at the first import
and again when the flight is reduced again; a value out of range refused beside its field."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest

from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.horizon.conftest import FORWARD_AFT, flight_csv
from tests.reductions.horizon_simulation import simulate_flight

pytestmark = pytest.mark.browser


def test_u_k_at_the_import_and_when_reduced_again(
    browser: Any, server: Server, shot: Shots
) -> None:
    camera = server.camera()
    for c in FORWARD_AFT:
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
    flight = simulate_flight(np.random.default_rng(8), 30, FORWARD_AFT, points=(2, 3))
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(f"{server.url}/cameras/{camera['id']}/horizon/import")
    page.get_by_label("Flown on").fill("2026-05-15")
    page.get_by_label("Uncertainty of the refraction coefficient k").fill("0.05")
    page.set_input_files(
        "input[type=file]",
        files=[
            {
                "name": "k.csv",
                "mimeType": "text/csv",
                "buffer": flight_csv(flight, FORWARD_AFT).encode(),
            }
        ],
    )
    shot(page, "import-form")
    page.get_by_role("button", name=re.compile("Import")).click()
    page.wait_for_url(re.compile(r"/horizon/imports/\d+"))
    page.get_by_role("link", name=re.compile("flight", re.I)).first.wait_for(timeout=60_000)
    flight_link = page.locator("a[href^='/horizon/flights/']").first.get_attribute("href")
    assert flight_link
    flight_id = int(flight_link.rsplit("/", 1)[1])
    sets = server.api("GET", f"/api/v1/horizon-flights/{flight_id}/reductions")["items"]
    assert [s["refraction_k_u"] for s in sets] == [0.05]

    page.goto(f"{server.url}/horizon/flights/{flight_id}")
    page.get_by_label("Why reduce again").fill("u(k) from the new refraction study")
    page.get_by_label("Uncertainty of the refraction coefficient k").fill("1.5")
    page.get_by_role("button", name="Reduce again").click()
    error = page.locator("#err-refraction_k_u")
    error.wait_for()
    assert "less than 1" in error.inner_text()
    summary = page.locator("#reduce-error").inner_text()
    assert "Uncertainty of the refraction coefficient k: Must be less than 1" in summary
    shot(page, "reduce-refused")

    page.get_by_label("Uncertainty of the refraction coefficient k").fill("0.08")
    page.get_by_role("button", name="Reduce again").click()
    # A re-reduction is a job: its page follows it and, once published, links the flight.
    page.wait_for_url(re.compile(r"/horizon/reductions/\d+$"))
    page.get_by_role("link", name="See the flight and its new results").click(timeout=60_000)
    page.wait_for_url(re.compile(r"\?reduced=1$"))
    shot(page, "reduced-again")
    sets = server.api("GET", f"/api/v1/horizon-flights/{flight_id}/reductions")["items"]
    assert sorted(s["refraction_k_u"] for s in sets) == [0.05, 0.08]
