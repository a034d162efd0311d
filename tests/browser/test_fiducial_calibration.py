"""A comparator session of the fiducial calibration in Chromium: the comparator's CSV file
(eight marks by the maker's numbers, four plate positions) imported through the browser,
submitted, the result page with its drawing, then the certificate approved and its PDF
read back with pdftotext: the fiducial table and the centre's verdict."""

from __future__ import annotations

import datetime as dt
import re
import subprocess
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.api.test_comparator_sessions import MIDSIDE_CENTRE, NUMBERING, _csv
from tests.browser.conftest import Server, Shots, new_page, sign_in

pytestmark = pytest.mark.browser


def _records(server: Server) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    today = dt.date.today()
    serial = server.unique("K")
    comparator = server.api(
        "POST",
        "/api/v1/instruments",
        {
            "kind": "comparator",
            "name": f"Comparator {serial}",
            "serial": serial,
            "certificate_number": f"CAL-{serial}",
            "calibrated_on": (today - dt.timedelta(days=20)).isoformat(),
            "due_on": (today + dt.timedelta(days=300)).isoformat(),
            "coordinate_u_mm": 0.0005,
            "scale_error_ppm": 25.0,
            "scale_error_u_ppm": 0.5,
            "squareness_arcsec": 3.0,
            "squareness_u_arcsec": 0.2,
        },
    )
    spec = server.api(
        "POST",
        "/api/v1/specifications",
        {
            "name": server.unique("USGS mapping camera"),
            "tolerance_arcsec": 30.0,
            "corner_tolerance_arcsec": 30.0,
            "centre_tolerance_um": 25.0,
        },
    )
    customer = server.api("POST", "/api/v1/customers", {"name": server.unique("Survey Co.")})
    camera = server.api(
        "POST",
        "/api/v1/cameras",
        {
            "make": "Zeiss",
            "model": "RMK TOP 15",
            "serial": server.unique("RMK"),
            "customer_id": customer["id"],
            "format_width_mm": 230.0,
            "format_height_mm": 230.0,
            "fiducial_layout": "side_and_corner",
            "fiducial_distance_mm": 224.0,
            "fiducial_numbering": NUMBERING,
        },
    )
    return comparator, spec, camera


def test_a_comparator_file_imported_in_the_browser_is_certified(
    browser: Any, server: Server, shot: Shots, tmp_path: Path
) -> None:
    comparator, spec, camera = _records(server)
    plate = tmp_path / "plate.csv"
    plate.write_bytes(_csv((0, 90, 180, 270)))
    broken = tmp_path / "broken.csv"
    broken.write_bytes(_csv((0,)).replace(b"\n8,", b"\n8,x", 1))

    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(server.url + "/sessions/new")
    page.get_by_label("Camera body").select_option(str(camera["id"]))
    page.locator("#method-comparator").check()
    page.get_by_role("button", name="Continue").click()
    page.locator("#f-instrument_id").select_option(str(comparator["id"]))
    page.locator("#f-specification_id").select_option(str(spec["id"]))
    shot(page, "setup")
    page.get_by_role("button", name="Start the session").click()
    page.wait_for_url(re.compile(r"/sessions/\d+$"))
    session_id = int(page.url.rsplit("/", 1)[1])

    page.get_by_role("link", name="Import a comparator CSV file").click()
    assert "NW (1)" in page.locator("svg.frame").inner_html()
    page.locator("#f-file").set_input_files(str(broken))
    page.get_by_role("button", name="Import").click()
    problems = page.locator("#import-problems").inner_text()
    assert "nothing was stored" in problems and re.search(r"line \d+, column 2 \(x\)", problems)
    shot(page, "refused-file")
    page.locator("#f-file").set_input_files(str(plate))
    page.get_by_role("button", name="Import").click()
    page.wait_for_url(re.compile(r"imported_sets=1,2,3,4"))
    shot(page, "imported")
    page.get_by_role("button", name="Submit for review").click()
    page.wait_for_url(re.compile(r"/result"))
    section = page.locator("#fiducial")
    assert "Radial centre offset" in section.inner_text()
    assert section.locator("svg.fiducial-result").count() == 1
    shot(page, "result")
    page.context.close()

    result_id = server.api("GET", f"/api/v1/sessions/{session_id}/result")["id"]
    certificate = server.api(
        "POST", f"/api/v1/sessions/{session_id}/approve", {"result_id": result_id}
    )
    pdf = httpx.get(
        f"{server.url}/api/v1/certificates/{certificate['number']}/pdf",
        headers={"Authorization": f"Bearer {server.token}"},
        timeout=20,
    )
    assert pdf.status_code == 200
    path = tmp_path / "certificate.pdf"
    path.write_bytes(pdf.content)
    text = " ".join(
        subprocess.run(
            ["pdftotext", "-layout", str(path), "-"], check=True, capture_output=True, text=True
        ).stdout.split()
    )
    assert "Fiducial marks" in text and "NW 1" in text and "N 2" in text
    assert "corner marks (NW–SE, SW–NE) −14.0″" in text
    offset = f"Δx = {MIDSIDE_CENTRE[0] * 1000:+.1f} µm, Δy = {MIDSIDE_CENTRE[1] * 1000:+.1f} µm"
    assert offset in text
    assert re.search(
        r"Offset of the fiducial centre from the principal "
        r"\d+\.\d µm ± \d+\.\d µm ≤ 25\.0 µm conforms",
        text,
    ), text
