"""What the session pages show about one session, gathered once: its records, its sets
with their revisions, and the people named in them. Reads only."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from sqlalchemy.orm import Session

from app.cameras.models import CameraBody
from app.instruments.models import Instrument, InstrumentCalibration
from app.reductions.fiducial import Method
from app.sessions.models import CalibrationSession
from app.sessions.queries import records
from app.sessions.queries.records import user_names
from app.sessions.schemas import (
    EDITABLE_STATUSES,
    SUBMITTABLE_STATUSES,
    ReadingSetRead,
    SessionStatus,
)
from app.sessions.set_kinds import SetKind, kind_of, kinds_for
from app.specifications.models import Specification


@dataclass(frozen=True)
class SetHistory:
    """One set number: the revision in force and every revision, oldest first."""

    number: int
    kind: SetKind
    current: ReadingSetRead
    revisions: list[ReadingSetRead]


@dataclass(frozen=True)
class SessionView:
    session: CalibrationSession
    method: Method
    status: SessionStatus
    camera: CameraBody
    instrument: Instrument
    master: Instrument | None
    # The calibrations the session names: its constants, whatever came after.
    calibration: InstrumentCalibration
    master_calibration: InstrumentCalibration | None
    specification: Specification
    sets: list[SetHistory]
    names: dict[int, str]
    kinds: tuple[SetKind, ...]

    @property
    def editable(self) -> bool:
        return self.status in EDITABLE_STATUSES

    @property
    def submittable(self) -> bool:
        return self.status in SUBMITTABLE_STATUSES

    @property
    def correctable(self) -> bool:
        return self.status != SessionStatus.APPROVED

    def count(self, kind: SetKind) -> int:
        return sum(1 for s in self.sets if s.kind == kind)

    @property
    def ready_to_submit(self) -> bool:
        if self.method is Method.SUPERPOSITION:
            return self.count(SetKind.MEASURING) > 0
        return bool(self.sets)


def session_view(db: Session, session_id: int, *, with_history: bool = True) -> SessionView:
    """The session and its records; ``with_history=False`` leaves ``sets`` and ``names``
    empty, for fragments that show neither (the live preview, asked for at every
    keystroke, where loading every revision and every name would be most of its cost)."""
    session = records.get_session(db, session_id)
    method = Method(session.method)
    history = records.reading_set_history(db, session_id) if with_history else []
    grouped: dict[int, list[ReadingSetRead]] = defaultdict(list)
    for revision in history:
        grouped[revision.set_number].append(revision)
    sets = []
    for number in sorted(grouped):
        revisions = sorted(grouped[number], key=lambda r: r.revision)
        current = next(r for r in revisions if r.current)
        sets.append(SetHistory(number, kind_of(method, current.orientation), current, revisions))
    camera = db.get(CameraBody, session.camera_id)
    instrument = db.get(Instrument, session.instrument_id)
    specification = db.get(Specification, session.specification_id)
    assert camera is not None and instrument is not None and specification is not None
    master = db.get(Instrument, session.master_id) if session.master_id else None
    calibration = db.get(InstrumentCalibration, session.instrument_calibration_id)
    assert calibration is not None
    master_calibration = (
        db.get(InstrumentCalibration, session.master_calibration_id)
        if session.master_calibration_id
        else None
    )
    people = {session.performed_by_id, *(r.created_by_id for r in history)}
    return SessionView(
        session=session,
        method=method,
        status=SessionStatus(session.status),
        camera=camera,
        instrument=instrument,
        master=master,
        calibration=calibration,
        master_calibration=master_calibration,
        specification=specification,
        sets=sets,
        names=user_names(db, people) if with_history else {},
        kinds=kinds_for(method),
    )
