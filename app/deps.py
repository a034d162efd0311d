"""Request dependencies shared by every router: the database transaction."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.orm import Session

from app.db import Database

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})


def get_database(request: Request) -> Database:
    database: Database = request.app.state.database
    return database


def get_db(request: Request) -> Iterator[Session]:
    """The request's transaction: a write transaction for unsafe methods, committed when
    the route returns and rolled back when it raises."""
    database = get_database(request)
    with database.transaction(write=request.method not in SAFE_METHODS) as db:
        yield db


# scope="function": the commit happens before the response is sent, so a failed commit
# is an error response, never a success the database does not hold.
Db = Annotated[Session, Depends(get_db, scope="function")]
