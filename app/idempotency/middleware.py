"""Holds back the response of a keyed POST until it is stored with its key."""

from __future__ import annotations

from fastapi import FastAPI, Request, Response
from starlette.concurrency import run_in_threadpool
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.db import Database
from app.idempotency.service import Replay, StoredResponse, complete

RECORD_ID = "idempotency_record_id"
KEY_HEADER = b"idempotency-key"


class IdempotencyMiddleware:
    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if (
            scope["type"] != "http"
            or scope["method"] != "POST"
            or not any(name == KEY_HEADER for name, _ in scope.get("headers", []))
        ):
            await self.app(scope, receive, send)
            return
        held: list[Message] = []

        async def hold(message: Message) -> None:
            held.append(message)

        await self.app(scope, receive, hold)
        record_id = scope.get("state", {}).get(RECORD_ID)
        if record_id is not None and held and held[0]["type"] == "http.response.start":
            start = held[0]
            body = b"".join(
                m.get("body", b"") for m in held[1:] if m["type"] == "http.response.body"
            )
            headers = dict(start.get("headers", []))
            content_type = headers.get(b"content-type", b"").decode() or None
            location = headers.get(b"location", b"").decode("latin-1") or None
            stored = StoredResponse(start["status"], content_type, body, location)
            database: Database = scope["app"].state.database
            await run_in_threadpool(complete, database, record_id, stored)
        for message in held:
            await send(message)


async def _replay(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, Replay)
    stored = exc.response
    headers = {"Idempotent-Replayed": "true"}
    if stored.location is not None:
        headers["Location"] = stored.location
    return Response(
        stored.body, status_code=stored.status_code, media_type=stored.content_type, headers=headers
    )


def install_idempotency(app: FastAPI) -> None:
    app.add_middleware(IdempotencyMiddleware)
    app.add_exception_handler(Replay, _replay)
