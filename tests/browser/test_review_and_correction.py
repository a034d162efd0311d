"""Review and correction of a certified session, in Chromium: a reviewer opens the review
page of a submitted session, is refused with a wrong password and approves with the right
one; the technician then finds a reading wrong on the certified session, opens a
correction (ISO/IEC 17025 §7.8.8), corrects the set and submits; the reviewer approves the
correction into an amended certificate, which verifies, and the superseded certificate's
verify page names its successor."""

from __future__ import annotations

import re
from typing import Any

import pytest

from app.auth.roles import Role
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING
from tests.browser.conftest import (
    CERTIFICATE_URL,
    Server,
    Shots,
    approve_on_review_page,
    new_page,
    sign_in,
)

pytestmark = pytest.mark.browser


def _submitted_with_a_misread(server: Server) -> int:
    """A technician's session whose measuring set has E misread by 2 div."""
    specification = server.api("GET", "/api/v1/specifications")["items"][0]
    session = server.as_role(
        Role.TECHNICIAN,
        "POST",
        "/api/v1/sessions",
        {
            "camera_id": server.camera()["id"],
            "method": "superposition",
            "instrument_id": server.microscope()["id"],
            "specification_id": specification["id"],
            "temperature_c": 20.5,
            "humidity_pct": 45.0,
        },
    )
    sid = int(session["id"])
    misread = {**PAPER_MEASURING, "readings": {**PAPER_MEASURING["readings"], "E": 12.40}}  # type: ignore[dict-item]
    for reading_set in (PAPER_CONTROL, misread):
        server.as_role(Role.TECHNICIAN, "POST", f"/api/v1/sessions/{sid}/reading-sets", reading_set)
    server.as_role(Role.TECHNICIAN, "POST", f"/api/v1/sessions/{sid}/submit")
    return sid


def test_review_with_password_then_correct_the_certified_session(
    browser: Any, server: Server, shot: Shots
) -> None:
    sid = _submitted_with_a_misread(server)
    reference = f"CS-{sid:06d}"

    reviewer = new_page(browser)
    sign_in(reviewer, server, "reviewer")
    reviewer.goto(server.url + "/reviews")
    shot(reviewer, "queue")
    reviewer.get_by_role("link", name=f"Review {reference}").click()
    reviewer.get_by_role("heading", name="What the certificate will say").wait_for()
    assert reviewer.locator("a[href*='/revise']").count() == 0, "no Correct links"
    shot(reviewer, "review-page")

    reviewer.get_by_label(re.compile("I reviewed this result")).check()
    reviewer.get_by_label("Your password, to sign the approval").fill("not the password")
    reviewer.get_by_role("button", name="Approve and issue").click()
    error = reviewer.locator("#err-password")
    error.wait_for()
    assert "not your password" in error.inner_text()
    assert reviewer.get_by_label("Your password, to sign the approval").get_attribute(
        "aria-invalid"
    )
    shot(reviewer, "wrong-password")
    approve_on_review_page(reviewer, shot)
    old = CERTIFICATE_URL.search(reviewer.url)[1]  # type: ignore[index]
    reviewer.get_by_text(f"Certificate {old} was issued.").wait_for()
    shot(reviewer, "issued")

    technician = new_page(browser)
    sign_in(technician, server, "technician")
    technician.goto(f"{server.url}/sessions/{sid}")
    technician.get_by_text("Correct this certified session…").click()
    technician.get_by_label("Why the certified session must be corrected").fill(
        "E of set 2 was misread by 2 div; the plate was read again"
    )
    shot(technician, "open-correction")
    technician.get_by_role("button", name="Open a correction").click()
    technician.locator("#correction-notice").wait_for()
    assert old in technician.locator("#correction-notice").inner_text()
    technician.get_by_role("link", name="Correct set 2").click()
    technician.locator("#f-value_E").fill("10.40")
    technician.get_by_label("Why is this set corrected?").fill("E read again: 10.40 div")
    shot(technician, "correct-set")
    technician.get_by_role("button", name="Save the correction").click()
    technician.wait_for_url(re.compile(r"revised_set=2"))
    technician.get_by_role("button", name="Submit for review").click()
    technician.wait_for_url(re.compile(r"/result\?submitted=1"))
    assert "+6.2″" in technician.locator("section.result").inner_text()
    assert technician.locator("form[action$='/approve']").count() == 0
    shot(technician, "resubmitted")

    reviewer.goto(f"{server.url}/reviews/{sid}")
    notice = reviewer.locator("#review-correction")
    assert old in notice.inner_text()
    changes = reviewer.locator("#certificate-preview #amendment-changes")
    assert "E read again: 10.40 div" in changes.inner_text()
    shot(reviewer, "review-correction")
    approve_on_review_page(reviewer)
    new = CERTIFICATE_URL.search(reviewer.url)[1]  # type: ignore[index]
    assert new == f"{old}-R1", new
    shot(reviewer, "amended")

    codes = {
        number: server.as_role(Role.VIEWER, "GET", f"/api/v1/certificates/{number}")["links"][
            "verify"
        ].split("code=")[1]
        for number in (old, new)
    }
    public = new_page(browser)
    public.goto(f"{server.url}/verify/{new}?code={codes[new]}")
    assert "valid" in public.locator(".verdict-line").inner_text()
    shot(public, "amended-verifies")
    public.goto(f"{server.url}/verify/{old}?code={codes[old]}")
    assert "superseded" in public.locator(".verdict-line").inner_text()
    public.get_by_role("link", name=new).wait_for()
    shot(public, "old-names-successor")
    for page in (reviewer, technician, public):
        page.context.close()
