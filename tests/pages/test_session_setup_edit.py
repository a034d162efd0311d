"""A draft session's set-up edited in the browser, as PATCH /api/v1/sessions/{id} edits
it: the same use case, the same checks, the same audit trail."""

from __future__ import annotations

import datetime as dt
import re
from typing import Any

from app.auth.roles import Role
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING, Lab
from tests.pages.conftest import Browser


def _draft(lab: Lab) -> dict[str, Any]:
    camera = lab.camera()
    microscope = lab.microscope()
    response = lab.post(
        "/api/v1/sessions",
        {
            "camera_id": camera["id"],
            "method": "superposition",
            "instrument_id": microscope["id"],
            "specification_id": lab.specification_id(),
            "negative_plate_id": "NEG-1",
            "positive_plate_id": "POS-1",
            "performed_on": dt.date.today().isoformat(),
        },
    )
    assert response.status_code == 201, response.text
    return dict(response.json())


def _form(session: dict[str, Any], **changes: str) -> dict[str, str]:
    return {
        "instrument_id": str(session["instrument_id"]),
        "specification_id": str(session["specification_id"]),
        "performed_on": session["performed_on"],
        "negative_plate_id": session["negative_plate_id"] or "",
        "positive_plate_id": session["positive_plate_id"] or "",
        "temperature_c": "",
        "humidity_pct": "",
        "received_on": "",
        "recalibration_interval_months": "",
        "notes": "",
        **changes,
    }


def test_the_technician_edits_the_set_up_and_the_change_is_audited(
    page_lab: Lab, technician: Browser
) -> None:
    session = _draft(page_lab)
    sid = session["id"]
    detail = technician.get(f"/sessions/{sid}")
    assert f'href="/sessions/{sid}/edit"' in detail.text
    form = technician.get(f"/sessions/{sid}/edit")
    assert form.status_code == 200
    assert 'value="NEG-1"' in form.text

    response = technician.post(
        f"/sessions/{sid}",
        _form(
            session,
            negative_plate_id="NEG-7",
            temperature_c="20.5",
            humidity_pct="45",
            notes="plates re-numbered",
            recalibration_requested="on",
            recalibration_interval_months="24",
        ),
    )
    assert response.status_code == 303, response.text
    assert response.headers["location"] == f"/sessions/{sid}?saved_setup=1"
    assert "Set-up saved." in technician.get(response.headers["location"]).text

    stored = page_lab.get(f"/api/v1/sessions/{sid}").json()
    assert stored["negative_plate_id"] == "NEG-7"
    assert stored["temperature_c"] == 20.5 and stored["humidity_pct"] == 45
    assert stored["notes"] == "plates re-numbered"
    assert stored["recalibration_requested"] is True
    assert stored["recalibration_interval_months"] == 24
    trail = page_lab.get(
        "/api/v1/audit-events",
        params={"entity_type": "calibration_session", "entity_id": str(sid)},
    ).json()["items"]
    update = trail[0]
    assert update["action"] == "update"
    assert update["actor_label"] == "technician@lab.test"
    assert update["before"]["negative_plate_id"] == "NEG-1"
    assert update["after"]["negative_plate_id"] == "NEG-7"


def test_a_bad_value_is_refused_next_to_its_field_and_nothing_changes(
    page_lab: Lab, technician: Browser
) -> None:
    session = _draft(page_lab)
    sid = session["id"]
    response = technician.post(
        f"/sessions/{sid}",
        _form(session, negative_plate_id="NEG-9", humidity_pct="150", instrument_id=""),
    )
    assert response.status_code == 422
    assert re.search(r'class="field has-error">\s*<label for="f-humidity_pct"', response.text)
    assert re.search(r'id="err-humidity_pct"[^>]*>[^<]*Must be 100(\.0)? or less', response.text)
    assert re.search(r'id="err-instrument_id"[^>]*>[^<]*This is required', response.text)
    assert 'value="NEG-9"' in response.text, "what was typed stays in the form"
    assert page_lab.get(f"/api/v1/sessions/{sid}").json()["negative_plate_id"] == "NEG-1"


def test_an_overdue_instrument_is_refused_as_the_api_refuses_it(
    page_lab: Lab, technician: Browser
) -> None:
    session = _draft(page_lab)
    today = dt.date.today()
    old = page_lab.microscope(
        serial="M-OLD",
        calibrated_on=(today - dt.timedelta(days=400)).isoformat(),
        due_on=(today - dt.timedelta(days=35)).isoformat(),
    )
    response = technician.post(
        f"/sessions/{session['id']}", _form(session, instrument_id=str(old["id"]))
    )
    assert response.status_code == 422
    assert re.search(r'id="err-instrument_id"[^>]*>[^<]*calibration', response.text)
    stored = page_lab.get(f"/api/v1/sessions/{session['id']}").json()
    assert stored["instrument_id"] == session["instrument_id"]


def test_a_submitted_session_cannot_be_edited(page_lab: Lab, technician: Browser) -> None:
    session = _draft(page_lab)
    sid = session["id"]
    for reading_set in (PAPER_CONTROL, PAPER_MEASURING):
        assert page_lab.post(f"/api/v1/sessions/{sid}/reading-sets", reading_set).status_code == 201
    assert page_lab.post(f"/api/v1/sessions/{sid}/submit", None).status_code == 200
    assert f'href="/sessions/{sid}/edit"' not in technician.get(f"/sessions/{sid}").text
    page = technician.get(f"/sessions/{sid}/edit")
    assert "This set-up cannot be edited now" in page.text
    assert '<form method="post" action="/sessions/' not in page.text
    response = technician.post(f"/sessions/{sid}", _form(session, negative_plate_id="NEG-X"))
    assert response.status_code == 409
    assert page_lab.get(f"/api/v1/sessions/{sid}").json()["negative_plate_id"] == "NEG-1"


def test_a_viewer_may_not_edit_a_set_up(page_lab: Lab, viewer: Browser) -> None:
    session = _draft(page_lab)
    sid = session["id"]
    assert viewer.get(f"/sessions/{sid}/edit").status_code == 403
    assert viewer.post(f"/sessions/{sid}", _form(session, notes="x")).status_code == 403
    assert page_lab.get(f"/api/v1/sessions/{sid}", role=Role.VIEWER).json()["notes"] == ""
