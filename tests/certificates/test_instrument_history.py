"""A session uses the calibration of its instrument in force on the day it was performed,
for its whole life: a recalibration entered after the measurement changes neither its
reduction nor its certificate, and never blocks its approval."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import Any

from app.auth.roles import Role
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING, Lab
from tests.certificates.conftest import approve, camera_with_customer, pdf_text

TODAY = dt.date.today()
FIRST_K = 0.0454
NEW_K = 0.0461


def _day(days: int) -> str:
    return (TODAY + dt.timedelta(days=days)).isoformat()


def _recalibrate(lab: Lab, instrument_id: int, **overrides: Any) -> dict[str, Any]:
    body = {
        "certificate_number": "CAL-M1-2027",
        "issuer": "National Metrology Lab",
        "calibrated_on": _day(-5),
        "due_on": _day(360),
        "division_mm": NEW_K,
        "division_u_mm": 0.00004,
        "reading_u_div": 0.05,
        **overrides,
    }
    response = lab.post(f"/api/v1/instruments/{instrument_id}/calibrations", body, role=Role.ADMIN)
    assert response.status_code == 201, response.text
    return dict(response.json())


def _session(lab: Lab, instrument_id: int, performed_on: str) -> dict[str, Any]:
    known = len(lab.get("/api/v1/cameras", params={"limit": 200}).json()["items"])
    body = {
        "camera_id": camera_with_customer(lab, f"RC8-{2001 + known}")["id"],
        "method": "superposition",
        "instrument_id": instrument_id,
        "specification_id": lab.specification_id(),
        "performed_on": performed_on,
    }
    created = lab.post("/api/v1/sessions", body)
    assert created.status_code == 201, created.text
    for reading_set in (PAPER_CONTROL, PAPER_MEASURING):
        added = lab.post(f"/api/v1/sessions/{created.json()['id']}/reading-sets", reading_set)
        assert added.status_code == 201, added.text
    return dict(created.json())


def test_a_recalibration_after_the_measurement_changes_nothing(lab: Lab, tmp_path: Path) -> None:
    microscope = lab.microscope()  # CAL-M1-2026: calibrated 100 days ago, k = 0.0454
    first = lab.get(f"/api/v1/instruments/{microscope['id']}/calibrations").json()["items"]
    session = _session(lab, microscope["id"], _day(-10))
    assert session["instrument_calibration_id"] == first[0]["id"]

    # Recalibrated after the readings were taken, before the session is submitted.
    _recalibrate(lab, microscope["id"])
    assert lab.get(f"/api/v1/instruments/{microscope['id']}").json()["division_mm"] == NEW_K
    submitted = lab.post(f"/api/v1/sessions/{session['id']}/submit", {})
    assert submitted.status_code == 200, submitted.text
    result = lab.get(f"/api/v1/sessions/{session['id']}/result").json()
    assert result["inputs"]["division_mm"] == FIRST_K

    # And once more between submission and approval: approval is not blocked.
    _recalibrate(lab, microscope["id"], certificate_number="CAL-M1-2027b", calibrated_on=_day(0))
    issued = approve(lab, session["id"])
    number = issued["number"]
    pdf = pdf_text(lab.get(f"/api/v1/certificates/{number}/pdf").content, tmp_path)
    csv = lab.get(f"/api/v1/certificates/{number}/csv").text
    dcc = lab.get(f"/api/v1/certificates/{number}/xml").text
    for form in (pdf, csv, dcc):
        assert "CAL-M1-2026" in form
        assert "CAL-M1-2027" not in form
        assert "0.0454" in form and "0.0461" not in form
    assert first[0]["calibrated_on"] in dcc and first[0]["due_on"] in dcc
    assert " ".join(pdf.split()).count("k = 0.0454 mm per division, u(k) = 0.000 05 mm") == 1


def test_a_session_uses_the_calibration_valid_on_its_day(lab: Lab) -> None:
    microscope = lab.microscope()
    old = lab.get(f"/api/v1/instruments/{microscope['id']}/calibrations").json()["items"][0]
    new = _recalibrate(lab, microscope["id"])  # from five days ago
    # An older certificate entered for the record does not become the current one.
    older = _recalibrate(
        lab,
        microscope["id"],
        certificate_number="CAL-M1-2025",
        calibrated_on=_day(-500),
        due_on=_day(-101),
        division_mm=0.0452,
    )
    items = lab.get(f"/api/v1/instruments/{microscope['id']}/calibrations").json()["items"]
    assert [c["certificate_number"] for c in items] == ["CAL-M1-2027", "CAL-M1-2026", "CAL-M1-2025"]
    assert [c["current"] for c in items] == [True, False, False]
    assert lab.get(f"/api/v1/instruments/{microscope['id']}").json()["certificate_number"] == (
        "CAL-M1-2027"
    )

    def used_on(days: int) -> int:
        return int(_session(lab, microscope["id"], _day(days))["instrument_calibration_id"])

    assert used_on(-10) == old["id"]
    assert used_on(-3) == new["id"], "overlapping certificates: the latest calibration"
    assert used_on(0) == new["id"]
    # A day before any calibration entered: refused, naming the field and the rule.
    body = {
        "camera_id": lab.camera(serial="RC8-EARLY")["id"],
        "method": "superposition",
        "instrument_id": microscope["id"],
        "specification_id": lab.specification_id(),
        "performed_on": _day(-600),
    }
    refused = lab.post("/api/v1/sessions", body)
    assert refused.status_code == 422
    assert refused.json()["errors"][0]["field"] == "instrument_id"
    assert refused.json()["errors"][0]["rule"] == "calibration_in_force"
    # A draft moved to another day follows it.
    draft = _session(lab, microscope["id"], _day(-3))
    moved = lab.patch(f"/api/v1/sessions/{draft['id']}", {"performed_on": _day(-150)})
    assert moved.status_code == 200, moved.text
    assert moved.json()["instrument_calibration_id"] == older["id"]
    result = lab.post(f"/api/v1/sessions/{draft['id']}/submit", {}).json()
    assert result["inputs"]["division_mm"] == 0.0452
