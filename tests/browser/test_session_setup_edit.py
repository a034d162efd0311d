"""A draft session's set-up edited in Chromium: from the session's page, a value refused
beside its field, then saved."""

from __future__ import annotations

import datetime as dt
from typing import Any

import pytest

from app.auth.roles import Role
from tests.browser.conftest import Server, Shots, new_page, sign_in

pytestmark = pytest.mark.browser


def test_the_technician_edits_a_drafts_set_up(browser: Any, server: Server, shot: Shots) -> None:
    camera = server.camera()
    microscope = server.microscope()
    specification = server.api("GET", "/api/v1/specifications")["items"][0]
    session = server.as_role(
        Role.TECHNICIAN,
        "POST",
        "/api/v1/sessions",
        {
            "camera_id": camera["id"],
            "method": "superposition",
            "instrument_id": microscope["id"],
            "specification_id": specification["id"],
            "negative_plate_id": "NEG-1",
            "performed_on": dt.date.today().isoformat(),
        },
    )
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(f"{server.url}/sessions/{session['id']}")
    page.get_by_role("link", name="Edit the set-up").click()
    page.wait_for_url(f"{server.url}/sessions/{session['id']}/edit")
    page.get_by_label("Negative (flash) plate").fill("NEG-7")
    page.get_by_label("Relative humidity").fill("150")
    shot(page, "filled")
    page.get_by_role("button", name="Save the set-up").click()
    error = page.locator("#err-humidity_pct")
    error.wait_for()
    assert "100" in error.inner_text()
    assert page.get_by_label("Negative (flash) plate").input_value() == "NEG-7"
    shot(page, "refused")

    page.get_by_label("Relative humidity").fill("45")
    page.get_by_role("button", name="Save the set-up").click()
    page.wait_for_url(f"{server.url}/sessions/{session['id']}?saved_setup=1")
    shot(page, "saved")
    assert page.get_by_role("status").filter(has_text="Set-up saved.").is_visible()
    assert "negative NEG-7" in page.locator("dl.facts").inner_text()
    stored = server.api("GET", f"/api/v1/sessions/{session['id']}")
    assert stored["negative_plate_id"] == "NEG-7" and stored["humidity_pct"] == 45
