"""camcal's routers: routes whose worker thread also ends the request's transaction, in
routers that step aside at once for a path outside their prefix.

FastAPI runs a plain (``def``) route in a worker thread, and would end a yield
dependency's transaction in another hop after it. Here the route's own hop claims the
Idempotency-Key, runs the route, commits (or rolls back) and, for a route that returns
its declared model, writes the JSON, so a request costs one hop; a ``short_read`` route
on SQLite costs none (``app.deps.runs_on_loop``). Every router is made
with ``api_router`` so that no route is left out; a test checks it.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from fastapi import APIRouter, Request, Response
from fastapi.datastructures import DefaultPlaceholder
from fastapi.routing import APIRoute
from pydantic import BaseModel
from starlette.concurrency import run_in_threadpool
from starlette.routing import Match
from starlette.types import Scope

from app.deps import request_transaction

# The extra keyword the wrapper asks FastAPI for; no route has a parameter of this name.
_REQUEST = "camcal_route_request__"


def in_request_transaction(endpoint: Callable[..., Any]) -> Callable[..., Any]:
    """``endpoint`` run inside the request's transaction, on the same worker thread."""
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
                result = endpoint(*args, **kwargs)
            else:
                result = transaction.run(lambda: endpoint(*args, **kwargs))
            as_json: _JsonAs | None = getattr(run, "camcal_json_as", None)
            return as_json.response(result) if as_json is not None else result

        if transaction is not None and transaction.on_loop:
            return work()
        return await run_in_threadpool(work)

    run.__signature__ = signature.replace(parameters=parameters)  # type: ignore[attr-defined]
    run.camcal_in_transaction = True  # type: ignore[attr-defined]
    return run


@dataclass(frozen=True)
class _JsonAs:
    """The JSON response FastAPI would make of a route's declared model, made in the
    route's thread. For a plain route FastAPI checks the returned value against the
    response model in one more worker-thread hop; a value that is an instance of exactly
    that model passes unchanged, so it is serialised here, as FastAPI would (by alias,
    straight to JSON bytes), and anything else is left to FastAPI."""

    model: type[BaseModel]
    status_code: int

    def response(self, result: object) -> object:
        if type(result) is not self.model:
            return result
        assert isinstance(result, BaseModel)
        return Response(
            result.model_dump_json(by_alias=True),
            status_code=self.status_code,
            media_type="application/json",
        )


def _sets_response_itself(endpoint: Callable[..., Any]) -> bool:
    # A route taking FastAPI's Response (to set headers or cookies) keeps FastAPI's path,
    # which copies them onto the response it makes.
    parameters = inspect.signature(endpoint, eval_str=True).parameters.values()
    return any(p.annotation is Response for p in parameters)


class TransactionRoute(APIRoute):
    def __init__(self, path: str, endpoint: Callable[..., Any], **kwargs: Any) -> None:
        plain = not (
            inspect.iscoroutinefunction(endpoint)
            or inspect.isgeneratorfunction(endpoint)
            or inspect.isasyncgenfunction(endpoint)
        )
        wrapped = in_request_transaction(endpoint) if plain else endpoint
        super().__init__(path, wrapped, **kwargs)
        model = self.response_model
        if (
            plain
            and isinstance(self.response_class, DefaultPlaceholder)
            and isinstance(model, type)
            and issubclass(model, BaseModel)
            and not _sets_response_itself(endpoint)
        ):
            wrapped.camcal_json_as = _JsonAs(model, self.status_code or 200)  # type: ignore[attr-defined]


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
