"""Real databases for the tests: a migrated SQLite file per test, and a PostgreSQL
database per test cloned from a migrated template.

PostgreSQL comes from CAMCAL_TEST_POSTGRES_URL (default: the local server, user postgres).
When it cannot be reached the PostgreSQL tests skip on a developer's machine and fail in
CI (CI=true), where they must run.
"""

from __future__ import annotations

import datetime as dt
import itertools
import os
import shutil
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import settings
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

from app.db import Database
from app.migrate import upgrade
from app.signing.credentials import Credentials, make_self_signed
from app.signing.keyfiles import KeyRing, write_key_file
from app.signing.service import key_record

POSTGRES_ADMIN_URL = os.environ.get(
    "CAMCAL_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/postgres"
)
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")

# A complete laboratory identity as the environment's defaults, so that every app and
# server process the tests start can issue certificates; a test of a laboratory not yet
# set up overrides them (``Settings(lab_name="")``, or the variables set empty).
TEST_LABORATORY = {
    "CAMCAL_LAB_NAME": "Test calibration laboratory",
    "CAMCAL_LAB_ADDRESS": "1 Test Street, 12345 Testville",
    "CAMCAL_LAB_COUNTRY": "DE",
    "CAMCAL_PUBLIC_BASE_URL": "https://calibration.lab.test",
}
for _name, _value in TEST_LABORATORY.items():
    os.environ.setdefault(_name, _value)
_counter = itertools.count()

# Hypothesis fails an example that takes longer than 200 ms by default: a speed assertion
# in disguise, which a busy two-core machine trips. Speed is measured in bench/.
settings.register_profile("camcal", deadline=None)
settings.load_profile("camcal")


def _postgres_reachable() -> str | None:
    try:
        engine = create_engine(POSTGRES_ADMIN_URL, isolation_level="AUTOCOMMIT")
        with engine.connect() as connection:
            connection.execute(text("SELECT 1"))
        engine.dispose()
        return None
    except Exception as exc:  # the reason is reported, whatever it is
        return f"{type(exc).__name__}: {exc}"


class PostgresServer:
    """Creates and drops databases on the test server."""

    def __init__(self) -> None:
        self.admin = create_engine(
            POSTGRES_ADMIN_URL, isolation_level="AUTOCOMMIT", pool_pre_ping=True
        )
        self.prefix = f"camcal_test_{uuid.uuid4().hex[:8]}"
        self.template = f"{self.prefix}_template"
        self.made: list[str] = []

    def url(self, name: str) -> str:
        return make_url(POSTGRES_ADMIN_URL).set(database=name).render_as_string(hide_password=False)

    def create(self, name: str, template: str | None = None) -> str:
        with self.admin.connect() as connection:
            suffix = f" TEMPLATE {template}" if template else ""
            connection.execute(text(f'CREATE DATABASE "{name}"{suffix}'))
        self.made.append(name)
        return self.url(name)

    def drop(self, name: str) -> None:
        with self.admin.connect() as connection:
            connection.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))

    def close(self) -> None:
        for name in reversed(self.made):
            self.drop(name)
        self.admin.dispose()


# A test that uses one of these fixtures gets the marker, whether or not its author wrote
# it: `make test-quick` selects by the markers, so a marker forgotten would put a slow or
# server-bound test in the quick run (or keep it out of a PostgreSQL-only run).
# The `database` fixture's "postgres" parameter carries its marker itself.
MARKERS_OF_FIXTURES = {
    "postgres": "postgres",
    "postgres_template": "postgres",
    "browser": "browser",
    "chromium_path": "browser",
    "live_server": "slow",
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        for fixture in getattr(item, "fixturenames", ()):
            marker = MARKERS_OF_FIXTURES.get(fixture)
            if marker is not None and item.get_closest_marker(marker) is None:
                item.add_marker(marker)


@pytest.fixture(scope="session")
def postgres() -> Iterator[PostgresServer]:
    problem = _postgres_reachable()
    if problem is not None:
        message = f"PostgreSQL at {POSTGRES_ADMIN_URL} is unreachable ({problem})"
        if IN_CI:
            pytest.fail(message + ": in CI the PostgreSQL tests must run")
        pytest.skip(message)
    server = PostgresServer()
    try:
        yield server
    finally:
        server.close()


@pytest.fixture(scope="session")
def postgres_template(postgres: PostgresServer) -> str:
    url = postgres.create(postgres.template)
    upgrade(url)
    return postgres.template


@pytest.fixture(scope="session")
def sqlite_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("sqlite-template") / "template.db"
    upgrade(f"sqlite:///{path}")
    return path


@dataclass(frozen=True)
class DatabaseUnderTest:
    backend: str
    url: str


def _sqlite_copy(template: Path, directory: Path) -> DatabaseUnderTest:
    path = directory / "camcal.db"
    shutil.copyfile(template, path)
    return DatabaseUnderTest("sqlite", f"sqlite:///{path}")


def _postgres_copy(postgres: PostgresServer, template: str) -> Iterator[DatabaseUnderTest]:
    name = f"{postgres.prefix}_{next(_counter)}"
    url = postgres.create(name, template=template)
    try:
        yield DatabaseUnderTest("postgres", url)
    finally:
        postgres.drop(name)
        postgres.made.remove(name)


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def database(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[DatabaseUnderTest]:
    """A freshly migrated database, once on SQLite and once on PostgreSQL."""
    if request.param == "sqlite":
        yield _sqlite_copy(request.getfixturevalue("sqlite_template"), tmp_path)
        return
    postgres = request.getfixturevalue("postgres")
    yield from _postgres_copy(postgres, request.getfixturevalue("postgres_template"))


@pytest.fixture
def sqlite_database(sqlite_template: Path, tmp_path: Path) -> DatabaseUnderTest:
    """A freshly migrated SQLite file, for tests that need only one backend."""
    return _sqlite_copy(sqlite_template, tmp_path)


ISSUING_KEY_NAME = "Test calibration laboratory signing key"


@dataclass(frozen=True)
class IssuingKey:
    """The lab key the test apps sign certificates with, made once per test process: an
    RSA-3072 key takes a while to make and about a second to load, so every app of the
    process shares this one ring. Each test registers its certificate in its own
    database (:meth:`register`), as `camcal keys create` would."""

    credentials: Credentials
    directory: Path
    ring: KeyRing

    def register(self, database_url: str) -> None:
        handle = Database(database_url)
        try:
            with handle.transaction() as db:
                db.add(key_record(self.credentials, name=ISSUING_KEY_NAME, origin="created"))
        finally:
            handle.dispose()


@pytest.fixture(scope="session")
def issuing_key(tmp_path_factory: pytest.TempPathFactory) -> IssuingKey:
    directory = tmp_path_factory.mktemp("issuing-keys")
    directory.chmod(0o700)
    credentials = make_self_signed(
        ISSUING_KEY_NAME,
        "Test calibration laboratory",
        "DE",
        valid_from=dt.datetime.now(dt.UTC) - dt.timedelta(hours=1),
        valid_days=365,
    )
    write_key_file(directory, credentials.private_key)  # mode 0600, as camcal writes it
    return IssuingKey(credentials, directory, KeyRing(directory))
