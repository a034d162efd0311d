"""POST /api/v1/reductions/fiducial, as spec/api.md promises it to other lab systems."""

from __future__ import annotations

from typing import Any

import pytest

from app.auth.roles import Role
from app.calculations.fiducial_schemas import PAPER_REQUEST
from tests.api.conftest import Lab, make_lab
from tests.conftest import DatabaseUnderTest

REQUIRED_FIELDS = {
    "theta_rad",
    "theta_arcsec",
    "first_quadrant_dms",
    "expanded_uncertainty_arcsec",
    "coverage_factor",
    "verdict",
    "controls",
    "sets",
    "rotation_offset_arcmin",
    "warnings",
}


def _reduce(lab: Lab, body: Any) -> Any:
    return lab.post("/api/v1/reductions/fiducial", body, role=Role.VIEWER)


def test_the_papers_two_sets(sqlite_lab: Lab) -> None:
    response = _reduce(sqlite_lab, PAPER_REQUEST)
    assert response.status_code == 200
    body = response.json()
    assert body.keys() >= REQUIRED_FIELDS
    assert round(body["theta_arcsec"], 1) == 6.2
    assert round(body["theta_rad"] * 1e6, 1) == 30.1
    assert body["first_quadrant_dms"] == "89° 59′ 53.8″"
    assert body["verdict"] == "pass"
    assert body["coverage_factor"] == 2.0
    assert [round(c["theta_arcsec"], 1) for c in body["controls"]] == [-1.0]
    assert body["controls"][0]["orientation"] == "N"


def test_near_far_pairs_and_mm_readings(sqlite_lab: Lab) -> None:
    k = 0.0454
    body = {
        "s_mm": 226.0,
        "division_mm": k,
        "sets": [
            {
                "orientation": "W",
                "unit": "div",
                "readings": {
                    "N": {"near": 12.1, "far": 16.7},
                    "W": {"near": 8.05, "far": 12.65},
                    "S": {"near": 3.75, "far": 8.35},
                    "E": {"near": 8.1, "far": 12.7},
                },
            },
            {
                "orientation": "E",
                "unit": "mm",
                "readings": {"N": 14.4 * k, "W": 10.35 * k, "S": 6.05 * k, "E": 10.4 * k},
            },
        ],
    }
    result = _reduce(sqlite_lab, body).json()
    assert [round(s["theta_arcsec"], 1) for s in result["sets"]] == [6.2, 6.2]
    assert result["sets"][0]["dot_diameters_mm"][0] == pytest.approx(4.6 * k)


def test_comparator_and_master(sqlite_lab: Lab) -> None:
    comparator = _reduce(
        sqlite_lab,
        {
            "method": "comparator",
            "coordinates_mm": {"N": [113, 0], "W": [0, 113], "S": [-113, 0], "E": [0, -113]},
        },
    )
    assert comparator.status_code == 200, comparator.text
    assert abs(comparator.json()["theta_arcsec"]) < 1e-9
    master = _reduce(
        sqlite_lab,
        {**PAPER_REQUEST, "method": "right_angle_master", "sets": [PAPER_REQUEST["sets"][1]]},
    )
    assert master.status_code == 200
    assert round(master.json()["theta_arcsec"], 1) == 12.4


@pytest.mark.parametrize(
    ("body", "field", "rule"),
    [
        ({**PAPER_REQUEST, "division_mm": -0.0454}, "division_mm", "greater_than_equal"),
        ({**PAPER_REQUEST, "division_mm": None}, "division_mm", "required"),
        (
            {**PAPER_REQUEST, "sets": [{**PAPER_REQUEST["sets"][1], "orientation": "X"}]},
            "sets[0].orientation",
            "enum",
        ),
        (
            {**PAPER_REQUEST, "sets": [{"orientation": "W", "readings": {"N": 1, "W": 1, "S": 1}}]},
            "sets[0].readings.E",
            "missing",
        ),
        (
            {**PAPER_REQUEST, "sets": [{**PAPER_REQUEST["sets"][1], "unit": "mm"}]},
            "sets[0].readings.N",
            "within_micrometer_range",
        ),
        ({**PAPER_REQUEST, "sets": []}, "sets", "required"),
        ({**PAPER_REQUEST, "s_mm": None}, "s_mm", "required"),
        ({**PAPER_REQUEST, "s_ac_mm": 226.0}, "s_bd_mm", "both_diagonals"),
        ({"method": "comparator"}, "coordinates_mm", "required"),
        ({**PAPER_REQUEST, "surprise": 1}, "surprise", "extra_forbidden"),
    ],
)
def test_bad_input_names_the_field_and_the_rule(
    sqlite_lab: Lab, body: dict[str, Any], field: str, rule: str
) -> None:
    response = _reduce(sqlite_lab, body)
    assert response.status_code == 422, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    problem = response.json()
    assert {"type", "title", "status", "detail", "errors"} <= problem.keys()
    assert {"field": field, "rule": rule} in [
        {"field": e["field"], "rule": e["rule"]} for e in problem["errors"]
    ], problem["errors"]


@pytest.mark.parametrize("literal", [b"NaN", b"Infinity", b"-Infinity"])
def test_non_finite_numbers_are_refused(sqlite_lab: Lab, literal: bytes) -> None:
    raw = b'{"s_mm": ' + literal + b', "division_mm": 0.0454, "sets": []}'
    response = sqlite_lab.client.post(
        "/api/v1/reductions/fiducial",
        content=raw,
        headers={**sqlite_lab.auth(Role.VIEWER), "content-type": "application/json"},
    )
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"] == "s_mm"
    assert response.json()["errors"][0]["rule"] == "finite_number"


def test_a_setting_opens_the_reductions(sqlite_database: DatabaseUnderTest) -> None:
    for lab in make_lab(sqlite_database, open_reductions=True):
        assert lab.client.post("/api/v1/reductions/fiducial", json=PAPER_REQUEST).status_code == 200


def test_openapi_carries_the_papers_sets_as_examples(sqlite_lab: Lab) -> None:
    spec = sqlite_lab.client.get("/openapi.json").json()
    schemas = spec["components"]["schemas"]
    examples = schemas["FiducialReductionRequest"]["examples"]
    assert examples[0]["sets"][1]["readings"] == {"N": 14.4, "W": 10.35, "S": 6.05, "E": 10.4}
    assert schemas["ReadingSetCreate"]["examples"][0]["orientation"] == "N"
