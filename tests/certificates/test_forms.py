"""The three forms rendered from one content, without a database: the DCC validates
against the official schema for every kind of certificate, the CSV and the PDF say the
same numbers, and a form that would not validate is never issued."""

from __future__ import annotations

import csv
import datetime as dt
import io
import math
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
from pypdf import PdfReader

from app.calculations.fiducial_schemas import PAPER_REQUEST
from app.certificates import numbering
from app.certificates.content.document import add_months
from app.certificates.formats.csv import render_csv
from app.certificates.formats.dcc.document import render_dcc
from app.certificates.formats.dcc.elements import CONFORMITY, DCC_NS, SI_NS
from app.certificates.formats.dcc.validation import validate
from app.certificates.formats.pdf import render_print_html
from app.certificates.formats.rendering import CertificateNotIssuableError, render_forms
from app.cross import PRINT_CENTRE as CENTRE
from app.cross import exaggeration_for
from app.cross import exaggeration_for as exaggeration
from app.cross import print_cross_svg as cross_svg
from app.reductions.angles import ARCSEC_PER_RAD
from tests.certificates.conftest import dcc_schema, pdf_text
from tests.certificates.sample import sample_content

NS = {"dcc": DCC_NS, "si": SI_NS}
PDFAID = "{http://www.aiim.org/pdfa/ns/id/}"

COMPARATOR_REQUEST: dict[str, Any] = {
    "method": "comparator",
    "reading_u_mm": 0.001,
    "tolerance_arcsec": 30.0,
    "decision_rule": "guard_band",
    "coordinates_mm": {
        "N": [113.0, 0.0],
        "W": [0.004, 112.9],
        "S": [-113.0, 0.0],
        "E": [0.0, -113.1],
    },
}
MASTER_REQUEST: dict[str, Any] = {
    **PAPER_REQUEST,
    "method": "right_angle_master",
    "master_deviation_arcsec": 1.5,
    "master_u_arcsec": 0.5,
    "sets": [PAPER_REQUEST["sets"][1]],
}
GUARD_BAND_REQUEST: dict[str, Any] = {
    **PAPER_REQUEST,
    "tolerance_arcsec": 8.0,
    "decision_rule": "guard_band",
}
KINDS = {
    "paper example": {},
    "amendment with recalibration": {"amendment": True, "recalibration": True},
    "comparator, guard band": {"request": COMPARATOR_REQUEST},
    "right-angle master": {"request": MASTER_REQUEST},
    "conditional verdict": {"request": GUARD_BAND_REQUEST},
}


def _theta_reals(xml: bytes) -> dict[str, float]:
    root = ET.fromstring(xml)
    result = root.find(".//dcc:result[@id='theta']", NS)
    assert result is not None
    return {
        real.findtext("si:unit", namespaces=NS) or "": float(real.findtext("si:value", "", NS))
        for real in result.iterfind(".//si:hybrid/si:real", NS)
    }


@pytest.mark.parametrize("kind", list(KINDS))
def test_the_dcc_validates_against_the_official_schema(kind: str) -> None:
    content = sample_content(**KINDS[kind])
    xml = render_dcc(content)
    dcc_schema().validate(xml.decode())
    validate(xml)

    root = ET.fromstring(xml)
    assert root.get("schemaVersion") == "3.2.0"
    assert root.findtext(".//dcc:coreData/dcc:uniqueIdentifier", namespaces=NS) == content.number
    reals = _theta_reals(xml)
    assert reals["\\radian"] == content.results.theta_rad
    assert math.isclose(reals["\\arcsecond"], content.results.theta_rad * ARCSEC_PER_RAD)
    verdict = root.findtext(".//dcc:statement[@refType='basic_conformity']/dcc:conformity", "", NS)
    assert verdict == CONFORMITY[content.conformity.verdict]
    previous = root.find(".//dcc:coreData/dcc:previousReport", NS)
    recalibration = root.find(".//dcc:statement[@refType='basic_recalibration']", NS)
    assert (previous is not None) == content.is_amendment
    assert (recalibration is not None) == (content.recalibration is not None)


def test_the_guard_band_example_is_conditional() -> None:
    content = sample_content(request=GUARD_BAND_REQUEST)
    assert content.conformity.verdict == "conditional_pass"
    assert b"<dcc:conformity>conditionalPass</dcc:conformity>" in render_dcc(content)


def test_a_dcc_that_would_not_validate_is_never_issued() -> None:
    content = sample_content()
    broken = content.model_copy(update={"item": content.item.model_copy(update={"model": ""})})
    with pytest.raises(CertificateNotIssuableError, match="does not validate"):
        render_forms(broken)


def test_the_csv_has_one_row_per_result_agreeing_with_the_content() -> None:
    content = sample_content()
    rows = list(csv.DictReader(io.StringIO(render_csv(content).decode("utf-8"))))
    results = content.results
    assert [r["row"] for r in rows] == ["result"] + ["control"] * len(results.controls) + [
        "set"
    ] * len(results.sets) + ["instrument"] * len(content.instruments)
    microscope = rows[-len(content.instruments)]
    used = content.instruments[0]
    assert microscope["instrument_certificate_number"] == used.certificate_number
    assert microscope["instrument_due_on"] == used.due_on.isoformat()
    first = rows[0]
    assert first["certificate_number"] == content.number
    assert float(first["theta_rad"]) == results.theta_rad
    assert first["theta_arcsec"] == "6.2"
    assert first["expanded_uncertainty_arcsec"] == f"{results.expanded_uncertainty_arcsec:.1f}"
    assert first["verdict"] == "pass"
    assert first["first_quadrant_dms"] == "89° 59′ 53.8″"
    assert rows[1]["theta_arcsec"] == "-1.0"


def test_the_pdf_is_pdfa_3b_and_carries_the_other_two_forms(tmp_path: Path) -> None:
    content = sample_content(amendment=True)
    forms = render_forms(content)
    reader = PdfReader(io.BytesIO(forms.pdf))

    metadata = reader.trailer["/Root"]["/Metadata"].get_object().get_data()
    descriptions = ET.fromstring(
        metadata[metadata.index(b"<rdf:RDF") : metadata.index(b"</rdf:RDF>") + 10]
    )
    ids = {
        key: value
        for element in descriptions
        for key, value in element.attrib.items()
        if key.startswith(PDFAID)
    }
    assert ids == {f"{PDFAID}part": "3", f"{PDFAID}conformance": "B"}
    assert reader.attachments[f"{content.number}.xml"] == [forms.xml]
    assert reader.attachments[f"{content.number}.csv"] == [forms.csv]

    text = pdf_text(forms.pdf, tmp_path)
    pages = text.split("\f")[: forms.page_count]
    assert forms.page_count == len(reader.pages)
    for n, page in enumerate(pages, start=1):
        assert f"Certificate {content.number}" in page
        assert f"Page {n} of {forms.page_count}" in page
    assert f"End of certificate {content.number}" in pages[-1]
    for expected in (
        "ϑ = +6.2″, U = 4.1″ (k = 2)",
        "89° 59′ 53.8″",
        "Verdict: Pass",
        "supersedes certificate CAMCAL-2026-0007",
        "Tess Technician",
        "Rita Reviewer",
        "CAL-M1-2026",
        "The results relate only to the item calibrated.",
        "shall not be reproduced except in full",
    ):
        assert expected in " ".join(text.split()), expected


def test_no_recalibration_date_unless_the_customer_asked() -> None:
    without = sample_content()
    assert without.recalibration is None
    assert "Recalibration" not in render_print_html(without)
    assert b"basic_recalibration" not in render_dcc(without)
    with_date = sample_content(recalibration=True)
    assert "by 2028-03-10, as the customer requested" in render_print_html(with_date)
    assert b"<dcc:period>P24M</dcc:period>" in render_dcc(with_date)


def _w_end(svg: str) -> tuple[float, float]:
    """The end of the blue WE arm nearer the top of the picture (the W mark)."""
    line = re.search(r'<line stroke="#0b5cad"[^>]*/>', svg)
    assert line is not None
    values = dict(re.findall(r'(x1|y1|x2|y2)="([-\d.]+)"', line.group(0)))
    x1, y1, x2, y2 = (float(values[k]) for k in ("x1", "y1", "x2", "y2"))
    return (x1, y1) if y1 < y2 else (x2, y2)


@pytest.mark.parametrize(("theta", "towards_n"), [(6.2, True), (-6.2, False)])
def test_the_drawing_closes_the_first_quadrant_when_theta_is_positive(
    theta: float, towards_n: bool
) -> None:
    x, _ = _w_end(cross_svg(theta, f"{theta:+.1f}″"))
    # N is drawn on the right: a smaller first quadrant N–O–W tilts W towards it.
    assert (x > CENTRE) is towards_n
    # One rule with the result page: a round 1-2-5 factor, the arm drawn 4.8° to 12° off.
    assert exaggeration(theta) == exaggeration_for(theta) == 5000
    assert 4.8 < exaggeration(theta) * abs(theta) / 3600.0 <= 12.0


def test_a_zero_deviation_is_drawn_true_to_scale() -> None:
    assert exaggeration(0.0) == 1.0
    x, _ = _w_end(cross_svg(0.0, "0.0″"))
    assert x == pytest.approx(CENTRE)


@pytest.mark.parametrize(
    ("day", "months", "expected"),
    [
        (dt.date(2026, 1, 31), 1, dt.date(2026, 2, 28)),
        (dt.date(2028, 1, 31), 1, dt.date(2028, 2, 29)),
        (dt.date(2026, 11, 15), 3, dt.date(2027, 2, 15)),
        (dt.date(2026, 3, 10), 24, dt.date(2028, 3, 10)),
    ],
)
def test_recalibration_months(day: dt.date, months: int, expected: dt.date) -> None:
    assert add_months(day, months) == expected


def test_numbers_and_revisions() -> None:
    base = numbering.base_number(2026, 7)
    assert base == "CAMCAL-2026-0007"
    assert numbering.revision_number(base, 0) == base
    assert numbering.revision_number(base, 1) == "CAMCAL-2026-0007-R1"
    assert numbering.is_certificate_number("CAMCAL-2026-0007-R12")
    assert not numbering.is_certificate_number("CAMCAL-2026-0007-R0")
    assert not numbering.is_certificate_number("camcal-2026-7")


@pytest.mark.slow  # a new interpreter rendering three certificates: left out of test-quick
def test_a_process_that_rendered_certificates_exits_cleanly(tmp_path: Path) -> None:
    # The reused font configurations must be freed before interpreter teardown, or the
    # process (a server shutting down, the CLI) dies with a segmentation fault.
    script = (
        "import threading\n"
        "from app.certificates.formats.rendering import render_forms\n"
        "from tests.certificates.test_forms import COMPARATOR_REQUEST, sample_content\n"
        "t = threading.Thread(target=lambda: render_forms(sample_content()))\n"
        "t.start(); t.join()\n"
        "render_forms(sample_content())\n"
        "render_forms(sample_content(request=COMPARATOR_REQUEST))\n"
    )
    root = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-c", script], cwd=root, capture_output=True)
    assert done.returncode == 0, done.stderr.decode()[-2000:]
