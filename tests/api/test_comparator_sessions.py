"""Comparator sessions of the fiducial calibration through the API: coordinate sets of
eight marks in four plate positions as JSON or as a comparator's CSV file, the camera's
numbering, the specification's limits and the comparator's own calibration in the stored
result."""

from __future__ import annotations

import datetime as dt
import math
from typing import Any

import pytest

from app.auth.roles import Role
from app.calculations.fiducial_schemas import FiducialReductionRequest
from app.calculations.fiducial_service import inputs_digest
from app.sessions.comparator_csv import ComparatorFileError, parse_comparator_csv
from app.validation import comparator_plates as plates
from tests.api.conftest import Lab

ARCSEC = math.pi / 648000.0
NUMBERING = {"1": "NW", "2": "N", "3": "NE", "4": "E", "5": "SE", "6": "S", "7": "SW", "8": "W"}
NUMBER_OF = {name: int(number) for number, name in NUMBERING.items()}
MIDSIDE_THETA, CORNER_THETA = 8.0, -14.0
MIDSIDE_CENTRE, CORNER_CENTRE = (0.0032, -0.0051), (-0.0024, 0.0042)
SCALE_PPM, SQUARENESS_ARCSEC = 25.0, 3.0


def _readings(turn_deg: int) -> dict[str, list[float]]:
    made = plates.make_plates(
        MIDSIDE_THETA * ARCSEC,
        CORNER_THETA * ARCSEC,
        [MIDSIDE_CENTRE],
        [CORNER_CENTRE],
        [[224.01, 223.99, 300.02, 299.97]],
        [[0.502, 0.498, 0.501, 0.499]],
    )
    read = plates.comparator_readings(
        made.marks_mm[0], math.radians(turn_deg), SCALE_PPM, SQUARENESS_ARCSEC * ARCSEC
    )
    return {m: [float(v) for v in read[j]] for j, m in enumerate(plates.MARK_ORDER)}


def _csv(positions: tuple[int, ...], *, by_number: bool = True) -> bytes:
    lines = ["mark,x,y,position"]
    for turn in positions:
        for mark, (x, y) in _readings(turn).items():
            name = str(NUMBER_OF[mark]) if by_number else mark
            lines.append(f"{name},{x:.10f},{y:.10f},{turn}")
    return ("\n".join(lines) + "\n").encode()


def _session(
    lab: Lab, *, calibrated: bool = True, customer_id: int | None = None, **camera_fields: Any
) -> dict[str, Any]:
    today = dt.date.today()
    comparator = lab.post(
        "/api/v1/instruments",
        {
            "kind": "comparator",
            "name": "Comparator K1",
            "serial": "K1",
            "certificate_number": "CAL-K1",
            "calibrated_on": (today - dt.timedelta(days=5)).isoformat(),
            "due_on": (today + dt.timedelta(days=300)).isoformat(),
            "coordinate_u_mm": 0.0005,
            **(
                {
                    "scale_error_ppm": SCALE_PPM,
                    "scale_error_u_ppm": 0.5,
                    "squareness_arcsec": SQUARENESS_ARCSEC,
                    "squareness_u_arcsec": 0.2,
                }
                if calibrated
                else {}
            ),
        },
        role=Role.ADMIN,
    ).json()
    spec = lab.post(
        "/api/v1/specifications",
        {
            "name": "USGS",
            "tolerance_arcsec": 30.0,
            "corner_tolerance_arcsec": 30.0,
            "centre_tolerance_um": 25.0,
        },
        role=Role.ADMIN,
    ).json()
    camera = lab.camera(
        fiducial_layout="side_and_corner",
        fiducial_numbering=NUMBERING,
        customer_id=customer_id,
        **camera_fields,
    )
    return lab.session(
        camera=camera,
        instrument=comparator,
        method="comparator",
        specification_id=spec["id"],
    )


def _assert_truth(detail: dict[str, Any]) -> None:
    assert detail["theta_arcsec"] == pytest.approx(MIDSIDE_THETA, abs=1e-6)
    assert detail["corner_theta_arcsec"] == pytest.approx(CORNER_THETA, abs=1e-6)
    assert detail["fiducial_centre_mm"] == pytest.approx(MIDSIDE_CENTRE, abs=1e-7)
    assert detail["corner_centre_mm"] == pytest.approx(CORNER_CENTRE, abs=1e-7)
    assert {c["name"]: c["verdict"] for c in detail["criteria"]} == {
        "midside_theta": "pass",
        "corner_theta": "pass",
        "centre_offset_radial": "pass",
    }


def test_four_plate_positions_as_json_sets(lab: Lab) -> None:
    session = _session(lab)
    for turn in (0, 90, 180, 270):
        response = lab.post(
            f"/api/v1/sessions/{session['id']}/reading-sets",
            {"unit": "mm", "coordinates_mm": _readings(turn), "position_deg": turn},
        )
        assert response.status_code == 201, response.text
        assert response.json()["position_deg"] == turn
        assert set(response.json()["coordinates_mm"]) == set(plates.MARK_ORDER)
    result = lab.post(f"/api/v1/sessions/{session['id']}/submit", {})
    assert result.status_code == 200, result.text
    body = result.json()
    _assert_truth(body["detail"])
    assert [s["position_deg"] for s in body["detail"]["coordinate_sets"]] == [0, 90, 180, 270]
    # The stored inputs are the request that was reduced: the limits and the comparator's
    # calibration from the records, and the digest of exactly those inputs.
    inputs = body["inputs"]
    assert inputs["centre_tolerance_um"] == 25.0 and inputs["corner_tolerance_arcsec"] == 30.0
    assert inputs["comparator"]["scale_error_ppm"] == SCALE_PPM
    assert len(inputs["coordinate_sets"]) == 4
    request = FiducialReductionRequest.model_validate(inputs)
    assert inputs_digest(request)[1] == body["inputs_sha256"]


def test_a_comparator_csv_with_a_position_column(lab: Lab) -> None:
    session = _session(lab)
    response = lab.client.post(
        f"/api/v1/sessions/{session['id']}/reading-sets/csv",
        files={"file": ("plate.csv", _csv((0, 90, 180, 270)), "text/csv")},
        headers=lab.auth(Role.TECHNICIAN),
    )
    assert response.status_code == 201, response.text
    assert [s["position_deg"] for s in response.json()] == [0, 90, 180, 270]
    result = lab.post(f"/api/v1/sessions/{session['id']}/submit", {}).json()
    _assert_truth(result["detail"])


def test_a_bad_csv_names_line_and_column_and_stores_nothing(lab: Lab) -> None:
    session = _session(lab)
    good = _csv((0,)).decode().splitlines()
    good[3] = "9,12.5,1.0,0"  # the camera has no mark 9
    good[6] = "7,abc,1.0,0"  # x is no number
    good.append(good[2])  # mark 1 (NW) a second time
    response = lab.client.post(
        f"/api/v1/sessions/{session['id']}/reading-sets/csv",
        files={"file": ("plate.csv", ("\n".join(good) + "\n").encode(), "text/csv")},
        headers=lab.auth(Role.TECHNICIAN),
    )
    assert response.status_code == 422, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    errors = response.json()["errors"]
    fields = {(e["field"], e["rule"]) for e in errors}
    assert ("file[4].mark", "mark") in fields
    assert ("file[7].x", "number") in fields
    assert ("file[10].mark", "duplicate") in fields
    assert any(e["message"].startswith("line 4, column 1 (mark)") for e in errors)
    assert lab.get(f"/api/v1/sessions/{session['id']}/reading-sets").json() == []


def test_a_csv_with_one_pair_half_measured_stores_nothing(lab: Lab) -> None:
    session = _session(lab)
    lines = _csv((0, 90)).decode().splitlines()
    del lines[12]  # one mark of position 90°
    response = lab.client.post(
        f"/api/v1/sessions/{session['id']}/reading-sets/csv",
        files={"file": ("plate.csv", ("\n".join(lines) + "\n").encode(), "text/csv")},
        headers=lab.auth(Role.TECHNICIAN),
    )
    assert response.status_code == 422, response.text
    assert "position 90°" in response.json()["errors"][0]["message"]
    assert lab.get(f"/api/v1/sessions/{session['id']}/reading-sets").json() == []


def test_the_parser_reads_names_numbers_and_positions() -> None:
    numbering = {int(k): v for k, v in NUMBERING.items()}
    text = b"# comparator K1\nMark;X;Y\n2;112.0;0.01\nW;0.0;112.0\n6;-112.0;0.0\nE;0.0;-112.0\n"
    (plate,) = parse_comparator_csv(text, numbering, 90)
    assert plate.position_deg == 90
    assert plate.coordinates_mm["N"] == (112.0, 0.01) and plate.lines["S"] == 5
    for content, words in (
        (b"x,y\n1,2\n", "mark is missing"),
        (b"mark,x,y\n1,1400,0\n", "line 2, column 2 (x): 1400 mm is beyond"),
        (b"mark,x,y\nQ,1,0\n", "line 2, column 1 (mark): 'Q' is not a mark"),
        (b"mark,x,y,position\nN,1,0,45\n", "line 2, column 4 (position)"),
        (b"mark,x,y\n\xff,1,0\n", "line 2: is not UTF-8"),
        (b"mark,x,y\n", "holds no marks"),
    ):
        with pytest.raises(ComparatorFileError) as caught:
            parse_comparator_csv(content, numbering)
        assert words in str(caught.value), (content, str(caught.value))
    with pytest.raises(ComparatorFileError, match="does not number its marks"):
        parse_comparator_csv(b"mark,x,y\n1,1,0\n", {})


def test_a_comparator_recalibrated_after_the_measurement_keeps_its_calibration(
    lab: Lab,
) -> None:
    # The comparator's own calibration has its history like a microscope's constant: a
    # session measured before a recalibration is corrected with the scale error and
    # squareness it was measured under, and its truth comes out unchanged.
    session = _session(lab)
    for turn in (0, 90, 180, 270):
        added = lab.post(
            f"/api/v1/sessions/{session['id']}/reading-sets",
            {"unit": "mm", "coordinates_mm": _readings(turn), "position_deg": turn},
        )
        assert added.status_code == 201, added.text
    today = dt.date.today()
    recalibrated = lab.post(
        f"/api/v1/instruments/{session['instrument_id']}/calibrations",
        {
            "certificate_number": "CAL-K1-2",
            "calibrated_on": today.isoformat(),
            "due_on": (today + dt.timedelta(days=365)).isoformat(),
            "coordinate_u_mm": 0.0005,
            "scale_error_ppm": -4.0,
            "scale_error_u_ppm": 0.4,
            "squareness_arcsec": -1.0,
            "squareness_u_arcsec": 0.1,
        },
        role=Role.ADMIN,
    )
    assert recalibrated.status_code == 201, recalibrated.text
    result = lab.post(f"/api/v1/sessions/{session['id']}/submit", {})
    assert result.status_code == 200, result.text
    inputs = result.json()["inputs"]
    assert inputs["comparator"]["scale_error_ppm"] == SCALE_PPM
    assert inputs["comparator"]["squareness_arcsec"] == SQUARENESS_ARCSEC
    _assert_truth(result.json()["detail"])
