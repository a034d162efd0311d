"""The real app on a real database, with a user of each role and their API tokens."""

from __future__ import annotations

import datetime as dt
import functools
import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.auth.models import User
from app.auth.passwords import hash_password
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import TokenCreate
from app.auth.service import create_token
from app.config import Settings
from app.db import Database
from app.main import create_app
from tests.conftest import DatabaseUnderTest, IssuingKey

PASSWORD = "a long enough password"
CSRF_FIELD = re.compile(r'name="csrf_token" value="([^"]+)"')


@dataclass
class Lab:
    """A running app with one user per role, and helpers to make the usual records."""

    client: TestClient
    database: Database
    tokens: dict[Role, str]
    user_ids: dict[Role, int]
    backend: str

    def auth(self, role: Role) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.tokens[role]}"}

    def post(self, path: str, json: Any, role: Role = Role.TECHNICIAN, **kw: Any) -> Any:
        return self.client.post(path, json=json, headers=self.auth(role), **kw)

    def get(self, path: str, role: Role = Role.VIEWER, **kw: Any) -> Any:
        return self.client.get(path, headers=self.auth(role), **kw)

    def patch(self, path: str, json: Any, role: Role = Role.TECHNICIAN) -> Any:
        return self.client.patch(path, json=json, headers=self.auth(role))

    def camera(self, **overrides: Any) -> dict[str, Any]:
        body = {
            "make": "Wild",
            "model": "RC8",
            "serial": "RC8-1001",
            "lens_make": "Wild",
            "lens_model": "Aviogon",
            "lens_serial": "AV-77",
            "calibrated_focal_length_mm": 152.37,
            "format_width_mm": 230.0,
            "format_height_mm": 230.0,
            "fiducial_layout": "side",
            "fiducial_distance_mm": 226.0,
            **overrides,
        }
        response = self.post("/api/v1/cameras", body)
        assert response.status_code == 201, response.text
        return dict(response.json())

    def microscope(self, **overrides: Any) -> dict[str, Any]:
        today = dt.date.today()
        body = {
            "kind": "microscope",
            "name": "Measuring microscope M1",
            "serial": "M1",
            "certificate_number": "CAL-M1-2026",
            "calibrated_on": (today - dt.timedelta(days=100)).isoformat(),
            "due_on": (today + dt.timedelta(days=265)).isoformat(),
            "division_mm": 0.0454,
            "division_u_mm": 0.00005,
            "reading_u_div": 0.05,
            **overrides,
        }
        response = self.post("/api/v1/instruments", body, role=Role.ADMIN)
        assert response.status_code == 201, response.text
        return dict(response.json())

    def specification_id(self, name: str = "MIL-C-1365A, ±1′") -> int:
        items = self.get("/api/v1/specifications").json()["items"]
        return int(next(s["id"] for s in items if s["name"] == name))

    def session(self, **overrides: Any) -> dict[str, Any]:
        camera = overrides.pop("camera", None) or self.camera()
        instrument = overrides.pop("instrument", None) or self.microscope()
        body = {
            "camera_id": camera["id"],
            "method": "superposition",
            "instrument_id": instrument["id"],
            "specification_id": self.specification_id(),
            "negative_plate_id": "NEG-1",
            "positive_plate_id": "POS-1",
            "temperature_c": 20.5,
            "humidity_pct": 45.0,
            **overrides,
        }
        response = self.post("/api/v1/sessions", body)
        assert response.status_code == 201, response.text
        return dict(response.json())


@functools.cache
def _password_hash() -> str:
    return hash_password(PASSWORD)


def make_lab(
    database: DatabaseUnderTest, issuing_key: IssuingKey | None = None, **settings: Any
) -> Iterator[Lab]:
    """The app on ``database``; with ``issuing_key`` registered, so it can issue."""
    if issuing_key is not None:
        issuing_key.register(database.url)
        settings.setdefault("key_dir", issuing_key.directory)
    # Tests that age an import's lease mark and sweep it themselves, deterministically.
    settings.setdefault("import_sweep_s", 0)
    app = create_app(
        Settings(database_url=database.url, **settings),
        key_ring=issuing_key.ring if issuing_key is not None else None,
    )
    with TestClient(app, raise_server_exceptions=False) as client:
        db_handle: Database = app.state.database
        tokens: dict[Role, str] = {}
        user_ids: dict[Role, int] = {}
        with db_handle.transaction() as db:
            for role in Role:
                # One real Argon2 hash, shared: hashing per test would dominate the suite.
                user = User(
                    email=f"{role.value}@lab.test",
                    name=f"{role.value.title()} Person",
                    role=role.value,
                    password_hash=_password_hash(),
                    active=True,
                )
                db.add(user)
                db.flush()
                owner = Principal(user.id, user.email, user.name, role, "cli")
                _, raw = create_token(db, owner, TokenCreate(name="tests"))
                tokens[role] = raw
                user_ids[role] = user.id
        yield Lab(client, db_handle, tokens, user_ids, database.backend)


@pytest.fixture
def lab(database: DatabaseUnderTest, issuing_key: IssuingKey) -> Iterator[Lab]:
    yield from make_lab(database, issuing_key)


@pytest.fixture
def slow_lab(database: DatabaseUnderTest, issuing_key: IssuingKey) -> Iterator[Lab]:
    """A lab whose sign-in delays start at a minute, so that a test's tries, however slow
    the machine, land inside them."""
    yield from make_lab(database, issuing_key, login_base_delay_s=60.0)


@pytest.fixture
def sqlite_lab(sqlite_database: DatabaseUnderTest, issuing_key: IssuingKey) -> Iterator[Lab]:
    yield from make_lab(sqlite_database, issuing_key)


PAPER_CONTROL = {
    "orientation": "N",
    "unit": "div",
    "readings": {"N": 15.15, "W": 14.35, "S": 7.10, "E": 7.85},
}
PAPER_MEASURING = {
    "orientation": "W",
    "unit": "div",
    "readings": {"N": 14.40, "W": 10.35, "S": 6.05, "E": 10.40},
}


def signed_in_browser(lab: Lab, email: str, password: str = PASSWORD) -> TestClient:
    """A browser of its own on ``lab``'s app, signed in through the sign-in form."""
    client = TestClient(lab.client.app)
    token = CSRF_FIELD.search(client.get("/login").text)
    assert token is not None
    answer = client.post(
        "/login",
        data={"email": email, "password": password, "csrf_token": token.group(1)},
        follow_redirects=False,
    )
    assert answer.status_code == 303, answer.text
    return client


def page_csrf(client: TestClient, page: str = "/account") -> str:
    """The CSRF token a signed-in page hands its forms."""
    match = CSRF_FIELD.search(client.get(page).text)
    assert match is not None
    return match.group(1)
