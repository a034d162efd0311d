"""A comparator session in the browser without JavaScript: eight marks typed beside the
drawing of the camera's marks and numbers, and a comparator's CSV file imported."""

from __future__ import annotations

import datetime as dt
import re
from typing import Any

from app.auth.roles import Role
from tests.api.conftest import Lab
from tests.api.test_comparator_sessions import NUMBERING, _csv, _readings
from tests.pages.conftest import Browser


def _session(page_lab: Lab, technician: Browser) -> int:
    today = dt.date.today()
    comparator = page_lab.post(
        "/api/v1/instruments",
        {
            "kind": "comparator",
            "name": "Comparator K2",
            "serial": "K2",
            "certificate_number": "CAL-K2",
            "calibrated_on": (today - dt.timedelta(days=5)).isoformat(),
            "due_on": (today + dt.timedelta(days=300)).isoformat(),
            "coordinate_u_mm": 0.0005,
        },
        role=Role.ADMIN,
    ).json()
    camera = page_lab.camera(fiducial_layout="side_and_corner", fiducial_numbering=NUMBERING)
    created = technician.post(
        "/sessions",
        {
            "camera_id": str(camera["id"]),
            "method": "comparator",
            "instrument_id": str(comparator["id"]),
            "specification_id": str(page_lab.specification_id()),
        },
    )
    assert created.status_code == 303, created.text
    return int(created.headers["location"].rsplit("/", 1)[1])


def _typed(turn: int) -> dict[str, Any]:
    fields: dict[str, Any] = {"kind": "coordinates", "position_deg": str(turn)}
    for mark, (x, y) in _readings(turn).items():
        fields[f"x_{mark}"], fields[f"y_{mark}"] = f"{x:.10f}", f"{y:.10f}"
    return fields


def test_eight_marks_typed_in_two_plate_positions(page_lab: Lab, technician: Browser) -> None:
    session_id = _session(page_lab, technician)
    form = technician.get(f"/sessions/{session_id}/sets/new?kind=coordinates").text
    # The drawing and the fields name each mark with the maker's number.
    assert "Expected layout of the marks" in form and "NW (1)" in form and "N (2)" in form
    assert 'name="x_SE"' in form and 'name="position_deg"' in form
    half = {k: v for k, v in _typed(0).items() if not k.endswith("_NE")}
    refused = technician.post(f"/sessions/{session_id}/sets", half)
    assert refused.status_code == 422
    assert re.search(r'id="err-x_NE">Enter the coordinates of NE', refused.text)
    assert technician.post(f"/sessions/{session_id}/sets", _typed(0)).status_code == 303
    second = technician.get(f"/sessions/{session_id}/sets/new?kind=coordinates").text
    assert re.search(r'<option value="90" selected>', second)  # the next quarter turn
    assert technician.post(f"/sessions/{session_id}/sets", _typed(90)).status_code == 303
    assert technician.post(f"/sessions/{session_id}/submit", {}).status_code == 303
    result = page_lab.get(f"/api/v1/sessions/{session_id}/result").json()
    assert round(result["detail"]["corner_theta_arcsec"], 6) == -14.0
    assert [s["position_deg"] for s in result["detail"]["coordinate_sets"]] == [0, 90]


def test_a_comparator_file_imported_through_the_form(page_lab: Lab, technician: Browser) -> None:
    session_id = _session(page_lab, technician)
    page = technician.get(f"/sessions/{session_id}/sets/import")
    assert page.status_code == 200 and 'enctype="multipart/form-data"' in page.text
    bad = _csv((0,)).replace(b"\n2,", b"\n2,twelve-", 1)
    refused = technician.client.post(
        f"/sessions/{session_id}/sets/import",
        data={"csrf_token": technician.csrf, "position_deg": "0"},
        files={"file": ("plate.csv", bad, "text/csv")},
    )
    assert refused.status_code == 422
    assert "nothing was stored" in refused.text
    assert re.search(r"line \d+, column 2 \(x\): &#39;twelve-", refused.text)
    assert page_lab.get(f"/api/v1/sessions/{session_id}/reading-sets").json() == []
    imported = technician.client.post(
        f"/sessions/{session_id}/sets/import",
        data={"csrf_token": technician.csrf, "position_deg": "0"},
        files={"file": ("plate.csv", _csv((0, 180)), "text/csv")},
        follow_redirects=False,
    )
    assert imported.status_code == 303, imported.text
    assert "Imported from the file: sets 1, 2." in technician.get(imported.headers["location"]).text
