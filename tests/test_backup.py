"""camcal backup while writers go on, then restore, on both databases."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from sqlalchemy import func, select

from app.customers.models import Customer
from app.db import Database
from tests.conftest import DatabaseUnderTest

CAMCAL = [sys.executable, "-m", "app.cli"]


def _count(url: str) -> int:
    database = Database(url)
    try:
        with database.transaction(write=False) as db:
            return int(db.scalar(select(func.count()).select_from(Customer)) or 0)
    finally:
        database.dispose()


def _camcal(url: str, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "CAMCAL_DATABASE_URL": url}
    return subprocess.run([*CAMCAL, *args], capture_output=True, text=True, env=env, timeout=300)


# Four camcal processes and a writer running throughout: left out of test-quick.
@pytest.mark.slow
def test_backup_under_writes_and_restore(database: DatabaseUnderTest, tmp_path: Path) -> None:
    stop = threading.Event()
    written = [0]

    def writer() -> None:
        handle = Database(database.url)
        while not stop.is_set():
            with handle.transaction() as db:
                db.add(Customer(name=f"customer {written[0]}"))
            written[0] += 1
        handle.dispose()

    thread = threading.Thread(target=writer)
    thread.start()
    try:
        while written[0] < 50:
            stop.wait(0.01)
        copy = tmp_path / ("backup.db" if database.backend == "sqlite" else "backup.dump")
        made = _camcal(database.url, "backup", str(copy))
        assert made.returncode == 0, made.stderr
        written_during = written[0]
    finally:
        stop.set()
        thread.join()
    after = _count(database.url)
    assert after == written[0] > written_during >= 50, "writes went on around the backup"

    if database.backend == "sqlite":
        target_url = f"sqlite:///{tmp_path / 'restored.db'}"
        Path(tmp_path / "restored.db").touch()
    else:
        target_url = database.url
    refused = _camcal(target_url, "restore", str(copy))
    assert refused.returncode == 2 and "--yes" in refused.stderr
    restored = _camcal(target_url, "restore", str(copy), "--yes")
    assert restored.returncode == 0, restored.stderr
    in_copy = _count(target_url)
    assert 50 <= in_copy <= after
    names = set()
    handle = Database(target_url)
    with handle.transaction(write=False) as db:
        names = {c.name for c in db.scalars(select(Customer))}
    handle.dispose()
    assert names == {f"customer {i}" for i in range(in_copy)}, "a prefix of the writes, no gaps"
