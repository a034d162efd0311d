"""Chromium: a flight imported from a semicolon file with decimal commas and a time
column; its page shows each camera's own roll and pitch, the cameras' disagreement as a
warning of its own, and the uncertainty with k and what was not stated."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.browser.test_horizon_corrections import _import, _register
from tests.horizon.conftest import FORWARD_AFT, flight_csv
from tests.reductions.horizon_simulation import simulate_flight

pytestmark = pytest.mark.browser


def _european(content: str) -> str:
    out = []
    for i, line in enumerate(content.splitlines()):
        if line.startswith("#"):
            continue
        cells = line.split(",")
        if cells[0] == "frame":
            out.append(";".join(["time", *cells]))
        else:
            cells = [c.replace(".", ",") if c[:1] != "F" else c for c in cells]
            out.append(";".join([f"10:{i // 60:02d}:{i % 60:02d}", *cells]))
    return "\r\n".join(out) + "\r\n"


def test_the_flight_page_shows_each_camera_and_the_budget(
    browser: Any, server: Server, shot: Shots
) -> None:
    rng = np.random.default_rng(21)
    flight = simulate_flight(rng, 12, FORWARD_AFT, points=(2, 2), max_attitude_deg=2.0)
    flight.points_mm["forward"][0] = -flight.points_mm["forward"][0]
    camera = server.camera()
    _register(server, camera["id"])
    flight_id = _import(server, camera["id"], _european(flight_csv(flight, FORWARD_AFT)))
    page = new_page(browser)
    sign_in(page, server, "viewer")
    page.goto(f"{server.url}/horizon/flights/{flight_id}")
    card = page.locator("#uncertainty")
    assert "k = 2" in card.inner_text()
    assert "not stated" in card.inner_text()
    shot(page, "flight-uncertainty")
    first = page.locator("#flight-results tbody tr").first
    cells = first.locator("td.per-camera").inner_text()
    assert "forward:" in cells and "aft:" in cells
    assert "10:00:0" in first.inner_text()  # the time column, kept as metadata
    assert "cameras disagree" in first.inner_text()
    first.scroll_into_view_if_needed()
    shot(page, "flight-exposures-per-camera")
