"""POST /api/v1/reductions/horizon: the spec's worked cases, a simulated flight of
thousands of exposures, and validation errors that name the field."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from app.auth.roles import Role
from app.calculations.horizon_schemas import HorizonReductionResponse
from tests.api.conftest import Lab
from tests.horizon.conftest import ARCSEC, FORWARD_AFT
from tests.reductions.horizon_simulation import SimCamera, random_cameras, simulate_flight

PATH = "/api/v1/reductions/horizon"
T4_MOUNT = {"azimuth": 90.3, "elevation": 0.5, "roll": -0.4}
T4_POINTS = [[-25.0, 1.039217], [25.0, 0.091212]]


def body(exposures: list[dict[str, Any]], **extra: Any) -> dict[str, Any]:
    return {
        "horizon_cameras": [{"label": "forward", "focal_length_mm": 100.0, "mount_deg": T4_MOUNT}],
        "exposures": exposures,
        **extra,
    }


def test_spec_cases_t4_t5(sqlite_lab: Lab) -> None:
    """Same image at headings 37° and 217° (given as ASP κ and as headings): same pitch
    and roll, ASP ω, φ of opposite signs (spec/horizon.md, T4 and T5)."""
    exposures = [
        {
            "id": "T4",
            "altitude_ft": 10000,
            "asp_kappa_deg": 52.993071,
            "points_mm": {"forward": T4_POINTS},
        },
        {
            "id": "T5",
            "altitude_ft": 10000,
            "asp_kappa_deg": -127.006929,
            "points_mm": {"forward": T4_POINTS},
        },
        {
            "id": "T4h",
            "altitude_ft": 10000,
            "heading_deg": 37.0,
            "points_mm": {"forward": T4_POINTS},
        },
        {"id": "none", "altitude_m": 3048.0, "points_mm": {"forward": T4_POINTS}},
    ]
    response = sqlite_lab.post(PATH, body(exposures), role=Role.VIEWER)
    assert response.status_code == 200, response.text
    out = {e["id"]: e for e in response.json()["exposures"]}
    for key in ("T4", "T5", "T4h", "none"):
        assert out[key]["roll_deg"] == pytest.approx(1.5, abs=0.003 / ARCSEC)
        assert out[key]["pitch_deg"] == pytest.approx(-2.5, abs=0.003 / ARCSEC)
        camera = out[key]["per_camera"]["forward"]
        assert camera["omega_exact_deg"] == pytest.approx(-2.007987, abs=1e-6)
        assert camera["kappa_exact_deg"] == pytest.approx(1.086373, abs=1e-6)
        assert camera["omega_paper_deg"] == pytest.approx(-1.957729, abs=1e-6)
        assert camera["kappa_paper_deg"] == pytest.approx(1.086204, abs=1e-6)
        assert len(camera["up"]) == 3
    for key, sign in (("T4", 1), ("T5", -1), ("T4h", 1)):
        assert out[key]["asp_omega_deg"] == pytest.approx(-1.093935 * sign, abs=2e-6)
        assert out[key]["asp_phi_deg"] == pytest.approx(2.702362 * sign, abs=2e-6)
    assert out["none"]["asp_omega_deg"] is None and out["none"]["asp_phi_deg"] is None
    assert out["none"]["vertical"] == pytest.approx(out["T4"]["vertical"])


def test_right_reading_film_is_negated(sqlite_lab: Lab) -> None:
    mirrored = [[-x, y] for x, y in T4_POINTS]
    exposures = [{"id": "r", "altitude_ft": 10000, "points_mm": {"forward": mirrored}}]
    response = sqlite_lab.post(PATH, body(exposures, film_orientation="right_reading"))
    assert response.json()["exposures"][0]["roll_deg"] == pytest.approx(1.5, abs=1e-6)
    response = sqlite_lab.post(PATH, body(exposures))
    # Read as a negative, the mirror image turns the right-wing-down roll the other way.
    assert response.json()["exposures"][0]["roll_deg"] < 0.0


def test_a_flight_of_thousands_agrees_with_the_forward_model(sqlite_lab: Lab) -> None:
    rng = np.random.default_rng(4)
    sims = random_cameras(rng, 3)
    n = 3000
    flight = simulate_flight(rng, n, sims, points=(2, 4), missing_fraction=0.2)
    exposures = []
    for i in range(n):
        points = {
            c.label: [p for p in flight.points_mm[c.label][i].tolist() if not np.isnan(p[0])]
            for c in sims
        }
        exposures.append(
            {
                "id": f"E{i}",
                "altitude_ft": float(flight.altitude_ft[i]),
                "heading_deg": float(flight.heading_deg[i]),
                "points_mm": {k: v for k, v in points.items() if v},
            }
        )
    request = {
        "horizon_cameras": [
            {
                "label": c.label,
                "focal_length_mm": c.focal_length_mm,
                "mount_deg": {
                    "azimuth": c.azimuth_deg,
                    "elevation": c.elevation_deg,
                    "roll": c.roll_deg,
                },
            }
            for c in sims
        ],
        "exposures": exposures,
    }
    response = sqlite_lab.post(PATH, request)
    assert response.status_code == 200, response.text[:500]
    # Serialised without a second validation: hold it to its declared schema here.
    out = HorizonReductionResponse.model_validate(response.json()).model_dump()["exposures"]
    assert [e["id"] for e in out] == [f"E{i}" for i in range(n)]
    roll = np.array([e["roll_deg"] for e in out])
    pitch = np.array([e["pitch_deg"] for e in out])
    omega = np.array([e["asp_omega_deg"] for e in out])
    phi = np.array([e["asp_phi_deg"] for e in out])
    worst = max(
        float(np.max(np.abs(roll - flight.roll_deg))),
        float(np.max(np.abs(pitch - flight.pitch_deg))),
        float(np.max(np.abs(omega - flight.asp_deg[:, 0]))),
        float(np.max(np.abs(phi - flight.asp_deg[:, 1]))),
    )
    assert worst * ARCSEC < 1e-5


def test_needs_a_token(sqlite_lab: Lab) -> None:
    exposures = [{"id": "1", "altitude_ft": 10000, "points_mm": {"forward": T4_POINTS}}]
    assert sqlite_lab.client.post(PATH, json=body(exposures)).status_code == 401


def _fields(response: Any) -> list[str]:
    assert response.status_code == 422, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    return [e["field"] for e in response.json()["errors"]]


def test_schema_errors_name_the_field(sqlite_lab: Lab) -> None:
    good = {"id": "ok", "altitude_ft": 10000, "points_mm": {"forward": T4_POINTS}}
    bad_pair = {**good, "id": "b", "points_mm": {"forward": [[-25.0, 1.0], [25.0, 0.1, 3.0]]}}
    exposures = [good, good | {"id": "2"}, good | {"id": "3"}, bad_pair]
    assert "exposures[3].points_mm.forward[1]" in _fields(sqlite_lab.post(PATH, body(exposures)))
    negative = [good | {"altitude_ft": -5}]
    assert _fields(sqlite_lab.post(PATH, body(negative))) == ["exposures[0].altitude_ft"]
    unknown = body([good], extra_field=1)
    assert _fields(sqlite_lab.post(PATH, unknown)) == ["extra_field"]
    broken = sqlite_lab.client.post(
        PATH, content=b'{"exposures": [', headers=sqlite_lab.auth(Role.VIEWER)
    )
    assert broken.status_code == 422


def test_reduction_errors_name_the_field(sqlite_lab: Lab) -> None:
    good = {"id": "ok", "altitude_ft": 10000, "points_mm": {"forward": T4_POINTS}}
    exposures = [
        good,
        {"id": "two", "altitude_ft": 10000, "points_mm": {"aft": T4_POINTS}},
        {"id": "one", "altitude_ft": 10000, "points_mm": {"forward": T4_POINTS[:1]}},
        {
            "id": "both",
            "altitude_ft": 10000,
            "altitude_m": 3048,
            "points_mm": {"forward": T4_POINTS},
        },
        good,
    ]
    fields = _fields(sqlite_lab.post(PATH, body(exposures)))
    assert "exposures[3].altitude_m" in fields
    assert "exposures[4].id" in fields  # "ok" repeats
    exposures = [good, exposures[1], exposures[2]]
    fields = _fields(sqlite_lab.post(PATH, body(exposures)))
    assert "exposures[1].points_mm.aft" in fields
    fields = _fields(sqlite_lab.post(PATH, body([good, exposures[2]])))
    assert fields == ["exposures[1].points_mm"]


def test_warnings_reach_the_client(sqlite_lab: Lab) -> None:
    """A camera whose mount is rolled 180° shows as upside down; close points warn."""
    sims = [SimCamera("forward", 100.0, 90.3, 0.5, -0.4)]
    close = [[-2.0, 0.95], [2.0, 0.88]]
    exposures = [
        {"id": "close", "altitude_ft": 10000, "points_mm": {"forward": close}},
        {"id": "noalt", "points_mm": {"forward": T4_POINTS}},
    ]
    request = body(exposures)
    response = sqlite_lab.post(PATH, request)
    warnings = {e["id"]: {w["code"] for w in e["warnings"]} for e in response.json()["exposures"]}
    assert "points_too_close" in warnings["close"]
    assert warnings["noalt"] == {"altitude_missing"}
    request["horizon_cameras"][0]["mount_deg"] = {**T4_MOUNT, "roll": 179.6}
    response = sqlite_lab.post(
        PATH,
        body(
            [exposures[0] | {"id": "x", "points_mm": {"forward": T4_POINTS}}],
            horizon_cameras=request["horizon_cameras"],
        ),
    )
    assert "camera_upside_down" in {w["code"] for w in response.json()["exposures"][0]["warnings"]}
    assert sims  # the mounts above are the spec's T4 camera


def test_opposite_cameras_and_estimated_dip(sqlite_lab: Lab) -> None:
    rng = np.random.default_rng(9)
    flight = simulate_flight(
        rng, 50, FORWARD_AFT, points=(3, 3), min_span_mm=40.0, half_width_mm=35.0
    )
    request = {
        "estimate_dip": True,
        "horizon_cameras": [
            {
                "label": c.label,
                "focal_length_mm": c.focal_length_mm,
                "mount_deg": {
                    "azimuth": c.azimuth_deg,
                    "elevation": c.elevation_deg,
                    "roll": c.roll_deg,
                },
            }
            for c in FORWARD_AFT
        ],
        "exposures": [
            {
                "id": str(i),
                "points_mm": {c.label: flight.points_mm[c.label][i].tolist() for c in FORWARD_AFT},
            }
            for i in range(50)
        ],
    }
    out = sqlite_lab.post(PATH, request).json()["exposures"]
    assert all(e["dip_estimated"] for e in out)
    dip = np.array([e["dip_arcsec"] for e in out])
    np.testing.assert_allclose(dip, 58.82 * np.sqrt(flight.altitude_ft), atol=1e-3)
    assert max(e["disagreement_deg"] for e in out) * ARCSEC < 1e-5
