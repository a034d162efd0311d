"""The reading-set screens in Chromium at 1280×900: a correction previewed before its
reason is typed, each set's value on the session page before submit, a warning beside the
reading it points at, the side panel's last warning in reach, and keyboard focus never
hidden under the sticky "Save set" bar."""

from __future__ import annotations

import re
from typing import Any

import pytest

from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.browser.test_technician_workflow import CONTROL, MEASURING

pytestmark = pytest.mark.browser


def _session(server: Server, *sets: dict[str, Any]) -> int:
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
    for body in sets:
        server.api("POST", f"/api/v1/sessions/{session['id']}/reading-sets", body)
    return int(session["id"])


def _readings(values: dict[str, str], orientation: str, **signs: float) -> dict[str, Any]:
    return {
        "orientation": orientation,
        "unit": "div",
        "readings": {m: float(v) * signs.get(m, 1.0) for m, v in values.items()},
    }


def _box(page: Any, selector: str) -> dict[str, float]:
    box = page.locator(selector).bounding_box()
    assert box is not None, selector
    return dict(box)


def test_a_correction_is_previewed_before_its_reason(
    browser: Any, server: Server, shot: Shots
) -> None:
    session_id = _session(server, _readings(CONTROL, "N"), _readings(MEASURING, "W", S=-1.0))
    server.api("POST", f"/api/v1/sessions/{session_id}/submit")
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(f"{server.url}/sessions/{session_id}/sets/2/revise")
    preview = page.locator("#preview")
    assert "+256.9″" in preview.locator(".figures").inner_text()
    shot(page, "stored-wrong-side")
    page.locator("#f-cw_S").uncheck()
    preview.locator(".figures").get_by_text("+6.2″").wait_for()
    assert "+6.2″" in preview.locator(".this-set").inner_text()
    assert "The reason for the correction" in preview.locator(".to-save").inner_text()
    shot(page, "previewed-without-reason")
    page.get_by_role("button", name="Check without saving").click()
    page.locator("#preview .this-set").wait_for()
    assert "+6.2″" in page.locator("#preview .figures").inner_text()
    assert "+6.2″" in page.locator("#preview .this-set").inner_text()
    assert "The reason for the correction" in page.locator("#preview .to-save").inner_text()
    assert not page.locator("#f-cw_S").is_checked()
    shot(page, "checked-without-saving")
    page.context.close()


def test_each_sets_value_shows_before_submit(browser: Any, server: Server, shot: Shots) -> None:
    session_id = _session(server, _readings(CONTROL, "N"))
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(f"{server.url}/sessions/{session_id}")
    row = page.locator("#set-value-1")
    assert "−1.0″" in row.inner_text() and "within its U of zero" in row.inner_text()
    shot(page, "control-set-alone")
    server.api("POST", f"/api/v1/sessions/{session_id}/reading-sets", _readings(MEASURING, "W"))
    page.reload()
    assert "+6.2″" in page.locator("#set-value-2").inner_text()
    assert page.get_by_role("button", name="Submit for review").is_enabled()
    shot(page, "before-submit")
    page.context.close()


EDGES = {"N": ("14.30", "14.50"), "W": ("10.25", "10.45"), "S": ("5.95", "6.15")}


def test_a_misread_edge_is_shown_at_e(browser: Any, server: Server, shot: Shots) -> None:
    session_id = _session(server, _readings(CONTROL, "N"))
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(f"{server.url}/sessions/{session_id}/sets/new?kind=measuring")
    page.get_by_label(re.compile("Positive W — turned clockwise")).check()
    page.locator("#mode-pair").check()
    for mark, (near, far) in {**EDGES, "E": ("10.10", "10.90")}.items():
        page.locator(f"#f-near_{mark}").fill(near)
        page.locator(f"#f-far_{mark}").fill(far)
    beside = page.locator("#warn-near_E")
    beside.get_by_text("most likely at E").wait_for()
    assert page.locator("#warn-far_E").is_visible()
    assert not page.locator("#warn-near_N").is_visible()
    described = page.locator("#f-near_E").get_attribute("aria-describedby") or ""
    assert "warn-near_E" in described.split()
    assert "most likely at E" in page.locator("#preview .warnings").inner_text()
    page.locator("#mark-E").scroll_into_view_if_needed()
    shot(page, "warning-at-e")
    page.context.close()


def test_the_panels_last_warning_is_in_reach(browser: Any, server: Server, shot: Shots) -> None:
    session_id = _session(server)  # no control set
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(f"{server.url}/sessions/{session_id}/sets/new?kind=measuring")
    for mark, value in MEASURING.items():
        page.locator(f"#f-value_{mark}").fill(value)
    warning = page.locator("#preview .w-no-control-set")
    warning.wait_for()
    for scroll in (0, 600, 10_000):  # the top of the page, midway, the bottom
        page.evaluate("y => window.scrollTo(0, y)", scroll)
        warning.scroll_into_view_if_needed()
        panel = _box(page, "#preview")
        shown = _box(page, "#preview .w-no-control-set")
        assert panel["y"] + panel["height"] <= 900 + 0.5, (scroll, panel)
        assert (
            shown["y"] >= panel["y"]
            and shown["y"] + shown["height"] <= min(900, panel["y"] + panel["height"]) + 0.5
        ), (scroll, panel, shown)
    shot(page, "no-control-set-warning")
    page.context.close()


def test_keyboard_focus_stays_above_the_save_bar(browser: Any, server: Server, shot: Shots) -> None:
    session_id = _session(server, _readings(CONTROL, "N"))
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(f"{server.url}/sessions/{session_id}/sets/new?kind=measuring")
    page.locator("#f-value_N").focus()
    seen = []
    # Forward through the readings and their boxes, then back again: q2 is W, q4 is E.
    for key in ["Tab"] * 7 + ["Shift+Tab"] * 7:
        page.keyboard.press(key)
        focused = page.evaluate("document.activeElement.id")
        if focused in {"f-value_W", "f-cw_W", "f-value_E", "f-cw_E"}:
            seen.append(focused)
            box = _box(page, f"#{focused}")
            bar = _box(page, ".sticky-actions")
            assert box["y"] >= 0 and box["y"] + box["height"] <= bar["y"], (key, focused, box, bar)
            if focused == "f-cw_E":
                shot(page, "focus-on-q4-box")
    assert {"f-value_W", "f-cw_W", "f-value_E", "f-cw_E"} <= set(seen)
    page.context.close()
