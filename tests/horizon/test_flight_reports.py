"""Flight reports and mount acceptance through the API, on SQLite and PostgreSQL: a report
is a draft until a second person approves it, its PDF (read back) states the figures the
stateless reduction gives for the same exposures, and a mount calibration becomes current
only when someone other than its maker accepts it."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest
from pypdf import PdfReader
from sqlalchemy import text

from app.auth.roles import Role
from app.horizon.pages.flight_plot import fmt
from tests.api.conftest import Lab
from tests.horizon.conftest import (
    FORWARD_AFT,
    accept_calibration,
    as_spreadsheet,
    flight_csv,
    reduce_again,
    register,
    stand,
    upload,
    wait_for,
)
from tests.reductions.horizon_simulation import SimCamera, simulate_flight

TOLERANCE_DEG = 2.5


def _pdf_text(data: bytes) -> str:
    reader = PdfReader(io.BytesIO(data))
    return "\n".join(page.extract_text() for page in reader.pages)


def _imported(lab: Lab, role: Role = Role.TECHNICIAN) -> tuple[int, list[dict]]:
    rng = np.random.default_rng(21)
    flight = simulate_flight(rng, 60, FORWARD_AFT, points=(2, 3), noise_mm=0.002)
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    response = upload(lab, camera["id"], flight_csv(flight, FORWARD_AFT, unit="m"), role=role)
    assert response.status_code == 202, response.text
    job = wait_for(lab, response.headers["location"])
    assert job["status"] == "succeeded", job
    items = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}/results").json()["items"]
    return job["flight_id"], items


def _stateless(lab: Lab, items: list[dict]) -> list[dict]:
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
            for c in FORWARD_AFT
        ],
        "exposures": [
            {
                "id": e["id"],
                "altitude_m": e["altitude_m"],
                "heading_deg": e["heading_deg"],
                "points_mm": e["points_mm"],
            }
            for e in items
        ],
    }
    response = lab.post("/api/v1/reductions/horizon", request)
    assert response.status_code == 200, response.text
    results: list[dict] = response.json()["exposures"]
    return results


def test_a_report_is_a_draft_until_a_second_person_approves_it(lab: Lab) -> None:
    # The reviewer imports the flight: they may not approve its report.
    flight_id, items = _imported(lab, role=Role.REVIEWER)
    base = f"/api/v1/horizon-flights/{flight_id}/reports"
    assert lab.post(base, {}, role=Role.VIEWER).status_code == 403
    response = lab.post(base, {"tilt_tolerance_deg": TOLERANCE_DEG, "notes": "for the customer"})
    assert response.status_code == 201, response.text
    report = response.json()
    assert report["status"] == "draft" and report["set"] == 1
    number = report["sequence"]

    draft = lab.client.get(report["pdf"], headers=lab.auth(Role.VIEWER))
    assert draft.status_code == 200 and draft.content.startswith(b"%PDF")
    assert "DRAFT" in draft.headers["content-disposition"]
    draft_text = _pdf_text(draft.content)
    assert "DRAFT" in draft_text and report["reference"] in draft_text

    # The figures are the stateless reduction's for the same exposures.
    results = _stateless(lab, items)
    tilts = [r["tilt_deg"] for r in results if r["tilt_deg"] is not None]
    largest = max(tilts)
    over = sum(1 for t in tilts if t > TOLERANCE_DEG)
    assert 0 < over < len(tilts)
    assert fmt(largest, 3) in draft_text
    assert f"{over} of {len(tilts)}" in draft_text
    frame_of_largest = next(r["id"] for r in results if r["tilt_deg"] == largest)
    assert f"frame {frame_of_largest}" in draft_text
    u_roll = [2 * r["roll_u_arcsec"] for r in results if r["roll_u_arcsec"] is not None]
    assert fmt(max(u_roll), 1, "″") in draft_text
    assert "k = 2" in draft_text
    for r in results:
        if r["tilt_deg"] is not None and r["tilt_deg"] > TOLERANCE_DEG:
            assert r["id"] in draft_text

    # Four eyes: the technician lacks the role, the importer is refused, a stranger 401.
    approve = f"{base}/{number}/approve"
    assert lab.client.post(approve, json={}).status_code == 401
    assert lab.post(approve, {}, role=Role.TECHNICIAN).status_code == 403
    refused = lab.post(approve, {}, role=Role.REVIEWER)
    assert refused.status_code == 403 and "imported" in refused.json()["detail"]
    assert lab.get(f"{base}/{number}").json()["status"] == "draft"
    approved = lab.post(approve, {"comment": "checked against the film"}, role=Role.ADMIN)
    assert approved.status_code == 200, approved.text
    assert approved.json()["status"] == "approved"
    assert lab.post(approve, {}, role=Role.ADMIN).status_code == 409

    final = lab.client.get(report["pdf"], headers=lab.auth(Role.VIEWER))
    final_text = _pdf_text(final.content)
    assert "DRAFT" not in final_text and "Admin Person" in final_text
    assert "Reviewer Person" in final_text  # who imported
    assert fmt(largest, 3) in final_text

    rows = list(csv.DictReader(io.StringIO(lab.get(report["csv"]).text)))
    assert len(rows) == len(items)
    by_frame = {r["id"]: r for r in results}
    for row in rows:
        mine = float(row["tilt_deg"]) if row["tilt_deg"] else None
        theirs = by_frame[row["frame"]]["tilt_deg"]
        assert (mine is None) == (theirs is None)
        if mine is not None:
            assert math.isclose(mine, theirs, rel_tol=0, abs_tol=1e-12)
            assert (row["over_tolerance"] == "true") == (theirs > TOLERANCE_DEG)

    with lab.database.transaction(write=False) as db:
        kinds = (
            db.execute(
                text("SELECT action FROM audit_event WHERE entity_type = 'horizon_flight_report'")
            )
            .scalars()
            .all()
        )
    assert sorted(kinds) == ["approve", "create"]


def test_the_preparer_cannot_approve_either(lab: Lab) -> None:
    flight_id, _ = _imported(lab)
    base = f"/api/v1/horizon-flights/{flight_id}/reports"
    report = lab.post(base, {}, role=Role.REVIEWER).json()
    refused = lab.post(f"{base}/{report['sequence']}/approve", {}, role=Role.REVIEWER)
    assert refused.status_code == 403 and "prepared" in refused.json()["detail"]
    assert lab.post(f"{base}/{report['sequence']}/approve", {}, role=Role.ADMIN).status_code == 200
    assert lab.get(f"{base}/99").status_code == 404
    assert lab.post(base, {"set": 7}).status_code == 404
    assert lab.post(base, {"tilt_tolerance_deg": 0}).status_code == 422


def test_a_mount_calibration_is_current_only_once_a_second_person_accepts_it(lab: Lab) -> None:
    rng = np.random.default_rng(5)
    camera = lab.camera()
    forward = register(lab, camera["id"], FORWARD_AFT[:1])[0]
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{forward['id']}"
    body = {
        "calibrated_on": "2026-06-01",
        "method": "stand",
        "exposures": stand(FORWARD_AFT[0], 8, rng),
    }
    first = lab.post(f"{base}/mount-calibrations", body, role=Role.ADMIN).json()
    assert (first["current"], first["accepted"]) == (False, False)
    assert lab.get(base).json()["mount_calibration_id"] is None

    accept = f"{base}/mount-calibrations/{first['id']}/accept"
    assert lab.post(accept, {}, role=Role.TECHNICIAN).status_code == 403
    own = lab.post(accept, {}, role=Role.ADMIN)
    assert own.status_code == 403 and "second person" in own.json()["detail"]
    accepted = lab.post(accept, {"comment": "residuals fine"}, role=Role.REVIEWER)
    assert accepted.status_code == 200, accepted.text
    assert accepted.json()["current"] and accepted.json()["accepted"]
    assert lab.post(accept, {}, role=Role.REVIEWER).status_code == 409
    assert lab.get(base).json()["mount_calibration_id"] == first["id"]

    body["calibrated_on"] = "2026-07-01"
    second = lab.post(f"{base}/mount-calibrations", body, role=Role.ADMIN).json()
    reinstate = f"{base}/mount-calibrations/{second['id']}/reinstate"
    assert (
        lab.post(reinstate, {"reason": "x"}, role=Role.REVIEWER).status_code == 409
    )  # not accepted
    lab.post(f"{base}/mount-calibrations/{second['id']}/accept", {}, role=Role.REVIEWER)
    assert lab.get(base).json()["mount_calibration_id"] == second["id"]

    back = f"{base}/mount-calibrations/{first['id']}/reinstate"
    assert lab.post(back, {}, role=Role.REVIEWER).status_code == 422  # a reason is needed
    response = lab.post(back, {"reason": "the July stand was not level"}, role=Role.REVIEWER)
    assert response.status_code == 200, response.text
    assert response.json()["mount_calibration_id"] == first["id"]
    assert lab.post(back, {"reason": "again"}, role=Role.REVIEWER).status_code == 409
    listed = {c["id"]: c for c in lab.get(f"{base}/mount-calibrations").json()["items"]}
    assert listed[first["id"]]["current"] and not listed[second["id"]]["current"]
    revisions = lab.get(f"{base}/revisions").json()["items"]
    assert "the July stand was not level" in revisions[0]["reason"]
    with lab.database.transaction(write=False) as db:
        kinds = (
            db.execute(
                text(
                    "SELECT action FROM audit_event WHERE entity_type = 'horizon_mount_calibration'"
                )
            )
            .scalars()
            .all()
        )
    assert sorted(kinds) == ["accept", "accept", "create", "create", "reinstate"]


@pytest.mark.parametrize("spreadsheet", [False, True], ids=["comma", "semicolon"])
def test_a_report_of_a_set_reduced_again_after_an_accepted_calibration(
    lab: Lab, spreadsheet: bool
) -> None:
    """Imported with a nominal mount (as a comma file, or as a European spreadsheet saves
    it: semicolons and decimal commas), calibrated, accepted, reduced again, reported: the
    report states the stateless reduction's figures with the calibrated mount."""
    rng = np.random.default_rng(33)
    flight = simulate_flight(rng, 50, FORWARD_AFT, points=(2, 3), noise_mm=0.002)
    camera = lab.camera()
    forward_nominal = SimCamera("forward", 100.0, 90.0, 0.0, 0.0)
    forward, _aft = register(lab, camera["id"], [forward_nominal, FORWARD_AFT[1]])
    content = flight_csv(flight, FORWARD_AFT, unit="m")
    response = upload(
        lab, camera["id"], as_spreadsheet(content, ";", True) if spreadsheet else content
    )
    job = wait_for(lab, response.headers["location"])
    flight_id = job["flight_id"]
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{forward['id']}"
    made = lab.post(
        f"{base}/mount-calibrations",
        {
            "calibrated_on": "2026-06-01",
            "method": "stand",
            "exposures": stand(FORWARD_AFT[0], 10, rng),
        },
        role=Role.ADMIN,
    ).json()
    calibrated = accept_calibration(lab, base, made["id"])["mount_deg"]
    again = reduce_again(lab, flight_id, {"reason": "calibrated"})
    assert again["status"] == "succeeded", again
    items = lab.get(f"/api/v1/horizon-flights/{flight_id}/results?limit=100").json()["items"]

    request = {
        "horizon_cameras": [
            {"label": "forward", "focal_length_mm": 100.0, "mount_deg": calibrated},
            {
                "label": "aft",
                "focal_length_mm": FORWARD_AFT[1].focal_length_mm,
                "mount_deg": {
                    "azimuth": FORWARD_AFT[1].azimuth_deg,
                    "elevation": FORWARD_AFT[1].elevation_deg,
                    "roll": FORWARD_AFT[1].roll_deg,
                },
            },
        ],
        "exposures": [
            {
                "id": e["id"],
                "altitude_m": e["altitude_m"],
                "heading_deg": e["heading_deg"],
                "points_mm": e["points_mm"],
            }
            for e in items
        ],
    }
    stateless = lab.post("/api/v1/reductions/horizon", request).json()["exposures"]
    tilts = [r["tilt_deg"] for r in stateless if r["tilt_deg"] is not None]

    reports_path = f"/api/v1/horizon-flights/{flight_id}/reports"
    report = lab.post(
        reports_path, {"tilt_tolerance_deg": TOLERANCE_DEG}, role=Role.REVIEWER
    ).json()
    assert report["set"] == 2
    assert (
        lab.post(f"{reports_path}/{report['sequence']}/approve", {}, role=Role.ADMIN).status_code
        == 200
    )
    text_ = _pdf_text(lab.client.get(report["pdf"], headers=lab.auth(Role.VIEWER)).content)
    assert fmt(max(tilts), 3) in text_
    assert f"{sum(1 for t in tilts if t > TOLERANCE_DEG)} of {len(tilts)}" in text_
    assert f"calibration {made['id']}, stand, 2026-06-01" in text_
    assert "accepted by Reviewer Person" in text_
    assert "reduced again: calibrated" in text_
