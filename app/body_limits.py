"""Request bodies are refused before they are read: too large by their Content-Length,
too large as they arrive (a chunked body is counted and stopped at the limit), or sent
without a credential to a route that needs one.

The limit is the app's small one (``CAMCAL_MAX_BODY_BYTES``) for JSON and forms; a route
that takes a file declares its own with ``@accepts_upload``. Over the limit the answer is
413 problem+json. Pure ASGI: nothing is buffered here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from fastapi import HTTPException, Request
from fastapi.routing import APIRoute
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.auth.dependencies import authenticate_on_loop
from app.auth.roles import Role
from app.errors import NotAuthenticated
from app.route_facts import access_rule_of

# Room for the multipart framing and the form's other fields around an upload's bytes.
MULTIPART_ALLOWANCE_BYTES = 256 * 1024
SCOPE_KEY = "camcal.body_limit"

EndpointT = TypeVar("EndpointT", bound=Callable[..., object])


def upload_limit(file_bytes: int) -> int:
    """The body limit of a route that takes a file of at most ``file_bytes``."""
    return file_bytes + MULTIPART_ALLOWANCE_BYTES


def accepts_upload(file_bytes: int) -> Callable[[EndpointT], EndpointT]:
    """Marks a route that takes a file of up to ``file_bytes``: its body may be that large."""

    def mark(endpoint: EndpointT) -> EndpointT:
        endpoint.camcal_body_limit = upload_limit(file_bytes)  # type: ignore[attr-defined]
        return endpoint

    return mark


@dataclass
class BodyBudget:
    limit: int
    received: int = 0


def too_large(limit: int) -> HTTPException:
    # An HTTPException, so that FastAPI passes it on from its body parsing unchanged.
    return HTTPException(413, f"This operation accepts a body of at most {limit} bytes.")


class BodyLimitMiddleware:
    def __init__(self, app: ASGIApp, default_limit: int) -> None:
        self.app = app
        self.default_limit = default_limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        budget = BodyBudget(self.default_limit)
        scope[SCOPE_KEY] = budget

        async def counted() -> Message:
            message = await receive()
            if message["type"] == "http.request":
                budget.received += len(message.get("body", b""))
                if budget.received > budget.limit:
                    raise too_large(budget.limit)
            return message

        await self.app(scope, counted, send)


def _declared_length(request: Request) -> int | None:
    value = request.headers.get("content-length")
    return int(value) if value is not None and value.isdigit() else None


async def refuse_before_reading(request: Request, route: APIRoute) -> None:
    """Run by every route before FastAPI reads the body (app.routing)."""
    length = _declared_length(request)
    if not length and "transfer-encoding" not in request.headers:
        return
    budget = request.scope.get(SCOPE_KEY)
    if isinstance(budget, BodyBudget):
        budget.limit = getattr(route.endpoint, "camcal_body_limit", budget.limit)
        if length is not None and length > budget.limit:
            raise too_large(budget.limit)
    # The principal is kept for the role dependency: one credential lookup a request.
    needs_role = access_rule_of(route) in {role.value for role in Role}
    if needs_role and await authenticate_on_loop(request) is None:
        raise NotAuthenticated("Sign in, or send an API token, to use this.")
