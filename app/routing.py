"""camcal's routers: routes whose worker-thread hop also ends the request's transaction,
in routers that step aside at once for a path outside their prefix.

FastAPI runs a plain (``def``) route in a worker thread, ends a yield dependency's
transaction in another hop after it, and checks the returned value against the response
model in a third. Here the route's own hop claims the Idempotency-Key, runs the route and
commits (or rolls back), and the rest happens on the loop: a request costs one hop; a
``short_read`` route on SQLite costs none (``app.deps.runs_on_loop``). Every router is
made with ``api_router`` so that no route is left out; a test checks it.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import APIRouter, Request, Response
from fastapi.dependencies.models import Dependant
from fastapi.routing import APIRoute
from starlette.concurrency import run_in_threadpool
from starlette.routing import Match
from starlette.types import Scope

from app.body_limits import refuse_before_reading
from app.deps import request_transaction

# The extra keyword the wrapper asks FastAPI for; no route has a parameter of this name.
_REQUEST = "camcal_route_request__"


def in_request_transaction(endpoint: Callable[..., Any]) -> Callable[..., Any]:
    """``endpoint`` run inside the request's transaction in one worker-thread hop, or on
    the event loop for a ``short_read`` on SQLite. The wrapper is a coroutine, so FastAPI
    also checks the returned value on the loop rather than in a hop of its own."""
    if getattr(endpoint, "camcal_in_transaction", False):
        return endpoint
    signature = inspect.signature(endpoint, eval_str=True)
    # FastAPI hands the request to one parameter only: reuse the route's own, if any.
    own = next((p.name for p in signature.parameters.values() if p.annotation is Request), None)
    parameters = list(signature.parameters.values())
    if own is None:
        parameters.append(
            inspect.Parameter(_REQUEST, inspect.Parameter.KEYWORD_ONLY, annotation=Request)
        )

    @functools.wraps(endpoint)
    async def run(*args: Any, **kwargs: Any) -> Any:
        request: Request = kwargs[own] if own is not None else kwargs.pop(_REQUEST)
        transaction = request_transaction(request)

        def work() -> object:
            if transaction is None or transaction.finished:
                return endpoint(*args, **kwargs)
            return transaction.run(lambda: endpoint(*args, **kwargs))

        if transaction is not None and transaction.on_loop:
            return work()
        return await run_in_threadpool(work)

    run.__signature__ = signature.replace(parameters=parameters)  # type: ignore[attr-defined]
    run.camcal_in_transaction = True  # type: ignore[attr-defined]
    return run


def _plain_dependencies(dependant: Dependant) -> list[str]:
    """The dependencies (however deep) that FastAPI would run in a worker thread."""
    found = []
    for dependency in dependant.dependencies:
        call = dependency.call
        if call is not None and not (
            inspect.iscoroutinefunction(call) or inspect.isasyncgenfunction(call)
        ):
            found.append(getattr(call, "__qualname__", repr(call)))
        found += _plain_dependencies(dependency)
    return found


class TransactionRoute(APIRoute):
    def __init__(self, path: str, endpoint: Callable[..., Any], **kwargs: Any) -> None:
        plain = not (
            inspect.iscoroutinefunction(endpoint)
            or inspect.isgeneratorfunction(endpoint)
            or inspect.isasyncgenfunction(endpoint)
        )
        super().__init__(path, in_request_transaction(endpoint) if plain else endpoint, **kwargs)
        # A short read uses the event loop's one connection on SQLite: a dependency in a
        # worker thread would take it from there and wait, or fail after pool_timeout.
        # Refused here, when the route is made, rather than left to a written rule.
        if getattr(endpoint, "camcal_short_read", False) and (
            threaded := _plain_dependencies(self.dependant)
        ):
            raise TypeError(
                f"@short_read route {path} has dependencies that run in a worker thread "
                f"({', '.join(threaded)}): make them async, or drop @short_read"
            )

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def refusing_early(request: Request) -> Response:
            # Before FastAPI reads (and parses) the body: see app.body_limits.
            await refuse_before_reading(request, self)
            return await handler(request)

        return refusing_early


class PrefixRouter(APIRouter):
    """An APIRouter that answers "no match" without trying its routes when the path is
    outside its prefix. FastAPI tries every route of every included router in turn, and
    with camcal's two dozen routers that scan cost a late route about 0.2 ms a request,
    as much as a whole bare request."""

    def matches(self, scope: Scope) -> tuple[Match, Scope]:
        # The literal part of the prefix: "/sessions/{session_id}/sets" gives "/sessions/".
        literal = self.prefix.split("{", 1)[0]
        if literal:
            path, root = scope.get("path", ""), scope.get("root_path", "")
            route_path = path[len(root) :] if root and path.startswith(root) else path
            if not route_path.startswith(literal):
                return Match.NONE, {}
        return super().matches(scope)


def api_router(**kwargs: Any) -> APIRouter:
    """A router of TransactionRoutes that skips paths outside its prefix."""
    return PrefixRouter(route_class=TransactionRoute, **kwargs)
