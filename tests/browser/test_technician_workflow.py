"""The technician's path in Chromium: a superposition session with a control set, one
reading entered on the wrong side and corrected, submit, the stored result; an overdue
instrument refused; and the whole session again with JavaScript switched off."""

from __future__ import annotations

import re
from typing import Any

import pytest

from tests.browser.conftest import Server, Shots, new_page, open_lab_menu, sign_in

pytestmark = pytest.mark.browser

CONTROL = {"N": "15.15", "W": "14.35", "S": "7.10", "E": "7.85"}
MEASURING = {"N": "14.40", "W": "10.35", "S": "6.05", "E": "10.40"}


def _preview(page: Any) -> Any:
    return page.locator("#preview")


def test_superposition_session_with_a_corrected_wrong_side_reading(
    browser: Any, server: Server, shot: Shots
) -> None:
    camera = server.camera()
    microscope = server.microscope()
    page = new_page(browser)
    page.goto(server.url + "/")  # signed out: sent to the sign-in page
    page.wait_for_url(re.compile(r"/login\?next=/"))
    shot(page, "sign-in")
    sign_in(page, server, "technician")
    shot(page, "dashboard")

    page.get_by_role("link", name="Start a new calibration session").click()
    page.get_by_label("Camera body").select_option(str(camera["id"]))
    # htmx brings step 2 in place once the camera is chosen.
    instrument = page.get_by_label("Microscope")
    instrument.select_option(str(microscope["id"]))
    page.get_by_label("Negative (flash) plate").fill("NEG-7")
    page.get_by_label("Positive (contact) plate").fill("POS-7")
    shot(page, "new-session")
    page.get_by_role("button", name="Start the session").click()
    page.wait_for_url(re.compile(r"/sessions/\d+$"))
    shot(page, "session-steps")

    page.get_by_role("link", name="Enter the control set").click()
    # The live check puts its message next to the field while typing.
    page.locator("#f-value_N").fill("-15.15")
    page.locator("#err-value_N").get_by_text("without a sign").wait_for()
    for mark, value in CONTROL.items():
        page.locator(f"#f-value_{mark}").fill(value)
    page.locator("#err-value_N").wait_for(state="hidden")
    this_set = _preview(page).locator(".this-set")
    this_set.get_by_text("−1.0″").wait_for()
    shot(page, "control-set-preview")
    page.get_by_role("button", name="Save set").click()
    page.wait_for_url(re.compile(r"/sessions/\d+\?saved_set=1"))

    page.get_by_role("link", name="Enter the measuring set").click()
    assert page.locator(".instructions .o-E").is_visible()
    page.get_by_label(re.compile("Positive W — turned clockwise")).check()
    # The words follow the chosen setting: W's instructions, and "positive W" at N.
    assert page.locator(".instructions .o-W").is_visible()
    assert not page.locator(".instructions .o-E").is_visible()
    assert page.locator("#mark-N .o-text").inner_text() == "positive W"
    # By keyboard alone: type, Tab past the clockwise box to the next mark.
    page.locator("#f-value_N").focus()
    page.keyboard.type(MEASURING["N"])
    page.keyboard.press("Tab")
    page.keyboard.press("Tab")
    page.keyboard.type(MEASURING["W"])
    page.keyboard.press("Tab")
    page.keyboard.press("Tab")
    page.keyboard.type(MEASURING["S"])
    page.keyboard.press("Tab")
    page.keyboard.press("Space")  # the wrong-side reading: S ticked "clockwise"
    page.keyboard.press("Tab")
    page.keyboard.type(MEASURING["E"])
    note = page.locator("#cw-note-S")
    assert note.is_visible()
    assert "not turned far enough" in note.inner_text()
    _preview(page).get_by_text("Negative reading.").wait_for()
    shot(page, "wrong-side-reading")
    page.get_by_role("button", name="Save set").click()
    page.wait_for_url(re.compile(r"saved_set=2"))
    assert page.locator("#set-2 .cw-tag").inner_text() == "clockwise"

    page.get_by_role("link", name="Correct set 2").click()
    assert page.locator("#f-cw_S").is_checked()
    page.locator("#f-cw_S").uncheck()
    page.get_by_label("Why is this set corrected?").fill(
        "S was read on the counterclockwise side; the box was ticked by mistake"
    )
    _preview(page).locator(".figures").get_by_text("+6.2″").wait_for()
    shot(page, "correction")
    page.get_by_role("button", name="Save the correction").click()
    page.wait_for_url(re.compile(r"revised_set=2"))
    history = page.locator("#set-2 + tr.revisions")
    assert "ticked by mistake" in history.inner_text()
    shot(page, "history")

    page.get_by_role("button", name="Submit for review").click()
    page.wait_for_url(re.compile(r"/result\?submitted=1"))
    result = page.locator("section.result")
    assert "+6.2″" in result.inner_text()
    assert "89° 59′ 53.8″" in result.inner_text()
    assert "Pass — conforms" in result.inner_text()
    assert "−1.0″" in page.locator("table").first.inner_text()
    shot(page, "result")
    page.goto(server.url + f"/cameras/{camera['id']}")
    assert page.locator("svg.history").count() == 1
    shot(page, "camera-history")
    page.context.close()


def test_an_overdue_instrument_is_refused(browser: Any, server: Server, shot: Shots) -> None:
    camera = server.camera()
    good = server.microscope()
    overdue = server.microscope(overdue=True, name="Old microscope")
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(server.url + f"/sessions/new?camera_id={camera['id']}")
    option = page.locator(f"#f-instrument_id option[value='{overdue['id']}']")
    assert option.is_disabled()
    assert "calibration overdue since" in option.inner_text()
    reason = page.locator("#refused-instruments")
    assert f"{overdue['name']} (serial {overdue['serial']}) cannot be chosen" in reason.inner_text()
    assert page.locator(f"#f-instrument_id option[value='{good['id']}']").is_enabled()
    shot(page, "overdue-not-offered")
    # A page opened before the instrument fell due would still offer it: the server
    # refuses it then, and says why next to the field.
    page.evaluate(
        "id => { const o = document.querySelector(`#f-instrument_id option[value='${id}']`);"
        " o.disabled = false; }",
        overdue["id"],
    )
    page.locator("#f-instrument_id").select_option(str(overdue["id"]))
    page.get_by_role("button", name="Start the session").click()
    error = page.locator("#err-instrument_id")
    error.wait_for()
    assert "was due for calibration on" in error.inner_text()
    assert page.locator("#error-summary").is_visible()
    shot(page, "overdue-refused")
    page.context.close()


def test_a_whole_session_without_javascript(browser: Any, server: Server, shot: Shots) -> None:
    camera = server.camera()
    microscope = server.microscope()
    page = new_page(browser, javascript=False, width=820)  # and on a tablet
    sign_in(page, server, "technician")
    page.goto(server.url + "/sessions/new")
    page.get_by_label("Camera body").select_option(str(camera["id"]))
    page.get_by_role("button", name="Continue").click()
    page.get_by_label("Microscope").select_option(str(microscope["id"]))
    shot(page, "setup")
    page.get_by_role("button", name="Start the session").click()
    page.wait_for_url(re.compile(r"/sessions/\d+$"))

    page.get_by_role("link", name="Enter the control set").click()
    for mark, value in CONTROL.items():
        page.locator(f"#f-value_{mark}").fill(value)
    page.get_by_role("button", name="Check without saving").click()
    assert "−1.0″" in page.locator("#preview").inner_text()
    assert page.locator("#f-value_S").input_value() == CONTROL["S"]
    shot(page, "checked-without-saving")
    page.get_by_role("button", name="Save set").click()
    page.wait_for_url(re.compile(r"saved_set=1"))

    page.get_by_role("link", name="Enter the measuring set").click()
    page.get_by_label(re.compile("Positive W — turned clockwise")).check()
    page.locator("#f-value_N").fill(MEASURING["N"])
    page.locator("#f-value_W").fill("-10.35")  # a typed minus sign: refused, explained
    page.locator("#f-value_S").fill(MEASURING["S"])
    page.get_by_role("button", name="Save set").click()
    assert "without a sign" in page.locator("#err-value_W").inner_text()
    assert "Enter the reading at E" in page.locator("#err-value_E").inner_text()
    shot(page, "errors-next-to-fields")
    page.locator("#f-value_W").fill(MEASURING["W"])
    page.locator("#f-value_E").fill(MEASURING["E"])
    page.get_by_role("button", name="Save set").click()
    page.wait_for_url(re.compile(r"saved_set=2"))
    page.get_by_role("button", name="Submit for review").click()
    page.wait_for_url(re.compile(r"/result"))
    text = page.locator("section.result").inner_text()
    assert "+6.2″" in text and "89° 59′ 53.8″" in text
    shot(page, "result")
    page.context.close()


def test_the_admin_adds_an_instrument_through_the_form(
    browser: Any, server: Server, shot: Shots
) -> None:
    page = new_page(browser, width=820)  # a tablet held upright
    sign_in(page, server, "admin")
    open_lab_menu(page, "Instruments")
    page.get_by_role("link", name="Add an instrument").click()
    page.get_by_label("Name").fill("Measuring microscope M9")
    page.get_by_label("Serial number").fill(server.unique("M9"))
    page.get_by_label("Calibration certificate number").fill("CAL-M9")
    page.get_by_label("Calibrated on").fill("2026-01-10")
    page.get_by_label("Calibration due on").fill("2025-01-10")
    page.get_by_role("button", name="Add instrument").click()
    assert "before the calibration date" in page.locator("#err-due_on").inner_text()
    assert "needs this" in page.locator("#err-division_mm").inner_text()
    shot(page, "instrument-errors")
    page.get_by_label("Calibration due on").fill("2027-01-10")
    page.get_by_label("Division constant k (mm per division)").fill("0.0454")
    page.get_by_label("Standard uncertainty of k (mm)").fill("0.00005")
    page.get_by_role("button", name="Add instrument").click()
    page.wait_for_url(re.compile(r"/instruments/\d+\?saved=1"))
    shot(page, "instrument-saved")
    page.context.close()


def test_the_live_preview_writes_nothing(browser: Any, server: Server, shot: Shots) -> None:
    camera = server.camera()
    microscope = server.microscope()
    specs = server.api("GET", "/api/v1/specifications")["items"]
    session = server.api(
        "POST",
        "/api/v1/sessions",
        {
            "camera_id": camera["id"],
            "method": "superposition",
            "instrument_id": microscope["id"],
            "specification_id": specs[0]["id"],
        },
    )
    server.api(
        "POST",
        f"/api/v1/sessions/{session['id']}/reading-sets",
        {
            "orientation": "N",
            "unit": "div",
            "readings": {m: float(v) for m, v in CONTROL.items()},
        },
    )
    page = new_page(browser)
    sign_in(page, server, "technician")
    query = "&".join(
        ["kind=measuring&orientation=W&unit=div&mode=single"]
        + [f"value_{m}={v}" for m, v in MEASURING.items()]
    )
    url = f"{server.url}/sessions/{session['id']}/sets/preview?{query}"
    # The page asks again at every keystroke: asking repeatedly stores nothing. How fast
    # it answers is measured by `make bench` (the live preview's p99 round trip).
    for _ in range(3):
        response = page.request.get(url, headers={"HX-Request": "true"})
        assert response.ok and "+6.2″" in response.text()
    history = server.api("GET", f"/api/v1/sessions/{session['id']}/reading-sets")
    assert len(history) == 1
    page.context.close()
