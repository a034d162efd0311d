"""The first start: the one-time setup link that creates the first admin (SQLite; the
token's claim is also run on PostgreSQL)."""

from __future__ import annotations

import datetime as dt
import re
from collections.abc import Iterator
from typing import Any

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from app.audit.models import AuditEvent
from app.auth.models import User
from app.cli import first_start_message
from app.config import Settings
from app.db import Database
from app.main import create_app
from app.setup.models import SetupToken
from app.setup.service import issue_setup_token
from tests.conftest import DatabaseUnderTest

PASSWORD = "correct horse battery staple"
HTML = {"Accept": "text/html"}


class Empty:
    """A running app on a database with no user at all."""

    def __init__(self, client: TestClient, database: Database) -> None:
        self.client = client
        self.database = database

    def token(self, **kw: Any) -> str:
        with self.database.transaction() as db:
            token = issue_setup_token(db, **kw)
        assert token is not None
        return token

    def submit(self, token: str, **fields: str) -> Any:
        form = {
            "name": "First Admin",
            "email": "first@lab.test",
            "password": PASSWORD,
            "password_again": PASSWORD,
            **fields,
        }
        return self.client.post(f"/setup/{token}", data=form, headers=HTML, follow_redirects=False)

    def users(self) -> list[User]:
        with self.database.transaction(write=False) as db:
            return list(db.scalars(select(User)))

    def events(self, entity_type: str) -> list[AuditEvent]:
        with self.database.transaction(write=False) as db:
            rows = db.scalars(select(AuditEvent).where(AuditEvent.entity_type == entity_type))
            return list(rows)


def _empty(database: DatabaseUnderTest) -> Iterator[Empty]:
    app = create_app(Settings(database_url=database.url))
    with TestClient(app, raise_server_exceptions=True) as client:
        yield Empty(client, app.state.database)


@pytest.fixture
def empty(sqlite_database: DatabaseUnderTest) -> Iterator[Empty]:
    yield from _empty(sqlite_database)


@pytest.fixture
def empty_any(database: DatabaseUnderTest) -> Iterator[Empty]:
    yield from _empty(database)


def test_the_setup_link_creates_the_first_admin_once(empty_any: Empty) -> None:
    empty = empty_any
    token = empty.token()
    page = empty.client.get(f"/setup/{token}", headers=HTML)
    assert page.status_code == 200
    assert "Create the admin account" in page.text
    assert page.headers["referrer-policy"] == "no-referrer"
    assert page.headers["cache-control"] == "no-store"

    created = empty.submit(token)

    assert created.status_code == 303, created.text
    assert created.headers["location"] == "/login?next=/laboratory"
    [user] = empty.users()
    assert (user.email, user.role, user.name) == ("first@lab.test", "admin", "First Admin")
    assert empty.submit(token, email="second@lab.test").status_code == 404
    assert empty.client.get(f"/setup/{token}", headers=HTML).status_code == 404
    assert len(empty.users()) == 1
    [made] = empty.events("user")
    assert made.actor_label == "setup link"
    actions = sorted(e.action for e in empty.events("setup_token"))
    assert actions == ["issue", "use"]
    # And the new admin signs in with the password just chosen.
    login = empty.client.get("/login")
    csrf = re.search(r'name="csrf_token" value="([^"]+)"', login.text)
    assert csrf
    signed_in = empty.client.post(
        "/login",
        data={"email": "first@lab.test", "password": PASSWORD, "csrf_token": csrf[1],
              "next": "/laboratory"},
        follow_redirects=False,
    )  # fmt: skip
    assert signed_in.status_code == 303
    assert empty.client.get("/laboratory", headers=HTML).status_code == 200


def _without_request_id(page: str) -> str:
    return re.sub(r"[0-9a-f]{32}", "<request id>", page)


def test_a_wrong_expired_or_superseded_link_is_a_plain_404(empty: Empty) -> None:
    expired = empty.token(lifetime=dt.timedelta(seconds=-1))
    assert empty.client.get(f"/setup/{expired}", headers=HTML).status_code == 404
    superseded = empty.token()
    latest = empty.token()
    wrong = empty.client.get("/setup/not-a-token", headers=HTML)
    for token in (superseded, expired):
        response = empty.client.get(f"/setup/{token}", headers=HTML)
        assert response.status_code == 404
        # Alike but for the request's own correlation id.
        assert _without_request_id(response.text) == _without_request_id(
            wrong.text.replace("not-a-token", token)
        )
    assert empty.submit(superseded).status_code == 404
    assert empty.users() == []
    assert empty.client.get(f"/setup/{latest}", headers=HTML).status_code == 200


def test_no_link_once_a_user_exists(empty: Empty) -> None:
    token = empty.token()
    assert empty.submit(token).status_code == 303
    with empty.database.transaction() as db:
        assert issue_setup_token(db) is None
        assert db.scalars(select(SetupToken).where(SetupToken.used_at.is_(None))).all() == []


@pytest.mark.parametrize(
    ("fields", "field", "message"),
    [
        ({"password": "short", "password_again": "short"}, "password", "12"),
        ({"password_again": PASSWORD + "!"}, "password_again", "differ"),
        ({"email": "not-an-address"}, "email", ""),
        ({"name": ""}, "name", ""),
    ],
)
def test_bad_input_keeps_the_link_and_names_the_field(
    empty: Empty, fields: dict[str, str], field: str, message: str
) -> None:
    token = empty.token()
    refused = empty.submit(token, **fields)
    assert refused.status_code == 422
    assert f'id="err-{field}">' in refused.text
    error = re.search(rf'id="err-{field}">([^<]*)<', refused.text)
    assert error and message in error[1]
    assert empty.users() == []
    assert empty.submit(token).status_code == 303  # the link still works


@pytest.mark.parametrize(
    ("host", "shown"),
    [
        ("127.0.0.1", "127.0.0.1"),
        ("0.0.0.0", "127.0.0.1"),
        ("::1", "[::1]"),
        ("cal.lan", "cal.lan"),
    ],
)
def test_the_printed_link_is_one_a_browser_opens(host: str, shown: str) -> None:
    message = first_start_message(host, 8123, "TOKEN")
    assert f"    http://{shown}:8123/setup/TOKEN\n" in message
    assert "    camcal create-user " in message
    assert ".venv" not in message
