"""The reviewer's page, as a browser without JavaScript drives it: the result, the readings
with their history, the instruments and the certificate's preview; approving takes a
confirmation and the reviewer's password (wrong: an error on that field, audited and
throttled like sign-in); returning takes a comment the technician then sees; reviewers see
no "Correct" links and technicians no approve buttons. The certificate and the audit trail
record the reviewer's name, role, time and the meaning of the signature."""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from app.audit.models import AuditEvent
from app.auth.models import LoginAttempt
from app.auth.roles import Role
from app.certificates.content.document import SIGNATURE_MEANING
from tests.api.conftest import PAPER_MEASURING, PASSWORD, Lab, make_lab
from tests.certificates.conftest import approval, pdf_text, submitted_session
from tests.certificates.test_pages import HTML, _csrf, _signed_in
from tests.conftest import DatabaseUnderTest, IssuingKey


@pytest.fixture
def strict_lab(sqlite_database: DatabaseUnderTest, issuing_key: IssuingKey) -> Iterator[Lab]:
    """A lab whose wrong passwords cost a long wait after the first free ones."""
    yield from make_lab(
        sqlite_database,
        issuing_key,
        login_base_delay_s=60.0,
        login_free_failures_per_account_address=1,
    )


def _events(lab: Lab, action: str) -> list[AuditEvent]:
    with lab.database.transaction(write=False) as db:
        return list(db.scalars(select(AuditEvent).where(AuditEvent.action == action)))


def _approve_form(
    browser: TestClient, sid: int, result_id: int, **fields: str
) -> tuple[str, dict[str, str]]:
    page = browser.get(f"/reviews/{sid}", headers=HTML)
    assert page.status_code == 200, page.text
    data = {
        "csrf_token": _csrf(page.text),
        "result_id": str(result_id),
        "confirmed": "on",
        "password": PASSWORD,
        "comment": "",
        **fields,
    }
    return page.text, data


def _post(browser: TestClient, path: str, data: dict[str, str]) -> object:
    return browser.post(path, data=data, headers=HTML, follow_redirects=False)


def test_the_review_page_shows_what_is_approved(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    sid = submitted_session(lab)["id"]
    browser = _signed_in(lab, Role.REVIEWER)
    queue = browser.get("/reviews", headers=HTML).text
    assert f'href="/reviews/{sid}"' in queue
    assert f'action="/reviews/{sid}/approve"' not in queue, "no approval from the list"

    page = browser.get(f"/reviews/{sid}", headers=HTML)
    assert page.status_code == 200
    text = page.text
    for expected in (
        "ϑ = +6.2″",  # the certificate preview
        'class="cross-figure"',  # the drawing
        "control (should be ≈ 0)",  # the control set
        "Readings and corrections",
        "Instruments used and their calibration",
        "CAL-M1-2026",  # the microscope's calibration certificate
        "What the certificate will say",
        f"Reviewer Person, reviewer: {SIGNATURE_MEANING}",
        f'name="result_id" value="{approval(lab, sid)["result_id"]}"',
        'name="confirmed"',
        'type="password"',
    ):
        assert expected in text, expected
    assert "/revise" not in text, "a reviewer sees no Correct links"


def test_a_revision_shows_in_the_history_with_its_reason(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    sid = submitted_session(lab)["id"]
    revised = lab.post(
        f"/api/v1/sessions/{sid}/reading-sets/2/revisions",
        {**PAPER_MEASURING, "reason": "W read again under better light"},
    )
    assert revised.status_code == 201
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200
    page = _signed_in(lab, Role.REVIEWER).get(f"/reviews/{sid}", headers=HTML).text
    assert "History of set 2: 2 revisions" in page
    assert "W read again under better light" in page


def test_approval_needs_the_confirmation_and_the_password(sqlite_lab: Lab, tmp_path: Path) -> None:
    lab = sqlite_lab
    sid = submitted_session(lab)["id"]
    result_id = approval(lab, sid)["result_id"]
    browser = _signed_in(lab, Role.REVIEWER)

    _, data = _approve_form(browser, sid, result_id, confirmed="")
    unconfirmed = _post(browser, f"/reviews/{sid}/approve", data)
    assert unconfirmed.status_code == 422  # type: ignore[attr-defined]
    assert 'id="err-confirmed"' in unconfirmed.text  # type: ignore[attr-defined]
    assert "Tick the box" in unconfirmed.text  # type: ignore[attr-defined]

    _, data = _approve_form(browser, sid, result_id, password="not my password at all")
    wrong = _post(browser, f"/reviews/{sid}/approve", data)
    assert wrong.status_code == 422  # type: ignore[attr-defined]
    error = re.search(r'<p class="field-error" id="err-password">([^<]*)</p>', wrong.text)  # type: ignore[attr-defined]
    assert error is not None and "not your password" in error[1]
    assert lab.get("/api/v1/certificates").json()["items"] == []
    [failed] = _events(lab, "reauthentication_failed")
    assert failed.actor_user_id == lab.user_ids[Role.REVIEWER]

    _, data = _approve_form(browser, sid, result_id, comment="Control set within 1″ of zero.")
    issued = _post(browser, f"/reviews/{sid}/approve", data)
    assert issued.status_code == 303, issued.text  # type: ignore[attr-defined]
    number = issued.headers["location"].split("/")[-1].split("?")[0]  # type: ignore[attr-defined]

    [approved] = _events(lab, "approve")
    assert approved.after is not None
    assert approved.after["reviewer"] == "Reviewer Person"
    assert approved.after["role"] == "reviewer"
    assert approved.after["meaning"] == SIGNATURE_MEANING
    assert approved.after["confirmed_by"] == "password"
    assert approved.after["comment"] == "Control set within 1″ of zero."
    assert approved.after["approved_at"]

    pdf = lab.get(f"/api/v1/certificates/{number}/pdf").content
    text = " ".join(pdf_text(pdf, tmp_path).split())
    assert f"Certificate authorized by Reviewer Person, reviewer: {SIGNATURE_MEANING}," in text
    rows = list(csv.DictReader(io.StringIO(lab.get(f"/api/v1/certificates/{number}/csv").text)))
    assert {(r["approved_by"], r["approved_role"], r["signature_meaning"]) for r in rows} == {
        ("Reviewer Person", "reviewer", SIGNATURE_MEANING)
    }
    xml = lab.get(f"/api/v1/certificates/{number}/xml").text
    assert f"Authorized the certificate: {SIGNATURE_MEANING}, as reviewer, at " in xml


def test_wrong_passwords_are_throttled_like_sign_in(strict_lab: Lab) -> None:
    lab = strict_lab
    sid = submitted_session(lab)["id"]
    result_id = approval(lab, sid)["result_id"]
    browser = _signed_in(lab, Role.REVIEWER)
    _, data = _approve_form(browser, sid, result_id, password="wrong guess one")
    assert _post(browser, f"/reviews/{sid}/approve", data).status_code == 422  # type: ignore[attr-defined]
    _, data = _approve_form(browser, sid, result_id, password="wrong guess two")
    assert _post(browser, f"/reviews/{sid}/approve", data).status_code == 422  # type: ignore[attr-defined]
    # Now even the right password waits: guessing here is no cheaper than at sign-in.
    _, data = _approve_form(browser, sid, result_id)
    throttled = _post(browser, f"/reviews/{sid}/approve", data)
    assert throttled.status_code == 429  # type: ignore[attr-defined]
    assert "Too many wrong passwords" in throttled.text  # type: ignore[attr-defined]
    assert throttled.headers["retry-after"]  # type: ignore[attr-defined]
    assert lab.get("/api/v1/certificates").json()["items"] == []
    with lab.database.transaction(write=False) as db:
        attempts = db.scalars(select(LoginAttempt.succeeded)).all()
    assert list(attempts).count(False) == 2
    assert len(_events(lab, "reauthentication_throttled")) == 1


def test_a_stale_form_is_refused_and_shows_the_current_result(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    sid = submitted_session(lab)["id"]
    seen = approval(lab, sid)["result_id"]
    browser = _signed_in(lab, Role.REVIEWER)
    _, data = _approve_form(browser, sid, seen)
    revised = lab.post(
        f"/api/v1/sessions/{sid}/reading-sets/2/revisions",
        {**PAPER_MEASURING, "reason": "re-read"},
    )
    assert revised.status_code == 201
    refused = _post(browser, f"/reviews/{sid}/approve", data)
    assert refused.status_code == 409  # type: ignore[attr-defined]
    assert "nothing was approved" in refused.text  # type: ignore[attr-defined]
    assert lab.get("/api/v1/certificates").json()["items"] == []


def test_a_return_needs_a_comment_which_the_technician_sees(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    sid = submitted_session(lab)["id"]
    browser = _signed_in(lab, Role.REVIEWER)
    token = _csrf(browser.get(f"/reviews/{sid}", headers=HTML).text)
    empty = _post(browser, f"/reviews/{sid}/return", {"csrf_token": token, "comment": " "})
    assert empty.status_code == 422  # type: ignore[attr-defined]
    assert 'id="err-return_comment"' in empty.text  # type: ignore[attr-defined]
    done = _post(
        browser,
        f"/reviews/{sid}/return",
        {"csrf_token": token, "comment": "The humidity at the start is missing."},
    )
    assert done.status_code == 303  # type: ignore[attr-defined]

    technician = _signed_in(lab, Role.TECHNICIAN)
    session_page = technician.get(f"/sessions/{sid}", headers=HTML).text
    notice = session_page.split('id="returned-comment"', 1)[1].split("</div>", 1)[0]
    assert "The humidity at the start is missing." in notice
    # Who returned it, by name as the rest of the page names people, not by e-mail.
    assert "by Reviewer Person" in notice and "reviewer@lab.test" not in notice


def test_technicians_see_no_approval_and_reviewers_no_corrections(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    sid = submitted_session(lab)["id"]
    technician = _signed_in(lab, Role.TECHNICIAN)
    assert technician.get(f"/reviews/{sid}", headers=HTML).status_code == 403
    for path in (f"/sessions/{sid}", f"/sessions/{sid}/result"):
        text = technician.get(path, headers=HTML).text
        assert "/approve" not in text and f'href="/reviews/{sid}"' not in text
        assert f"/sessions/{sid}/sets/1/revise" in text, "the technician may still correct"

    reviewer = _signed_in(lab, Role.REVIEWER)
    for path in (f"/sessions/{sid}", f"/sessions/{sid}/result", f"/reviews/{sid}"):
        text = reviewer.get(path, headers=HTML).text
        assert "/revise" not in text, path
    assert f'href="/reviews/{sid}"' in reviewer.get(f"/sessions/{sid}", headers=HTML).text

    # The performer, though a reviewer, is offered no decision on their own session.
    own = submitted_session(lab, role=Role.REVIEWER)["id"]
    page = reviewer.get(f"/reviews/{own}", headers=HTML).text
    assert "a second person must review it" in page
    assert f'action="/reviews/{own}/approve"' not in page


def test_the_api_approves_with_a_token_and_no_password(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    sid = submitted_session(lab)["id"]
    issued = lab.post(f"/api/v1/sessions/{sid}/approve", approval(lab, sid), role=Role.REVIEWER)
    assert issued.status_code == 201, issued.text
    [approved] = _events(lab, "approve")
    assert approved.after is not None and approved.after["confirmed_by"] == "token"
    # A signed-in browser cannot skip the password through the API.
    browser = _signed_in(lab, Role.REVIEWER)
    page = browser.get(f"/sessions/{sid}", headers=HTML).text
    other = submitted_session(lab)["id"]
    refused = browser.post(
        f"/api/v1/sessions/{other}/approve",
        json=approval(lab, other),
        headers={"X-CSRF-Token": _csrf(page)},
    )
    assert refused.status_code == 403, refused.text
    assert f"/reviews/{other}" in refused.json()["detail"]
