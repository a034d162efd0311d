"""The fiducial calibration's records through the API: a camera's numbering of its marks,
a specification's corner and centre limits, a comparator's own calibration; each audited."""

from __future__ import annotations

import datetime as dt
from typing import Any

from app.auth.roles import Role
from tests.api.conftest import Lab

EIGHT = {"1": "NW", "2": "N", "3": "NE", "4": "E", "5": "SE", "6": "S", "7": "SW", "8": "W"}


def _comparator(lab: Lab, **overrides: Any) -> Any:
    today = dt.date.today()
    body = {
        "kind": "comparator",
        "name": "Comparator C1",
        "serial": "C1",
        "certificate_number": "CAL-C1-2026",
        "calibrated_on": (today - dt.timedelta(days=30)).isoformat(),
        "due_on": (today + dt.timedelta(days=300)).isoformat(),
        "coordinate_u_mm": 0.001,
        **overrides,
    }
    return lab.post("/api/v1/instruments", body, role=Role.ADMIN)


def _trail(lab: Lab, entity_type: str, entity_id: int) -> list[dict[str, Any]]:
    return list(
        lab.get(
            "/api/v1/audit-events",
            params={"entity_type": entity_type, "entity_id": str(entity_id)},
        ).json()["items"]
    )


def test_a_camera_maps_its_numbers_to_the_names(lab: Lab) -> None:
    camera = lab.camera(fiducial_layout="side_and_corner", fiducial_numbering=EIGHT)
    assert camera["fiducial_numbering"] == {str(k): v for k, v in EIGHT.items()}
    again = lab.get(f"/api/v1/cameras/{camera['id']}").json()
    assert again["fiducial_numbering"]["2"] == "N" and again["fiducial_numbering"]["1"] == "NW"

    swapped = {**EIGHT, "2": "S", "6": "N"}
    changed = lab.patch(f"/api/v1/cameras/{camera['id']}", {"fiducial_numbering": swapped})
    assert changed.status_code == 200, changed.text
    update, create = _trail(lab, "camera_body", camera["id"])
    assert update["before"]["fiducial_numbering"]["2"] == "N"
    assert update["after"]["fiducial_numbering"]["2"] == "S"
    assert create["after"]["fiducial_numbering"]["6"] == "S"


def test_a_numbering_must_fit_the_layout(lab: Lab) -> None:
    side = {"1": "N", "2": "W", "3": "S", "4": "E"}
    for layout, numbering, words in (
        ("side", EIGHT, "has no mark NE, NW, SE, SW"),
        ("side", {**side, "4": "N"}, "mark N has more than one number"),
        ("side_and_corner", side, "NW, SW, SE, NE have none"),
    ):
        response = lab.post(
            "/api/v1/cameras",
            {**_camera_body(), "fiducial_layout": layout, "fiducial_numbering": numbering},
        )
        assert response.status_code == 422, response.text
        error = response.json()["errors"][0]
        assert error["field"] == "fiducial_numbering" and error["rule"] == "fits_layout"
        assert words in error["message"]
    for numbering, field in (
        ({"9": "N"}, "fiducial_numbering.9.[key]"),
        ({"1": "X"}, "fiducial_numbering.1"),
    ):
        response = lab.post("/api/v1/cameras", {**_camera_body(), "fiducial_numbering": numbering})
        assert response.status_code == 422
        assert response.json()["errors"][0]["field"].startswith("fiducial_numbering"), field
    camera = lab.camera(fiducial_numbering=side)
    # Changing the layout alone leaves a numbering that no longer fits: refused.
    response = lab.patch(f"/api/v1/cameras/{camera['id']}", {"fiducial_layout": "corner"})
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"] == "fiducial_numbering"
    cleared = lab.patch(
        f"/api/v1/cameras/{camera['id']}", {"fiducial_layout": "corner", "fiducial_numbering": None}
    )
    assert cleared.status_code == 200 and cleared.json()["fiducial_numbering"] is None


def _camera_body() -> dict[str, Any]:
    return {
        "make": "Zeiss",
        "model": "RMK A 15/23",
        "serial": "RMK-9",
        "format_width_mm": 230.0,
        "format_height_mm": 230.0,
        "fiducial_distance_mm": 226.0,
    }


def test_a_specification_carries_corner_and_centre_limits(lab: Lab) -> None:
    body = {
        "name": "USGS mapping camera",
        "tolerance_arcsec": 30.0,
        "corner_tolerance_arcsec": 30.0,
        "centre_tolerance_um": 25.0,
    }
    created = lab.post("/api/v1/specifications", body, role=Role.ADMIN)
    assert created.status_code == 201, created.text
    spec = created.json()
    assert spec["corner_tolerance_arcsec"] == 30.0 and spec["centre_tolerance_um"] == 25.0
    assert lab.post("/api/v1/specifications", {**body, "name": "x"}).status_code == 403
    bad = lab.post(
        "/api/v1/specifications", {**body, "name": "y", "centre_tolerance_um": 0}, role=Role.ADMIN
    )
    assert bad.status_code == 422 and bad.json()["errors"][0]["field"] == "centre_tolerance_um"
    patched = lab.client.patch(
        f"/api/v1/specifications/{spec['id']}",
        json={"centre_tolerance_um": 20.0},
        headers=lab.auth(Role.ADMIN),
    )
    assert patched.status_code == 200 and patched.json()["centre_tolerance_um"] == 20.0
    update = _trail(lab, "specification", spec["id"])[0]
    assert update["before"] == {"centre_tolerance_um": 25.0}
    assert update["after"] == {"centre_tolerance_um": 20.0}
    # The specifications seeded before have neither limit.
    seeded = lab.get(f"/api/v1/specifications/{lab.specification_id()}").json()
    assert seeded["corner_tolerance_arcsec"] is None and seeded["centre_tolerance_um"] is None


def test_a_comparator_states_its_own_calibration(lab: Lab) -> None:
    created = _comparator(
        lab,
        scale_error_ppm=12.0,
        scale_error_u_ppm=1.5,
        squareness_arcsec=-3.0,
        squareness_u_arcsec=0.4,
    )
    assert created.status_code == 201, created.text
    comparator = created.json()
    assert (comparator["scale_error_ppm"], comparator["squareness_u_arcsec"]) == (12.0, 0.4)
    unpaired = _comparator(lab, serial="C2", squareness_arcsec=2.0)
    assert unpaired.status_code == 422
    assert "squareness_arcsec needs its standard uncertainty" in unpaired.text
    response = lab.client.patch(
        f"/api/v1/instruments/{comparator['id']}",
        json={"squareness_u_arcsec": None},
        headers=lab.auth(Role.ADMIN),
    )
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"] == "squareness_u_arcsec"
    response = lab.client.patch(
        f"/api/v1/instruments/{comparator['id']}",
        json={"scale_error_ppm": 10.0},
        headers=lab.auth(Role.ADMIN),
    )
    assert response.status_code == 200
    update = _trail(lab, "instrument", comparator["id"])[0]
    assert update["before"] == {"scale_error_ppm": 12.0} and update["after"] == {
        "scale_error_ppm": 10.0
    }
    far = _comparator(lab, serial="C3", scale_error_ppm=20_000, scale_error_u_ppm=1)
    assert far.status_code == 422 and far.json()["errors"][0]["field"] == "scale_error_ppm"
