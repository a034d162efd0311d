"""The certificate of a comparator session with eight marks in four plate positions: the
PDF (read back with pdftotext), the CSV and the DCC carry the fiducial table with the
maker's numbers, the distances, ϑ of each pair, the centre offset with U and a verdict per
criterion; the result page draws the marks and the centre."""

from __future__ import annotations

import csv
import io
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from app.auth.roles import Role
from app.certificates.formats.dcc.elements import DCC_NS, SI_NS
from tests.api.conftest import Lab
from tests.api.test_comparator_sessions import (
    CORNER_THETA,
    MIDSIDE_CENTRE,
    MIDSIDE_THETA,
    _csv,
    _session,
)
from tests.certificates.conftest import approve, customer, dcc_schema, pdf_text

NS = {"dcc": DCC_NS, "si": SI_NS}


def _certified(lab: Lab) -> tuple[dict, dict]:  # type: ignore[type-arg]
    session = _session(lab, customer_id=customer(lab)["id"])
    imported = lab.client.post(
        f"/api/v1/sessions/{session['id']}/reading-sets/csv",
        files={"file": ("plate.csv", _csv((0, 90, 180, 270)), "text/csv")},
        headers=lab.auth(Role.TECHNICIAN),
    )
    assert imported.status_code == 201, imported.text
    stored = lab.post(f"/api/v1/sessions/{session['id']}/submit", {}).json()
    return stored, approve(lab, session["id"])


def test_the_certificate_states_the_fiducial_calibration(lab: Lab, tmp_path: Path) -> None:
    stored, certificate = _certified(lab)
    number = certificate["number"]
    detail = stored["detail"]
    pdf = lab.get(f"/api/v1/certificates/{number}/pdf").content
    text = " ".join(pdf_text(pdf, tmp_path).split())
    x_n = next(m["x_mm"] for m in detail["marks"] if m["name"] == "N")
    for expected in (
        "Fiducial marks",
        f"N 2 {x_n:.4f}",  # name, maker's number, x
        "NW 1",
        "N–S 224.0100",
        "corner marks (NW–SE, SW–NE) −14.0″",
        "midside marks (N–S, W–E) +8.0″",
        f"Δx = {MIDSIDE_CENTRE[0] * 1000:+.1f} µm, Δy = {MIDSIDE_CENTRE[1] * 1000:+.1f} µm",
        "Offset of the fiducial centre from the principal",
        "≤ 25.0 µm conforms",
        "ϑ of the corner marks −14.0″ ± 0.7″ |ϑ| ≤ 30.0″ conforms",
        "mean of 4 plate positions",
    ):
        assert expected in text, expected

    rows = list(csv.DictReader(io.StringIO(lab.get(f"/api/v1/certificates/{number}/csv").text)))
    marks = {r["label"]: r for r in rows if r["row"] == "mark"}
    assert marks["N"]["mark_number"] == "2" and float(marks["N"]["x_mm"]) == x_n
    pairs = {r["label"]: float(r["value"]) for r in rows if r["row"] == "pair"}
    assert pairs == {
        "midside": pytest.approx(MIDSIDE_THETA, abs=1e-6),
        "corner": pytest.approx(CORNER_THETA, abs=1e-6),
    }
    criteria = {r["label"]: r["verdict"] for r in rows if r["row"] == "criterion"}
    assert criteria == {
        "midside_theta": "pass",
        "corner_theta": "pass",
        "centre_offset_radial": "pass",
    }
    radial = next(r for r in rows if r["row"] == "centre_offset" and r["label"] == "radial")
    assert float(radial["value"]) == detail["centre_offset_radial_um"]

    xml = lab.get(f"/api/v1/certificates/{number}/xml").content
    dcc_schema().validate(xml.decode())
    root = ET.fromstring(xml)
    centre = root.find(".//dcc:result[@id='fiducial_centre']", NS)
    assert centre is not None
    values = [float(v.text or "") for v in centre.iterfind(".//si:value", NS)]
    assert values[-1] == detail["centre_offset_radial_um"]
    verdicts = centre.findall(".//dcc:metaData[@refType='basic_conformity']", NS)
    assert len(verdicts) == 3


def test_the_result_page_draws_the_marks_and_the_centre(lab: Lab) -> None:
    stored, _ = _certified(lab)
    page = lab.client.get(
        f"/sessions/{stored['session_id']}/result",
        headers={**lab.auth(Role.VIEWER), "Accept": "text/html"},
    )
    assert page.status_code == 200
    assert "Fiducial marks and centre" in page.text and "The fiducial centre" in page.text
    assert "NW (1)" in page.text
    assert "Radial centre offset" in page.text
