"""The acceptance of the lab's signature, in Chromium: a reviewer approves a session on
the review page, downloads the certificate's PDF and DCC from its page, and the
customer's own tools accept both (pdfsig: valid, the whole document signed; xmlsec1 with
the self-signed certificate) and refuse both after a one-byte change. The signed DCC
still validates against the shipped schemas, and the PDF is still PDF/A-3b."""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Any

import pytest
from pypdf import PdfReader

from app.auth.roles import Role
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING
from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.browser.test_review_and_correction import approve_on_review_page
from tests.certificates.conftest import dcc_schema
from tests.signing.forms import one_byte_changed, run, write

pytestmark = pytest.mark.browser

PDFSIG = ["pdfsig"]
XMLSEC_VERIFY = ["xmlsec1", "--verify", "--enabled-key-data", "x509", "--insecure"]


def _submitted_session(server: Server) -> int:
    """A technician's session of the paper's two sets, submitted for review."""
    customer = server.api(
        "POST",
        "/api/v1/customers",
        {"name": server.unique("Signed Mapping Co"), "address": "5 Photo Lane, Reston"},
    )
    camera = server.camera()
    server.api("PATCH", f"/api/v1/cameras/{camera['id']}", {"customer_id": customer["id"]})
    microscope = server.microscope()
    specifications = server.api("GET", "/api/v1/specifications")["items"]
    session = server.as_role(
        Role.TECHNICIAN,
        "POST",
        "/api/v1/sessions",
        {
            "camera_id": camera["id"],
            "method": "superposition",
            "instrument_id": microscope["id"],
            "specification_id": specifications[0]["id"],
            "negative_plate_id": "NEG-1",
            "positive_plate_id": "POS-1",
            "temperature_c": 20.5,
            "humidity_pct": 45.0,
        },
    )
    for reading_set in (PAPER_CONTROL, PAPER_MEASURING):
        server.as_role(
            Role.TECHNICIAN,
            "POST",
            f"/api/v1/sessions/{session['id']}/reading-sets",
            reading_set,
        )
    server.as_role(Role.TECHNICIAN, "POST", f"/api/v1/sessions/{session['id']}/submit", {})
    return int(session["id"])


def _download(page: Any, name: str, tmp_path: Path) -> bytes:
    with page.expect_download() as info:
        page.get_by_role("link", name=name).click()
    path = tmp_path / info.value.suggested_filename
    info.value.save_as(path)
    return path.read_bytes()


def test_a_certificate_approved_in_the_browser_is_signed_in_both_forms(
    browser: Any, server: Server, shot: Shots, tmp_path: Path
) -> None:
    session_id = _submitted_session(server)
    page = new_page(browser)
    sign_in(page, server, "reviewer")
    page.goto(server.url + "/reviews")
    shot(page, "review-queue")
    page.get_by_role("link", name=f"Review CS-{session_id:06d}").click()
    approve_on_review_page(page)
    number = re.search(r"CAMCAL-\d{4}-\d{4}", page.url)[0]  # type: ignore[index]
    page.get_by_text(f"Certificate {number} was issued.").wait_for()
    shot(page, "issued")

    pdf = _download(page, "Download PDF", tmp_path)
    xml = _download(page, "DCC XML", tmp_path)

    checked = run(PDFSIG, write(tmp_path, f"{number}.pdf", pdf))
    assert "Signature is Valid" in checked.stdout, checked.stdout + checked.stderr
    assert "Total document signed" in checked.stdout, checked.stdout
    assert "Test calibration laboratory signing key" in checked.stdout
    verified = run(XMLSEC_VERIFY, write(tmp_path, f"{number}.xml", xml))
    assert verified.returncode == 0, verified.stderr
    dcc_schema().validate(io.BytesIO(xml))

    # Still PDF/A-3b, carrying exactly the signed DCC.
    reader = PdfReader(io.BytesIO(pdf))
    xmp = reader.trailer["/Root"]["/Metadata"].get_object().get_data()
    assert re.search(rb"pdfaid:part(>|=\")3", xmp) and re.search(
        rb"pdfaid:conformance(>|=\")B", xmp
    )
    assert reader.pdf_header == "%PDF-1.7"
    assert reader.attachments[f"{number}.xml"] == [xml]

    # One byte changed: both tools refuse.
    changed_pdf = one_byte_changed(pdf, len(pdf) // 3)
    refused = run(PDFSIG, write(tmp_path, "changed.pdf", changed_pdf))
    assert "Signature is Valid" not in refused.stdout, refused.stdout
    at = xml.index(f">{number}<".encode()) + 1
    refused_xml = run(XMLSEC_VERIFY, write(tmp_path, "changed.xml", one_byte_changed(xml, at)))
    assert refused_xml.returncode != 0

    # The public verification page says the same of the downloaded PDF.
    public = new_page(browser)
    public.goto(f"{server.url}/verify/{number}")
    public.get_by_label("Certificate file (PDF, CSV or DCC XML)").set_input_files(
        str(tmp_path / f"{number}.pdf")
    )
    public.get_by_role("button", name="Check the file").click()
    public.get_by_text("The PDF’s signature is valid").wait_for()
    shot(public, "verified")
