"""The admin's people pages and each person's tokens, through the real app on both
databases: invitations and password links that work once, roles, deactivation, tokens."""

from __future__ import annotations

import re

from fastapi.testclient import TestClient
from sqlalchemy import select

from app.audit.models import AuditEvent
from app.auth.roles import Role
from tests.api.conftest import CSRF_FIELD, Lab, page_csrf, signed_in_browser

LINK = re.compile(r'value="(https?://[^"]+/password-link/[^"]+)"')
NEW_PASSWORD = "pale lantern over quiet harbour"


def _actions(lab: Lab) -> list[str]:
    with lab.database.transaction(write=False) as db:
        return list(db.scalars(select(AuditEvent.action).order_by(AuditEvent.id)))


def _path(link: str) -> str:
    return "/password-link/" + link.rsplit("/password-link/", 1)[1]


def test_an_invitation_lets_the_person_set_their_own_password_once(lab: Lab) -> None:
    admin = signed_in_browser(lab, "admin@lab.test")
    assert "People" in admin.get("/").text
    made = admin.post(
        "/people",
        data={
            "csrf_token": page_csrf(admin),
            "name": "Nora New",
            "email": "nora@lab.test",
            "role": "technician",
        },
    )
    assert made.status_code == 200, made.text
    link = LINK.search(made.text)
    assert link is not None, "the link is shown once, on the answer to the invitation"
    assert (
        "Nora New" in admin.get("/people").text
        and "invited, no password yet" in admin.get("/people").text
    )

    stranger = TestClient(lab.client.app)
    form = stranger.get(_path(link.group(1)))
    assert form.status_code == 200 and "Hello Nora New" in form.text
    weak = stranger.post(
        _path(link.group(1)),
        data={"new_password": "aaaaaaaaaaaa", "new_password_again": "aaaaaaaaaaaa"},
    )
    assert weak.status_code == 422 and "too easy to guess" in weak.text
    differ = stranger.post(
        _path(link.group(1)),
        data={"new_password": NEW_PASSWORD, "new_password_again": NEW_PASSWORD + "x"},
    )
    assert differ.status_code == 422 and "differ" in differ.text
    done = stranger.post(
        _path(link.group(1)),
        data={"new_password": NEW_PASSWORD, "new_password_again": NEW_PASSWORD},
        follow_redirects=False,
    )
    assert done.status_code == 303 and done.headers["location"] == "/login?password_set=true"
    again = stranger.get(_path(link.group(1)))
    assert again.status_code == 404 and "not valid" in again.text, "a link works once"
    nora = signed_in_browser(lab, "nora@lab.test", NEW_PASSWORD)
    assert nora.get("/api/v1/me").json()["role"] == "technician"
    assert {"password_link_invitation", "password_set_by_link"} <= set(_actions(lab))


def test_an_invited_account_cannot_be_signed_into_before_its_password_is_set(lab: Lab) -> None:
    admin = signed_in_browser(lab, "admin@lab.test")
    admin.post(
        "/people",
        data={"csrf_token": page_csrf(admin), "name": "P", "email": "p@lab.test", "role": "viewer"},
    )
    client = TestClient(lab.client.app)
    token = CSRF_FIELD.search(client.get("/login").text)
    assert token is not None
    for guess in ("", "!no password set", "no password set"):
        answer = client.post(
            "/login", data={"email": "p@lab.test", "password": guess, "csrf_token": token.group(1)}
        )
        assert answer.status_code in (401, 422)


def test_a_reset_link_replaces_the_earlier_one_and_the_old_password_works_until_used(
    lab: Lab,
) -> None:
    admin = signed_in_browser(lab, "admin@lab.test")
    person_id = lab.user_ids[Role.VIEWER]
    page = f"/people/{person_id}"
    first = LINK.search(
        admin.post(f"{page}/password-link", data={"csrf_token": page_csrf(admin, page)}).text
    )
    second = LINK.search(
        admin.post(f"{page}/password-link", data={"csrf_token": page_csrf(admin, page)}).text
    )
    assert first and second and first.group(1) != second.group(1)
    stranger = TestClient(lab.client.app)
    assert stranger.get(_path(first.group(1))).status_code == 404, "replaced by the newer link"
    old_session = signed_in_browser(lab, "viewer@lab.test")
    done = stranger.post(
        _path(second.group(1)),
        data={"new_password": NEW_PASSWORD, "new_password_again": NEW_PASSWORD},
        follow_redirects=False,
    )
    assert done.status_code == 303
    assert old_session.get("/api/v1/me").status_code == 401, "a reset ends the old sessions"
    signed_in_browser(lab, "viewer@lab.test", NEW_PASSWORD)


def test_the_admin_changes_a_role_deactivates_and_revokes_a_token(lab: Lab) -> None:
    admin = signed_in_browser(lab, "admin@lab.test")
    reviewer_id = lab.user_ids[Role.REVIEWER]
    page = f"/people/{reviewer_id}"
    shown = admin.get(page)
    assert "tests" in shown.text and "Revoke" in shown.text, "the person's tokens are listed"
    demoted = admin.post(
        page,
        data={
            "csrf_token": page_csrf(admin, page),
            "name": "Reviewer Person",
            "role": "viewer",
            "active": "true",
        },
        follow_redirects=False,
    )
    assert demoted.status_code == 303
    assert lab.get("/api/v1/me", role=Role.REVIEWER).json()["role"] == "viewer"

    token_id = re.search(rf"/people/{reviewer_id}/tokens/(\d+)/revoke", admin.get(page).text)
    assert token_id is not None
    revoked = admin.post(
        f"{page}/tokens/{token_id.group(1)}/revoke",
        data={"csrf_token": page_csrf(admin, page)},
        follow_redirects=False,
    )
    assert revoked.status_code == 303
    assert lab.get("/api/v1/me", role=Role.REVIEWER).status_code == 401

    myself = admin.post(
        f"/people/{lab.user_ids[Role.ADMIN]}",
        data={"csrf_token": page_csrf(admin, page), "name": "Admin Person", "role": "admin"},
    )
    assert myself.status_code == 422 and "cannot deactivate yourself" in myself.text


def test_people_pages_are_the_admins_alone(lab: Lab) -> None:
    anonymous = TestClient(lab.client.app)
    assert anonymous.get("/people", follow_redirects=False).status_code in (303, 401)
    technician = signed_in_browser(lab, "technician@lab.test")
    assert technician.get("/people").status_code == 403
    assert "/people" not in technician.get("/").text.split("<main", 1)[0]
    denied = technician.post(
        "/people",
        data={
            "csrf_token": page_csrf(technician),
            "name": "X",
            "email": "x@lab.test",
            "role": "admin",
        },
    )
    assert denied.status_code == 403


def test_a_person_makes_and_revokes_their_own_tokens(lab: Lab) -> None:
    me = signed_in_browser(lab, "technician@lab.test")
    too_high = me.post(
        "/account/tokens",
        data={"csrf_token": page_csrf(me), "token_name": "LIMS", "token_role": "admin"},
    )
    assert too_high.status_code == 422 and "exceed your own role" in too_high.text
    made = me.post(
        "/account/tokens",
        data={"csrf_token": page_csrf(me), "token_name": "LIMS", "token_role": "viewer"},
    )
    assert made.status_code == 200
    raw = re.search(r'id="new-token" value="([^"]+)"|value="(ccl_[^"]+)"', made.text)
    assert raw is not None
    token = raw.group(1) or raw.group(2)
    bearer = {"Authorization": f"Bearer {token}"}
    assert lab.client.get("/api/v1/me", headers=bearer).json()["role"] == "viewer"
    listed = me.get("/account").text
    assert "LIMS" in listed and token not in listed, "shown once, never again"
    token_id = re.findall(r"/account/tokens/(\d+)/revoke", listed)[-1]
    out = me.post(
        f"/account/tokens/{token_id}/revoke",
        data={"csrf_token": page_csrf(me)},
        follow_redirects=False,
    )
    assert out.status_code == 303
    assert lab.client.get("/api/v1/me", headers=bearer).status_code == 401
