"""One session's records and those around it, read: the session, its reading sets and
results, the preview of what submitting would store; names of people, a camera's
calibration history, each session's latest result. The certificates issued from a session
are the certificates' read (``app.certificates.queries.issued``): sessions lie below
certificates."""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.auth.models import User
from app.errors import NotFound
from app.reductions import fiducial
from app.reductions.fiducial_record import FiducialRecord
from app.sessions.conditions import (
    Condition,
    reduce_conditions,
)
from app.sessions.models import (
    CalibrationSession,
    ReadingSet,
    Result,
)
from app.sessions.queries.reduction_inputs import (
    coordinates_of,
    reading_values,
    session_requests_of,
)
from app.sessions.schemas import (
    ReadingSetRead,
)
from app.sessions.statements import WrittenSet


def user_names(db: Session, ids: Iterable[int]) -> dict[int, str]:
    wanted = set(ids)
    if not wanted:
        return {}
    rows = db.execute(select(User.id, User.name).where(User.id.in_(wanted)))
    return {row.id: row.name for row in rows}


def latest_results(db: Session, session_ids: Iterable[int]) -> dict[int, Result]:
    """The newest result of each session that has one."""
    wanted = set(session_ids)
    if not wanted:
        return {}
    newest = (
        select(Result.session_id, func.max(Result.sequence).label("sequence"))
        .where(Result.session_id.in_(wanted))
        .group_by(Result.session_id)
        .subquery()
    )
    rows = db.scalars(
        select(Result).join(
            newest,
            (Result.session_id == newest.c.session_id) & (Result.sequence == newest.c.sequence),
        )
    )
    return {r.session_id: r for r in rows}


@dataclass(frozen=True)
class HistoryRow:
    session: CalibrationSession
    result: Result | None


def camera_history(db: Session, camera_id: int) -> list[HistoryRow]:
    """Every session of the camera, oldest first, with its latest result if any."""
    sessions = list(
        db.scalars(
            select(CalibrationSession)
            .where(CalibrationSession.camera_id == camera_id)
            .order_by(CalibrationSession.performed_on, CalibrationSession.id)
        )
    )
    results = latest_results(db, (s.id for s in sessions))
    return [HistoryRow(s, results.get(s.id)) for s in sessions]


def get_session(db: Session, session_id: int, *, for_update: bool = False) -> CalibrationSession:
    # Writers lock the session row (PostgreSQL) so that concurrent additions to one
    # session queue up; SQLite's BEGIN IMMEDIATE already serialises writers.
    # Under the lock the row is read afresh (populate_existing): a record loaded earlier in
    # the transaction would otherwise keep what it held before the wait.
    session = db.get(
        CalibrationSession, session_id, with_for_update=for_update, populate_existing=for_update
    )
    if session is None:
        raise no_session(session_id)
    return session


def no_session(session_id: int) -> NotFound:
    return NotFound(f"There is no calibration session with id {session_id}.")


def all_reading_sets(db: Session, session_id: int) -> list[ReadingSet]:
    return list(
        db.scalars(
            select(ReadingSet)
            .where(ReadingSet.session_id == session_id)
            .order_by(ReadingSet.set_number, ReadingSet.revision)
        )
    )


def current_sets(sets: Sequence[ReadingSet]) -> list[ReadingSet]:
    """The latest revision of each set number, in set order."""
    latest: dict[int, ReadingSet] = {}
    for reading_set in sets:
        known = latest.get(reading_set.set_number)
        if known is None or reading_set.revision > known.revision:
            latest[reading_set.set_number] = reading_set
    return [latest[n] for n in sorted(latest)]


def results_of(db: Session, session_id: int) -> list[Result]:
    get_session(db, session_id)
    return list(
        db.scalars(select(Result).where(Result.session_id == session_id).order_by(Result.sequence))
    )


def current_result(db: Session, session_id: int) -> Result:
    results = results_of(db, session_id)
    if not results:
        raise NotFound(f"Session {session_id} has no result yet: submit it first.")
    return results[-1]


def to_reading_set_read(reading_set: ReadingSet | WrittenSet, *, current: bool) -> ReadingSetRead:
    readings = reading_set.readings
    comparator = any(r.x_mm is not None for r in readings)
    return ReadingSetRead(
        id=reading_set.id,
        set_number=reading_set.set_number,
        revision=reading_set.revision,
        replaces_id=reading_set.replaces_id,
        reason=reading_set.reason,
        orientation=fiducial.Orientation(reading_set.orientation)
        if reading_set.orientation
        else None,
        unit=fiducial.ReadingUnit(reading_set.unit),
        readings=None if comparator else reading_values(readings),
        coordinates_mm=coordinates_of(readings) if comparator else None,
        position_deg=reading_set.position_deg,
        condition=Condition(reading_set.condition) if reading_set.condition else None,
        current=current,
        created_by_id=reading_set.created_by_id,
        created_at=reading_set.created_at or dt.datetime.now(dt.UTC),
    )


def reading_set_history(db: Session, session_id: int) -> list[ReadingSetRead]:
    get_session(db, session_id)
    history = all_reading_sets(db, session_id)
    current_ids = {s.id for s in current_sets(history)}
    return [to_reading_set_read(s, current=s.id in current_ids) for s in history]


def preview(db: Session, session_id: int) -> FiducialRecord:
    return reduce_conditions(session_requests_of(db, get_session(db, session_id)))
