"""As found and as left: a session of a camera adjusted during its calibration holds sets
of both conditions, each reduced on its own. The result is the as-left one with the
as-found one beside it; the certificate (PDF read back with pdftotext, CSV, DCC) states
both, each with its verdict, and the statement of conformity is made on the as left."""

from __future__ import annotations

import csv
import io
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest

from app.calculations.fiducial_schemas import FiducialReductionRequest
from app.calculations.fiducial_service import inputs_digest
from app.certificates.formats.dcc.elements import DCC_NS, SI_NS
from app.sessions.conditions import SessionRequests, conditions_digest
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING, Lab
from tests.api.test_comparator_sessions import _readings, _session
from tests.certificates.conftest import approve, camera_with_customer, dcc_schema, pdf_text

NS = {"dcc": DCC_NS, "si": SI_NS}
# Before the adjustment the W reading of the measuring set is 4 divisions off: ϑ = +89.1″,
# outside the ±60″ of the specification; after it the paper's sets give +6.2″.
FOUND_MEASURING = {**PAPER_MEASURING, "readings": {**PAPER_MEASURING["readings"], "W": 14.35}}


def _superposition_session(lab: Lab) -> dict[str, Any]:
    camera = camera_with_customer(lab)
    return lab.session(camera=camera, instrument=lab.microscope(serial="M-AF"))


def _add(lab: Lab, session_id: int, body: dict[str, Any], condition: str | None) -> Any:
    extra = {} if condition is None else {"condition": condition}
    added = lab.post(f"/api/v1/sessions/{session_id}/reading-sets", {**body, **extra})
    assert added.status_code == 201, added.text
    return added.json()


def _adjusted(lab: Lab) -> tuple[dict[str, Any], dict[str, Any]]:
    session = _superposition_session(lab)
    sid = session["id"]
    _add(lab, sid, PAPER_CONTROL, "as_found")
    _add(lab, sid, FOUND_MEASURING, "as_found")
    _add(lab, sid, PAPER_CONTROL, "as_left")
    _add(lab, sid, PAPER_MEASURING, None)  # no condition: as left
    submitted = lab.post(f"/api/v1/sessions/{sid}/submit", {})
    assert submitted.status_code == 200, submitted.text
    return session, submitted.json()


def test_both_conditions_are_reduced_and_stored(lab: Lab) -> None:
    session, result = _adjusted(lab)
    detail = result["detail"]
    assert detail["theta_arcsec"] == pytest.approx(6.2153, abs=1e-4)
    assert result["verdict"] == detail["verdict"] == "pass"
    found = detail["as_found"]
    assert found["theta_arcsec"] == pytest.approx(89.0863, abs=1e-4)
    assert found["verdict"] == "fail" and found["as_found"] is None
    assert len(found["sets"]) == len(detail["sets"]) == 1
    # The inputs are both requests; the digest is theirs and reproducible from them.
    inputs = dict(result["inputs"])
    found_inputs = inputs.pop("as_found")
    requests = SessionRequests(
        as_left=FiducialReductionRequest.model_validate(inputs),
        as_found=FiducialReductionRequest.model_validate(found_inputs),
    )
    assert conditions_digest(requests)[1] == result["inputs_sha256"]
    assert result["inputs_sha256"] != inputs_digest(requests.as_left)[1]
    sets = lab.get(f"/api/v1/sessions/{session['id']}/reading-sets").json()
    assert [s["condition"] for s in sets] == ["as_found", "as_found", "as_left", None]
    preview = lab.post(f"/api/v1/sessions/{session['id']}/preview", {})
    assert preview.status_code == 200 and preview.json()["as_found"]["verdict"] == "fail"


def test_a_correction_keeps_the_sets_condition(lab: Lab) -> None:
    session, _ = _adjusted(lab)
    revised = lab.post(
        f"/api/v1/sessions/{session['id']}/reading-sets/2/revisions",
        {**PAPER_MEASURING, "reason": "misread W"},
    )
    assert revised.status_code == 201, revised.text
    assert revised.json()["condition"] == "as_found"
    result = lab.get(f"/api/v1/sessions/{session['id']}/result").json()
    assert result["detail"]["as_found"]["theta_arcsec"] == pytest.approx(6.2153, abs=1e-4)


def test_sets_only_as_found_cannot_be_submitted(lab: Lab) -> None:
    session = _superposition_session(lab)
    _add(lab, session["id"], PAPER_CONTROL, "as_found")
    _add(lab, session["id"], PAPER_MEASURING, "as_found")
    refused = lab.post(f"/api/v1/sessions/{session['id']}/submit", {})
    assert refused.status_code == 422, refused.text
    assert refused.json()["errors"][0]["rule"] == "as_left_needed"
    bad = lab.post(
        f"/api/v1/sessions/{session['id']}/reading-sets", {**PAPER_CONTROL, "condition": "after"}
    )
    assert bad.status_code == 422 and bad.json()["errors"][0]["field"] == "condition"


def test_the_certificate_states_both_conditions(lab: Lab, tmp_path: Path) -> None:
    session, _ = _adjusted(lab)
    number = approve(lab, session["id"])["number"]
    text = " ".join(
        pdf_text(lab.get(f"/api/v1/certificates/{number}/pdf").content, tmp_path).split()
    )
    for expected in (
        "Results: as left (after adjustment)",
        "ϑ = +6.2″, U = 4.1″ (k = 2)",
        "Results: as found (before adjustment)",
        "As found: ϑ = +89.1″, U = 4.1″ (k = 2)",
        "As found: Fail — the item does not conform to the specification",
        "The statement of conformity is made on the camera as left",
        "Verdict (as left): Pass — the item conforms to the specification",
    ):
        assert expected in text, expected

    rows = list(csv.DictReader(io.StringIO(lab.get(f"/api/v1/certificates/{number}/csv").text)))
    by_kind = {r["row"]: r for r in rows}
    assert by_kind["result"]["verdict"] == "pass" and by_kind["result"]["theta_arcsec"] == "6.2"
    assert by_kind["as_found_result"]["verdict"] == "fail"
    assert by_kind["as_found_result"]["theta_arcsec"] == "89.1"
    assert "as_found_set" in by_kind and "as_found_control" in by_kind

    xml = lab.get(f"/api/v1/certificates/{number}/xml").content
    dcc_schema().validate(xml.decode())
    root = ET.fromstring(xml)
    found = root.find(".//dcc:result[@id='as_found_theta']", NS)
    assert found is not None
    assert found.find(".//dcc:conformity", NS).text == "fail"  # type: ignore[union-attr]
    theta = root.find(".//dcc:result[@id='theta']", NS)
    assert theta is not None and theta.find(".//dcc:conformity", NS).text == "pass"  # type: ignore[union-attr]


def test_a_comparator_session_with_both_conditions(lab: Lab, tmp_path: Path) -> None:
    session = _session(lab, customer_id=camera_customer(lab))
    sid = session["id"]
    found = _readings(0)
    found["N"] = [found["N"][0], found["N"][1] + 0.010]  # N 10 µm off before the adjustment
    for body in (
        {"unit": "mm", "coordinates_mm": found, "position_deg": 0, "condition": "as_found"},
        {"unit": "mm", "coordinates_mm": _readings(0), "position_deg": 0},
        {"unit": "mm", "coordinates_mm": _readings(180), "position_deg": 180},
    ):
        added = lab.post(f"/api/v1/sessions/{sid}/reading-sets", body)
        assert added.status_code == 201, added.text
    result = lab.post(f"/api/v1/sessions/{sid}/submit", {}).json()
    detail = result["detail"]
    assert [s["position_deg"] for s in detail["coordinate_sets"]] == [0, 180]
    assert detail["as_found"]["theta_arcsec"] != pytest.approx(detail["theta_arcsec"], abs=1.0)
    assert {c["name"] for c in detail["as_found"]["criteria"]} == {
        "midside_theta",
        "corner_theta",
        "centre_offset_radial",
    }
    number = approve(lab, sid)["number"]
    text = " ".join(
        pdf_text(lab.get(f"/api/v1/certificates/{number}/pdf").content, tmp_path).split()
    )
    assert "As found: squareness of the lines" in text and "Criterion, as found" in text
    rows = list(csv.DictReader(io.StringIO(lab.get(f"/api/v1/certificates/{number}/csv").text)))
    kinds = {r["row"] for r in rows}
    assert {"mark", "as_found_mark", "as_found_criterion", "as_found_centre_offset"} <= kinds
    xml = lab.get(f"/api/v1/certificates/{number}/xml").content
    dcc_schema().validate(xml.decode())
    assert ET.fromstring(xml).find(".//dcc:result[@id='as_found_fiducial_centre']", NS) is not None


def camera_customer(lab: Lab) -> int:
    from tests.certificates.conftest import customer

    return int(customer(lab)["id"])


def test_as_found_sets_that_cannot_be_reduced_say_so(lab: Lab) -> None:
    session = _superposition_session(lab)
    _add(lab, session["id"], PAPER_CONTROL, "as_found")  # no measuring set as found
    _add(lab, session["id"], PAPER_CONTROL, None)
    _add(lab, session["id"], PAPER_MEASURING, None)
    refused = lab.post(f"/api/v1/sessions/{session['id']}/submit", {})
    assert refused.status_code == 422, refused.text
    errors = refused.json()["errors"]
    assert errors and all(e["field"].startswith("as_found.") for e in errors)
    assert all(e["message"].startswith("as found: ") for e in errors)


def test_a_session_of_one_condition_is_as_it_was(lab: Lab, tmp_path: Path) -> None:
    session = _superposition_session(lab)
    _add(lab, session["id"], PAPER_CONTROL, None)
    _add(lab, session["id"], PAPER_MEASURING, None)
    result = lab.post(f"/api/v1/sessions/{session['id']}/submit", {}).json()
    assert result["detail"]["as_found"] is None and "as_found" not in result["inputs"]
    request = FiducialReductionRequest.model_validate(result["inputs"])
    assert inputs_digest(request)[1] == result["inputs_sha256"]
    number = approve(lab, session["id"])["number"]
    text = " ".join(
        pdf_text(lab.get(f"/api/v1/certificates/{number}/pdf").content, tmp_path).split()
    )
    assert "Verdict: Pass" in text and "as found" not in text.lower()
    assert "as left" not in text.lower()
    rows = list(csv.DictReader(io.StringIO(lab.get(f"/api/v1/certificates/{number}/csv").text)))
    assert not any(r["row"].startswith("as_found") for r in rows)
    assert b"as_found" not in lab.get(f"/api/v1/certificates/{number}/xml").content
