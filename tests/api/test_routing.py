"""The request's transaction ends in the route's own worker thread: committed when the
route returns, rolled back when it raises, with the route's parameters intact."""

from __future__ import annotations

import datetime as dt
import threading
from collections.abc import Iterator
from typing import Annotated

import pytest
from fastapi import APIRouter, Depends, FastAPI, Request
from fastapi.routing import APIRoute
from fastapi.testclient import TestClient
from pydantic import BaseModel, Field
from sqlalchemy import func, select
from starlette.routing import Match

from app.auth.dependencies import Public
from app.config import Settings
from app.customers.models import Customer
from app.deps import Db, short_read
from app.main import create_app
from app.routing import PrefixRouter, TransactionRoute, api_router
from tests.conftest import DatabaseUnderTest


def test_every_route_of_the_app_is_a_transaction_route_in_a_prefix_router(
    database: DatabaseUnderTest,
) -> None:
    app = create_app(Settings(database_url=database.url))
    # FastAPI keeps an included router whole; its routes are on the original router.
    routers = [getattr(r, "original_router", None) for r in app.router.routes]
    routes = [r for router in routers if router for r in router.routes if isinstance(r, APIRoute)]
    assert len(routes) > 50
    assert [r.path for r in routes if not isinstance(r, TransactionRoute)] == []
    assert [r for r in routers if r and not isinstance(r, PrefixRouter)] == []


def test_a_router_steps_aside_for_a_path_outside_its_prefix(
    probe: tuple[TestClient, FastAPI, dict[str, object]],
) -> None:
    client, _, _ = probe
    router = api_router(prefix="/probe")
    outside = {"type": "http", "path": "/elsewhere/write", "root_path": "", "method": "POST"}
    assert router.matches(outside)[0] is Match.NONE
    # Inside the prefix, the routes answer as before.
    assert client.post("/probe/write", params={"name": "Inside"}).status_code == 200
    assert client.post("/probe/nothing-here").status_code == 404


def _probe_app(database: DatabaseUnderTest) -> tuple[FastAPI, dict[str, object]]:
    seen: dict[str, object] = {}
    router = api_router(prefix="/probe")

    @router.post("/write-then-fail", dependencies=[Public])
    def write_then_fail(db: Db) -> None:
        db.add(Customer(name="Never stored"))
        db.flush()
        raise RuntimeError("after the write")

    @router.post("/write", dependencies=[Public])
    def write(request: Request, db: Db, name: str) -> dict[str, str]:
        db.add(Customer(name=name))
        seen["route_thread"] = threading.get_ident()
        seen["request_path"] = request.url.path
        # After the route returns, the commit runs on this same thread.
        session_commit = db.commit

        def commit_and_note() -> None:
            seen["commit_thread"] = threading.get_ident()
            session_commit()

        db.commit = commit_and_note  # type: ignore[method-assign]
        return {"stored": name}

    @router.get("/loop-thread", dependencies=[Public])
    async def loop_thread() -> int:
        return threading.get_ident()

    @router.get("/short-read", dependencies=[Public])
    @short_read
    def a_short_read(db: Db) -> dict[str, object]:
        seen["short_read_thread"] = threading.get_ident()
        seen["short_read_bind"] = db.get_bind()
        return {"customers": db.scalar(select(func.count()).select_from(Customer))}

    app = create_app(Settings(database_url=database.url))
    app.include_router(router)
    return app, seen


@pytest.fixture
def probe(database: DatabaseUnderTest) -> Iterator[tuple[TestClient, FastAPI, dict[str, object]]]:
    app, seen = _probe_app(database)
    with TestClient(app, raise_server_exceptions=False) as client:
        yield client, app, seen


def _customers(app: FastAPI, name: str) -> int:
    with app.state.database.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).where(Customer.name == name)) or 0)


def test_a_route_that_raises_after_writing_leaves_nothing(
    probe: tuple[TestClient, FastAPI, dict[str, object]],
) -> None:
    client, app, _ = probe
    assert client.post("/probe/write-then-fail").status_code == 500
    assert _customers(app, "Never stored") == 0


def test_the_commit_runs_on_the_route_thread_before_the_response(
    probe: tuple[TestClient, FastAPI, dict[str, object]],
) -> None:
    client, app, seen = probe
    response = client.post("/probe/write", params={"name": "Aerial Survey Ltd"})
    assert response.status_code == 200, response.text
    assert response.json() == {"stored": "Aerial Survey Ltd"}
    # The route's own Request parameter still receives the request.
    assert seen["request_path"] == "/probe/write"
    assert seen["commit_thread"] == seen["route_thread"]
    assert _customers(app, "Aerial Survey Ltd") == 1


class _Figures(BaseModel):
    theta_arcsec: float
    label: str = Field(serialization_alias="name")
    when: dt.date


def test_a_route_answers_the_json_fastapi_makes_of_it(database: DatabaseUnderTest) -> None:
    figures = _Figures(theta_arcsec=-6.2, label="ϑ ≈ 0", when=dt.date(2026, 12, 14))
    fastapi_router, camcal_router = APIRouter(prefix="/fastapi"), api_router(prefix="/camcal")
    for router in (fastapi_router, camcal_router):

        @router.post("/figures", status_code=201, dependencies=[Public])
        def give(db: Db) -> _Figures:
            return figures

        @router.post("/other", status_code=201, dependencies=[Public])
        def give_a_dict(db: Db) -> _Figures:
            return {"theta_arcsec": 1, "label": "x", "when": "2026-12-14"}  # type: ignore[return-value]

    app = create_app(Settings(database_url=database.url))
    app.include_router(fastapi_router)
    app.include_router(camcal_router)
    with TestClient(app) as client:
        for path in ("/figures", "/other"):
            theirs, ours = client.post(f"/fastapi{path}"), client.post(f"/camcal{path}")
            assert (ours.status_code, ours.content) == (theirs.status_code, theirs.content)
            assert ours.headers["content-type"] == theirs.headers["content-type"]


def test_a_short_read_runs_on_the_event_loop_on_sqlite_only(
    probe: tuple[TestClient, FastAPI, dict[str, object]], database: DatabaseUnderTest
) -> None:
    client, app, seen = probe
    loop_thread = client.get("/probe/loop-thread").json()
    assert client.get("/probe/short-read").json() == {"customers": 0}
    if database.backend == "sqlite":
        assert seen["short_read_thread"] == loop_thread
        assert seen["short_read_bind"] is app.state.database.loop_engine
    else:
        assert seen["short_read_thread"] != loop_thread
        assert seen["short_read_bind"] is app.state.database.read_engine


def plain_dependency() -> int:
    return 1


async def async_dependency() -> int:
    return 1


def test_a_short_read_with_a_dependency_in_a_thread_is_refused_when_made() -> None:
    router = api_router()

    @router.get("/fine", dependencies=[Public])
    @short_read
    def fine(db: Db, value: Annotated[int, Depends(async_dependency)]) -> int:
        return value

    with pytest.raises(TypeError, match="plain_dependency"):

        @router.get("/broken", dependencies=[Public])
        @short_read
        def broken(db: Db, value: Annotated[int, Depends(plain_dependency)]) -> int:
            return value
