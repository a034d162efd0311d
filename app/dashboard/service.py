"""What the dashboard lists: read-only queries, nothing here writes."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

from sqlalchemy import ColumnElement, select
from sqlalchemy.orm import Session

from app.cameras.models import CameraBody
from app.instruments.models import Instrument
from app.instruments.schemas import CalibrationStatus
from app.instruments.service import calibration_status
from app.sessions.models import CalibrationSession
from app.sessions.schemas import SUBMITTABLE_STATUSES, SessionStatus

LIST_LIMIT = 50


@dataclass(frozen=True)
class SessionLine:
    session: CalibrationSession
    camera_serial: str


@dataclass(frozen=True)
class InstrumentLine:
    instrument: Instrument
    status: CalibrationStatus


def _sessions(db: Session, *where: ColumnElement[bool]) -> list[SessionLine]:
    query = (
        select(CalibrationSession, CameraBody.serial)
        .join(CameraBody, CameraBody.id == CalibrationSession.camera_id)
        .where(*where)
        .order_by(CalibrationSession.created_at.desc(), CalibrationSession.id.desc())
        .limit(LIST_LIMIT)
    )
    return [SessionLine(s, serial) for s, serial in db.execute(query)]


def open_sessions_of(db: Session, user_id: int) -> list[SessionLine]:
    """Drafts, returned, changed and corrected sessions of this person: the work still on
    their bench."""
    return _sessions(
        db,
        CalibrationSession.performed_by_id == user_id,
        CalibrationSession.status.in_([s.value for s in SUBMITTABLE_STATUSES]),
    )


def sessions_awaiting_review(db: Session) -> list[SessionLine]:
    return _sessions(db, CalibrationSession.status == SessionStatus.SUBMITTED.value)


def has_instruments(db: Session) -> bool:
    """Whether any instrument is in use, so that an empty list can say what is true."""
    return db.scalar(select(Instrument.id).where(Instrument.active.is_(True)).limit(1)) is not None


def instruments_needing_attention(
    db: Session, on: dt.date, due_soon_days: int
) -> list[InstrumentLine]:
    """Active instruments overdue or due within ``due_soon_days``, the most urgent first."""
    horizon = on + dt.timedelta(days=due_soon_days)
    rows = db.scalars(
        select(Instrument)
        .where(Instrument.active.is_(True), Instrument.due_on <= horizon)
        .order_by(Instrument.due_on, Instrument.id)
    )
    return [InstrumentLine(i, calibration_status(i, on, due_soon_days)) for i in rows]
