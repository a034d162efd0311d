"""Request dependencies shared by every router: the database transaction."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Annotated, TypeVar

from fastapi import Depends, Request
from sqlalchemy.orm import Session

from app.db import Database
from app.idempotency import service as idempotency
from app.idempotency.service import HEADER, KeyedRequest

# The cookie's name, repeated here because app.auth depends on this module.
SESSION_COOKIE = "camcal_session"

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})


def get_database(request: Request) -> Database:
    database: Database = request.app.state.database
    return database


EndpointT = TypeVar("EndpointT", bound=Callable[..., object])


def read_only(endpoint: EndpointT) -> EndpointT:
    """Marks an unsafe-method route that writes nothing (a calculation, a preview): it gets
    a read transaction, so on SQLite it never queues behind the writers."""
    endpoint.camcal_read_only = True  # type: ignore[attr-defined]
    return endpoint


def is_write_request(request: Request) -> bool:
    if request.method in SAFE_METHODS:
        return False
    return not getattr(request.scope.get("endpoint"), "camcal_read_only", False)


async def keyed_request(request: Request) -> KeyedRequest | None:
    """A POST's Idempotency-Key with what identifies the request, when one was sent."""
    key = request.headers.get(HEADER)
    if key is None or request.method != "POST":
        return None
    credential = request.headers.get("authorization") or request.cookies.get(SESSION_COOKIE)
    if credential is None:
        return None
    return idempotency.keyed_request(
        key, credential, request.method, request.url.path, await request.body()
    )


def get_db(
    request: Request, keyed: Annotated[KeyedRequest | None, Depends(keyed_request)]
) -> Iterator[Session]:
    """The request's transaction: a write transaction for unsafe methods, committed when
    the route returns and rolled back when it raises. A keyed POST claims its key in this
    same transaction, so the key is recorded exactly when the writes are."""
    database = get_database(request)
    with database.transaction(write=is_write_request(request)) as db:
        if keyed is not None:
            request.state.idempotency_record_id = idempotency.claim(db, keyed)
        yield db


# scope="function": the commit happens before the response is sent, so a failed commit
# is an error response, never a success the database does not hold.
Db = Annotated[Session, Depends(get_db, scope="function")]
