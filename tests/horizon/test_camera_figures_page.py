"""The flight page shows each camera's own roll and pitch beside the combined ones, the
cameras' disagreement as a warning of its own, and the uncertainty budget with k and
what was not stated (on SQLite and PostgreSQL)."""

from __future__ import annotations

import html
import re

import numpy as np

from app.auth.roles import Role
from tests.api.conftest import Lab
from tests.horizon.conftest import FORWARD_AFT, flight_csv, import_flight, register
from tests.reductions.horizon_simulation import simulate_flight


def test_each_cameras_own_roll_and_pitch_and_the_budget_are_on_the_page(lab: Lab) -> None:
    rng = np.random.default_rng(12)
    flight = simulate_flight(rng, 6, FORWARD_AFT, points=(2, 2), max_attitude_deg=2.0)
    # The forward film of the first exposure read upside down: x and y negated.
    flight.points_mm["forward"][0] = -flight.points_mm["forward"][0]
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    assert job["status"] == "succeeded", job["errors"]
    items = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}/results").json()["items"]
    first = items[0]["result"]
    assert "cameras_disagree" in {w["code"] for w in first["warnings"]}
    page = html.unescape(
        lab.client.get(f"/horizon/flights/{job['flight_id']}", headers=lab.auth(Role.VIEWER)).text
    )
    text = re.sub(r"<[^>]+>", " ", page)
    text = re.sub(r"\s+", " ", text)
    for label in ("forward", "aft"):
        own = first["per_camera"][label]
        shown = f"{label}: {own['roll_deg']:.4f}°, {own['pitch_deg']:.4f}°".replace("-", "−")
        assert shown in text or shown.replace("−", "-") in text, shown
    assert "cameras disagree" in text
    assert "Expanded uncertainty (k = 2" in text
    assert "not stated" in text
    assert "forward: mount azimuth, elevation, roll" in text
