"""Read-only queries the browser pages need beyond the use cases in service.py: names of
people, a camera's calibration history, each session's latest result."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.auth.models import User
from app.sessions.models import CalibrationSession, Result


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
