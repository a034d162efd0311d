"""Flight imports through the API, on SQLite and PostgreSQL: a simulated flight yields
results (JSON and CSV) that agree with the independent forward model; a bad file is
reported by line and column and nothing of it is stored."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import func, select

from app.audit.models import AuditEvent
from app.auth.roles import Role
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonExposure,
    HorizonFlight,
    HorizonPoint,
    HorizonResult,
    HorizonResultWarning,
)
from tests.api.conftest import Lab
from tests.horizon.conftest import (
    ARCSEC,
    FORWARD_AFT,
    flight_csv,
    import_flight,
    register,
    upload,
)
from tests.reductions.horizon_simulation import SimCamera, simulate_flight

STORED = (HorizonFlight, HorizonExposure, HorizonPoint, HorizonResult, HorizonCameraResult)


def counts(lab: Lab) -> dict[str, int]:
    with lab.database.transaction(write=False) as db:
        return {
            m.__tablename__: int(db.scalar(select(func.count()).select_from(m)) or 0)
            for m in STORED
        }


def test_imported_flight_agrees_with_the_forward_model(lab: Lab) -> None:
    rng = np.random.default_rng(2026)
    n = 400
    flight = simulate_flight(
        rng, n, FORWARD_AFT, points=(2, 4), missing_fraction=0.15, min_span_mm=30.0
    )
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT), label="sortie 7")
    assert job["status"] == "succeeded", job
    assert job["progress"] == 1.0 and job["rows_done"] == n
    flight_id = job["flight_id"]
    record = lab.get(f"/api/v1/horizon-flights/{flight_id}").json()
    assert record["exposure_count"] == n and record["label"] == "sortie 7"
    assert record["altitude_unit"] == "ft"
    assert record["reduction"]["algorithm_version"] == "horizon-1.1.0"
    assert [c["label"] for c in record["reduction"]["cameras"]] == ["aft", "forward"]

    text = lab.get(f"/api/v1/horizon-flights/{flight_id}/results.csv").text
    rows = list(csv.DictReader(io.StringIO(text)))
    assert [r["frame"] for r in rows] == [f"F{i + 1:05d}" for i in range(n)]

    def column(name: str) -> np.ndarray:
        return np.array([float(r[name]) for r in rows])

    tilt = np.degrees(
        np.arccos(np.cos(np.radians(flight.roll_deg)) * np.cos(np.radians(flight.pitch_deg)))
    )
    errors = {
        "roll": column("roll_deg") - flight.roll_deg,
        "pitch": column("pitch_deg") - flight.pitch_deg,
        "tilt": column("tilt_deg") - tilt,
        "asp_omega": column("asp_omega_deg") - flight.asp_deg[:, 0],
        "asp_phi": column("asp_phi_deg") - flight.asp_deg[:, 1],
        "asp_kappa": (column("asp_kappa_deg") - flight.asp_deg[:, 2] + 180) % 360 - 180,
    }
    vertical = np.column_stack([column(f"vertical_{c}") for c in "xyz"])
    errors["vertical"] = np.degrees(vertical - flight.up_in_c).ravel()
    for sim in FORWARD_AFT:
        own = np.array([r[f"{sim.label}.roll_deg"] or "nan" for r in rows], dtype=float)
        seen = ~np.isnan(own)
        assert seen.sum() > n / 2
        errors[f"{sim.label}.roll"] = own[seen] - flight.roll_deg[seen]
        u = flight.up_in_h[sim.label]
        omega = np.array([r[f"{sim.label}.omega_exact_deg"] or "nan" for r in rows], dtype=float)
        errors[f"{sim.label}.omega*"] = omega[seen] - np.degrees(np.arcsin(u[seen, 2]))
    worst = {k: float(np.max(np.abs(v))) * ARCSEC for k, v in errors.items()}
    print("worst errors against the forward model (″):", worst)
    assert max(worst.values()) < 1e-5, worst

    page = lab.get(f"/api/v1/horizon-flights/{flight_id}/results?limit=150&offset=300").json()
    assert [e["sequence"] for e in page["items"]] == list(range(301, 401))
    assert page["next_offset"] is None
    first = lab.get(f"/api/v1/horizon-flights/{flight_id}/results?limit=1").json()
    exposure = first["items"][0]
    assert exposure["altitude_ft"] == flight.altitude_ft[0]
    assert exposure["result"]["roll_deg"] == float(rows[0]["roll_deg"])
    for label, points in exposure["points_mm"].items():
        expected = flight.points_mm[label][0]
        np.testing.assert_array_equal(points, expected[~np.isnan(expected[:, 0])])
    listed = lab.get(f"/api/v1/cameras/{camera['id']}/horizon-flights").json()["items"]
    assert [f["id"] for f in listed] == [flight_id]
    with lab.database.transaction(write=False) as db:
        audit = db.scalars(
            select(AuditEvent).where(AuditEvent.entity_type == "horizon_flight")
        ).all()
    assert len(audit) == 1 and audit[0].after is not None
    assert audit[0].after["exposure_count"] == n
    assert audit[0].actor_label == "technician@lab.test"


def assert_close(mine: object, theirs: object, where: str = "") -> None:
    if isinstance(mine, dict) and isinstance(theirs, dict):
        assert mine.keys() == theirs.keys(), where
        for key in mine:
            assert_close(mine[key], theirs[key], f"{where}.{key}")
    elif isinstance(mine, list) and isinstance(theirs, list):
        assert len(mine) == len(theirs), where
        for k, (a, b) in enumerate(zip(mine, theirs, strict=True)):
            assert_close(a, b, f"{where}[{k}]")
    elif isinstance(mine, float) and isinstance(theirs, float):
        assert mine == pytest.approx(theirs, rel=1e-12, abs=1e-12), where
    else:
        assert mine == theirs, where


def test_stored_results_equal_the_stateless_reduction(lab: Lab) -> None:
    """One shape, one computation: the flight's results and POST /reductions/horizon."""
    rng = np.random.default_rng(8)
    flight = simulate_flight(rng, 30, FORWARD_AFT, points=(2, 3), noise_mm=0.003)
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = flight_csv(flight, FORWARD_AFT, unit="m", heading=False)
    job = import_flight(lab, camera["id"], content, film_orientation="negative")
    items = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}/results").json()["items"]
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
            {"id": e["id"], "altitude_m": e["altitude_m"], "points_mm": e["points_mm"]}
            for e in items
        ],
    }
    stateless = lab.post("/api/v1/reductions/horizon", request).json()["exposures"]
    # Equal but for the last bits: the file pads every camera to the flight's most points,
    # which changes the order of a few sums.
    assert_close([e["result"] for e in items], stateless)


def test_bad_rows_are_reported_by_line_and_column_and_nothing_is_stored(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = (
        "# line 1 is a comment\n"
        "frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm\n"
        "A1,10000,-25,1.039217,25,0.091212\n"
        "A2,10000,-25,1,04,25,0.09\n"
        "A3,10000,-25,1.03,25,\n"
        "A1,10000,-25,1.03,25,0.09\n"
        "A5,-3,-25,1.03,25,0.09\n"
        "A6,10000,-25,1.03,,\n"
        "A7,10000,-25,x1.0,25,0.09\n"
    )
    before = counts(lab)
    job = import_flight(lab, camera["id"], content)
    assert job["status"] == "failed"
    found = {(e["line"], e["column"]) for e in job["errors"]}
    # One pass: the row with too few points (line 8) among the unreadable ones.
    assert found == {(4, None), (5, 6), (6, 1), (7, 2), (8, None), (9, 4)}, job["errors"]
    by_line = {e["line"]: e for e in job["errors"]}
    assert "7 fields" in by_line[4]["message"]
    assert by_line[5]["column_name"] == "forward.y2_mm"
    assert "line 3" in by_line[6]["message"]
    assert by_line[9]["column_name"] == "forward.y1_mm"
    assert "at least 2 horizon points" in by_line[8]["message"]
    assert counts(lab) == before
    # The reduction's own checks come back by line and column too.
    short = (
        "frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm\n"
        "B1,10000,-25,1.039217,25,0.091212\n"
        "B2,10000,-25,1.039217,,\n"
    )
    job = import_flight(lab, camera["id"], short)
    assert job["status"] == "failed"
    assert [(e["line"], e["column"]) for e in job["errors"]] == [(3, None)]
    assert "at least 2" in job["errors"][0]["message"]
    assert counts(lab) == before


def test_header_problems(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = (
        "frame,altitude_ft,altitude_m,forward.x1_mm,forward.y1_mm,side.x1_mm,side.y1_mm,"
        "aft.x1_mm,aft.x3_mm,aft.y3_mm,forward.z1_mm\n"
        "A1,1,2,3,4,5,6,7,8,9,10\n"
    )
    job = import_flight(lab, camera["id"], content)
    problems = {(e["line"], e["column"]): e["message"] for e in job["errors"]}
    assert "exactly one altitude column" in problems[(1, 3)]
    assert "no horizon camera labelled 'side'" in problems[(1, 6)]
    assert "partner column aft.y1_mm" in problems[(1, 8)]
    assert "not a column of a flight file" in problems[(1, 11)]
    assert any("none for point 2" in m for m in problems.values())
    assert counts(lab)["horizon_flight"] == 0


def test_upload_refusals(lab: Lab) -> None:
    camera = lab.camera()
    no_cameras = upload(lab, camera["id"], "frame\n")
    assert no_cameras.status_code == 422
    assert no_cameras.json()["errors"][0]["field"] == "file"
    register(lab, camera["id"], FORWARD_AFT)
    assert upload(lab, camera["id"], b"").status_code == 422
    assert upload(lab, camera["id"], "frame\n", role=Role.VIEWER).status_code == 403
    assert upload(lab, 999999, "frame\n").status_code == 404
    bad_date = upload(lab, camera["id"], "frame\n", flown_on="yesterday")
    assert bad_date.status_code == 422 and bad_date.json()["errors"][0]["field"] == "flown_on"
    latin1 = "frame,altitude_ft,forward.x1_mm,forward.y1_mm\nÄ1,1,2,3\n".encode("latin-1")
    job = import_flight(lab, camera["id"], latin1.decode("latin-1"))  # valid UTF-8 text
    assert job["status"] == "failed"  # one point per exposure is too few
    response = upload(lab, camera["id"], latin1)
    location = response.headers["location"]
    job = lab.get(location).json()
    while job["status"] in ("queued", "running"):
        job = lab.get(location).json()
    assert job["errors"][0]["line"] == 2 and "UTF-8" in job["errors"][0]["message"]


def test_warnings_are_stored_per_exposure(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT[:1])
    content = (
        "frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm\n"
        "W1,,-25,1.039217,25,0.091212\n"
        "W2,10000,-2,0.95,2,0.88\n"
    )
    job = import_flight(lab, camera["id"], content)
    items = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}/results").json()["items"]
    codes = {e["id"]: [w["code"] for w in e["result"]["warnings"]] for e in items}
    assert codes["W1"] == ["altitude_missing"]
    assert "points_too_close" in codes["W2"]
    assert items[0]["result"]["roll_deg"] is None and items[0]["altitude_ft"] is None
    with lab.database.transaction(write=False) as db:
        assert db.scalar(select(func.count()).select_from(HorizonResultWarning)) == 2
    text = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}/results.csv").text
    assert "points_too_close(forward)" in text


def test_the_documented_example_imports(lab: Lab) -> None:
    """docs/horizon-import.md's example file, as printed, gives the attitudes it states."""
    doc = (Path(__file__).resolve().parents[2] / "docs" / "horizon-import.md").read_text()
    example = doc.split("```csv\n")[1].split("```")[0]
    camera = lab.camera()
    register(
        lab,
        camera["id"],
        [SimCamera("forward", 100.0, 90.3, 0.5, -0.4), SimCamera("aft", 100.0, 270.2, -0.3, 0.6)],
    )
    job = import_flight(lab, camera["id"], example)
    assert job["status"] == "succeeded", job
    items = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}/results").json()["items"]
    attitudes = [(e["id"], e["result"]["pitch_deg"], e["result"]["roll_deg"]) for e in items]
    assert attitudes == [
        ("0421", pytest.approx(-2.5, abs=1e-5), pytest.approx(1.5, abs=1e-5)),
        ("0422", pytest.approx(-2.3, abs=1e-5), pytest.approx(1.7, abs=1e-5)),
    ]
    assert items[0]["result"]["disagreement_deg"] * ARCSEC < 0.01
