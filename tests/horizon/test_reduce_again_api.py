"""A stored flight reduced again after a mount calibration (on SQLite and PostgreSQL):
the new set agrees with the stateless reduction of the same exposures with the new
mount, the old set is unchanged and selectable, and each set says what it used."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from app.auth.roles import Role
from tests.api.conftest import Lab
from tests.horizon.conftest import (
    FORWARD_AFT,
    accept_calibration,
    flight_csv,
    import_flight,
    reduced_set,
    register,
    stand,
)
from tests.reductions.horizon_simulation import SimCamera, simulate_flight

# The forward camera entered with a rough nominal mount; the flight flown with the true one.
NOMINAL = [SimCamera("forward", 100.0, 90.0, 0.0, 0.0), FORWARD_AFT[1]]


def assert_close(mine: Any, theirs: Any, where: str = "") -> None:
    if isinstance(mine, dict) and isinstance(theirs, dict):
        assert mine.keys() == theirs.keys(), where
        for key in mine:
            assert_close(mine[key], theirs[key], f"{where}.{key}")
    elif isinstance(mine, list) and isinstance(theirs, list):
        assert len(mine) == len(theirs), where
        for k, (a, b) in enumerate(zip(mine, theirs, strict=True)):
            assert_close(a, b, f"{where}[{k}]")
    elif isinstance(mine, float) and isinstance(theirs, float):
        assert mine == pytest.approx(theirs, rel=1e-9, abs=1e-9), where
    else:
        assert mine == theirs, where


def _all_results(lab: Lab, flight_id: int, query: str = "") -> dict[str, Any]:
    page: dict[str, Any] = lab.get(
        f"/api/v1/horizon-flights/{flight_id}/results?limit=5000{query}"
    ).json()
    return page


def _stateless(lab: Lab, camera_id: int, items: list[dict[str, Any]]) -> list[dict[str, Any]]:
    cameras = lab.get(f"/api/v1/cameras/{camera_id}/horizon-cameras").json()["items"]
    request = {
        "horizon_cameras": [
            {
                "label": c["label"],
                "focal_length_mm": c["focal_length_mm"],
                "mount_deg": c["mount_deg"],
                # A calibrated mount states its uncertainties: the budget uses them.
                "mount_u_arcsec": c["mount_u_arcsec"],
            }
            for c in cameras
        ],
        "exposures": [
            {
                "id": e["id"],
                "altitude_ft": e["altitude_ft"],
                "heading_deg": e["heading_deg"],
                "points_mm": e["points_mm"],
            }
            for e in items
        ],
    }
    response = lab.post("/api/v1/reductions/horizon", request)
    assert response.status_code == 200, response.text
    exposures: list[dict[str, Any]] = response.json()["exposures"]
    return exposures


def test_reduced_again_after_a_mount_calibration(lab: Lab) -> None:
    rng = np.random.default_rng(19)
    flight = simulate_flight(rng, 3000, FORWARD_AFT, points=(2, 4), noise_mm=0.002)
    camera = lab.camera()
    forward, _aft = register(lab, camera["id"], NOMINAL)
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    assert job["status"] == "succeeded", job
    flight_id = job["flight_id"]
    first = _all_results(lab, flight_id)
    assert (first["set"], first["newest_set"], first["changed_since"]) == (1, 1, [])

    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{forward['id']}"
    calibration = lab.post(
        f"{base}/mount-calibrations",
        {
            "calibrated_on": "2026-06-01",
            "method": "stand",
            "exposures": stand(FORWARD_AFT[0], 12, rng),
        },
        role=Role.ADMIN,
    ).json()
    # Not current until a second person accepts it: the set is not stale yet.
    assert _all_results(lab, flight_id)["changed_since"] == []
    accept_calibration(lab, base, calibration["id"])
    stale = _all_results(lab, flight_id)
    assert len(stale["changed_since"]) == 1
    assert f"mount calibration {calibration['id']} is newer" in stale["changed_since"][0]

    path = f"/api/v1/horizon-flights/{flight_id}/reductions"
    made = reduced_set(lab, flight_id, {"reason": "forward mount calibrated"})
    assert made["sequence"] == 2 and made["reason"] == "forward mount calibrated"
    used = {c["label"]: c for c in made["cameras"]}
    assert used["forward"]["mount_calibration_id"] == calibration["id"]
    assert used["forward"]["camera_revision"] == 2
    assert used["forward"]["azimuth_deg"] == calibration["mount_deg"]["azimuth"]
    assert used["aft"]["mount_calibration_id"] is None and used["aft"]["camera_revision"] == 1

    second = _all_results(lab, flight_id)
    assert (second["set"], second["newest_set"], second["changed_since"]) == (2, 2, [])
    assert second["reduction_id"] == made["id"]
    results = [e["result"] for e in second["items"]]
    assert_close(results, _stateless(lab, camera["id"], second["items"]))

    # The calibrated mount is the true one: the attitudes come back to the simulation's.
    def rms_arcsec(items: list[dict[str, Any]]) -> float:
        roll = np.array([e["result"]["roll_deg"] for e in items])
        return float(np.sqrt(np.mean((roll - flight.roll_deg) ** 2)) * 3600)

    assert rms_arcsec(second["items"]) < 20.0
    assert rms_arcsec(first["items"]) > 300.0

    # Set 1 is kept as it was, and selectable.
    again = _all_results(lab, flight_id, "&set=1")
    assert again["set"] == 1 and again["newest_set"] == 2
    assert again["items"] == first["items"]
    missing = lab.get(f"/api/v1/horizon-flights/{flight_id}/results?set=3")
    assert missing.status_code == 404
    csv_one = lab.get(f"/api/v1/horizon-flights/{flight_id}/results.csv?set=1")
    assert "set1" in csv_one.headers["content-disposition"]
    listed = lab.get(path).json()["items"]
    assert [(s["sequence"], s["reason"]) for s in listed] == [
        (2, "forward mount calibrated"),
        (1, None),
    ]
    assert lab.get(f"/api/v1/horizon-flights/{flight_id}").json()["reduction"]["sequence"] == 2


def test_settings_given_override_the_last_sets(lab: Lab) -> None:
    rng = np.random.default_rng(20)
    flight = simulate_flight(rng, 20, FORWARD_AFT, points=(2, 3))
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    made = reduced_set(lab, job["flight_id"], {"reason": "finer points", "point_u_mm": 0.001})
    assert made["point_u_mm"] == 0.001 and made["estimate_dip"] is False
    # Nothing changed but the point uncertainty: the same attitudes, smaller uncertainties.
    one = _all_results(lab, job["flight_id"], "&set=1")["items"]
    two = _all_results(lab, job["flight_id"])["items"]
    for a, b in zip(one, two, strict=True):
        assert a["result"]["roll_deg"] == pytest.approx(b["result"]["roll_deg"], abs=1e-9)
        assert b["result"]["roll_u_arcsec"] == pytest.approx(a["result"]["roll_u_arcsec"] / 2)


def test_refusals_leave_no_set(lab: Lab) -> None:
    rng = np.random.default_rng(21)
    flight = simulate_flight(rng, 10, FORWARD_AFT, points=(2, 3))
    camera = lab.camera()
    forward, aft = register(lab, camera["id"], FORWARD_AFT)
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    path = f"/api/v1/horizon-flights/{job['flight_id']}/reductions"
    assert lab.client.post(path, json={"reason": "x"}).status_code == 401
    assert lab.post(path, {"reason": "x"}, role=Role.VIEWER).status_code == 403
    no_reason = lab.post(path, {})
    assert no_reason.status_code == 422
    assert no_reason.json()["errors"][0]["field"] == "reason"
    assert lab.post("/api/v1/horizon-flights/999999/reductions", {"reason": "x"}).status_code == 404
    # The flight's two cameras come to share a label: refused, and nothing is stored.
    bodies = f"/api/v1/cameras/{camera['id']}/horizon-cameras"
    lab.post(f"{bodies}/{forward['id']}/retire", {"reason": "replaced"})
    renamed = lab.patch(f"{bodies}/{aft['id']}", {"label": "forward", "reason": "rename"})
    assert renamed.status_code == 200, renamed.text
    clash = lab.post(path, {"reason": "after the rename"})
    assert clash.status_code == 409
    assert "share the label 'forward'" in clash.json()["detail"]
    assert [s["sequence"] for s in lab.get(path).json()["items"]] == [1]


def test_a_stated_focal_length_uncertainty_enters_the_budget(lab: Lab) -> None:
    """u(f) stated on a stored camera (a correction, so a revision) reaches a reduction of
    the stored flight: its budget's focal line is a number, the stateless API's."""
    flight = simulate_flight(np.random.default_rng(21), 6, FORWARD_AFT, points=(2, 3))
    camera = lab.camera()
    cameras = register(lab, camera["id"], FORWARD_AFT)
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    flight_id = job["flight_id"]

    def focal_lines(items: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [
            next(
                line
                for line in e["result"]["uncertainty"]["lines"]
                if line["source"] == "focal_length"
            )
            for e in items
        ]

    first = _all_results(lab, flight_id)
    assert all(line["stated"] is False for line in focal_lines(first["items"]))
    for made, u_mm in zip(cameras, (0.01, 0.02), strict=True):
        base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{made['id']}"
        response = lab.patch(base, {"focal_length_u_mm": u_mm, "reason": "u(f) from the report"})
        assert response.status_code == 200, response.text
        assert response.json()["focal_length_u_mm"] == u_mm
        assert response.json()["revision"] == 2
        revisions = lab.get(f"{base}/revisions").json()["items"]
        assert [r["focal_length_u_mm"] for r in revisions] == [u_mm, None]
    stale = _all_results(lab, flight_id)["changed_since"]
    assert len(stale) == 2 and all("corrected since" in s for s in stale)

    reduced_set(lab, flight_id, {"reason": "focal-length uncertainties stated"})
    second = _all_results(lab, flight_id)
    assert second["set"] == 2 and second["changed_since"] == []
    lines = focal_lines(second["items"])
    assert all(line["stated"] is True for line in lines)
    assert all(isinstance(line["roll_arcsec"], float) for line in lines)
    assert any(line["roll_arcsec"] > 0.0 for line in lines)

    stated = lab.get(f"/api/v1/cameras/{camera['id']}/horizon-cameras").json()["items"]
    request = {
        "horizon_cameras": [
            {
                "label": c["label"],
                "focal_length_mm": c["focal_length_mm"],
                "focal_length_u_mm": c["focal_length_u_mm"],
                "mount_deg": c["mount_deg"],
            }
            for c in stated
        ],
        "exposures": [
            {
                "id": e["id"],
                "altitude_ft": e["altitude_ft"],
                "heading_deg": e["heading_deg"],
                "points_mm": e["points_mm"],
            }
            for e in second["items"]
        ],
    }
    stateless = lab.post("/api/v1/reductions/horizon", request)
    assert stateless.status_code == 200, stateless.text
    theirs = [
        next(line for line in e["uncertainty"]["lines"] if line["source"] == "focal_length")
        for e in stateless.json()["exposures"]
    ]
    assert_close(lines, theirs)
    assert_close([e["result"] for e in second["items"]], stateless.json()["exposures"])


def test_the_camera_s_flights_each_carry_their_newest_set(lab: Lab) -> None:
    rng = np.random.default_rng(21)
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    ids = []
    for label in ("first", "second"):
        flight = simulate_flight(rng, 6, FORWARD_AFT, points=(2, 3))
        ids.append(import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT), label=label))
    again = reduced_set(lab, ids[0]["flight_id"], {"reason": "finer", "point_u_mm": 0.001})
    listed = lab.get(f"/api/v1/cameras/{camera['id']}/horizon-flights").json()["items"]
    newest = {f["id"]: f["reduction"] for f in listed}
    assert newest[ids[0]["flight_id"]]["id"] == again["id"]
    assert newest[ids[0]["flight_id"]]["sequence"] == 2
    assert newest[ids[1]["flight_id"]]["sequence"] == 1
    one = lab.get(f"/api/v1/horizon-flights/{ids[0]['flight_id']}").json()
    assert one["reduction"] == newest[ids[0]["flight_id"]], "the list says what the flight says"
