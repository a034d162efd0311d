"""Schemathesis over the whole OpenAPI document, as an admin (the role that passes every
door): no 5xx, and every response conforms to its declared schema. On both databases."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
import schemathesis
from fastapi import FastAPI
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    ignored_auth,
    response_schema_conformance,
    status_code_conformance,
)

from app.auth.models import User
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import TokenCreate
from app.auth.service import create_token
from app.config import Settings
from app.main import create_app
from app.migrate import upgrade
from tests.api.conftest import _password_hash
from tests.conftest import PostgresServer

# What the API promises: no server error, responses that match their documented status
# codes, content types and schemas, and a 401 when the credentials are taken away. Not
# checked: that every schema-valid body is accepted, since domain rules (an instrument's
# due date, a session's state) refuse some.
CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_schema_conformance,
    ignored_auth,
]
pytestmark = pytest.mark.slow

EXAMPLES_PER_OPERATION = 60
MINIMUM_REQUESTS = 2000


@pytest.fixture(
    scope="module", params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)]
)
def fuzzed(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[tuple[FastAPI, str, str]]:
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path_factory.mktemp('fuzz') / 'fuzz.db'}"
        cleanup = None
    else:
        server: PostgresServer = request.getfixturevalue("postgres")
        name = f"{server.prefix}_fuzz"
        url = server.create(name)
        cleanup = (server, name)
    upgrade(url)
    app = create_app(Settings(database_url=url))
    with TestClient(app):
        with app.state.database.transaction() as db:
            user = User(
                email="admin@lab.test",
                name="Admin",
                role="admin",
                password_hash=_password_hash(),
                active=True,
            )
            db.add(user)
            db.flush()
            _, token = create_token(
                db,
                Principal(user.id, user.email, user.name, Role.ADMIN, "cli"),
                TokenCreate(name="fuzz"),
            )
        yield app, token, request.param
    if cleanup is not None:
        cleanup[0].drop(cleanup[1])
        cleanup[0].made.remove(cleanup[1])


def _operations(app: FastAPI) -> list[Any]:
    loaded = schemathesis.openapi.from_asgi("/openapi.json", app)
    return [result.ok() for result in loaded.get_all_operations()]


def test_api_conforms(fuzzed: tuple[FastAPI, str, str]) -> None:
    app, token, backend = fuzzed
    headers = {"Authorization": f"Bearer {token}"}
    count = 0
    operations = _operations(app)
    assert len(operations) > 20
    for operation in operations:

        @settings(
            max_examples=EXAMPLES_PER_OPERATION,
            deadline=None,
            suppress_health_check=list(HealthCheck),
            derandomize=True,
            database=None,
        )
        @given(case=operation.as_strategy())
        def exercise(case: Any) -> None:
            nonlocal count
            count += 1
            case.call_and_validate(headers=headers, checks=CHECKS)

        exercise()
    print(f"{backend}: {count} generated requests over {len(operations)} operations")
    assert count >= MINIMUM_REQUESTS
