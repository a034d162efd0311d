"""POST /api/v1/reductions/fiducial, method comparator: the fiducial calibration of spec/api.md.

The worked check of fiducial-calibration.md to its printed digits, plates made from a
known truth (4 and 8 marks, one set and four plate positions on a comparator with its own
scale and squareness), and the midside-only request of Method C answering as it did.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from app.auth.roles import Role
from app.calculations.fiducial_schemas import FiducialReductionRequest, FiducialReductionResponse
from app.calculations.fiducial_service import inputs_digest, reduce_request
from app.reductions import fiducial
from app.validation import comparator_plates as plates
from tests.api.conftest import Lab

ARCSEC = math.pi / 648000.0
WORKED = {
    "N": [112.006, 0.021],
    "W": [-0.021, 112.031],
    "S": [-111.994, -0.009],
    "E": [0.018, -111.987],
}
NEW_FIELDS = {
    "corner_theta_arcsec",
    "distances_mm",
    "fiducial_centre_mm",
    "corner_centre_mm",
    "centre_offset_um",
    "centre_offset_radial_um",
    "centre_offset_expanded_u_um",
    "criteria",
}
# Truth of the simulated plate: ϑ of each pair, both centres (mm), the four distances (mm).
MIDSIDE_THETA_ARCSEC, CORNER_THETA_ARCSEC = 12.5, -21.0
MIDSIDE_CENTRE_MM, CORNER_CENTRE_MM = (0.0041, -0.0127), (-0.0063, 0.0088)
DISTANCES_MM = (224.012, 223.987, 300.031, 299.968)


def _reduce(lab: Lab, body: Any) -> Any:
    return lab.post("/api/v1/reductions/fiducial", body, role=Role.VIEWER)


def _plate() -> plates.Plates:
    return plates.make_plates(
        MIDSIDE_THETA_ARCSEC * ARCSEC,
        CORNER_THETA_ARCSEC * ARCSEC,
        [MIDSIDE_CENTRE_MM],
        [CORNER_CENTRE_MM],
        [DISTANCES_MM],
        [[0.503, 0.497, 0.501, 0.499]],
    )


def _read(turn_deg: int, marks: tuple[str, ...], scale_ppm: float = 0.0, delta_arcsec: float = 0.0):  # type: ignore[no-untyped-def]
    made = plates.comparator_readings(
        _plate().marks_mm[0], math.radians(turn_deg), scale_ppm, delta_arcsec * ARCSEC
    )
    return {m: [float(v) for v in made[plates.MARK_ORDER.index(m)]] for m in marks}


def test_the_worked_check_through_the_api(lab: Lab) -> None:
    response = _reduce(
        lab,
        {
            "method": "comparator",
            "coordinates_mm": WORKED,
            "principal_point_mm": [0.0, 0.0],
            "coordinate_u_mm": 0.001,
            "centre_tolerance_um": 25.0,
        },
    )
    assert response.status_code == 200, response.text
    body = response.json()
    assert body.keys() >= NEW_FIELDS
    assert round(body["theta_arcsec"], 3) == -8.285
    assert body["first_quadrant_dms"] == "90° 00′ 08.3″"
    assert {k: round(v, 4) for k, v in body["distances_mm"].items()} == {
        "N-S": 224.0,
        "W-E": 224.018,
    }
    assert [round(c, 4) for c in body["fiducial_centre_mm"]] == [-0.0015, 0.0060]
    assert round(body["centre_offset_radial_um"], 1) == 6.2
    assert [round(c, 1) for c in body["centre_offset_um"]] == [-1.5, 6.0]
    # Each component of X has u ≈ u_xy/√2, so the radial U (k = 2) is about √2 µm.
    assert body["centre_offset_expanded_u_um"] == pytest.approx(math.sqrt(2.0), rel=1e-3)
    assert body["corner_theta_arcsec"] is None and body["corner_centre_mm"] is None
    assert [(c["name"], c["tolerance"], c["verdict"]) for c in body["criteria"]] == [
        ("midside_theta", 60.0, "pass"),
        ("centre_offset_radial", 25.0, "pass"),
    ]
    assert body["verdict"] == "pass"
    assert [m["name"] for m in body["marks"]] == ["N", "W", "S", "E"]


def test_a_midside_request_answers_as_method_c_did(sqlite_lab: Lab) -> None:
    """Every field Method C answered keeps its value; the digest of the request too."""
    for extra in ({}, {"reading_u_mm": 0.002, "tolerance_arcsec": 5.0}):
        body = {"method": "comparator", "coordinates_mm": WORKED, **extra}
        answer = _reduce(sqlite_lab, body).json()
        request = FiducialReductionRequest.model_validate(body)
        result = fiducial.reduce_fiducial(
            fiducial.FiducialInput(
                method=fiducial.Method.COMPARATOR,
                sets=(),
                coordinates_mm=tuple(tuple(WORKED[m]) for m in fiducial.MARKS),  # type: ignore[arg-type]
                reading_u_mm=extra.get("reading_u_mm"),
                tolerance_arcsec=float(extra.get("tolerance_arcsec", 60.0)),
            )
        )
        assert answer["theta_rad"] == result.theta_rad
        assert answer["expanded_uncertainty_arcsec"] == result.expanded_uncertainty_arcsec
        assert answer["verdict"] == result.verdict.value
        assert answer["s_ac_mm"] == result.s_ac_mm and answer["s_bd_mm"] == result.s_bd_mm
        assert [b["name"] for b in answer["budget"]] == [c.name for c in result.budget]
        assert answer["warnings"] == [] and answer["sets"] == [] and answer["controls"] == []
        assert answer["algorithm_version"] == fiducial.ALGORITHM_VERSION
        assert len(inputs_digest(request)[1]) == 64
    # The digest of a stored comparator request is what it was before the new fields.
    request = FiducialReductionRequest.model_validate(
        {"method": "comparator", "coordinates_mm": WORKED}
    )
    assert "coordinate_sets" not in inputs_digest(request)[0]
    assert inputs_digest(request)[1] == (
        "7830192d8a9c048acbaa14889ca35b01b30372b6092e5ccedd6c13baba59ee6c"
    )


def test_a_result_stored_before_the_calibration_still_reads() -> None:
    stored = reduce_request(
        FiducialReductionRequest.model_validate({"method": "comparator", "coordinates_mm": WORKED})
    ).model_dump(mode="json")
    for name in NEW_FIELDS:
        del stored[name]
    again = FiducialReductionResponse.model_validate(stored)
    assert again.criteria is None and again.theta_arcsec == stored["theta_arcsec"]


@pytest.mark.parametrize("marks", [plates.MIDSIDE, plates.CORNERS, plates.MARK_ORDER])
def test_a_simulated_plate_comes_back_to_its_truth(sqlite_lab: Lab, marks: tuple[str, ...]) -> None:
    response = _reduce(
        sqlite_lab,
        {
            "method": "comparator",
            "coordinates_mm": _read(0, marks),
            "principal_point_mm": [0.002, -0.003],
            "centre_tolerance_um": 25.0,
        },
    )
    assert response.status_code == 200, response.text
    body = response.json()
    has_midside, has_corners = "N" in marks, "NW" in marks
    stated = MIDSIDE_THETA_ARCSEC if has_midside else CORNER_THETA_ARCSEC
    assert body["theta_arcsec"] == pytest.approx(stated, abs=1e-6)
    names = [c["name"] for c in body["criteria"]]
    if has_corners:
        assert body["corner_theta_arcsec"] == pytest.approx(CORNER_THETA_ARCSEC, abs=1e-6)
        assert body["corner_centre_mm"] == pytest.approx(CORNER_CENTRE_MM, abs=1e-7)
        assert body["distances_mm"]["NW-SE"] == pytest.approx(DISTANCES_MM[2], abs=1e-7)
        assert body["distances_mm"]["SW-NE"] == pytest.approx(DISTANCES_MM[3], abs=1e-7)
        assert "corner_theta" in names
    else:
        assert body["corner_theta_arcsec"] is None and "corner_theta" not in names
    centre = MIDSIDE_CENTRE_MM if has_midside else CORNER_CENTRE_MM
    if has_midside:
        assert body["fiducial_centre_mm"] == pytest.approx(MIDSIDE_CENTRE_MM, abs=1e-7)
        assert body["distances_mm"]["N-S"] == pytest.approx(DISTANCES_MM[0], abs=1e-7)
        assert body["distances_mm"]["W-E"] == pytest.approx(DISTANCES_MM[1], abs=1e-7)
    else:
        assert body["fiducial_centre_mm"] is None
    offset_um = ((centre[0] - 0.002) * 1000, (centre[1] + 0.003) * 1000)
    assert body["centre_offset_um"] == pytest.approx(offset_um, abs=1e-4)
    assert body["centre_offset_radial_um"] == pytest.approx(math.hypot(*offset_um), abs=1e-4)
    assert names[-1] == "centre_offset_radial"
    assert body["verdict"] == "pass"


def test_four_plate_positions_on_an_imperfect_comparator(lab: Lab) -> None:
    """Scale and squareness of the comparator, corrected, and the plate turned 0–270°."""
    sets = [
        {
            "coordinates_mm": _read(turn, plates.MARK_ORDER, 35.0, 4.0),
            "position_deg": turn,
            "label": f"{turn}°",
        }
        for turn in (0, 90, 180, 270)
    ]
    response = _reduce(
        lab,
        {
            "method": "comparator",
            "coordinate_sets": sets,
            "comparator": {
                "scale_error_ppm": 35.0,
                "scale_error_u_ppm": 1.0,
                "squareness_arcsec": 4.0,
                "squareness_u_arcsec": 0.5,
            },
            "tolerance_arcsec": 30.0,
            "corner_tolerance_arcsec": 30.0,
            "centre_tolerance_um": 25.0,
        },
    )
    assert response.status_code == 200, response.text
    body = response.json()
    assert body["theta_arcsec"] == pytest.approx(MIDSIDE_THETA_ARCSEC, abs=1e-6)
    assert body["corner_theta_arcsec"] == pytest.approx(CORNER_THETA_ARCSEC, abs=1e-6)
    assert body["fiducial_centre_mm"] == pytest.approx(MIDSIDE_CENTRE_MM, abs=1e-7)
    assert body["corner_centre_mm"] == pytest.approx(CORNER_CENTRE_MM, abs=1e-7)
    assert list(body["distances_mm"].values()) == pytest.approx(DISTANCES_MM, abs=1e-7)
    assert [s["position_deg"] for s in body["coordinate_sets"]] == [0, 90, 180, 270]
    assert not any(s["flagged"] for s in body["coordinate_sets"])
    difference = np.subtract(MIDSIDE_CENTRE_MM, CORNER_CENTRE_MM) * 1000
    assert body["centre_difference"]["difference_um"] == pytest.approx(difference, abs=1e-4)
    assert {c["name"]: c["verdict"] for c in body["criteria"]} == {
        "midside_theta": "pass",
        "corner_theta": "pass",
        "centre_offset_radial": "pass",
    }
    assert body["sets"] == [] and body["budget"]


def test_a_centre_beyond_its_limit_fails_the_camera(sqlite_lab: Lab) -> None:
    body = {"method": "comparator", "coordinates_mm": WORKED, "centre_tolerance_um": 3.0}
    answer = _reduce(sqlite_lab, body).json()
    assert {c["name"]: c["verdict"] for c in answer["criteria"]} == {
        "midside_theta": "pass",
        "centre_offset_radial": "fail",
    }
    assert answer["verdict"] == "fail"


@pytest.mark.parametrize(
    ("body", "field", "rule"),
    [
        (
            {"coordinates_mm": {**WORKED, "N": [1012.0, 0.0]}},
            "coordinates_mm.N[0]",
            "less_than_equal",
        ),
        (
            {"coordinates_mm": {k: v for k, v in WORKED.items() if k != "E"}},
            "coordinates_mm.E",
            "fiducial_calibration",
        ),
        (
            {"coordinates_mm": {**WORKED, "NW": [150.0, 150.0]}},
            "coordinates_mm.SW",
            "fiducial_calibration",
        ),
        (
            {"coordinate_sets": [{"coordinates_mm": WORKED, "position_deg": 45}]},
            "coordinate_sets[0].position_deg",
            "literal_error",
        ),
        (
            {"coordinate_sets": [{"coordinates_mm": WORKED, "position_deg": 90}]},
            "coordinate_sets[0].position_deg",
            "fiducial_calibration",
        ),
        (
            {"coordinates_mm": WORKED, "coordinate_sets": [{"coordinates_mm": WORKED}]},
            "coordinate_sets",
            "one_of",
        ),
        (
            {"coordinates_mm": WORKED, "centre_tolerance_um": -1},
            "centre_tolerance_um",
            "greater_than",
        ),
        (
            {"coordinates_mm": WORKED, "principal_point_mm": [0, 1400]},
            "principal_point_mm[1]",
            "less_than_equal",
        ),
        (
            {"coordinates_mm": WORKED, "coordinate_u_mm": 0.001, "reading_u_mm": 0.002},
            "coordinate_u_mm",
            "one_of",
        ),
        (
            {"coordinates_mm": WORKED, "comparator": {"scale_error_ppm": 1e6}},
            "comparator.scale_error_ppm",
            "less_than",
        ),
    ],
)
def test_bad_comparator_input_names_the_field(
    sqlite_lab: Lab, body: dict[str, Any], field: str, rule: str
) -> None:
    response = _reduce(sqlite_lab, {"method": "comparator", **body})
    assert response.status_code == 422, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    assert {"field": field, "rule": rule} in [
        {"field": e["field"], "rule": e["rule"]} for e in response.json()["errors"]
    ], response.json()["errors"]


def test_calibration_fields_belong_to_the_comparator(sqlite_lab: Lab) -> None:
    from app.calculations.fiducial_schemas import PAPER_REQUEST

    response = _reduce(sqlite_lab, {**PAPER_REQUEST, "centre_tolerance_um": 25.0})
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"] == "centre_tolerance_um"
    assert response.json()["errors"][0]["rule"] == "comparator_only"
