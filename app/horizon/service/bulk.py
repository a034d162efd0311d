"""Bulk inserts of many rows into one table, inside the caller's transaction.

A flight is tens of thousands of rows. Measured on 12 000 exposures (about 130 000 rows):
the ORM's bulk path took 2.3 s on SQLite and 10 s on PostgreSQL, mostly in Python; the
driver's own executemany (SQLite) takes 0.5 s and COPY (PostgreSQL) 2.2 s, most of it
the server's index and foreign-key work. The ids of parent rows are taken up front, so
that their children can name them without RETURNING; leaf rows are numbered by the
database.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import psycopg
from sqlalchemy import JSON, BigInteger, Boolean, Float, Integer, String, Table, text
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session


def allocate_ids(db: Session, table: Table, count: int) -> list[int]:
    """``count`` fresh primary keys for ``table``.

    PostgreSQL: from the table's own sequence, so concurrent writers never collide.
    SQLite: after the largest id, which is safe because a write transaction there holds
    the database's write lock (``BEGIN IMMEDIATE``) until it commits.
    """
    if count == 0:
        return []
    if db.get_bind().dialect.name == "postgresql":
        rows = db.execute(
            text(
                "SELECT nextval(pg_get_serial_sequence(:table, 'id')) "
                "FROM generate_series(1, :count)"
            ),
            {"table": table.name, "count": count},
        )
        return sorted(int(r[0]) for r in rows)
    largest = db.execute(text(f"SELECT coalesce(max(id), 0) FROM {table.name}")).scalar_one()
    start = int(largest) + 1
    return list(range(start, start + count))


def copy_types(table: Table, columns: Sequence[str]) -> list[str]:
    """The PostgreSQL types a binary COPY into ``columns`` sends: each column's own, but
    text for strings and JSON (json's binary form is its text)."""
    names = []
    for name in columns:
        kind = table.c[name].type
        if isinstance(kind, Boolean):
            names.append("bool")
        elif isinstance(kind, Integer):
            names.append("int8" if isinstance(kind, BigInteger) else "int4")
        elif isinstance(kind, Float):
            names.append("float8")
        elif isinstance(kind, String | JSON):
            names.append("text")
        else:
            raise TypeError(f"{table.name}.{name}: no binary COPY for {kind!r}")
    return names


def insert_rows(
    db: Session, table: Table, columns: Sequence[str], rows: Iterable[Sequence[Any]]
) -> None:
    """Insert ``rows`` (tuples in the order of ``columns``; None for NULL). Leave ``id``
    out of ``columns`` and the database numbers the rows itself. No rows: no statement."""
    listed = rows if isinstance(rows, list) else list(rows)
    if not listed:
        return
    names = ", ".join(columns)
    connection = db.connection()
    if connection.dialect.name == "postgresql":
        driver = connection.connection.driver_connection
        assert driver is not None
        # Binary: the server converts no text, and the driver sends floats as they are.
        statement = f"COPY {table.name} ({names}) FROM STDIN (FORMAT BINARY)"
        try:
            with driver.cursor() as cursor, cursor.copy(statement) as copy:
                copy.set_types(copy_types(table, columns))
                for row in listed:
                    copy.write_row(row)
        except psycopg.IntegrityError as exc:
            # COPY runs on the driver's own cursor: say it as SQLAlchemy would.
            raise IntegrityError(statement, None, exc) from exc
        return
    marks = ", ".join("?" for _ in columns)
    statement = f"INSERT INTO {table.name} ({names}) VALUES ({marks})"
    connection.exec_driver_sql(statement, listed)
