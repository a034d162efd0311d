"""As found and as left in Chromium: a comparator file imported as found, the camera
adjusted, a second file imported as left (the condition chosen by its label, as a
keyboard or screen-reader user would), submitted; the result page and the certificate's
PDF (read back with pdftotext) state both, the verdict on the as left."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.api.test_comparator_sessions import _csv
from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.browser.test_fiducial_calibration import _records

pytestmark = pytest.mark.browser


def test_as_found_and_as_left_files_in_the_browser(
    browser: Any, server: Server, shot: Shots, tmp_path: Path
) -> None:
    comparator, spec, camera = _records(server)
    # As found, mark 2 (N) sits 12 µm off towards +y: the midside ϑ is then about 11″ off.
    lines = []
    for line in _csv((0,)).decode().splitlines():
        mark, *rest = line.split(",")
        if mark == "2":
            x, y, position = rest
            line = f"2,{x},{float(y) + 0.012:.10f},{position}"
        lines.append(line)
    (tmp_path / "found.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "left.csv").write_bytes(_csv((0, 180)))

    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(server.url + "/sessions/new")
    page.get_by_label("Camera body").select_option(str(camera["id"]))
    page.locator("#method-comparator").check()
    page.get_by_role("button", name="Continue").click()
    page.locator("#f-instrument_id").select_option(str(comparator["id"]))
    page.locator("#f-specification_id").select_option(str(spec["id"]))
    page.get_by_role("button", name="Start the session").click()
    page.wait_for_url(re.compile(r"/sessions/\d+$"))
    session_id = int(page.url.rsplit("/", 1)[1])

    for name, condition, sets in (("found.csv", "as_found", "1"), ("left.csv", "as_left", "2,3")):
        page.get_by_role("link", name="Import a comparator CSV file").click()
        page.get_by_label("Condition of the camera, for every set of the file").select_option(
            condition
        )
        page.locator("#f-file").set_input_files(str(tmp_path / name))
        page.get_by_role("button", name="Import").click()
        page.wait_for_url(re.compile(rf"imported_sets={sets}"))
    sets = page.locator("#sets").inner_text()
    assert "as found" in sets and "as left" in sets
    shot(page, "both-conditions")
    page.get_by_role("button", name="Submit for review").click()
    page.wait_for_url(re.compile(r"/result"))
    assert "as left (after adjustment)" in page.locator("#h-result").inner_text()
    assert "As found (before adjustment)" in page.locator("#as-found").inner_text()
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
    assert "Results: as left (after adjustment)" in text
    assert "Results: as found (before adjustment)" in text
    assert "The statement of conformity is made on the camera as left" in text
    assert "Verdict (as left):" in text and "As found:" in text
