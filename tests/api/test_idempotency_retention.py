"""Idempotency records are kept for the retention the settings give, and no longer: the
service deletes expired ones itself as keys are claimed — on SQLite and PostgreSQL."""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterator
from typing import Any

import pytest
from sqlalchemy import select, update

from app.auth.roles import Role
from app.db import utcnow
from app.idempotency.models import IdempotencyRecord
from tests.api.conftest import Lab, make_lab
from tests.conftest import DatabaseUnderTest

RETENTION_S = 3600


@pytest.fixture
def keyed_lab(database: DatabaseUnderTest) -> Iterator[Lab]:
    yield from make_lab(database, idempotency_retention_s=RETENTION_S)


def _create(lab: Lab, key: str, name: str) -> Any:
    headers = {**lab.auth(Role.TECHNICIAN), "Idempotency-Key": key}
    return lab.client.post("/api/v1/customers", json={"name": name}, headers=headers)


def _age(lab: Lab, key: str, seconds: float) -> None:
    with lab.database.transaction() as db:
        db.execute(
            update(IdempotencyRecord)
            .where(IdempotencyRecord.key == key)
            .values(created_at=utcnow() - dt.timedelta(seconds=seconds))
        )


def _keys(lab: Lab) -> set[str]:
    with lab.database.transaction(write=False) as db:
        return set(db.scalars(select(IdempotencyRecord.key)))


def test_expired_records_are_deleted_and_fresh_ones_replay(keyed_lab: Lab) -> None:
    lab = keyed_lab
    for key in ("old", "fresh"):
        assert _create(lab, key, f"Customer {key}").status_code == 201
    _age(lab, "old", RETENTION_S + 60)
    _age(lab, "fresh", RETENTION_S - 600)

    assert _create(lab, "new", "Customer new").status_code == 201
    assert _keys(lab) == {"fresh", "new"}

    replayed = _create(lab, "fresh", "Customer fresh")
    assert replayed.status_code == 201
    assert replayed.headers["Idempotent-Replayed"] == "true"


def test_a_key_whose_record_expired_is_a_new_request(keyed_lab: Lab) -> None:
    lab = keyed_lab
    first = _create(lab, "k", "First")
    assert first.status_code == 201
    _age(lab, "k", RETENTION_S + 1)
    # Same key, another body: within the retention a 422, after it a new request.
    again = _create(lab, "k", "Second")
    assert again.status_code == 201, again.text
    assert "Idempotent-Replayed" not in again.headers
    assert again.json()["name"] == "Second"
