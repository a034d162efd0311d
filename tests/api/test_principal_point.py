"""A camera's calibrated principal point: stated with its uncertainty and source (all
four fields or none, bounded, audited), used by its comparator sessions for the centre
offset (its uncertainty in quadrature), and stated on the certificate with its source;
a camera without one gets a certificate that says so."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from app.auth.roles import Role
from app.certificates.content.fiducial import NOT_STATED
from tests.api.conftest import Lab
from tests.api.test_comparator_sessions import MIDSIDE_CENTRE, _csv, _session
from tests.certificates.conftest import approve, customer, pdf_text

POINT = {
    "principal_point_x_mm": 0.002,
    "principal_point_y_mm": -0.003,
    "principal_point_u_mm": 0.004,
    "principal_point_source": "USGS report OSL/3119, 2024-03-04",
}


def _problem_fields(response: Any) -> dict[str, str]:
    assert response.status_code == 422, response.text
    return {e["field"]: e["rule"] for e in response.json()["errors"]}


@pytest.mark.parametrize(
    ("given", "field", "rule"),
    [
        ({"principal_point_x_mm": 0.002}, "principal_point_y_mm", "principal_point_complete"),
        (
            {k: v for k, v in POINT.items() if k != "principal_point_source"},
            "principal_point_source",
            "principal_point_complete",
        ),
        ({**POINT, "principal_point_x_mm": 1500.0}, "principal_point_x_mm", "less_than_equal"),
        ({**POINT, "principal_point_u_mm": 1.0}, "principal_point_u_mm", "less_than"),
        ({**POINT, "principal_point_u_mm": -0.001}, "principal_point_u_mm", "greater_than_equal"),
        ({**POINT, "principal_point_source": ""}, "principal_point_source", "string_too_short"),
    ],
)
def test_a_principal_point_is_whole_and_bounded(
    lab: Lab, given: dict[str, Any], field: str, rule: str
) -> None:
    response = lab.post("/api/v1/cameras", _camera_json(given))
    assert _problem_fields(response).get(field) == rule


def _camera_json(extra: dict[str, Any]) -> dict[str, Any]:
    return {
        "make": "Wild",
        "model": "RC8",
        "serial": "RC8-PP",
        "format_width_mm": 230.0,
        "format_height_mm": 230.0,
        "fiducial_distance_mm": 226.0,
        **extra,
    }


def test_the_principal_point_is_stated_changed_and_audited(lab: Lab) -> None:
    camera = lab.camera(**POINT)
    assert {k: camera[k] for k in POINT} == POINT
    half = lab.patch(f"/api/v1/cameras/{camera['id']}", {"principal_point_source": None})
    assert _problem_fields(half) == {"principal_point_source": "principal_point_complete"}
    moved = lab.patch(f"/api/v1/cameras/{camera['id']}", {"principal_point_x_mm": 0.001})
    assert moved.status_code == 200, moved.text
    events = lab.get(
        "/api/v1/audit-events", params={"entity_type": "camera_body", "entity_id": camera["id"]}
    ).json()["items"]
    change = next(e for e in events if e["action"] == "update")
    assert change["before"]["principal_point_x_mm"] == 0.002
    assert change["after"]["principal_point_x_mm"] == 0.001
    cleared = lab.patch(f"/api/v1/cameras/{camera['id']}", {k: None for k in POINT})
    assert cleared.status_code == 200 and cleared.json()["principal_point_x_mm"] is None


def _certified(lab: Lab, **camera_fields: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    session = _session(lab, customer_id=customer(lab)["id"], **camera_fields)
    imported = lab.client.post(
        f"/api/v1/sessions/{session['id']}/reading-sets/csv",
        files={"file": ("plate.csv", _csv((0, 90, 180, 270)), "text/csv")},
        headers=lab.auth(Role.TECHNICIAN),
    )
    assert imported.status_code == 201, imported.text
    stored = lab.post(f"/api/v1/sessions/{session['id']}/submit", {})
    assert stored.status_code == 200, stored.text
    return stored.json(), approve(lab, session["id"])


def test_a_session_uses_the_cameras_principal_point(lab: Lab, tmp_path: Path) -> None:
    stored, certificate = _certified(lab, **POINT)
    detail, inputs = stored["detail"], stored["inputs"]
    p = (POINT["principal_point_x_mm"], POINT["principal_point_y_mm"])
    assert inputs["principal_point_mm"] == list(p)
    assert inputs["principal_point_u_mm"] == POINT["principal_point_u_mm"]
    assert inputs["principal_point_source"] == POINT["principal_point_source"]
    assert detail["principal_point_stated"] is True
    assert detail["centre_offset_um"] == pytest.approx(
        [(MIDSIDE_CENTRE[i] - p[i]) * 1000 for i in (0, 1)], abs=1e-4
    )
    # u_p = 4 µm per coordinate, in quadrature with the rest: U ≥ 2·4 µm.
    assert detail["centre_offset_expanded_u_um"] > 2 * 4.0

    number = certificate["number"]
    text = " ".join(
        pdf_text(lab.get(f"/api/v1/certificates/{number}/pdf").content, tmp_path).split()
    )
    assert (
        "calibrated principal point x_p = +0.0020 mm, y_p = −0.0030 mm (standard uncertainty "
        "0.0040 mm per coordinate; from USGS report OSL/3119, 2024-03-04)"
    ) in text
    assert "offset from the principal point Δx" in text
    assert NOT_STATED not in text
    rows = lab.get(f"/api/v1/certificates/{number}/csv").text.splitlines()
    point = next(r for r in rows if ",principal_point," in r)
    assert "USGS report OSL/3119" in point and ",0.002,-0.003,,mm,0.008," in point
    xml = lab.get(f"/api/v1/certificates/{number}/xml").text
    assert "calibrated principal point, x_p" in xml and "USGS report OSL/3119" in xml


def test_without_a_principal_point_the_certificate_says_so(lab: Lab, tmp_path: Path) -> None:
    stored, certificate = _certified(lab)
    assert stored["detail"]["principal_point_stated"] is False
    assert "principal_point_mm" not in stored["inputs"]
    number = certificate["number"]
    text = " ".join(
        pdf_text(lab.get(f"/api/v1/certificates/{number}/pdf").content, tmp_path).split()
    )
    assert NOT_STATED in text and "offset from (0, 0) Δx" in text
    assert "calibrated principal point x_p" not in text
    rows = lab.get(f"/api/v1/certificates/{number}/csv").text.splitlines()
    assert any(",principal_point,not stated," in r for r in rows)
    assert NOT_STATED in lab.get(f"/api/v1/certificates/{number}/xml").text


def test_the_stateless_endpoint_takes_a_source_only_with_a_point(lab: Lab) -> None:
    worked = {
        "N": [112.006, 0.021],
        "W": [-0.021, 112.031],
        "S": [-111.994, -0.009],
        "E": [0.018, -111.987],
    }
    base = {"method": "comparator", "coordinates_mm": worked}
    alone = lab.post("/api/v1/reductions/fiducial", {**base, "principal_point_source": "report"})
    assert _problem_fields(alone) == {"principal_point_source": "with_principal_point"}
    stated = lab.post(
        "/api/v1/reductions/fiducial",
        {
            **base,
            "principal_point_mm": [0.0, 0.0],
            "principal_point_u_mm": 0.001,
            "principal_point_source": "report",
        },
    ).json()
    assert stated["principal_point_stated"] is True and stated["principal_point_source"] == "report"
    assert math.isclose(stated["centre_offset_radial_um"], 6.2, abs_tol=0.05)
