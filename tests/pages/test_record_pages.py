"""Cameras, instruments, specifications and the dashboard through their forms."""

from __future__ import annotations

import datetime as dt
import re

from app.auth.roles import Role
from tests.api.conftest import Lab
from tests.pages.conftest import Browser, sign_in

CAMERA_FORM = {
    "make": "Zeiss",
    "model": "RMK A 15/23",
    "serial": "RMK-77",
    "format_width_mm": "230",
    "format_height_mm": "230",
    "fiducial_layout": "side",
    "fiducial_distance_mm": "226.0",
}


def test_every_page_answers_for_a_viewer(page_lab: Lab, viewer: Browser) -> None:
    camera = page_lab.camera()
    instrument = page_lab.microscope()
    session = page_lab.session(camera=camera, instrument=instrument)
    for path in (
        "/",
        "/cameras",
        f"/cameras/{camera['id']}",
        "/instruments",
        f"/instruments/{instrument['id']}",
        "/specifications",
        "/sessions",
        f"/sessions/{session['id']}",
        f"/sessions/{session['id']}/result",
    ):
        response = viewer.get(path)
        assert response.status_code == 200, path
        assert response.headers["vary"] == "HX-Request"


def test_a_viewer_is_not_offered_forms_and_cannot_post(page_lab: Lab, viewer: Browser) -> None:
    assert "Register a camera body" not in viewer.get("/cameras").text
    assert viewer.get("/cameras/new").status_code == 403
    assert viewer.post("/cameras", CAMERA_FORM).status_code == 403
    assert viewer.get("/sessions/new").status_code == 403


def test_signed_out_pages_send_to_sign_in(page_lab: Lab) -> None:
    response = page_lab.client.get(
        "/sessions", headers={"Accept": "text/html"}, follow_redirects=False
    )
    assert response.status_code == 303
    assert response.headers["location"] == "/login?next=/sessions"


def test_a_post_without_the_csrf_token_is_refused(page_lab: Lab, technician: Browser) -> None:
    response = technician.client.post(
        "/cameras", data=CAMERA_FORM, headers={"Accept": "text/html"}, follow_redirects=False
    )
    assert response.status_code == 403


def test_register_search_and_edit_a_camera(page_lab: Lab, technician: Browser) -> None:
    response = technician.post("/cameras", CAMERA_FORM)
    assert response.status_code == 303
    detail = technician.get(response.headers["location"])
    assert "RMK A 15/23" in detail.text and "Saved." in detail.text
    camera_id = int(re.findall(r"/cameras/(\d+)", response.headers["location"])[0])

    found = technician.client.get("/cameras?q=RMK", headers={"HX-Request": "true"})
    assert found.text.lstrip().startswith('<div id="camera-results"')
    assert "RMK-77" in found.text
    assert "RMK-77" not in technician.client.get("/cameras?q=XYZ").text

    edit = technician.post(
        f"/cameras/{camera_id}", {**CAMERA_FORM, "s_ac_mm": "226.1", "s_bd_mm": "225.9"}
    )
    assert edit.status_code == 303
    assert "226.100 / 225.900 mm" in technician.get(f"/cameras/{camera_id}").text


def test_camera_form_errors_are_next_to_their_fields(page_lab: Lab, technician: Browser) -> None:
    response = technician.post(
        "/cameras", {**CAMERA_FORM, "fiducial_distance_mm": "abc", "make": ""}
    )
    assert response.status_code == 422
    assert re.search(r'id="err-fiducial_distance_mm">Enter a number', response.text)
    assert re.search(r'id="err-make">This is required', response.text)
    # What was typed stays in the form.
    assert 'value="RMK-77"' in response.text


def test_a_duplicate_serial_is_said_plainly(page_lab: Lab, technician: Browser) -> None:
    assert technician.post("/cameras", CAMERA_FORM).status_code == 303
    again = technician.post("/cameras", CAMERA_FORM)
    assert again.status_code == 422
    assert re.search(
        r'id="err-serial">A camera body with serial .{1,6}RMK-77.{1,6} is already', again.text
    )


def test_instruments_forms_are_for_the_admin(
    page_lab: Lab, admin: Browser, technician: Browser
) -> None:
    today = dt.date.today()
    form = {
        "kind": "comparator",
        "name": "Comparator C1",
        "serial": "C1",
        "certificate_number": "CAL-C1",
        "calibrated_on": (today - dt.timedelta(days=10)).isoformat(),
        "due_on": (today + dt.timedelta(days=10)).isoformat(),
    }
    assert technician.post("/instruments", {**form, "coordinate_u_mm": "0.001"}).status_code == 403
    missing = admin.post("/instruments", form)
    assert missing.status_code == 422
    assert re.search(r'id="err-coordinate_u_mm">A coordinate comparator needs this', missing.text)
    created = admin.post("/instruments", {**form, "coordinate_u_mm": "0.001"})
    assert created.status_code == 303
    instrument_id = int(re.findall(r"/instruments/(\d+)", created.headers["location"])[0])
    # Due within 30 days: the dashboard lists it, marked as due soon.
    dashboard = technician.get("/")
    assert "Comparator C1" in dashboard.text and "Calibration due soon" in dashboard.text

    edit = admin.post(
        f"/instruments/{instrument_id}",
        {**form, "name": "Comparator C1b", "coordinate_u_mm": "0.002"},
    )
    assert edit.status_code == 303
    page = admin.get(f"/instruments/{instrument_id}")
    assert "Comparator C1b" in page.text and "withdrawn from use" in page.text  # unticked


def test_specifications_forms(page_lab: Lab, admin: Browser) -> None:
    created = admin.post(
        "/specifications",
        {"name": "NBS 1938, ±30″", "tolerance_arcsec": "30", "decision_rule": "guard_band"},
    )
    assert created.status_code == 303
    listing = admin.get("/specifications")
    assert "NBS 1938, ±30″" in listing.text and "±30.0″" in listing.text
    bad = admin.post("/specifications", {"name": "x", "tolerance_arcsec": "0"})
    assert bad.status_code == 422
    assert re.search(r'id="err-tolerance_arcsec">Must be greater than 0', bad.text)


def test_dashboard_lists_my_open_sessions_and_those_waiting(page_lab: Lab) -> None:
    session = page_lab.session()
    tech = sign_in(page_lab, Role.TECHNICIAN)
    reviewer = sign_in(page_lab, Role.REVIEWER)
    assert session["reference"] in tech.get("/").text
    assert session["reference"] not in reviewer.get("/").text
