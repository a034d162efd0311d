"""Engines, the ORM base and the request-scoped transaction.

SQLite is the embedded default and needs care under a web server: WAL so readers do not
block the writer, a busy timeout so writers queue instead of failing, foreign keys on, and
``BEGIN IMMEDIATE`` for write transactions. With SQLite's default deferred transactions a
read that later turns into a write fails with "database is locked" (or loses an update)
when another writer got in between; taking the write lock up front makes writers queue.
Reads use plain deferred transactions so they never wait for a writer.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from sqlalchemy import JSON, DateTime, Engine, MetaData, create_engine, event, make_url
from sqlalchemy.engine import Dialect
from sqlalchemy.orm import DeclarativeBase, Session, sessionmaker
from sqlalchemy.types import TypeDecorator

from app import sqlite_write_lock

NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class UTCDateTime(TypeDecorator[dt.datetime]):
    """A timezone-aware UTC timestamp on every backend (SQLite stores no offset)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: dt.datetime | None, dialect: Dialect) -> Any:
        if value is None:
            return None
        if value.tzinfo is None:
            raise ValueError("naive datetimes are not stored: give a timezone-aware value")
        return value.astimezone(dt.UTC)

    def process_result_value(self, value: Any, dialect: Dialect) -> dt.datetime | None:
        if value is None:
            return None
        assert isinstance(value, dt.datetime)
        if value.tzinfo is None:
            return value.replace(tzinfo=dt.UTC)
        return value.astimezone(dt.UTC)


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING_CONVENTION)
    type_annotation_map = {dt.datetime: UTCDateTime(), dict[str, Any]: JSON()}


def utcnow() -> dt.datetime:
    return dt.datetime.now(dt.UTC)


def is_sqlite(url: str) -> bool:
    return url.startswith("sqlite")


def _configure_sqlite(engine: Engine, *, begin: str | None) -> None:
    """WAL, a busy timeout and foreign keys on every connection; ``begin`` opens each
    transaction (None: each statement on its own, as SQLite runs it by default)."""

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:
        # Let SQLAlchemy's "begin" event, not the driver, open each transaction.
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA busy_timeout=30000")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    if begin is None:
        return

    @event.listens_for(engine, "begin")
    def _on_begin(conn: Any) -> None:
        # Straight to the driver: this runs for every transaction, and SQLAlchemy's own
        # execution path (events, contexts, result objects) costs more than the BEGIN.
        conn.connection.driver_connection.execute(begin)


def make_engine(url: str, *, write: bool) -> Engine:
    if is_sqlite(url):
        engine = create_engine(url, connect_args={"check_same_thread": False}, pool_size=8)
        database_file = make_url(url).database
        if write and database_file and database_file != ":memory:":
            # Registered before the BEGIN below, so the lock is held when SQLite's is asked.
            sqlite_write_lock.install(engine, sqlite_write_lock.lock_path_for(database_file))
        _configure_sqlite(engine, begin="BEGIN IMMEDIATE" if write else "BEGIN")
        return engine
    return create_engine(url, pool_pre_ping=True, pool_size=10, max_overflow=10)


def make_loop_engine(url: str) -> Engine:
    """An engine for the short reads made on the event loop itself (credential lookups).

    Only the loop's own thread uses it, and code on the loop runs one piece at a time, so
    one connection is always enough: a checkout never waits on a worker thread (which the
    shared pool could make it do, while those threads wait on the loop). A misuse from a
    thread fails after ``pool_timeout`` instead of hanging. On PostgreSQL each lookup is
    one SELECT in autocommit: no BEGIN, no ROLLBACK, no liveness ping, so one round trip.
    After a restart the lookup fails once on a dead connection and is retried on a new
    one (``app.auth.dependencies.authenticate_on_loop``). On SQLite the short reads of
    ``short_read`` routes run here too (``Database.session``), in deferred transactions.
    """
    if is_sqlite(url):
        engine = create_engine(
            url, connect_args={"check_same_thread": False}, pool_size=1, max_overflow=0,
            pool_timeout=5,
        )  # fmt: skip
        _configure_sqlite(engine, begin="BEGIN")
        return engine
    return create_engine(
        url, pool_size=1, max_overflow=0, pool_timeout=5, isolation_level="AUTOCOMMIT"
    )


class Database:
    """The engines of one database and their session factories.

    On PostgreSQL reads and writes share one engine; on SQLite they differ only in how
    they begin a transaction.
    """

    def __init__(self, url: str) -> None:
        self.url = url
        self.write_engine = make_engine(url, write=True)
        self.read_engine = make_engine(url, write=False) if is_sqlite(url) else self.write_engine
        self.loop_engine = make_loop_engine(url)
        self._write = sessionmaker(self.write_engine, expire_on_commit=False)
        self._read = sessionmaker(self.read_engine, expire_on_commit=False)
        self._loop_read = sessionmaker(self.loop_engine, expire_on_commit=False)

    @property
    def dialect(self) -> str:
        return self.write_engine.dialect.name

    @property
    def reads_on_loop(self) -> bool:
        """Whether short reads run on the event loop: on SQLite a read is a local file
        read that never waits for a writer (WAL), and a worker thread would cost several
        times the read (sqlite3 hands Python's interpreter lock back and forth for every
        row it steps). PostgreSQL reads wait on the network: they stay on threads."""
        return is_sqlite(self.url)

    def session(self, *, write: bool, on_loop: bool = False) -> Session:
        """A new unit of work, not yet begun: it touches the database at its first
        statement, so making one costs no I/O. ``on_loop``: a read on the loop's own
        connection (see ``reads_on_loop``)."""
        if on_loop:
            assert not write and self.reads_on_loop
            return self._loop_read()
        return (self._write if write else self._read)()

    @contextmanager
    def transaction(self, *, write: bool = True) -> Iterator[Session]:
        """One unit of work: committed when the block ends, rolled back on any error."""
        factory = self._write if write else self._read
        with factory() as db:
            try:
                yield db
                db.commit()
            except BaseException:
                db.rollback()
                raise

    def dispose(self) -> None:
        self.write_engine.dispose()
        if self.read_engine is not self.write_engine:
            self.read_engine.dispose()
        self.loop_engine.dispose()
