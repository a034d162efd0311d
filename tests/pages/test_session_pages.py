"""The technician's session workflow through plain form posts (no JavaScript)."""

from __future__ import annotations

import datetime as dt
import re
from typing import Any

from app.auth.roles import Role
from tests.api.conftest import Lab
from tests.pages.conftest import Browser

CONTROL = {"value_N": "15.15", "value_W": "14.35", "value_S": "7.10", "value_E": "7.85"}
MEASURING = {"value_N": "14.40", "value_W": "10.35", "value_S": "6.05", "value_E": "10.40"}


def _start(lab: Lab, tech: Browser, **extra: str) -> int:
    camera = lab.camera()
    microscope = lab.microscope()
    response = tech.post(
        "/sessions",
        {
            "camera_id": str(camera["id"]),
            "method": "superposition",
            "instrument_id": str(microscope["id"]),
            "specification_id": str(lab.specification_id()),
            "negative_plate_id": "NEG-1",
            "positive_plate_id": "POS-1",
            "performed_on": dt.date.today().isoformat(),
            **extra,
        },
    )
    assert response.status_code == 303, response.text
    match = re.fullmatch(r"/sessions/(\d+)", response.headers["location"])
    assert match
    return int(match[1])


def _set(kind: str, orientation: str, readings: dict[str, str], **extra: str) -> dict[str, str]:
    return {
        "kind": kind,
        "orientation": orientation,
        "unit": "div",
        "mode": "single",
        **readings,
        **extra,
    }


def test_wizard_lists_instruments_and_explains_an_overdue_one(
    page_lab: Lab, technician: Browser
) -> None:
    today = dt.date.today()
    camera = page_lab.camera()
    page_lab.microscope()
    page_lab.microscope(
        serial="M2",
        name="Old microscope M2",
        calibrated_on=(today - dt.timedelta(days=400)).isoformat(),
        due_on=(today - dt.timedelta(days=35)).isoformat(),
    )
    page = technician.get(f"/sessions/new?camera_id={camera['id']}&method=superposition")
    assert page.status_code == 200
    assert re.search(
        r"<option value=\"\d+\" disabled>Old microscope M2 \(M2\) — calibration overdue", page.text
    )
    assert "cannot be chosen: its calibration" in page.text


def test_overdue_instrument_is_refused_next_to_its_field(
    page_lab: Lab, technician: Browser
) -> None:
    today = dt.date.today()
    camera = page_lab.camera()
    old = page_lab.microscope(
        serial="M2",
        name="Old microscope M2",
        calibrated_on=(today - dt.timedelta(days=400)).isoformat(),
        due_on=(today - dt.timedelta(days=35)).isoformat(),
    )
    response = technician.post(
        "/sessions",
        {
            "camera_id": str(camera["id"]),
            "method": "superposition",
            "instrument_id": str(old["id"]),
            "specification_id": str(page_lab.specification_id()),
        },
    )
    assert response.status_code == 422
    assert 'id="err-instrument_id">' in response.text
    assert "was due for calibration on" in response.text


def test_superposition_session_end_to_end_without_javascript(
    page_lab: Lab, technician: Browser
) -> None:
    session_id = _start(page_lab, technician)
    detail = technician.get(f"/sessions/{session_id}")
    assert "as for contact printing" in detail.text
    form = technician.get(f"/sessions/{session_id}/sets/new?kind=control")
    assert form.status_code == 200
    assert "q1 at N" in form.text

    saved = technician.post(f"/sessions/{session_id}/sets", _set("control", "N", CONTROL))
    assert saved.status_code == 303, saved.text
    wrong = dict(MEASURING, cw_S="on")
    saved = technician.post(f"/sessions/{session_id}/sets", _set("measuring", "W", wrong))
    assert saved.status_code == 303, saved.text

    page = technician.get(f"/sessions/{session_id}")
    assert "clockwise" in page.text and "Negative reading" in page.text

    fix = technician.post(
        f"/sessions/{session_id}/sets/2/revisions",
        _set("measuring", "W", MEASURING, reason="S was ticked clockwise by mistake"),
    )
    assert fix.status_code == 303, fix.text

    submitted = technician.post(f"/sessions/{session_id}/submit", {})
    assert submitted.status_code == 303
    result = technician.get(submitted.headers["location"])
    assert result.status_code == 200
    assert "+6.2″" in result.text
    assert "89° 59′ 53.8″" in result.text
    assert "−1.0″" in result.text  # the control set, shown beside the result
    assert "S was ticked clockwise by mistake" in result.text


def test_a_typed_minus_sign_is_refused_with_an_explanation(
    page_lab: Lab, technician: Browser
) -> None:
    session_id = _start(page_lab, technician)
    response = technician.post(
        f"/sessions/{session_id}/sets", _set("control", "N", dict(CONTROL, value_W="-14.35"))
    )
    assert response.status_code == 422
    assert "without a sign" in response.text


def test_preview_reduces_without_writing(page_lab: Lab, technician: Browser) -> None:
    session_id = _start(page_lab, technician)
    technician.post(f"/sessions/{session_id}/sets", _set("control", "N", CONTROL))
    params: dict[str, Any] = _set("measuring", "W", MEASURING)
    response = technician.client.get(
        f"/sessions/{session_id}/sets/preview", params=params, headers={"HX-Request": "true"}
    )
    assert response.status_code == 200
    assert response.text.lstrip().startswith('<aside id="preview"')
    assert "+6.2″" in response.text
    history = page_lab.get(f"/api/v1/sessions/{session_id}/reading-sets", role=Role.VIEWER).json()
    assert len(history) == 1


def test_a_control_set_alone_is_previewed_as_a_control(page_lab: Lab, technician: Browser) -> None:
    session_id = _start(page_lab, technician)
    response = technician.client.get(
        f"/sessions/{session_id}/sets/preview",
        params=_set("control", "N", CONTROL),
        headers={"HX-Request": "true"},
    )
    assert "This set (control)" in response.text
    assert "−1.0″" in response.text
    assert "need a measuring set" in response.text
    # The probe set used to reduce a control alone leaves no trace in what is shown.
    assert "Set 2" not in response.text


def test_an_implausible_reading_is_flagged_at_its_field(page_lab: Lab, technician: Browser) -> None:
    session_id = _start(page_lab, technician)
    technician.post(f"/sessions/{session_id}/sets", _set("control", "N", CONTROL))
    fields = _set("measuring", "E", dict(MEASURING, value_W="0.47"), unit="mm")
    fields = {**fields, "value_N": "0.65", "value_S": "0.27", "value_E": "9.2"}
    response = technician.client.get(
        f"/sessions/{session_id}/sets/preview", params=fields, headers={"HX-Request": "true"}
    )
    assert re.search(r'id="err-value_E" hx-swap-oob="true">A reading of 9.2 mm', response.text)
    assert re.search(r'id="err-value_N" hx-swap-oob="true" hidden>', response.text)
    saved = technician.post(f"/sessions/{session_id}/sets", fields)
    assert saved.status_code == 422
    assert "beyond a micrometer" in saved.text


def test_correcting_a_submitted_set_stores_a_new_result(page_lab: Lab, technician: Browser) -> None:
    session_id = _start(page_lab, technician)
    technician.post(f"/sessions/{session_id}/sets", _set("control", "N", CONTROL))
    technician.post(f"/sessions/{session_id}/sets", _set("measuring", "W", MEASURING))
    assert technician.post(f"/sessions/{session_id}/submit", {}).status_code == 303
    closed = technician.get(f"/sessions/{session_id}/sets/new?kind=measuring")
    assert closed.status_code == 409
    form = technician.get(f"/sessions/{session_id}/sets/2/revise")
    assert 'value="14.4"' in form.text and "Why is this set corrected?" in form.text
    no_reason = technician.post(
        f"/sessions/{session_id}/sets/2/revisions",
        _set("measuring", "W", dict(MEASURING, value_E="10.50")),
    )
    assert no_reason.status_code == 422 and 'id="err-reason">Say why' in no_reason.text
    fixed = technician.post(
        f"/sessions/{session_id}/sets/2/revisions",
        _set("measuring", "W", dict(MEASURING, value_E="10.50"), reason="E misread by 0.1 div"),
    )
    assert fixed.status_code == 303
    result = technician.get(f"/sessions/{session_id}/result")
    assert "Result 2" in result.text
    assert "correction of set 2: E misread by 0.1 div" in result.text
    assert "Revision 1</strong> (replaced)" in result.text


def test_submitting_without_a_measuring_set_says_why(page_lab: Lab, technician: Browser) -> None:
    session_id = _start(page_lab, technician)
    technician.post(f"/sessions/{session_id}/sets", _set("control", "N", CONTROL))
    response = technician.post(f"/sessions/{session_id}/submit", {})
    assert response.status_code == 422
    assert "no measuring set" in response.text


def test_a_comparator_session(page_lab: Lab, technician: Browser) -> None:
    today = dt.date.today()
    comparator = page_lab.post(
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
    camera = page_lab.camera()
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
    session_id = int(created.headers["location"].rsplit("/", 1)[1])
    form = technician.get(f"/sessions/{session_id}/sets/new?kind=coordinates")
    assert "Expected layout of the marks" in form.text
    # W turned 10″ towards N from the perpendicular: the first quadrant is 10″ smaller.
    import math

    angle = math.radians(90 - 10 / 3600)
    w = (113 * math.cos(angle), 113 * math.sin(angle))
    coords = {
        "x_N": "113",
        "y_N": "0",
        "x_S": "-113",
        "y_S": "0",
        "x_W": f"{w[0]:.6f}",
        "y_W": f"{w[1]:.6f}",
        "x_E": f"{-w[0]:.6f}",
        "y_E": f"{-w[1]:.6f}",
    }
    saved = technician.post(f"/sessions/{session_id}/sets", {"kind": "coordinates", **coords})
    assert saved.status_code == 303, saved.text
    assert technician.post(f"/sessions/{session_id}/submit", {}).status_code == 303
    assert "+10.0″" in technician.get(f"/sessions/{session_id}/result").text


def test_a_right_angle_master_session(page_lab: Lab, technician: Browser) -> None:
    today = dt.date.today()
    master = page_lab.post(
        "/api/v1/instruments",
        {
            "kind": "right_angle_master",
            "name": "Master R1",
            "serial": "R1",
            "certificate_number": "CAL-R1",
            "calibrated_on": (today - dt.timedelta(days=9)).isoformat(),
            "due_on": (today + dt.timedelta(days=300)).isoformat(),
            "deviation_arcsec": 0.0,
            "deviation_u_arcsec": 0.5,
        },
        role=Role.ADMIN,
    ).json()
    microscope = page_lab.microscope()
    camera = page_lab.camera()
    page = technician.get(f"/sessions/new?camera_id={camera['id']}&method=right_angle_master")
    assert "Master R1" in page.text
    created = technician.post(
        "/sessions",
        {
            "camera_id": str(camera["id"]),
            "method": "right_angle_master",
            "instrument_id": str(microscope["id"]),
            "master_id": str(master["id"]),
            "specification_id": str(page_lab.specification_id()),
        },
    )
    assert created.status_code == 303, created.text
    session_id = int(created.headers["location"].rsplit("/", 1)[1])
    form = technician.get(f"/sessions/{session_id}/sets/new?kind=master")
    assert "The master's line" in form.text
    saved = technician.post(f"/sessions/{session_id}/sets", _set("master", "N", MEASURING))
    assert saved.status_code == 303, saved.text
    assert technician.post(f"/sessions/{session_id}/submit", {}).status_code == 303
    # Eq. 18: twice the superposition value of the same readings.
    assert "+12.4″" in technician.get(f"/sessions/{session_id}/result").text


def test_check_without_saving_keeps_the_form(page_lab: Lab, technician: Browser) -> None:
    session_id = _start(page_lab, technician)
    checked = technician.post(
        f"/sessions/{session_id}/sets", _set("control", "N", CONTROL, intent="check")
    )
    assert checked.status_code == 200
    assert 'value="15.15"' in checked.text and "−1.0″" in checked.text
    history = technician.get(f"/sessions/{session_id}")
    assert "No sets entered yet." in history.text


def test_wizard_offers_each_camera_by_serial_make_and_model(
    page_lab: Lab, technician: Browser
) -> None:
    # The pickers are read as columns (app.cameras.service.camera_choices); the options
    # say what the records say.
    camera = page_lab.camera(serial="PICK-1", make="Zeiss", model="RMK A")
    page = technician.get("/sessions/new")
    assert page.status_code == 200
    assert f'<option value="{camera["id"]}">PICK-1 — Zeiss RMK A</option>' in page.text
