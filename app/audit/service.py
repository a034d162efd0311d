"""Recording audit events, and reading them back. There is deliberately no function here
that changes or deletes one."""

from __future__ import annotations

import datetime as dt
import enum
from collections.abc import Sequence
from typing import Any

from sqlalchemy import Table, event, insert, inspect, select
from sqlalchemy.orm import Session

from app.audit.models import AuditEvent
from app.auth.principal import Principal


def _audit_table() -> Table:
    table = AuditEvent.__table__
    assert isinstance(table, Table)
    return table


# Built once: building an INSERT costs more than running it.
_INSERT_EVENT = insert(_audit_table())


def snapshot(record: object, *, exclude: Sequence[str] = ()) -> dict[str, Any]:
    """The column values of an ORM record, as JSON-safe values."""
    mapper = inspect(type(record))
    out: dict[str, Any] = {}
    for column in mapper.columns:
        if column.key in exclude:
            continue
        out[column.key] = _json_safe(getattr(record, column.key))
    return out


def _json_safe(value: object) -> Any:
    if isinstance(value, dt.datetime | dt.date):
        return value.isoformat()
    if isinstance(value, enum.Enum):
        return value.value
    return value


def changed(before: dict[str, Any], after: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in after.items() if before.get(k) != v}


def record_event(
    db: Session,
    actor: Principal | None,
    action: str,
    entity_type: str,
    entity_id: object,
    *,
    before: dict[str, Any] | None = None,
    after: dict[str, Any] | None = None,
    actor_label: str | None = None,
    address: str | None = None,
) -> AuditEvent:
    audit = AuditEvent(
        **event_row(
            actor,
            action,
            entity_type,
            entity_id,
            before=before,
            after=after,
            actor_label=actor_label,
            address=address,
        )
    )
    db.add(audit)
    return audit


def insert_events(db: Session, rows: Sequence[dict[str, Any]]) -> None:
    """Insert audit events made by ``event_row``, in order, with one statement."""
    if not rows:
        return
    # Events recorded through the ORM earlier in this transaction go in first, so that
    # the ids keep the order in which things happened.
    db.flush()
    db.execute(_INSERT_EVENT, list(rows))


def event_row(
    actor: Principal | None,
    action: str,
    entity_type: str,
    entity_id: object,
    *,
    before: dict[str, Any] | None = None,
    after: dict[str, Any] | None = None,
    actor_label: str | None = None,
    address: str | None = None,
) -> dict[str, Any]:
    """The columns of one audit event (``at`` takes its default)."""
    return {
        "actor_user_id": actor.user_id if actor else None,
        "actor_token_id": actor.token_id if actor else None,
        "actor_label": actor.email if actor else (actor_label or "anonymous"),
        "action": action,
        "entity_type": entity_type,
        "entity_id": str(entity_id),
        "address": address if address is not None else (actor.address if actor else None),
        "before": before,
        "after": after,
    }


def list_events(
    db: Session,
    *,
    entity_type: str | None = None,
    entity_id: str | None = None,
    action: str | None = None,
    hidden_types: Sequence[str] = (),
    limit: int = 50,
    offset: int = 0,
) -> list[AuditEvent]:
    query = select(AuditEvent)
    if entity_type is not None:
        query = query.where(AuditEvent.entity_type == entity_type)
    if entity_id is not None:
        query = query.where(AuditEvent.entity_id == entity_id)
    if action is not None:
        query = query.where(AuditEvent.action == action)
    if hidden_types:
        query = query.where(AuditEvent.entity_type.not_in(hidden_types))
    query = query.order_by(AuditEvent.id.desc()).limit(limit).offset(offset)
    return list(db.scalars(query))


def trail_of(
    db: Session, entity_type: str, entity_id: object, limit: int = 200
) -> list[AuditEvent]:
    """A record's history, newest first, for its page."""
    return list_events(db, entity_type=entity_type, entity_id=str(entity_id), limit=limit)


class AuditEventIsImmutable(RuntimeError):
    pass


@event.listens_for(AuditEvent, "before_update")
def _refuse_update(*_args: object) -> None:
    raise AuditEventIsImmutable("audit events are append-only")


@event.listens_for(AuditEvent, "before_delete")
def _refuse_delete(*_args: object) -> None:
    raise AuditEventIsImmutable("audit events are append-only")
