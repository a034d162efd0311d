"""Each record's page shows its audit trail: who changed what, before and after."""

from __future__ import annotations

from app.auth.roles import Role
from tests.api.conftest import PAPER_MEASURING, Lab


def test_camera_instrument_and_session_pages_show_their_history(page_lab: Lab) -> None:
    lab = page_lab
    camera = lab.camera(serial="TRAIL-1")
    lab.patch(f"/api/v1/cameras/{camera['id']}", {"notes": "lens re-seated"})
    page = lab.get(f"/cameras/{camera['id']}", role=Role.VIEWER)
    assert page.status_code == 200
    assert "History of this record" in page.text
    assert "lens re-seated" in page.text and "technician@lab.test" in page.text

    instrument = lab.microscope(serial="TRAIL-M")
    assert "History of this record" in lab.get(f"/instruments/{instrument['id']}").text

    session = lab.session(camera=camera, instrument=instrument)
    lab.post(f"/api/v1/sessions/{session['id']}/reading-sets", PAPER_MEASURING)
    text = lab.get(f"/sessions/{session['id']}").text
    assert "add reading set" in text and "create" in text
