"""The fiducial calibration's records through their forms: a camera's numbering of its
marks, a specification's corner and centre limits, a comparator's own calibration."""

from __future__ import annotations

import datetime as dt
import re

from tests.api.conftest import Lab
from tests.pages.conftest import Browser
from tests.pages.test_record_pages import CAMERA_FORM

NUMBERS = {"mark_number_1": "N", "mark_number_2": "W", "mark_number_3": "S", "mark_number_4": "E"}


def test_the_camera_form_takes_the_makers_numbers(page_lab: Lab, technician: Browser) -> None:
    form = technician.get("/cameras/new").text
    assert 'name="mark_number_8"' in form and "The maker&#39;s numbers of the marks" in form
    created = technician.post("/cameras", {**CAMERA_FORM, **NUMBERS})
    assert created.status_code == 303, created.text
    detail = technician.get(created.headers["location"]).text
    assert "1 = N, 2 = W, 3 = S, 4 = E" in detail
    camera_id = int(re.findall(r"/cameras/(\d+)", created.headers["location"])[0])
    edit = technician.get(f"/cameras/{camera_id}/edit").text
    assert re.search(r'name="mark_number_3".*?<option value="S" selected>', edit, re.S)

    wrong = technician.post(
        f"/cameras/{camera_id}", {**CAMERA_FORM, **NUMBERS, "mark_number_5": "NW"}
    )
    assert wrong.status_code == 422
    assert re.search(r'id="err-fiducial_numbering">[^<]*has no mark NW', wrong.text)
    # Nothing was stored: the camera keeps its numbering.
    assert "1 = N, 2 = W, 3 = S, 4 = E" in technician.get(f"/cameras/{camera_id}").text


def test_the_specification_form_takes_the_fiducial_limits(page_lab: Lab, admin: Browser) -> None:
    created = admin.post(
        "/specifications",
        {
            "name": "USGS, ±30″ and 25 µm",
            "tolerance_arcsec": "30",
            "corner_tolerance_arcsec": "30",
            "centre_tolerance_um": "25",
            "decision_rule": "simple",
        },
    )
    assert created.status_code == 303, created.text
    listing = admin.get("/specifications").text
    assert "corners ±30.0″" in listing and "centre ≤ 25.0 µm" in listing
    bad = admin.post(
        "/specifications", {"name": "z", "tolerance_arcsec": "30", "centre_tolerance_um": "-2"}
    )
    assert bad.status_code == 422
    assert re.search(r'id="err-centre_tolerance_um">Must be greater than 0', bad.text)


def test_the_comparator_form_takes_its_calibration(page_lab: Lab, admin: Browser) -> None:
    today = dt.date.today()
    form = {
        "kind": "comparator",
        "name": "Comparator C7",
        "serial": "C7",
        "certificate_number": "CAL-C7",
        "calibrated_on": (today - dt.timedelta(days=10)).isoformat(),
        "due_on": (today + dt.timedelta(days=300)).isoformat(),
        "coordinate_u_mm": "0.001",
        "scale_error_ppm": "12",
    }
    unpaired = admin.post("/instruments", form)
    assert unpaired.status_code == 422
    assert re.search(r'id="err-scale_error_u_ppm">State the uncertainty', unpaired.text)
    created = admin.post("/instruments", {**form, "scale_error_u_ppm": "1.5"})
    assert created.status_code == 303, created.text
    page = admin.get(created.headers["location"]).text
    assert "Scale error m (ppm)" in page and "12.0" in page and "1.5" in page


PRINCIPAL_POINT = {
    "principal_point_x_mm": "0.002",
    "principal_point_y_mm": "-0.003",
    "principal_point_u_mm": "0.001",
    "principal_point_source": "USGS report OSL/3119",
}


def test_the_camera_form_takes_the_principal_point(page_lab: Lab, technician: Browser) -> None:
    form = technician.get("/cameras/new").text
    assert 'name="principal_point_source"' in form and "Calibrated principal point" in form
    half = {k: v for k, v in PRINCIPAL_POINT.items() if k != "principal_point_u_mm"}
    refused = technician.post("/cameras", {**CAMERA_FORM, **half})
    assert refused.status_code == 422
    assert re.search(r'id="err-principal_point_u_mm">[^<]*or not at all', refused.text)
    created = technician.post("/cameras", {**CAMERA_FORM, **PRINCIPAL_POINT})
    assert created.status_code == 303, created.text
    detail = technician.get(created.headers["location"]).text
    assert "x_p = 0.0020 mm, y_p = −0.0030 mm, u = 0.0010 mm; from USGS report OSL/3119" in detail
    camera_id = int(re.findall(r"/cameras/(\d+)", created.headers["location"])[0])
    cleared = technician.post(f"/cameras/{camera_id}", CAMERA_FORM)
    assert cleared.status_code == 303
    assert "not stated" in technician.get(f"/cameras/{camera_id}").text
