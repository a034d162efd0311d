"""A correlation id for every request, and the last word on errors nothing else handled.

The id is the client's ``X-Request-ID`` when it is sane (a proxy's or a caller's own),
otherwise a fresh one; it goes back as ``X-Request-ID``, into every problem body and
error page (``request_id_of``), and into the log line of an unexpected error, so that a
person quoting it from a screen finds the traceback. An exception that no handler took is
logged here and answered as a 500 problem (or the error page for a browser): never as
plain text.
"""

from __future__ import annotations

import logging
import re
import uuid
from collections.abc import Callable

from starlette.datastructures import MutableHeaders
from starlette.requests import Request
from starlette.responses import Response
from starlette.types import ASGIApp, Message, Receive, Scope, Send

HEADER = "X-Request-ID"
STATE_KEY = "request_id"
# Letters, digits and a few separators, as proxies and tracing systems make them: nothing
# that could forge a log line or a header.
SANE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._:-]{0,127}")

log = logging.getLogger("camcal.errors")


def request_id_of(request: Request) -> str | None:
    found = request.scope.get("state", {}).get(STATE_KEY)
    return found if isinstance(found, str) else None


def _chosen(scope: Scope) -> str:
    for name, value in scope.get("headers", []):
        if name == b"x-request-id":
            sent: str = value.decode("latin-1")
            if SANE.fullmatch(sent):
                return sent
    return uuid.uuid4().hex


class RequestIdMiddleware:
    """Gives every request its id; an exception nothing handled is logged with it and
    answered by ``unexpected`` (app.problems, passed in: it renders pages, which need
    this module's ids, so it cannot be imported here)."""

    def __init__(self, app: ASGIApp, *, unexpected: Callable[[Request], Response]) -> None:
        self.app = app
        self.unexpected = unexpected

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        request_id = _chosen(scope)
        scope.setdefault("state", {})[STATE_KEY] = request_id
        started = False

        async def with_id(message: Message) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
                MutableHeaders(scope=message)[HEADER] = request_id
            await send(message)

        try:
            await self.app(scope, receive, with_id)
        except Exception:
            log.exception(
                "unexpected error, request %s: %s %s",
                request_id,
                scope.get("method"),
                scope.get("path"),
            )
            if started:
                raise
            response = self.unexpected(Request(scope, receive))
            await response(scope, receive, with_id)
