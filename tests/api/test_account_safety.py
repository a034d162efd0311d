"""Accounts against a stranger: sessions end with a password change, deactivation revokes
tokens for good, sign-in throttling slows a guesser without locking the owner out (and
audits a bounded number of refused tries), and weak passwords are refused."""

from __future__ import annotations

import datetime as dt

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import func, select

from app.audit.models import AuditEvent
from app.auth import service, throttle
from app.auth.models import ApiToken, LoginAttempt
from app.auth.roles import Role
from app.config import Settings
from app.db import utcnow
from tests.api.conftest import CSRF_FIELD, PASSWORD, Lab, page_csrf, signed_in_browser

STRANGER = "203.0.113.66"
OWNER_DESK = "192.0.2.10"
POLICY = throttle.policy_from(Settings())


def _events(lab: Lab, action: str) -> list[AuditEvent]:
    with lab.database.transaction(write=False) as db:
        return list(db.scalars(select(AuditEvent).where(AuditEvent.action == action)))


def _change_password_in_browser(client: TestClient, new: str, *, revoke_tokens: bool) -> int:
    form = {"csrf_token": page_csrf(client), "current_password": PASSWORD, "new_password": new}
    if revoke_tokens:
        form["revoke_tokens"] = "true"
    return client.post("/account/password", data=form, follow_redirects=False).status_code


def test_a_password_change_signs_out_every_other_session(lab: Lab) -> None:
    here = signed_in_browser(lab, "technician@lab.test")
    elsewhere = signed_in_browser(lab, "technician@lab.test")
    assert elsewhere.get("/api/v1/me").status_code == 200
    assert "Also revoke my 1 API token" in here.get("/account").text

    assert (
        _change_password_in_browser(here, "pale lantern over quiet harbour", revoke_tokens=False)
        == 303
    )
    assert here.get("/api/v1/me").status_code == 200, "the browser that changed it stays in"
    assert elsewhere.get("/api/v1/me").status_code == 401, "whoever knew the old one is out"
    assert lab.get("/api/v1/me", role=Role.TECHNICIAN).status_code == 200, "tokens only if asked"
    changed = _events(lab, "password_changed")[-1]
    assert changed.after == {"other_sessions_ended": 1, "tokens_revoked": []}


def test_a_password_change_can_revoke_the_tokens_too(lab: Lab) -> None:
    here = signed_in_browser(lab, "reviewer@lab.test")
    assert (
        _change_password_in_browser(here, "pale lantern over quiet harbour", revoke_tokens=True)
        == 303
    )
    assert lab.get("/api/v1/me", role=Role.REVIEWER).status_code == 401
    changed = _events(lab, "password_changed")[-1]
    assert len(changed.after["tokens_revoked"]) == 1


def test_the_api_password_change_ends_the_browser_sessions(lab: Lab) -> None:
    browser = signed_in_browser(lab, "viewer@lab.test")
    changed = lab.post(
        "/api/v1/me/password",
        {"current_password": PASSWORD, "new_password": "pale lantern over quiet harbour"},
        role=Role.VIEWER,
    )
    assert changed.status_code == 204, changed.text
    assert browser.get("/api/v1/me").status_code == 401


def test_deactivation_revokes_tokens_for_good(lab: Lab) -> None:
    user_id = lab.user_ids[Role.REVIEWER]
    gone = lab.patch(f"/api/v1/users/{user_id}", {"active": False}, role=Role.ADMIN)
    assert gone.status_code == 200
    back = lab.patch(f"/api/v1/users/{user_id}", {"active": True}, role=Role.ADMIN)
    assert back.status_code == 200 and back.json()["active"] is True
    assert lab.get("/api/v1/me", role=Role.REVIEWER).status_code == 401, "old tokens stay dead"
    with lab.database.transaction(write=False) as db:
        tokens = list(db.scalars(select(ApiToken).where(ApiToken.user_id == user_id)))
    assert tokens and all(t.revoked_at is not None for t in tokens)
    revoked = _events(lab, "tokens_revoked")
    assert revoked and revoked[-1].after == {"tokens": [t.id for t in tokens]}


@pytest.mark.parametrize(
    ("password", "says"),
    [
        ("aaaaaaaaaaaa", "too easy to guess"),
        ("lab.person.new@lab.test", "must not be your e-mail address or name"),
        ("password1234", "too easy to guess"),
        ("short", "at least 12 characters"),
    ],
)
def test_weak_passwords_are_refused_with_what_would_pass(
    lab: Lab, password: str, says: str
) -> None:
    made = lab.post(
        "/api/v1/users",
        {
            "email": "lab.person.new@lab.test",
            "name": "New Person",
            "role": "viewer",
            "password": password,
        },
        role=Role.ADMIN,
    )
    assert made.status_code == 422, made.text
    error = made.json()["errors"][0]
    assert error["field"] == "password" and error["rule"] == "password_strength"
    assert says in error["message"] and "four or five unrelated words" in error["message"]


def test_a_strong_password_is_accepted(lab: Lab) -> None:
    made = lab.post(
        "/api/v1/users",
        {
            "email": "lab.person.new@lab.test",
            "name": "New Person",
            "role": "viewer",
            "password": "pale lantern over quiet harbour",
        },
        role=Role.ADMIN,
    )
    assert made.status_code == 201, made.text


def test_delays_grow_after_the_free_tries_up_to_a_ceiling() -> None:
    delays = [throttle.delay_after(n, 3, 1.0, 900.0) for n in range(0, 20)]
    assert delays[:4] == [0.0, 0.0, 0.0, 0.0]
    assert delays[4:9] == [1.0, 2.0, 4.0, 8.0, 16.0]
    assert max(delays) == 900.0 and delays == sorted(delays)
    assert throttle.delay_after(10**9, 3, 1.0, 900.0) == 900.0


def _stranger_guessed(lab: Lab, email: str, guesses: int, last_ago_s: float) -> None:
    """A stranger's failed guesses at ``email``, one every two seconds, the last one
    ``last_ago_s`` seconds ago."""
    now = utcnow()
    with lab.database.transaction() as db:
        for k in range(guesses):
            at = now - dt.timedelta(seconds=last_ago_s + 2.0 * (guesses - 1 - k))
            db.add(LoginAttempt(email=email, address=STRANGER, succeeded=False, at=at))


def _sign_in(lab: Lab, email: str, password: str, address: str) -> service.SignIn:
    with lab.database.transaction() as db:
        return service.sign_in(db, email, password, address, policy=POLICY, session_lifetime_s=3600)


def test_a_stranger_cannot_lock_the_owner_out(lab: Lab) -> None:
    _stranger_guessed(
        lab, "reviewer@lab.test", guesses=40, last_ago_s=POLICY.max_account_delay_s + 1
    )

    stranger = _sign_in(lab, "reviewer@lab.test", PASSWORD, STRANGER)
    assert not stranger.ok, "even the right password waits at the guesser's machine"
    assert stranger.retry_after_s > 5 * 60 and "minutes" in (stranger.throttled_message or "")

    owner = _sign_in(lab, "reviewer@lab.test", PASSWORD, OWNER_DESK)
    assert owner.ok, "the owner at their own desk waits no longer than the account's ceiling"


def test_the_owner_waits_seconds_at_worst_while_a_guesser_is_busy(lab: Lab) -> None:
    _stranger_guessed(lab, "reviewer@lab.test", guesses=40, last_ago_s=0.0)
    owner = _sign_in(lab, "reviewer@lab.test", PASSWORD, OWNER_DESK)
    assert not owner.ok and 0 < owner.retry_after_s <= POLICY.max_account_delay_s
    assert "seconds" in (owner.throttled_message or "")


def test_refused_tries_write_a_bounded_audit(lab: Lab) -> None:
    _stranger_guessed(lab, "admin@lab.test", guesses=12, last_ago_s=0.0)
    for _ in range(25):
        assert not _sign_in(lab, "admin@lab.test", "guess again", STRANGER).ok
    with lab.database.transaction(write=False) as db:
        attempts = db.scalar(select(func.count()).select_from(LoginAttempt))
    assert attempts == 12, "a refused try is not an attempt: the password was not even checked"
    assert len(_events(lab, "login_throttled")) == 1, "one audit event per failure it follows"


def test_the_browser_is_told_how_long_to_wait(slow_lab: Lab) -> None:
    lab = slow_lab
    client = TestClient(lab.client.app)

    def attempt(password: str) -> tuple[int, str | None]:
        token = CSRF_FIELD.search(client.get("/login").text)
        assert token is not None
        answer = client.post(
            "/login",
            data={"email": "viewer@lab.test", "password": password, "csrf_token": token.group(1)},
            follow_redirects=False,
        )
        return answer.status_code, answer.headers.get("retry-after")

    free = POLICY.free_per_account_address
    assert [attempt("not the password")[0] for _ in range(free + 1)] == [401] * (free + 1)
    status, retry_after = attempt(PASSWORD)
    assert status == 429 and retry_after is not None and 30 <= int(retry_after) <= 60
    assert _events(lab, "login_throttled")


def test_sign_in_and_sign_out_are_audited(lab: Lab) -> None:
    client = signed_in_browser(lab, "technician@lab.test")
    signed_in = _events(lab, "sign_in")
    assert signed_in and signed_in[-1].actor_user_id == lab.user_ids[Role.TECHNICIAN]
    assert signed_in[-1].address
    out = client.post("/logout", data={"csrf_token": page_csrf(client)}, follow_redirects=False)
    assert out.status_code == 303
    signed_out = _events(lab, "sign_out")
    assert signed_out and signed_out[-1].actor_label == "technician@lab.test"
