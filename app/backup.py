"""Consistent copies of the database while it is in use, and restoring them.

SQLite: the online backup API copies a snapshot page by page inside one read
transaction, so writers may go on (WAL) and the copy is never torn. PostgreSQL: pg_dump
works from one MVCC snapshot; pg_restore loads it into an empty or existing database.
"""

from __future__ import annotations

import shutil
import sqlite3
import subprocess
from pathlib import Path

from sqlalchemy.engine import make_url


class BackupError(RuntimeError):
    pass


def _sqlite_path(url: str) -> Path:
    database = make_url(url).database
    if not database or database == ":memory:":
        raise BackupError("an in-memory database cannot be backed up")
    return Path(database)


def _libpq_url(url: str) -> str:
    return make_url(url).set(drivername="postgresql").render_as_string(hide_password=False)


def _tool(name: str) -> str:
    found = shutil.which(name)
    if found is None:
        raise BackupError(f"{name} is not installed (Debian: postgresql-client)")
    return found


def integrity_check(path: Path) -> str:
    with sqlite3.connect(path) as connection:
        return str(connection.execute("PRAGMA integrity_check").fetchone()[0])


def backup(url: str, destination: Path) -> None:
    if url.startswith("sqlite"):
        source = sqlite3.connect(_sqlite_path(url), timeout=30)
        target = sqlite3.connect(destination)
        try:
            source.backup(target)
        finally:
            target.close()
            source.close()
        verdict = integrity_check(destination)
        if verdict != "ok":
            raise BackupError(f"the copy failed its integrity check: {verdict}")
        return
    subprocess.run(
        [
            _tool("pg_dump"),
            "--format=custom",
            "--no-owner",
            f"--file={destination}",
            _libpq_url(url),
        ],
        check=True,
        capture_output=True,
        text=True,
    )


def restore(url: str, source: Path) -> None:
    """Replace the database's content with the backup's. Stop the service first."""
    if url.startswith("sqlite"):
        verdict = integrity_check(source)
        if verdict != "ok":
            raise BackupError(f"{source} failed its integrity check: {verdict}")
        origin = sqlite3.connect(source)
        target = sqlite3.connect(_sqlite_path(url), timeout=30)
        try:
            origin.backup(target)
        finally:
            target.close()
            origin.close()
        return
    subprocess.run(
        [
            _tool("pg_restore"),
            "--clean",
            "--if-exists",
            "--no-owner",
            "--exit-on-error",
            f"--dbname={_libpq_url(url)}",
            str(source),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
