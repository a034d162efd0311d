"""An instrument's calibration history over the API: every calibration a record, its
certificate as a file for signed-in people only, and an overdue instrument refused for a
new session with the field and the rule named."""

from __future__ import annotations

import datetime as dt
from typing import Any

from app.auth.roles import Role
from tests.api.conftest import Lab

TODAY = dt.date.today()
PDF = b"%PDF-1.4\n1 0 obj << >> endobj\ntrailer << >>\n%%EOF\n"


def _day(days: int) -> str:
    return (TODAY + dt.timedelta(days=days)).isoformat()


def _calibrations(lab: Lab, instrument_id: int) -> list[dict[str, Any]]:
    response = lab.get(f"/api/v1/instruments/{instrument_id}/calibrations")
    assert response.status_code == 200, response.text
    return list(response.json()["items"])


def _comparator(lab: Lab, **overrides: Any) -> dict[str, Any]:
    body = {
        "kind": "comparator",
        "name": "Comparator C1",
        "serial": "C1",
        "certificate_number": "CAL-C1-1",
        "calibrated_on": _day(-30),
        "due_on": _day(300),
        "coordinate_u_mm": 0.001,
        "scale_error_ppm": 12.0,
        "scale_error_u_ppm": 1.5,
        **overrides,
    }
    response = lab.post("/api/v1/instruments", body, role=Role.ADMIN)
    assert response.status_code == 201, response.text
    return dict(response.json())


def test_an_instrument_starts_its_history_with_its_calibration(lab: Lab) -> None:
    microscope = lab.microscope(issuer="National Metrology Lab")
    (first,) = _calibrations(lab, microscope["id"])
    assert first["certificate_number"] == "CAL-M1-2026"
    assert first["issuer"] == "National Metrology Lab"
    assert (first["division_mm"], first["division_u_mm"]) == (0.0454, 0.00005)
    assert first["current"] and not first["replaced"] and first["file"] is None
    assert microscope["image_orientation"] == "erect", "erect unless said otherwise"


def test_a_recalibration_is_a_record_of_its_own(lab: Lab) -> None:
    microscope = lab.microscope()
    path = f"/api/v1/instruments/{microscope['id']}/calibrations"
    body = {
        "certificate_number": "CAL-M1-2027",
        "calibrated_on": _day(-1),
        "due_on": _day(364),
        "division_mm": 0.0455,
        "division_u_mm": 0.00004,
    }
    assert lab.post(path, body).status_code == 403, "instruments are the admin's"
    assert lab.client.post(path, json=body).status_code == 401
    created = lab.post(path, body, role=Role.ADMIN)
    assert created.status_code == 201, created.text
    assert created.json()["current"] is True
    history = _calibrations(lab, microscope["id"])
    assert [c["certificate_number"] for c in history] == ["CAL-M1-2027", "CAL-M1-2026"]
    instrument = lab.get(f"/api/v1/instruments/{microscope['id']}").json()
    assert (instrument["certificate_number"], instrument["division_mm"]) == ("CAL-M1-2027", 0.0455)
    assert instrument["due_on"] == _day(364)
    trail = lab.get(
        "/api/v1/audit-events",
        params={"entity_type": "instrument", "entity_id": microscope["id"]},
        role=Role.ADMIN,
    ).json()["items"]
    assert "add_calibration" in {e["action"] for e in trail}


def test_a_calibration_states_what_its_kind_needs(lab: Lab) -> None:
    comparator = _comparator(lab)
    path = f"/api/v1/instruments/{comparator['id']}/calibrations"
    base = {"certificate_number": "CAL-C1-2", "calibrated_on": _day(0), "due_on": _day(365)}

    def refused(body: dict[str, Any]) -> tuple[str, str]:
        response = lab.post(path, body, role=Role.ADMIN)
        assert response.status_code == 422, response.text
        error = response.json()["errors"][0]
        return error["field"], error["rule"]

    assert refused(base) == ("coordinate_u_mm", "required")
    full = {**base, "coordinate_u_mm": 0.001}
    assert refused({**full, "division_mm": 0.045}) == ("division_mm", "not_for_kind")
    assert refused({**full, "squareness_arcsec": 2.0}) == ("squareness_u_arcsec", "required")
    assert refused({**full, "due_on": _day(-1)}) == ("due_on", "after_calibration")
    created = lab.post(
        path, {**full, "squareness_arcsec": -3.0, "squareness_u_arcsec": 0.4}, role=Role.ADMIN
    )
    assert created.status_code == 201, created.text
    # The comparator's own calibration follows its history like a microscope's constant.
    now = lab.get(f"/api/v1/instruments/{comparator['id']}").json()
    assert (now["squareness_arcsec"], now["scale_error_ppm"]) == (-3.0, None)
    assert [c["scale_error_ppm"] for c in _calibrations(lab, comparator["id"])] == [None, 12.0]


def test_a_correction_of_the_instrument_keeps_what_it_corrects(lab: Lab) -> None:
    comparator = _comparator(lab)
    fixed = lab.patch(
        f"/api/v1/instruments/{comparator['id']}", {"scale_error_ppm": 10.0}, role=Role.ADMIN
    )
    assert fixed.status_code == 200, fixed.text
    new, old = _calibrations(lab, comparator["id"])
    assert (new["scale_error_ppm"], new["replaces_id"], new["current"]) == (10.0, old["id"], True)
    assert (old["scale_error_ppm"], old["replaced"]) == (12.0, True)
    renamed = lab.patch(
        f"/api/v1/instruments/{comparator['id']}", {"name": "Comparator C1b"}, role=Role.ADMIN
    )
    assert renamed.status_code == 200
    assert len(_calibrations(lab, comparator["id"])) == 2, "a new name is no calibration"


def test_the_certificate_file_is_kept_once_and_shown_to_the_signed_in(lab: Lab) -> None:
    microscope = lab.microscope()
    (calibration,) = _calibrations(lab, microscope["id"])
    path = f"/api/v1/instruments/{microscope['id']}/calibrations/{calibration['id']}/file"
    admin = {**lab.auth(Role.ADMIN), "Content-Type": "application/pdf"}
    assert lab.get(path).status_code == 404
    not_a_certificate = lab.client.put(path, content=b"MZ\x90\x00", headers=admin)
    assert not_a_certificate.status_code == 422
    assert not_a_certificate.json()["errors"][0] == {
        "field": "file",
        "rule": "file_type",
        "message": not_a_certificate.json()["errors"][0]["message"],
    }
    technician = {**lab.auth(Role.TECHNICIAN), "Content-Type": "application/pdf"}
    assert lab.client.put(path, content=PDF, headers=technician).status_code == 403
    kept = lab.client.put(path, content=PDF, headers=admin, params={"file_name": "cal.pdf"})
    assert kept.status_code == 200, kept.text
    assert kept.json()["file"]["file_name"] == "cal.pdf"
    assert kept.json()["file"]["size_bytes"] == len(PDF)
    again = lab.client.put(path, content=PDF, headers=admin)
    assert again.status_code == 409, "a file once kept is not replaced"
    served = lab.get(path)
    assert served.status_code == 200 and served.content == PDF
    assert served.headers["content-type"] == "application/pdf"
    assert "attachment" in served.headers["content-disposition"]
    assert "sandbox" in served.headers["content-security-policy"]
    assert lab.client.get(path).status_code == 401, "never to a stranger"
    assert (
        _calibrations(lab, microscope["id"])[0]["file"]["sha256"] == kept.json()["file"]["sha256"]
    )
    other = lab.microscope(serial="M2")
    wrong = f"/api/v1/instruments/{other['id']}/calibrations/{calibration['id']}/file"
    assert lab.get(wrong).status_code == 404, "a calibration belongs to its instrument"


def test_an_overdue_instrument_cannot_be_chosen_for_a_new_session(lab: Lab) -> None:
    overdue = lab.microscope(
        serial="M-OLD", calibrated_on=_day(-400), due_on=_day(-1), certificate_number="CAL-OLD"
    )
    body = {
        "camera_id": lab.camera()["id"],
        "method": "superposition",
        "instrument_id": overdue["id"],
        "specification_id": lab.specification_id(),
    }
    assert overdue["calibration_status"] == "overdue"
    for performed_on in (None, _day(-10)):
        refused = lab.post("/api/v1/sessions", {**body, "performed_on": performed_on})
        assert refused.status_code == 422, refused.text
        (error,) = refused.json()["errors"]
        assert (error["field"], error["rule"]) == ("instrument_id", "calibration_due")
        assert "CAL-OLD" in error["message"] and _day(-1) in error["message"]
    # Recalibrated: it may be chosen again.
    recalibrated = lab.post(
        f"/api/v1/instruments/{overdue['id']}/calibrations",
        {
            "certificate_number": "CAL-NEW",
            "calibrated_on": _day(0),
            "due_on": _day(365),
            "division_mm": 0.0454,
            "division_u_mm": 0.00005,
        },
        role=Role.ADMIN,
    )
    assert recalibrated.status_code == 201, recalibrated.text
    assert lab.post("/api/v1/sessions", body).status_code == 201
