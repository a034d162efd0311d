"""The calibration intervals through the camera and specification forms: bounded, the
error beside the field, what was typed kept; the saved interval shown on the camera."""

from __future__ import annotations

import re

from tests.api.conftest import Lab
from tests.pages.conftest import Browser, admin, page_lab, technician
from tests.pages.test_record_pages import CAMERA_FORM

__all__ = ["admin", "page_lab", "technician"]


def test_the_camera_form_takes_a_bounded_interval(page_lab: Lab, technician: Browser) -> None:
    for typed, message in (
        ("0", "Must be 1 or more"),
        ("121", "Must be 120 or less"),
    ):
        refused = technician.post("/cameras", {**CAMERA_FORM, "calibration_interval_months": typed})
        assert refused.status_code == 422
        assert re.search(rf'id="err-calibration_interval_months">[^<]*{message}', refused.text)
        assert f'value="{typed}"' in refused.text
    saved = technician.post("/cameras", {**CAMERA_FORM, "calibration_interval_months": "24"})
    assert saved.status_code == 303
    detail = technician.get(saved.headers["location"]).text
    assert "24 (the customer's contract)" in detail
    assert "no due date: it needs a valid certificate" in detail
    camera_id = re.findall(r"/cameras/(\d+)", saved.headers["location"])[0]
    edit = technician.get(f"/cameras/{camera_id}/edit").text
    assert 'name="calibration_interval_months" type="text" value="24"' in edit


def test_the_specification_form_takes_a_default_interval(page_lab: Lab, admin: Browser) -> None:
    refused = admin.post(
        "/specifications",
        {"name": "NBS", "tolerance_arcsec": "30", "default_interval_months": "1000"},
    )
    assert refused.status_code == 422
    assert re.search(r'id="err-default_interval_months">Must be 120 or less', refused.text)
    created = admin.post(
        "/specifications",
        {"name": "NBS", "tolerance_arcsec": "30", "default_interval_months": "36"},
    )
    assert created.status_code == 303
