"""Request dependencies shared by every router: the database transaction.

A hop to a worker thread is the dearest thing in a small request here (measured at about
0.3 ms of CPU on this deployment's two-core machines, against 0.3 ms for a whole bare
request). So the transaction is made on the event loop, where making it costs no I/O,
and the route's own worker thread runs the work and the commit together
(``app.routing``). Only a route that is not run that way pays a hop to end it.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from typing import Annotated, TypeVar

import anyio
from fastapi import Depends, Request
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from app.db import Database
from app.idempotency import service as idempotency
from app.idempotency.body_digest import body_sha256
from app.idempotency.service import HEADER, KeyedRequest
from app.route_facts import keeps_idempotency_keys

# The cookie's name, repeated here because app.auth depends on this module.
SESSION_COOKIE = "camcal_session"

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})

T = TypeVar("T")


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


def short_read(endpoint: EndpointT) -> EndpointT:
    """Marks a route whose reads take well under a millisecond (one page of a list, one
    record, stored bytes): on SQLite it runs on the event loop (``Database.reads_on_loop``).
    Never for a route that may read long (an export): it would hold up every request. Its
    dependencies must be ``async`` (as ``Db`` and the role dependencies are): the loop's
    one connection must not be taken by a worker thread."""
    endpoint.camcal_short_read = True  # type: ignore[attr-defined]
    return endpoint


def runs_on_loop(request: Request) -> bool:
    return (
        request.method in SAFE_METHODS
        and getattr(request.scope.get("endpoint"), "camcal_short_read", False)
        and get_database(request).reads_on_loop
    )


def runs_in_transaction(request: Request) -> bool:
    """Whether the route's worker thread ends the transaction (see app.routing)."""
    return bool(getattr(request.scope.get("endpoint"), "camcal_in_transaction", False))


async def keyed_request(request: Request) -> KeyedRequest | None:
    """A POST's Idempotency-Key with what identifies the request, when one was sent."""
    key = request.headers.get(HEADER)
    if key is None or not keeps_idempotency_keys(request.scope.get("route")):
        return None
    credential = request.headers.get("authorization") or request.cookies.get(SESSION_COOKIE)
    if credential is None:
        return None
    return idempotency.keyed_request(
        key, credential, request.method, request.url.path, await body_sha256(request)
    )


class RequestTransaction:
    """The request's unit of work: claimed key first, the route's writes, then one commit.

    Every method here does I/O and runs on a worker thread, one at a time, or for a
    ``short_read`` on SQLite, on the event loop.
    """

    STATE_KEY = "camcal_transaction"

    def __init__(
        self,
        session: Session,
        keyed: KeyedRequest | None,
        request: Request,
        *,
        on_loop: bool = False,
    ) -> None:
        self.session = session
        self._keyed = keyed
        self._request = request
        self.on_loop = on_loop
        self.finished = False

    def claim_key(self) -> None:
        # A keyed POST claims its key in this same transaction, so the key is recorded
        # exactly when the writes are.
        if self._keyed is not None:
            keyed, self._keyed = self._keyed, None
            retention_s = self._request.app.state.settings.idempotency_retention_s
            self._request.state.idempotency_record_id = idempotency.claim(
                self.session, keyed, retention_s=retention_s
            )

    def run(self, work: Callable[[], T]) -> T:
        """Claim, work, commit; roll back on any error. The commit comes before the
        response is sent, so a failed commit is an error response, never a success the
        database does not hold."""
        try:
            self.claim_key()
            result = work()
            self.session.commit()
        except BaseException:
            self.rollback()
            raise
        self.finished = True
        return result

    def commit(self) -> None:
        self.run(lambda: None)

    def rollback(self) -> None:
        self.finished = True
        self.session.rollback()


def request_transaction(request: Request) -> RequestTransaction | None:
    found = getattr(request.state, RequestTransaction.STATE_KEY, None)
    return found if isinstance(found, RequestTransaction) else None


async def get_db(
    request: Request, keyed: Annotated[KeyedRequest | None, Depends(keyed_request)]
) -> AsyncIterator[Session]:
    """The request's transaction: a write transaction for unsafe methods, committed when
    the route returns and rolled back when it raises."""
    database = get_database(request)
    on_loop = runs_on_loop(request)
    session = database.session(write=is_write_request(request), on_loop=on_loop)
    transaction = RequestTransaction(session, keyed, request, on_loop=on_loop)
    setattr(request.state, RequestTransaction.STATE_KEY, transaction)
    in_route_thread = runs_in_transaction(request)
    try:
        if keyed is not None and not in_route_thread:
            await run_in_threadpool(transaction.claim_key)
        yield transaction.session
    except BaseException:
        if not transaction.finished:
            with anyio.CancelScope(shield=True):
                await _finish(transaction, transaction.rollback)
        raise
    else:
        if not transaction.finished:
            await _finish(transaction, transaction.commit)
    finally:
        # After commit or rollback the connection is back in its pool: no I/O here.
        transaction.session.close()


async def _finish(transaction: RequestTransaction, step: Callable[[], None]) -> None:
    # The loop's own connection is used on the loop only; anything else on a thread.
    if transaction.on_loop:
        step()
    else:
        await run_in_threadpool(step)


# scope="function": the transaction ends before the response is sent.
Db = Annotated[Session, Depends(get_db, scope="function")]
