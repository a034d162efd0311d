"""Claiming a key inside the request's transaction, and completing it with the response."""

from __future__ import annotations

import datetime as dt
import hashlib
from dataclasses import dataclass

from sqlalchemy import delete, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db import Database, utcnow
from app.errors import Conflict, InvalidInput
from app.idempotency.models import IdempotencyRecord

HEADER = "Idempotency-Key"
MAX_KEY_LENGTH = 200
# Expired records deleted per claim at most: a claim stays one short step, and a backlog
# (after a long quiet spell, or a retention shortened) clears over the next claims.
PURGE_BATCH = 100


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


def purge_expired(db: Session, cutoff: dt.datetime, limit: int = PURGE_BATCH) -> int:
    """Delete up to ``limit`` records claimed before ``cutoff``, oldest first.

    Rows another transaction holds are skipped (on PostgreSQL), so concurrent claims never
    wait on, or deadlock over, one another's purge.
    """
    ids = db.scalars(
        select(IdempotencyRecord.id)
        .where(IdempotencyRecord.created_at < cutoff)
        .order_by(IdempotencyRecord.created_at)
        .limit(limit)
        .with_for_update(skip_locked=True)
    ).all()
    if ids:
        db.execute(delete(IdempotencyRecord).where(IdempotencyRecord.id.in_(ids)))
    return len(ids)


def claim(db: Session, request: KeyedRequest, *, retention_s: int) -> int:
    """Record the key in the request's transaction, or raise Replay / Conflict.

    A record is kept ``retention_s`` seconds (CAMCAL_IDEMPOTENCY_RETENTION_S): each claim
    first deletes a bounded batch of expired ones, so the table stays bounded without a
    scheduler, and a key whose record expired is a new request again.

    A concurrent request with the same key waits on the unique index until the first one
    commits or rolls back, then finds its record.
    """
    cutoff = utcnow() - dt.timedelta(seconds=retention_s)
    purge_expired(db, cutoff)
    try:
        return _insert(db, request)
    except _Taken as taken:
        if taken.existing.created_at >= cutoff:
            raise taken.outcome from None
        # Expired but not yet purged: it no longer binds the key.
        db.execute(delete(IdempotencyRecord).where(IdempotencyRecord.id == taken.existing.id))
        return _insert(db, request)


class _Taken(Exception):
    def __init__(self, existing: IdempotencyRecord, outcome: Exception) -> None:
        super().__init__("key taken")
        self.existing = existing
        self.outcome = outcome


def _insert(db: Session, request: KeyedRequest) -> int:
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
        raise _Taken(existing, _outcome(existing, request)) from None
    return record.id


def _outcome(existing: IdempotencyRecord, request: KeyedRequest) -> Exception:
    """What a request whose key is taken by ``existing`` is answered."""
    if (existing.method, existing.path, existing.body_sha256) != (
        request.method,
        request.path,
        request.body_sha256,
    ):
        return InvalidInput.on(
            HEADER,
            "same_request",
            "this key was used for a different request; use a new key for a new request",
        )
    if existing.status_code is None or existing.response_body is None:
        # The key is claimed in the transaction of the request's writes, so a record seen
        # here has committed them: only the answer is not stored yet, or never will be if
        # the worker stopped in between. Sending the request again must not repeat them.
        return Conflict(
            "A request with this Idempotency-Key was carried out, and its answer is not "
            "stored yet: retry shortly. If this persists, the answer was lost (the server "
            "stopped) but the request took effect: read the record rather than sending it "
            "again with a new key."
        )
    return Replay(
        StoredResponse(
            existing.status_code, existing.content_type, existing.response_body, existing.location
        )
    )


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
