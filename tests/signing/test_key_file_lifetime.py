"""A new key's private key file lives exactly as long as the transaction that records it,
on SQLite and PostgreSQL: whatever fails after the file is written (the audit event, the
rest of the transaction, the commit) removes the file, so no private key is left in the
key directory without its record; a savepoint rolled back inside the transaction does not."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError

from app.auth.principal import Principal
from app.auth.roles import Role
from app.db import Database
from app.signing.models import SigningKey
from app.signing.service import create_key
from tests.conftest import DatabaseUnderTest


@pytest.fixture
def db_handle(database: DatabaseUnderTest) -> Iterator[Database]:
    handle = Database(database.url)
    yield handle
    handle.dispose()


class Refused(Exception):
    """Whatever fails after the key was made, in the same transaction."""


def _make(db: object, key_dir: Path, actor: Principal | None = None) -> Path:
    _, path = create_key(
        db,  # type: ignore[arg-type]
        actor,
        name="Lab key 2026",
        organisation="Aerial Camera Calibration Lab",
        country="DE",
        key_dir=key_dir,
        valid_days=365,
    )
    assert path.exists()
    return path


def _keys(handle: Database) -> int:
    with handle.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).select_from(SigningKey)) or 0)


def test_a_transaction_that_fails_after_the_key_file_is_written_removes_it(
    db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    with pytest.raises(Refused), db_handle.transaction() as db:
        _make(db, key_dir)
        raise Refused
    assert list(key_dir.iterdir()) == []
    assert _keys(db_handle) == 0


def test_a_failed_audit_insert_after_the_key_file_is_written_removes_it(
    db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    # An actor whose user row does not exist: the audit event's foreign key refuses it,
    # after the key's record was flushed and its file written.
    ghost = Principal(987654, "ghost@lab.test", "Ghost", Role.ADMIN, "token")
    with pytest.raises(IntegrityError), db_handle.transaction() as db:
        _make(db, key_dir, ghost)
    assert list(key_dir.iterdir()) == []
    assert _keys(db_handle) == 0


def test_a_savepoint_rolled_back_later_keeps_the_committed_key_file(
    db_handle: Database, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    with db_handle.transaction() as db:
        path = _make(db, key_dir)
        with pytest.raises(Refused), db.begin_nested():
            raise Refused
    assert path.exists() and list(key_dir.iterdir()) == [path]
    assert _keys(db_handle) == 1
    # The next transaction of the same handle is no business of the key's: it stays.
    with pytest.raises(Refused), db_handle.transaction() as db:
        raise Refused
    assert path.exists()
