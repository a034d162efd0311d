"""Numbers that are finite but no instrument gives are refused before the reduction, a
result that is not finite is refused after it, and a likely slip of unit is warned of —
on the stateless endpoints, on stored sessions, and for any input in range (property
tests): never a 500, never a certificate of "0.0″ ± 0.0″"."""

from __future__ import annotations

import datetime as dt
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sqlalchemy import update

from app.auth.roles import Role
from app.calculations.fiducial_schemas import PAPER_REQUEST
from app.calculations.horizon_schemas import T4_REQUEST
from app.cameras.models import CameraBody
from app.reductions import limits
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING, Lab

FIDUCIAL = "/api/v1/reductions/fiducial"
HORIZON = "/api/v1/reductions/horizon"
SQUARE = {"N": [113.0, 0.0], "W": [0.0, 113.0], "S": [-113.0, 0.0], "E": [0.0, -113.0]}


def _scaled(scale: float) -> dict[str, list[float]]:
    return {mark: [x / 113.0 * scale, y / 113.0 * scale] for mark, (x, y) in SQUARE.items()}


def _fields(response: Any) -> set[str]:
    return {e["field"] for e in response.json()["errors"]}


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"method": "comparator", "coordinates_mm": _scaled(1e308)}, "coordinates_mm.N[0]"),
        ({"method": "comparator", "coordinates_mm": _scaled(1e200)}, "coordinates_mm.N[0]"),
        ({"method": "comparator", "coordinates_mm": _scaled(113_000.0)}, "coordinates_mm.N[0]"),
        ({**PAPER_REQUEST, "s_mm": 1e-300}, "s_mm"),
        ({**PAPER_REQUEST, "s_mm": 1e300}, "s_mm"),
        ({**PAPER_REQUEST, "division_mm": 1e-300}, "division_mm"),
        (
            {**PAPER_REQUEST, "sets": [{**PAPER_CONTROL, "readings": {**SQUARE, "N": 1e308}}]},
            "sets[0].readings.N",
        ),
    ],
)
def test_fiducial_inputs_out_of_range_are_refused(
    lab: Lab, body: dict[str, Any], field: str
) -> None:
    response = lab.post(FIDUCIAL, body, role=Role.VIEWER)
    assert response.status_code == 422, response.text
    assert field in _fields(response) or any(f.startswith(field) for f in _fields(response))


def _horizon(camera: dict[str, Any] | None = None, **request: Any) -> dict[str, Any]:
    cameras = [{**T4_REQUEST["horizon_cameras"][0], **(camera or {})}]
    return {**T4_REQUEST, "horizon_cameras": cameras, **request}


@pytest.mark.parametrize(
    ("body", "field"),
    [
        (_horizon({"focal_length_mm": 1e-300}), "horizon_cameras[0].focal_length_mm"),
        (_horizon(point_u_mm=1e-300), "point_u_mm"),
        (
            _horizon(
                exposures=[
                    {**T4_REQUEST["exposures"][0], "points_mm": {"forward": [[1e200, 0], [1, 1]]}}
                ]
            ),
            "exposures[0].points_mm.forward[0][0]",
        ),
    ],
)
def test_horizon_inputs_out_of_range_are_refused(
    lab: Lab, body: dict[str, Any], field: str
) -> None:
    response = lab.post(HORIZON, body, role=Role.VIEWER)
    assert response.status_code == 422, response.text
    assert field in _fields(response), response.json()["errors"]


def test_a_likely_unit_slip_is_warned_of_not_refused(lab: Lab) -> None:
    plain = lab.post(FIDUCIAL, {"method": "comparator", "coordinates_mm": SQUARE}, role=Role.VIEWER)
    assert plain.status_code == 200, plain.text
    assert plain.json()["warnings"] == []
    # Marks 0.226 m apart read in metres... as mm: 0.226 "mm" apart, or in cm: 22.6 "mm".
    for scale in (0.113, 450.0):
        response = lab.post(
            FIDUCIAL, {"method": "comparator", "coordinates_mm": _scaled(scale)}, role=Role.VIEWER
        )
        assert response.status_code == 200, response.text
        assert [w["code"] for w in response.json()["warnings"]] == ["coordinates_unit"]


def test_stored_values_out_of_range_answer_422_not_500(lab: Lab) -> None:
    """A camera stored before the ranges were enforced (here: written past the API) makes
    the session's preview and submit say what to correct, instead of failing for good."""
    session = lab.session()
    sid = session["id"]
    for reading_set in (PAPER_CONTROL, PAPER_MEASURING):
        added = lab.post(f"/api/v1/sessions/{sid}/reading-sets", reading_set)
        assert added.status_code == 201, added.text
    with lab.database.transaction() as db:
        db.execute(
            update(CameraBody)
            .where(CameraBody.id == session["camera_id"])
            .values(fiducial_distance_mm=1e-300)
        )
    for path in (f"/api/v1/sessions/{sid}/preview", f"/api/v1/sessions/{sid}/submit"):
        response = lab.post(path, {})
        assert response.status_code == 422, (path, response.text)
        assert "s_mm" in _fields(response)
    assert lab.get(f"/api/v1/sessions/{sid}").status_code == 200
    page = lab.get(f"/sessions/{sid}")
    assert page.status_code == 200
    assert "s_mm" in page.text


def test_sessions_refuse_out_of_range_readings(lab: Lab) -> None:
    today = dt.date.today()
    comparator = lab.post(
        "/api/v1/instruments",
        {
            "kind": "comparator",
            "name": "Comparator C1",
            "serial": "C1",
            "certificate_number": "CAL-C1",
            "calibrated_on": (today - dt.timedelta(days=9)).isoformat(),
            "due_on": (today + dt.timedelta(days=300)).isoformat(),
            "coordinate_u_mm": 0.001,
        },
        role=Role.ADMIN,
    ).json()
    session = lab.session(method="comparator", instrument=comparator)
    response = lab.post(
        f"/api/v1/sessions/{session['id']}/reading-sets", {"coordinates_mm": _scaled(1e200)}
    )
    assert response.status_code == 422, response.text
    camera = lab.post("/api/v1/cameras", {**_camera(), "fiducial_distance_mm": 1e-300})
    assert camera.status_code == 422 and "fiducial_distance_mm" in _fields(camera)


def _camera() -> dict[str, Any]:
    return {
        "make": "Wild",
        "model": "RC8",
        "serial": "RC8-2",
        "format_width_mm": 230.0,
        "format_height_mm": 230.0,
        "fiducial_distance_mm": 226.0,
    }


# Property tests: any finite input within the ranges gives an answer, never a 5xx.

coordinate = st.floats(-limits.MAX_COMPARATOR_MM, limits.MAX_COMPARATOR_MM)
reading = st.floats(-limits.MAX_READING_ABS, limits.MAX_READING_ABS)
distance = st.floats(limits.MIN_FIDUCIAL_DISTANCE_MM, limits.MAX_FIDUCIAL_DISTANCE_MM)
division = st.floats(limits.MIN_DIVISION_MM, limits.MAX_DIVISION_MM)
film = st.floats(-limits.MAX_FILM_MM, limits.MAX_FILM_MM)
PROPERTY = settings(
    max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture], deadline=None
)


def _answered(response: Any) -> None:
    assert response.status_code in (200, 422), response.text
    if response.status_code == 422:
        assert response.json()["errors"], response.text


@PROPERTY
@given(points=st.lists(st.tuples(coordinate, coordinate), min_size=4, max_size=4))
def test_any_comparator_input_in_range_is_answered(sqlite_lab: Lab, points: list[Any]) -> None:
    body = {"method": "comparator", "coordinates_mm": dict(zip("NWSE", points, strict=True))}
    _answered(sqlite_lab.post(FIDUCIAL, body, role=Role.VIEWER))


@PROPERTY
@given(
    values=st.lists(reading, min_size=8, max_size=8),
    s_mm=distance,
    division_mm=division,
    u=st.floats(0, 99),
    unit=st.sampled_from(["div", "mm"]),
)
def test_any_reading_set_in_range_is_answered(
    sqlite_lab: Lab, values: list[float], s_mm: float, division_mm: float, u: float, unit: str
) -> None:
    sets = [
        {"orientation": o, "unit": unit, "readings": dict(zip("NWSE", values[i::2], strict=True))}
        for i, o in enumerate(("N", "W"))
    ]
    body = {**PAPER_REQUEST, "s_mm": s_mm, "division_mm": division_mm, "reading_u_div": u}
    _answered(sqlite_lab.post(FIDUCIAL, {**body, "sets": sets}, role=Role.VIEWER))


@PROPERTY
@given(
    points=st.lists(st.tuples(film, film), min_size=2, max_size=6),
    focal=st.floats(limits.MIN_FOCAL_LENGTH_MM, 999.0),
    point_u=st.floats(limits.MIN_POINT_U_MM, 0.99),
    altitude=st.floats(0.0, 100_000.0),
    mount=st.tuples(st.floats(-360, 360), st.floats(-90, 90), st.floats(-360, 360)),
)
def test_any_horizon_input_in_range_is_answered(
    sqlite_lab: Lab,
    points: list[Any],
    focal: float,
    point_u: float,
    altitude: float,
    mount: tuple[float, float, float],
) -> None:
    camera = {
        "focal_length_mm": focal,
        "mount_deg": dict(zip(("azimuth", "elevation", "roll"), mount, strict=True)),
    }
    exposure = {"id": "1", "altitude_ft": altitude, "points_mm": {"forward": points}}
    body = _horizon(camera, exposures=[exposure], point_u_mm=point_u)
    _answered(sqlite_lab.post(HORIZON, body, role=Role.VIEWER))
