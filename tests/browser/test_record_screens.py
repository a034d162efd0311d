"""The record screens of issue 15 in Chromium at 1280×900: the wizard's microscope choice
read in full, the verify page's SHA-256 inside its box, the result page of a certified
session naming its certificate and approver, and the camera page with its customer and
no edit while a session waits for review."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import httpx
import pytest

from app.auth.roles import Role
from tests.browser.conftest import Server, Shots, new_page, sign_in
from tests.browser.test_technician_workflow import CONTROL, MEASURING

pytestmark = pytest.mark.browser


def _submitted(server: Server, camera: dict[str, Any]) -> int:
    """A session performed and submitted by the technician, so another may approve it."""
    microscope = server.microscope()
    specs = server.api("GET", "/api/v1/specifications")["items"]
    tech = Role.TECHNICIAN
    session = server.as_role(
        tech,
        "POST",
        "/api/v1/sessions",
        {
            "camera_id": camera["id"],
            "method": "superposition",
            "instrument_id": microscope["id"],
            "specification_id": specs[0]["id"],
        },
    )
    for orientation, values in (("N", CONTROL), ("W", MEASURING)):
        server.as_role(
            tech,
            "POST",
            f"/api/v1/sessions/{session['id']}/reading-sets",
            {
                "orientation": orientation,
                "unit": "div",
                "readings": {m: float(v) for m, v in values.items()},
            },
        )
    server.as_role(tech, "POST", f"/api/v1/sessions/{session['id']}/submit")
    return int(session["id"])


def _inside(inner: dict[str, float], outer: dict[str, float]) -> bool:
    return (
        inner["x"] >= outer["x"] - 0.5
        and inner["x"] + inner["width"] <= outer["x"] + outer["width"] + 0.5
    )


def test_the_wizards_choices_are_read_in_full(browser: Any, server: Server, shot: Shots) -> None:
    camera = server.camera()
    microscope = server.microscope(name="Measuring microscope with the long objective")
    page = new_page(browser)
    sign_in(page, server, "technician")
    page.goto(f"{server.url}/sessions/new?camera_id={camera['id']}")
    select = page.locator("#f-instrument_id")
    select.select_option(str(microscope["id"]))
    # The chosen option's text, measured in the select's own font, fits its box.
    room = select.evaluate(
        """s => {
            const style = getComputedStyle(s);
            const ctx = document.createElement("canvas").getContext("2d");
            ctx.font = style.font;
            const text = ctx.measureText(s.options[s.selectedIndex].text).width;
            const inner = s.clientWidth - parseFloat(style.paddingLeft)
                - parseFloat(style.paddingRight) - 24;  /* the drop-down arrow */
            return inner - text;
        }"""
    )
    assert room >= 0, room
    shot(page, "microscope-in-full")
    page.context.close()


def test_a_certified_session_and_its_camera(
    browser: Any, server: Server, shot: Shots, tmp_path: Path
) -> None:
    owner = server.api("POST", "/api/v1/customers", {"name": server.unique("Survey Flights")})
    camera = server.camera()
    server.api("PATCH", f"/api/v1/cameras/{camera['id']}", {"customer_id": owner["id"]})
    session_id = _submitted(server, camera)
    page = new_page(browser)
    sign_in(page, server, "technician")

    page.goto(f"{server.url}/cameras/{camera['id']}")
    assert page.locator("#camera-customer").inner_text() == owner["name"]
    assert "waits for review" in page.locator("#edit-refused").inner_text()
    assert page.get_by_role("button", name="Edit").is_disabled()
    shot(page, "camera-waiting-for-review")
    page.goto(f"{server.url}/cameras/{camera['id']}/edit")
    assert "cannot be edited" in page.locator("#error-summary").inner_text()
    assert page.locator("#f-model").count() == 0
    shot(page, "edit-refused")

    result_id = server.as_role(Role.REVIEWER, "GET", f"/api/v1/sessions/{session_id}/result")["id"]
    certificate = server.as_role(
        Role.REVIEWER,
        "POST",
        f"/api/v1/sessions/{session_id}/approve",
        {"result_id": result_id},
    )
    page.goto(f"{server.url}/sessions/{session_id}/result")
    block = page.locator("#certified")
    assert "Reviewer" in block.locator(".approver").inner_text()
    shot(page, "certified-result")
    block.get_by_role("link", name=certificate["number"]).click()
    page.wait_for_url(f"**/certificates/{certificate['number']}")
    shot(page, "certificate")

    pdf = httpx.get(
        f"{server.url}/api/v1/certificates/{certificate['number']}/pdf",
        headers={"Authorization": f"Bearer {server.token}"},
        timeout=20,
    )
    path = tmp_path / "certificate.pdf"
    path.write_bytes(pdf.content)
    page.goto(f"{server.url}/verify/{certificate['number']}")
    page.locator("#f-file").set_input_files(str(path))
    page.get_by_role("button", name="Check the file").click()
    digest = page.locator(".notice.ok .digest").first
    digest.wait_for()
    card = page.locator("section.card.narrow").bounding_box()
    box = digest.bounding_box()
    assert card is not None and box is not None
    assert _inside(box, card), (box, card)
    notice = page.locator(".notice.ok").first.bounding_box()
    assert notice is not None and _inside(notice, card), (notice, card)
    shot(page, "verify-digest-wrapped")
    page.context.close()
