"""Claiming a key inside the request's transaction, and completing it with the response."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

from sqlalchemy import select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db import Database, utcnow
from app.errors import Conflict, InvalidInput
from app.idempotency.models import IdempotencyRecord

HEADER = "Idempotency-Key"
MAX_KEY_LENGTH = 200


@dataclass(frozen=True)
class KeyedRequest:
    credential_sha256: str
    key: str
    method: str
    path: str
    body_sha256: str


@dataclass(frozen=True)
class StoredResponse:
    status_code: int
    content_type: str | None
    body: bytes
    location: str | None = None


class Replay(Exception):
    """The request was answered before: send the stored response instead."""

    def __init__(self, response: StoredResponse) -> None:
        super().__init__("idempotent replay")
        self.response = response


def keyed_request(
    key: str, credential: str, method: str, path: str, body_sha256: str
) -> KeyedRequest:
    if not key or len(key) > MAX_KEY_LENGTH:
        raise InvalidInput.on(HEADER, "length", f"must be 1 to {MAX_KEY_LENGTH} characters long")
    return KeyedRequest(
        credential_sha256=hashlib.sha256(credential.encode()).hexdigest(),
        key=key,
        method=method,
        path=path,
        body_sha256=body_sha256,
    )


def claim(db: Session, request: KeyedRequest) -> int:
    """Record the key in the request's transaction, or raise Replay / Conflict.

    A concurrent request with the same key waits on the unique index until the first one
    commits or rolls back, then finds its record.
    """
    record = IdempotencyRecord(
        credential_sha256=request.credential_sha256,
        key=request.key,
        method=request.method,
        path=request.path,
        body_sha256=request.body_sha256,
    )
    try:
        with db.begin_nested():
            db.add(record)
            db.flush()
    except IntegrityError:
        existing = db.scalar(
            select(IdempotencyRecord).where(
                IdempotencyRecord.credential_sha256 == request.credential_sha256,
                IdempotencyRecord.key == request.key,
            )
        )
        if existing is None:
            raise Conflict(
                "The Idempotency-Key was being used at the same moment: retry."
            ) from None
        if (existing.method, existing.path, existing.body_sha256) != (
            request.method,
            request.path,
            request.body_sha256,
        ):
            raise InvalidInput.on(
                HEADER,
                "same_request",
                "this key was used for a different request; use a new key for a new request",
            ) from None
        if existing.status_code is None or existing.response_body is None:
            raise Conflict(
                "A request with this Idempotency-Key is still being answered: retry shortly."
            ) from None
        raise Replay(
            StoredResponse(
                existing.status_code,
                existing.content_type,
                existing.response_body,
                existing.location,
            )
        ) from None
    return record.id


def complete(database: Database, record_id: int, response: StoredResponse) -> None:
    with database.transaction() as db:
        db.execute(
            update(IdempotencyRecord)
            .where(IdempotencyRecord.id == record_id)
            .values(
                status_code=response.status_code,
                content_type=response.content_type,
                response_body=response.body,
                location=response.location,
                completed_at=utcnow(),
            )
        )
