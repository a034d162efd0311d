"""Sign-in, sessions, CSRF, tokens, throttling and roles — and attempts to get around them."""

from __future__ import annotations

import re

from fastapi.testclient import TestClient
from sqlalchemy import select, text

from app.audit.models import AuditEvent
from app.auth.roles import Role
from app.deps import SESSION_COOKIE
from tests.api.conftest import PASSWORD, Lab

CSRF_FIELD = re.compile(r'name="csrf_token" value="([^"]+)"')


def _sign_in(client: TestClient, email: str, password: str = PASSWORD) -> int:
    page = client.get("/login")
    login_csrf = CSRF_FIELD.search(page.text)
    assert login_csrf is not None
    response = client.post(
        "/login",
        data={"email": email, "password": password, "csrf_token": login_csrf.group(1)},
        follow_redirects=False,
    )
    return int(response.status_code)


def _page_csrf(client: TestClient) -> str:
    match = CSRF_FIELD.search(client.get("/account").text)
    assert match is not None
    return match.group(1)


def _events(lab: Lab, action: str) -> list[AuditEvent]:
    with lab.database.transaction(write=False) as db:
        return list(db.scalars(select(AuditEvent).where(AuditEvent.action == action)))


def test_browser_sign_in_sets_a_hardened_cookie(lab: Lab) -> None:
    assert _sign_in(lab.client, "technician@lab.test") == 303
    cookie_header = next(h for h in lab.client.cookies.jar if h.name == SESSION_COOKIE)
    assert cookie_header.has_nonstandard_attr("HttpOnly")
    me = lab.client.get("/api/v1/me").json()
    assert me["email"] == "technician@lab.test" and me["via"] == "cookie"


def test_wrong_user_and_wrong_password_look_the_same_and_are_audited(lab: Lab) -> None:
    wrong_password = lab.client.get("/login")
    assert _sign_in(lab.client, "technician@lab.test", "not the password at all") == 401
    first = lab.client.get("/login")
    assert _sign_in(lab.client, "nobody@lab.test", "not the password at all") == 401
    assert wrong_password.status_code == first.status_code == 200
    failures = _events(lab, "login_failed")
    assert {e.entity_id for e in failures} == {"technician@lab.test", "nobody@lab.test"}
    page = lab.client.post(
        "/login",
        data={"email": "nobody@lab.test", "password": "x", "csrf_token": "forged"},
    )
    assert page.status_code == 403, "a login post without the form's token is refused"


def test_sign_in_is_throttled_per_account_even_with_the_right_password(slow_lab: Lab) -> None:
    # Three free failures, then a delay before the next try (tests/api/test_account_safety.py).
    lab = slow_lab
    for _ in range(4):
        assert _sign_in(lab.client, "reviewer@lab.test", "wrong password here") == 401
    assert _sign_in(lab.client, "reviewer@lab.test") == 429
    assert _events(lab, "login_throttled")
    assert _sign_in(lab.client, "technician@lab.test") == 303, "other accounts are unaffected"


def test_cookie_writes_need_the_csrf_token(lab: Lab) -> None:
    assert _sign_in(lab.client, "technician@lab.test") == 303
    camera = {
        "make": "Zeiss",
        "model": "RMK A",
        "serial": "RMK-9",
        "format_width_mm": 230.0,
        "format_height_mm": 230.0,
        "fiducial_distance_mm": 226.0,
    }
    refused = lab.client.post("/api/v1/cameras", json=camera)
    assert refused.status_code == 403
    forged = lab.client.post("/api/v1/cameras", json=camera, headers={"X-CSRF-Token": "0" * 64})
    assert forged.status_code == 403
    token = _page_csrf(lab.client)
    accepted = lab.client.post("/api/v1/cameras", json=camera, headers={"X-CSRF-Token": token})
    assert accepted.status_code == 201


def test_a_forged_or_replayed_cookie_is_anonymous(lab: Lab) -> None:
    assert _sign_in(lab.client, "admin@lab.test") == 303
    stolen = lab.client.cookies.get(SESSION_COOKIE)
    assert stolen is not None
    raw, _, signature = stolen.rpartition(".")
    lab.client.cookies.set(SESSION_COOKIE, raw + ".forged" + signature[:4])
    assert lab.client.get("/api/v1/me").status_code == 401

    lab.client.cookies.set(SESSION_COOKIE, stolen)
    csrf = _page_csrf(lab.client)
    out = lab.client.post("/logout", data={"csrf_token": csrf}, follow_redirects=False)
    assert out.status_code == 303
    lab.client.cookies.set(SESSION_COOKIE, stolen)
    assert lab.client.get("/api/v1/me").status_code == 401, "a signed-out cookie stays dead"


def test_tokens_are_shown_once_capped_by_role_and_revocable(lab: Lab) -> None:
    made = lab.post("/api/v1/tokens", {"name": "LIMS"}, role=Role.TECHNICIAN)
    assert made.status_code == 201
    raw = made.json()["token"]
    listed = lab.get("/api/v1/tokens", role=Role.TECHNICIAN).json()
    assert all("token" not in t for t in listed), "the token itself is never shown again"
    assert (
        lab.client.get("/api/v1/me", headers={"Authorization": f"Bearer {raw}"}).json()["role"]
        == "technician"
    )
    used = lab.get("/api/v1/tokens", role=Role.TECHNICIAN).json()
    assert next(t for t in used if t["name"] == "LIMS")["last_used_at"] is not None

    too_high = lab.post("/api/v1/tokens", {"name": "x", "role": "admin"}, role=Role.TECHNICIAN)
    assert too_high.status_code == 422
    assert too_high.json()["errors"][0]["field"] == "role"

    other = lab.client.delete(f"/api/v1/tokens/{made.json()['id']}", headers=lab.auth(Role.VIEWER))
    assert other.status_code == 404, "nobody else's token can be revoked (or probed)"
    revoked = lab.client.delete(
        f"/api/v1/tokens/{made.json()['id']}", headers=lab.auth(Role.TECHNICIAN)
    )
    assert revoked.status_code == 200 and revoked.json()["revoked_at"]
    assert (
        lab.client.get("/api/v1/me", headers={"Authorization": f"Bearer {raw}"}).status_code == 401
    )
    assert _events(lab, "token_created") and _events(lab, "token_revoked")


def test_demotion_caps_tokens_and_deactivation_stops_them(lab: Lab) -> None:
    users = lab.get("/api/v1/users", role=Role.ADMIN).json()["items"]
    reviewer = next(u for u in users if u["email"] == "reviewer@lab.test")
    demoted = lab.patch(f"/api/v1/users/{reviewer['id']}", {"role": "viewer"}, role=Role.ADMIN)
    assert demoted.status_code == 200
    assert lab.get("/api/v1/me", role=Role.REVIEWER).json()["role"] == "viewer"
    assert lab.post("/api/v1/cameras", {}, role=Role.REVIEWER).status_code == 403
    change = _events(lab, "role_changed")[0]
    assert change.before == {"role": "reviewer"} and change.after == {"role": "viewer"}

    gone = lab.patch(f"/api/v1/users/{reviewer['id']}", {"active": False}, role=Role.ADMIN)
    assert gone.status_code == 200 and gone.json()["deactivated_at"]
    assert lab.get("/api/v1/me", role=Role.REVIEWER).status_code == 401
    assert _sign_in(lab.client, "reviewer@lab.test") == 401


def test_password_change_checks_the_current_one(lab: Lab) -> None:
    bad = lab.post(
        "/api/v1/me/password",
        {"current_password": "wrong", "new_password": "another long password"},
        role=Role.VIEWER,
    )
    assert bad.status_code == 422 and bad.json()["errors"][0]["field"] == "current_password"
    short = lab.post(
        "/api/v1/me/password",
        {"current_password": PASSWORD, "new_password": "short"},
        role=Role.VIEWER,
    )
    assert short.status_code == 422 and short.json()["errors"][0]["field"] == "new_password"
    ok = lab.post(
        "/api/v1/me/password",
        {"current_password": PASSWORD, "new_password": "another long password"},
        role=Role.VIEWER,
    )
    assert ok.status_code == 204
    assert _sign_in(lab.client, "viewer@lab.test", "another long password") == 303


def test_every_write_is_audited_with_before_and_after(lab: Lab) -> None:
    camera = lab.camera(serial="AUD-1")
    lab.patch(f"/api/v1/cameras/{camera['id']}", {"notes": "lens re-seated"})
    trail = lab.get(
        "/api/v1/audit-events",
        params={"entity_type": "camera_body", "entity_id": str(camera["id"])},
    ).json()["items"]
    assert [e["action"] for e in trail] == ["update", "create"]
    update, create = trail
    assert update["before"] == {"notes": ""} and update["after"] == {"notes": "lens re-seated"}
    assert update["actor_label"] == "technician@lab.test"
    assert create["after"]["serial"] == "AUD-1"
    hidden = lab.get("/api/v1/audit-events", params={"entity_type": "login"}).json()
    assert hidden["items"] == [], "sign-in records are for admins only"


def test_the_database_refuses_to_change_an_audit_event(lab: Lab) -> None:
    lab.camera(serial="AUD-2")
    for statement in ("UPDATE audit_event SET action = 'x'", "DELETE FROM audit_event"):
        try:
            with lab.database.transaction() as db:
                db.execute(text(statement))
        except Exception as exc:
            assert "append-only" in str(exc)
        else:
            raise AssertionError(f"{statement} was allowed")
    assert _events(lab, "create")


def test_sign_in_survives_the_database_dropping_its_connections(lab: Lab) -> None:
    """Credentials are looked up on the event loop's own connection, without a liveness
    ping: when the database drops it (a restart), the lookup retries on a new one."""
    assert lab.get("/api/v1/me").status_code == 200
    if lab.backend == "postgres":
        with lab.database.write_engine.connect() as connection:
            connection.execute(
                text(
                    "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                    "WHERE datname = current_database() AND pid <> pg_backend_pid()"
                )
            )
    else:
        lab.database.loop_engine.dispose()
    assert lab.get("/api/v1/me").status_code == 200
    assert lab.get("/api/v1/me").status_code == 200


def test_sign_in_goes_on_only_to_a_path_of_this_site(lab: Lab) -> None:
    """The page to go on to after signing in is a path here, or the home page: a browser
    reads "/\\host" and "/<tab>/host" as "//host", another site."""
    for target, expected in (
        ("/sessions?status=draft", "/sessions?status=draft"),
        ("//evil.test/x", "/"),
        ("https://evil.test/", "/"),
        ("/\\evil.test", "/"),
        ("/\\/evil.test", "/"),
        ("/\t/evil.test", "/"),
        ("/\n/evil.test", "/"),
    ):
        client = TestClient(lab.client.app)
        page = client.get("/login")
        login_csrf = CSRF_FIELD.search(page.text)
        assert login_csrf is not None
        response = client.post(
            "/login",
            data={
                "email": "viewer@lab.test",
                "password": PASSWORD,
                "csrf_token": login_csrf.group(1),
                "next": target,
            },
            follow_redirects=False,
        )
        assert response.status_code == 303, (target, response.text)
        assert response.headers["location"] == expected, target
