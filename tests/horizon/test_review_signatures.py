"""A flight report's approval and a mount calibration's acceptance or reinstatement are
signatures, as a certificate's approval is: on their pages they need the reviewer's
password (a wrong one is 422 at the field, and throttled like sign-in: 429 with
Retry-After), and the API, which signs with a token, refuses a signed-in browser (403).
The audit trail says which proof of identity the signature had."""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from sqlalchemy import select

from app.audit.models import AuditEvent
from app.auth.roles import Role
from tests.api.conftest import PASSWORD, Lab, make_lab
from tests.conftest import DatabaseUnderTest, IssuingKey
from tests.horizon.conftest import FORWARD_AFT, import_flight, register, stand
from tests.pages.conftest import Browser, sign_in

FILE = "frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm\n" + "".join(
    f"C{i},10000,-25,1.039217,25,0.091212\n" for i in range(1, 20)
)


@pytest.fixture
def strict_lab(sqlite_database: DatabaseUnderTest, issuing_key: IssuingKey) -> Iterator[Lab]:
    """A lab whose wrong passwords cost a long wait after the first free one."""
    yield from make_lab(
        sqlite_database,
        issuing_key,
        login_base_delay_s=60.0,
        login_free_failures_per_account_address=1,
    )


def _events(lab: Lab, entity_type: str, action: str) -> list[AuditEvent]:
    with lab.database.transaction(write=False) as db:
        query = select(AuditEvent).where(
            AuditEvent.entity_type == entity_type, AuditEvent.action == action
        )
        return list(db.scalars(query))


def _draft_report(lab: Lab) -> tuple[int, str]:
    """A flight imported by the technician with a draft report the technician prepared."""
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT[:1])
    job = import_flight(lab, camera["id"], FILE)
    assert job["status"] == "succeeded", job
    flight_id = int(job["flight_id"])
    made = lab.post(f"/api/v1/horizon-flights/{flight_id}/reports", {})
    assert made.status_code == 201, made.text
    return flight_id, f"/horizon/flights/{flight_id}/reports/{made.json()['sequence']}/approve"


def _calibrations(lab: Lab, count: int) -> tuple[str, str, list[int]]:
    """Mount calibrations made by the admin: the API's base, the page's base, their ids."""
    rng = np.random.default_rng(5)
    camera = lab.camera(serial="RC30-77")
    forward = register(lab, camera["id"], FORWARD_AFT[:1])[0]
    api = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{forward['id']}/mount-calibrations"
    page = f"/cameras/{camera['id']}/horizon/cameras/{forward['id']}/calibrations"
    ids = []
    for month in range(count):
        body = {
            "calibrated_on": f"2026-0{month + 1}-01",
            "method": "stand",
            "exposures": stand(FORWARD_AFT[0], 8, rng),
        }
        made = lab.post(api, body, role=Role.ADMIN)
        assert made.status_code == 201, made.text
        ids.append(made.json()["id"])
    return api, page, ids


def _field_error(page: str, key: int) -> str:
    found = re.search(rf'<p class="field-error" id="err-password-{key}"[^>]*>([^<]*)</p>', page)
    assert found is not None, page
    return found[1]


def test_the_api_refuses_a_signed_in_browser_and_signs_with_a_token(lab: Lab) -> None:
    browser = sign_in(lab, Role.REVIEWER)
    csrf = {"X-CSRF-Token": browser.csrf}
    flight_id, _ = _draft_report(lab)
    approve = f"/api/v1/horizon-flights/{flight_id}/reports/1/approve"
    refused = browser.client.post(approve, json={}, headers=csrf)
    assert refused.status_code == 403, refused.text
    assert "asks for your password" in refused.json()["detail"]
    assert lab.get(f"/api/v1/horizon-flights/{flight_id}/reports/1").json()["status"] == "draft"
    approved = lab.post(approve, {}, role=Role.REVIEWER)
    assert approved.status_code == 200, approved.text
    [event] = _events(lab, "horizon_flight_report", "approve")
    assert event.after is not None and event.after["confirmed_by"] == "token"

    api, _, (first, second) = _calibrations(lab, 2)
    for calibration_id in (first, second):
        refused = browser.client.post(f"{api}/{calibration_id}/accept", json={}, headers=csrf)
        assert refused.status_code == 403, refused.text
        assert lab.post(f"{api}/{calibration_id}/accept", {}, role=Role.REVIEWER).status_code == 200
    back = f"{api}/{first}/reinstate"
    refused = browser.client.post(back, json={"reason": "the stand tilted"}, headers=csrf)
    assert refused.status_code == 403, refused.text
    reinstated = lab.post(back, {"reason": "the stand tilted"}, role=Role.REVIEWER)
    assert reinstated.status_code == 200, reinstated.text
    accepted = _events(lab, "horizon_mount_calibration", "accept")
    assert [e.after and e.after["confirmed_by"] for e in accepted] == ["token", "token"]
    [event] = _events(lab, "horizon_mount_calibration", "reinstate")
    assert event.after is not None and event.after["confirmed_by"] == "token"


def test_a_report_is_approved_on_its_page_with_the_password(page_lab: Lab) -> None:
    flight_id, approve = _draft_report(page_lab)
    reviewer = sign_in(page_lab, Role.REVIEWER)
    page = reviewer.get(f"/horizon/flights/{flight_id}").text
    assert 'name="password" type="password" required autocomplete="current-password"' in page

    unsigned = reviewer.post(approve, {"comment": "checked"})
    assert unsigned.status_code == 422
    assert _field_error(unsigned.text, 1) == "Enter your password to approve the report."
    wrong = reviewer.post(approve, {"comment": "checked", "password": "not my password at all"})
    assert wrong.status_code == 422
    assert "not your password" in _field_error(wrong.text, 1)
    assert 'aria-invalid="true" aria-describedby="err-password-1"' in wrong.text
    assert page_lab.get(f"/api/v1/horizon-flights/{flight_id}/reports/1").json()["status"] == (
        "draft"
    )
    [failed] = _events(page_lab, "user", "reauthentication_failed")
    assert failed.actor_user_id == page_lab.user_ids[Role.REVIEWER]
    assert failed.after == {"for": f"approve horizon_flight_report {flight_id}/1"}

    done = reviewer.post(approve, {"comment": "checked", "password": PASSWORD})
    assert done.status_code == 303, done.text
    report = page_lab.get(f"/api/v1/horizon-flights/{flight_id}/reports/1").json()
    assert report["status"] == "approved" and report["approval_comment"] == "checked"
    [event] = _events(page_lab, "horizon_flight_report", "approve")
    assert event.after is not None and event.after["confirmed_by"] == "password"


def test_a_mount_calibration_is_accepted_and_reinstated_with_the_password(page_lab: Lab) -> None:
    api, base, (first, second) = _calibrations(page_lab, 2)
    reviewer = sign_in(page_lab, Role.REVIEWER)
    unsigned = reviewer.post(f"{base}/{first}/accept", {})
    assert unsigned.status_code == 422
    assert _field_error(unsigned.text, first) == "Enter your password to accept the calibration."
    wrong = reviewer.post(f"{base}/{first}/accept", {"password": "a guess"})
    assert wrong.status_code == 422 and "not your password" in _field_error(wrong.text, first)
    assert not any(c["accepted"] for c in page_lab.get(api).json()["items"])
    for calibration_id in (first, second):
        done = reviewer.post(f"{base}/{calibration_id}/accept", {"password": PASSWORD})
        assert done.status_code == 303, done.text
    current = {c["id"]: c["current"] for c in page_lab.get(api).json()["items"]}
    assert current == {first: False, second: True}

    back = f"{base}/{first}/reinstate"
    unsigned = reviewer.post(back, {"reason": "the July stand was not level"})
    assert unsigned.status_code == 422
    assert "Enter your password" in _field_error(unsigned.text, first)
    no_reason = reviewer.post(back, {"reason": "", "password": PASSWORD})
    assert no_reason.status_code == 422 and "say why it is made current again" in no_reason.text
    done = reviewer.post(back, {"reason": "the July stand was not level", "password": PASSWORD})
    assert done.status_code == 303, done.text
    current = {c["id"]: c["current"] for c in page_lab.get(api).json()["items"]}
    assert current == {first: True, second: False}
    accepted = _events(page_lab, "horizon_mount_calibration", "accept")
    reinstated = _events(page_lab, "horizon_mount_calibration", "reinstate")
    assert {e.after and e.after["confirmed_by"] for e in accepted + reinstated} == {"password"}


def _throttled(browser: Browser, path: str, data: dict[str, Any]) -> Any:
    for guess in ("wrong guess one", "wrong guess two"):
        assert browser.post(path, {**data, "password": guess}).status_code == 422
    # Now even the right password waits: guessing here is no cheaper than at sign-in.
    return browser.post(path, {**data, "password": PASSWORD})


def test_wrong_passwords_on_the_flight_page_are_throttled_like_sign_in(strict_lab: Lab) -> None:
    flight_id, approve = _draft_report(strict_lab)
    throttled = _throttled(sign_in(strict_lab, Role.REVIEWER), approve, {})
    assert throttled.status_code == 429
    assert int(throttled.headers["retry-after"]) >= 1
    assert "Too many wrong passwords" in _field_error(throttled.text, 1)
    report = strict_lab.get(f"/api/v1/horizon-flights/{flight_id}/reports/1").json()
    assert report["status"] == "draft"
    assert len(_events(strict_lab, "user", "reauthentication_throttled")) == 1


def test_wrong_passwords_on_the_camera_page_are_throttled_like_sign_in(strict_lab: Lab) -> None:
    api, base, (first,) = _calibrations(strict_lab, 1)
    throttled = _throttled(sign_in(strict_lab, Role.REVIEWER), f"{base}/{first}/accept", {})
    assert throttled.status_code == 429
    assert int(throttled.headers["retry-after"]) >= 1
    assert "Too many wrong passwords" in _field_error(throttled.text, first)
    assert not any(c["accepted"] for c in strict_lab.get(api).json()["items"])
