"""Small helpers every domain service uses: fetch-or-404, audited create and update."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, TypeVar

from sqlalchemy import inspect
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.audit.service import changed, record_event, snapshot
from app.auth.principal import Principal
from app.db import Base
from app.errors import Conflict, InvalidInput, NotFound

RecordT = TypeVar("RecordT", bound=Base)


def get_or_404(db: Session, model: type[RecordT], record_id: int, what: str) -> RecordT:
    record = db.get(model, record_id)
    if record is None:
        raise NotFound(f"There is no {what} with id {record_id}.")
    return record


def flush_or_conflict(db: Session, message: str) -> None:
    """Flush, turning a unique-constraint violation into a 409 that says what clashed."""
    try:
        with db.begin_nested():
            db.flush()
    except IntegrityError as exc:
        raise Conflict(message) from exc


def create_audited(
    db: Session, actor: Principal, record: RecordT, entity_type: str, *, conflict: str
) -> RecordT:
    db.add(record)
    flush_or_conflict(db, conflict)
    record_event(db, actor, "create", entity_type, record_id(record), after=snapshot(record))
    return record


def update_audited(
    db: Session,
    actor: Principal,
    record: RecordT,
    changes: Mapping[str, Any],
    entity_type: str,
    *,
    conflict: str,
) -> RecordT:
    refuse_null_for_required(record, changes)
    before = snapshot(record)
    for key, value in changes.items():
        setattr(record, key, value)
    flush_or_conflict(db, conflict)
    after = snapshot(record)
    diff = changed(before, after)
    diff.pop("updated_at", None)
    if diff:
        record_event(
            db,
            actor,
            "update",
            entity_type,
            record_id(record),
            before={k: before.get(k) for k in diff},
            after=diff,
        )
    return record


def refuse_null_for_required(record: Base, changes: Mapping[str, Any]) -> None:
    """An update may leave a field out, but may not set a required one to null."""
    columns = inspect(type(record)).columns
    for key, value in changes.items():
        if value is None and key in columns and not columns[key].nullable:
            raise InvalidInput.on(key, "not_null", "cannot be null; leave it out to keep it")


def record_id(record: Base) -> Any:
    return getattr(record, "id")  # noqa: B009
