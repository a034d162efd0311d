"""Issue #14's "Done when", in Chromium, by the browser alone: the admin creates the
customer, the instrument with its calibration, the camera, a session with its readings and
submits it; the instrument is recalibrated before the review; a second person approves;
the certificate names the calibration in force when the readings were taken, not the
recalibration."""

from __future__ import annotations

import datetime as dt
import re
from pathlib import Path
from typing import Any

import pytest

from tests.browser.conftest import (
    Server,
    Shots,
    approve_on_review_page,
    new_page,
    open_lab_menu,
    sign_in,
)
from tests.certificates.conftest import pdf_text

pytestmark = pytest.mark.browser

TODAY = dt.date.today()
CONTROL = {"N": "15.15", "W": "14.35", "S": "7.10", "E": "7.85"}
MEASURING = {"N": "14.40", "W": "10.35", "S": "6.05", "E": "10.40"}
FIRST = {
    "certificate": "CAL-WL-2026",
    "calibrated_on": (TODAY - dt.timedelta(days=100)).isoformat(),
    "due_on": (TODAY + dt.timedelta(days=265)).isoformat(),
    "constant": "k = 0.0454 mm per division, u(k) = 0.000 05 mm",
}
PERFORMED_ON = (TODAY - dt.timedelta(days=2)).isoformat()
RECALIBRATION = {
    "certificate": "CAL-WL-2027",
    "calibrated_on": (TODAY - dt.timedelta(days=1)).isoformat(),
    "due_on": (TODAY + dt.timedelta(days=364)).isoformat(),
}
PDF = b"%PDF-1.4\n%%EOF\n"


def approve_in_browser(page: Any, server: Server, session_id: int) -> str:
    """The reviewer opens ``session_id`` from the review queue, confirms, signs with the
    password and approves on its review page; the certificate's number."""
    page.goto(server.url + "/reviews")
    page.locator(f'a[href="/reviews/{session_id}"]').first.click()
    page.wait_for_url(re.compile(rf"/reviews/{session_id}$"))
    approve_on_review_page(page)
    found = re.search(r"CAMCAL-\d{4}-\d{4}", page.url)
    assert found is not None
    return found[0]


def _instrument_block(pdf: str, serial: str) -> str:
    """The certificate's line for the instrument of ``serial``, spaces collapsed."""
    flat = " ".join(pdf.split())
    start = flat.index("Instrument (traceability)")
    block = flat[start : flat.index("Results", start)]
    assert serial in block, block
    return block


def test_the_whole_lab_in_the_browser(
    browser: Any, server: Server, shot: Shots, tmp_path: Path
) -> None:
    customer_name = server.unique("Whole Lab Mapping")
    camera_serial = server.unique("RMK-WL")
    microscope_serial = server.unique("M-WL")
    page = new_page(browser)
    sign_in(page, server, "admin")
    shot(page, "signed-in")

    page.get_by_role("navigation").get_by_role("link", name="Customers").click()
    page.get_by_role("link", name="Add a customer").click()
    page.locator("#f-name").fill(customer_name)
    page.get_by_label("Postal address (as printed on certificates)").fill("7 Survey Road, Reston")
    page.get_by_label("Contact e-mail").fill("ops@whole-lab.test")
    shot(page, "customer-form")
    page.get_by_role("button", name="Add customer").click()
    page.wait_for_url(re.compile(r"/customers/\d+"))
    shot(page, "customer-saved")

    open_lab_menu(page, "Instruments")
    page.get_by_role("link", name="Add an instrument").click()
    page.locator("#f-name").fill("Measuring microscope WL")
    page.get_by_label("Serial number").fill(microscope_serial)
    page.get_by_label("Calibration certificate number").fill(FIRST["certificate"])
    page.get_by_label("Issued by (calibration laboratory)").fill("National Metrology Lab")
    page.get_by_label("Calibrated on").fill(FIRST["calibrated_on"])
    page.get_by_label("Calibration due on").fill(FIRST["due_on"])
    page.get_by_label("Division constant k (mm per division)").fill("0.0454")
    page.get_by_label("Standard uncertainty of k (mm)").fill("0.00005")
    shot(page, "instrument-form")
    page.get_by_role("button", name="Add instrument").click()
    page.wait_for_url(re.compile(r"/instruments/\d+\?saved=1"))
    instrument_url = page.url.split("?")[0]
    history = page.locator("table.calibration-history")
    assert FIRST["certificate"] in history.inner_text()
    assert "National Metrology Lab" in history.inner_text()
    shot(page, "instrument-with-its-calibration")

    page.get_by_role("navigation").get_by_role("link", name="Cameras").click()
    page.get_by_role("link", name="Register a camera body").click()
    page.locator("#f-make").fill("Zeiss")
    page.locator("#f-model").fill("RMK A 15/23")
    page.locator("#f-serial").fill(camera_serial)
    page.get_by_label("Customer").select_option(label=customer_name)
    page.get_by_label("Format width").fill("230")
    page.get_by_label("Format height").fill("230")
    page.get_by_label("Distance between opposite marks (s)").fill("226")
    shot(page, "camera-form")
    page.get_by_role("button", name="Register camera body").click()
    page.wait_for_url(re.compile(r"/cameras/\d+"))
    camera_id = page.url.split("?")[0].rsplit("/", 1)[1]
    shot(page, "camera-saved")

    page.get_by_role("navigation").get_by_role("link", name="Dashboard").click()
    page.get_by_role("link", name="Start a new calibration session").click()
    page.get_by_label("Camera body").select_option(camera_id)
    page.get_by_label("Microscope").select_option(instrument_url.rsplit("/", 1)[1])
    page.get_by_label("Negative (flash) plate").fill("NEG-WL")
    page.get_by_label("Positive (contact) plate").fill("POS-WL")
    page.get_by_label("Performed on").fill(PERFORMED_ON)
    shot(page, "new-session")
    page.get_by_role("button", name="Start the session").click()
    page.wait_for_url(re.compile(r"/sessions/\d+$"))
    session_id = int(page.url.rsplit("/", 1)[1])
    assert FIRST["certificate"] in page.locator(".calibration-used").inner_text()

    page.get_by_role("link", name="Enter the control set").click()
    for mark, value in CONTROL.items():
        page.locator(f"#f-value_{mark}").fill(value)
    shot(page, "control-set")
    page.get_by_role("button", name="Save set").click()
    page.wait_for_url(re.compile(r"saved_set=1"))
    page.get_by_role("link", name="Enter the measuring set").click()
    page.get_by_label(re.compile("Positive W — turned clockwise")).check()
    for mark, value in MEASURING.items():
        page.locator(f"#f-value_{mark}").fill(value)
    shot(page, "measuring-set")
    page.get_by_role("button", name="Save set").click()
    page.wait_for_url(re.compile(r"saved_set=2"))
    page.get_by_role("button", name="Submit for review").click()
    page.wait_for_url(re.compile(r"/result\?submitted=1"))
    assert "+6.2″" in page.locator("section.result").inner_text()
    shot(page, "submitted")

    # Between the measurement and the approval the microscope is recalibrated.
    page.goto(instrument_url)
    form = page.locator("form.calibration-form")
    form.get_by_label("Calibration certificate number").fill(RECALIBRATION["certificate"])
    form.get_by_label("Calibrated on").fill(RECALIBRATION["calibrated_on"])
    form.get_by_label("Calibration due on").fill(RECALIBRATION["due_on"])
    form.get_by_label("Division constant k (mm per division)").fill("0.0461")
    form.get_by_label("Standard uncertainty of k (mm)").fill("0.00004")
    certificate_file = tmp_path / "cal-wl-2027.pdf"
    certificate_file.write_bytes(PDF)
    form.get_by_label("The certificate as a file (PDF, PNG, JPEG or XML)").set_input_files(
        str(certificate_file)
    )
    shot(page, "recalibration-form")
    form.get_by_role("button", name="Record the calibration").click()
    page.wait_for_url(re.compile(r"/instruments/\d+\?saved=1"))
    rows = page.locator("table.calibration-history tbody tr")
    assert RECALIBRATION["certificate"] in rows.nth(0).inner_text()
    assert "current" in rows.nth(0).inner_text()
    assert "cal-wl-2027.pdf" in rows.nth(0).inner_text()
    shot(page, "recalibrated")
    page.context.close()

    reviewer = new_page(browser)
    sign_in(reviewer, server, "reviewer")
    reviewer.goto(server.url + "/reviews")
    shot(reviewer, "review-queue")
    number = approve_in_browser(reviewer, server, session_id)
    reviewer.get_by_text(f"Certificate {number} was issued.").wait_for()
    shot(reviewer, "certificate-issued")

    with reviewer.expect_download() as info:
        reviewer.get_by_role("link", name="Download PDF").click()
    path = tmp_path / "certificate.pdf"
    info.value.save_as(path)
    block = _instrument_block(pdf_text(path.read_bytes(), tmp_path), microscope_serial)
    # The calibration in force on the day of the readings, as it was entered.
    assert FIRST["certificate"] in block
    assert f"{FIRST['calibrated_on']} {FIRST['due_on']}" in block
    assert FIRST["constant"] in block
    assert RECALIBRATION["certificate"] not in block and "0.0461" not in block
    reviewer.goto(f"{server.url}/sessions/{session_id}")
    assert FIRST["certificate"] in reviewer.locator(".calibration-used").inner_text()
    shot(reviewer, "session-names-its-calibration")
    reviewer.context.close()
