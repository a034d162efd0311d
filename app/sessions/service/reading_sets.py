"""Add a reading set to a session, and correct one as a new revision with its reason (a
submitted session whose readings change goes back to its technician)."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from app.audit.service import event_row, insert_events
from app.auth.principal import Principal
from app.calculations.fiducial_schemas import (
    NearFar,
)
from app.cameras.fiducial_numbering import MARK_NAMES
from app.db import utcnow
from app.errors import Conflict, NotFound
from app.reductions.fiducial import MARKS
from app.sessions.conditions import (
    Condition,
)
from app.sessions.models import (
    CalibrationSession,
    ReadingSet,
    Result,
)
from app.sessions.queries.records import all_reading_sets, current_sets, to_reading_set_read
from app.sessions.queries.reduction_inputs import (
    session_requests_of,
)
from app.sessions.schemas import (
    ReadingSetCreate,
    ReadingSetRevise,
    SessionStatus,
)
from app.sessions.service.checks import check_kind, check_marks, is_coordinates, require_editable
from app.sessions.service.drafts import lock_session
from app.sessions.service.submission import store_result
from app.sessions.statements import (
    INSERT_NEXT_SET,
    INSERT_READINGS,
    INSERT_SET,
    MARK_SUBMITTED,
    WrittenReading,
    WrittenSet,
)


def _readings_of(data: ReadingSetCreate) -> tuple[WrittenReading, ...]:
    readings: list[WrittenReading] = []
    if data.coordinates_mm is not None:
        given = data.coordinates_mm.given()
        return tuple(
            WrittenReading(mark, x_mm=given[mark][0], y_mm=given[mark][1])
            for mark in MARK_NAMES
            if mark in given
        )
    for mark in MARKS:
        assert data.readings is not None
        value = getattr(data.readings, mark)
        if isinstance(value, NearFar):
            readings.append(WrittenReading(mark, near=value.near, far=value.far))
        else:
            readings.append(WrittenReading(mark, value=value))
    return tuple(readings)


def _insert_set(
    db: Session,
    actor: Principal,
    session_id: int,
    data: ReadingSetCreate,
    *,
    set_number: int | None,
    revision: int,
    replaces_id: int | None,
    reason: str | None,
) -> WrittenSet:
    """Write a reading set and its readings; ``set_number`` None takes the next one."""
    values: dict[str, Any] = {
        "revision": revision,
        "replaces_id": replaces_id,
        "reason": reason,
        "orientation": data.orientation.value if data.orientation else None,
        "unit": data.unit.value,
        "position_deg": (data.position_deg or 0) if is_coordinates(data) else None,
        "condition": data.condition.value if data.condition else None,
        "created_by_id": actor.user_id,
        "created_at": utcnow(),
    }
    if set_number is None:
        inserted = db.execute(INSERT_NEXT_SET, {"of_session": session_id, **values}).one()
    else:
        params = {"of_session": session_id, "set_number": set_number, **values}
        inserted = db.execute(INSERT_SET, params).one()
    set_id = inserted.id
    readings = _readings_of(data)
    # Every row names every column: an executemany takes one set of them.
    rows = [
        {
            "reading_set_id": set_id,
            "position": position,
            "mark": r.mark,
            "value": r.value,
            "near": r.near,
            "far": r.far,
            "x_mm": r.x_mm,
            "y_mm": r.y_mm,
        }
        for position, r in enumerate(readings)
    ]
    db.execute(INSERT_READINGS, rows)
    return WrittenSet(id=set_id, set_number=inserted.set_number, **values, readings=readings)


def add_reading_set(
    db: Session, actor: Principal, session_id: int, data: ReadingSetCreate
) -> WrittenSet:
    session = lock_session(db, session_id)
    require_editable(session, "adding reading sets")
    check_kind(session, data)
    check_marks(db, session, data)
    reading_set = _insert_set(
        db,
        actor,
        session.id,
        data,
        set_number=None,
        revision=1,
        replaces_id=None,
        reason=None,
    )
    after = reading_set_json(reading_set)
    insert_events(
        db, [event_row(actor, "add_reading_set", "calibration_session", session.id, after=after)]
    )
    return reading_set


def revise_reading_set(
    db: Session, actor: Principal, session_id: int, set_number: int, data: ReadingSetRevise
) -> tuple[WrittenSet, Result | None]:
    """A correction: a new revision naming the one it replaces. The old stays readable.
    On a submitted session the result is reduced again and stored as a new result, and
    the session goes back to its technician ("changed after submission")."""
    session = lock_session(db, session_id)
    if SessionStatus(session.status) == SessionStatus.APPROVED:
        raise Conflict(
            f"{session.reference} is certified: open a correction of it (with the reason) "
            "first; its approval then issues an amended certificate."
        )
    check_kind(session, data)
    check_marks(db, session, data)
    history = all_reading_sets(db, session_id)
    latest = next((s for s in current_sets(history) if s.set_number == set_number), None)
    if latest is None:
        raise NotFound(f"{session.reference} has no reading set {set_number}.")
    if data.condition is None and latest.condition is not None:
        # A correction of the readings alone must not move a set to the other condition.
        data = data.model_copy(update={"condition": Condition(latest.condition)})
    # The session row is locked (or SQLite holds the write lock): no concurrent clash.
    revision = _insert_set(
        db,
        actor,
        session.id,
        data,
        set_number=set_number,
        revision=latest.revision + 1,
        replaces_id=latest.id,
        reason=data.reason,
    )
    events = [
        event_row(
            actor,
            "revise_reading_set",
            "calibration_session",
            session.id,
            before=reading_set_json(latest),
            after=reading_set_json(revision),
        )
    ]
    result = None
    if SessionStatus(session.status) == SessionStatus.SUBMITTED:
        reason = f"correction of set {set_number}: {data.reason}"
        requests = session_requests_of(db, session)
        result, stored = store_result(db, actor, session, reason, requests)
        events.append(stored)
        events.append(_send_back(db, actor, session.id, reason))
    insert_events(db, events)
    return revision, result


def _send_back(db: Session, actor: Principal, session_id: int, reason: str) -> dict[str, Any]:
    """A submitted session whose readings changed goes back to its technician: the
    reviewer may have opened the result it had, and must not approve one they never saw
    (the approval names its result too, ``app.certificates.service.decisions``). Its audit event
    is returned for the caller to insert with its own."""
    now = utcnow()
    db.execute(
        MARK_SUBMITTED,
        {"of_session": session_id, "status": SessionStatus.CHANGED.value, "updated_at": now},
    )
    loaded = db.identity_map.get(Session.identity_key(CalibrationSession, session_id))
    if loaded is not None:
        db.expire(loaded)
    return event_row(
        actor,
        "changed_after_submission",
        "calibration_session",
        session_id,
        before={"status": SessionStatus.SUBMITTED.value},
        after={"status": SessionStatus.CHANGED.value, "reason": reason},
    )


def reading_set_json(reading_set: ReadingSet | WrittenSet) -> dict[str, Any]:
    read = to_reading_set_read(reading_set, current=True)
    return read.model_dump(mode="json", exclude={"current", "created_at"})
