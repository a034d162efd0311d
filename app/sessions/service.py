"""Use cases of a calibration session: create, edit while a draft, add and correct reading
sets, submit, and read results. Services flush; the request commits.

Creating a session, adding a set and submitting are what a lab does all day, so they
write with prebuilt Core statements instead of the unit of work and read only the columns
they use, in as few statements as the row lock allows: that costs well under half the CPU
time of loading and flushing ORM records. What they return is built from what they wrote
and is not attached to ``db``.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any, Protocol

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.audit.service import event_row, insert_events, snapshot
from app.auth.principal import Principal
from app.calculations.fiducial_schemas import (
    FiducialReductionResponse,
    NearFar,
)
from app.cameras.fiducial_numbering import MARK_NAMES, MARKS_OF_LAYOUT
from app.cameras.models import CameraBody
from app.db import utcnow
from app.errors import Conflict, InvalidInput, NotFound
from app.instruments.schemas import InstrumentKind
from app.instruments.service import today
from app.records import update_audited
from app.reductions import fiducial
from app.reductions.angles import ARCSEC_PER_RAD
from app.reductions.fiducial import MARKS, Method
from app.sessions.conditions import (
    Condition,
    SessionRequests,
    conditions_digest,
    reduce_conditions,
)
from app.sessions.models import (
    CalibrationSession,
    ReadingSet,
    Result,
)
from app.sessions.reduction_inputs import (
    coordinates_of,
    current_readings,
    master_of,
    reading_values,
    session_requests,
    session_requests_of,
)
from app.sessions.schemas import (
    EDITABLE_STATUSES,
    SUBMITTABLE_STATUSES,
    ReadingSetCreate,
    ReadingSetRead,
    ReadingSetRevise,
    SessionCreate,
    SessionStatus,
    SessionUpdate,
)
from app.sessions.statements import (
    CALIBRATION_IN_FORCE,
    CAMERA_AND_SPECIFICATION,
    INSERT_NEXT_SET,
    INSERT_READINGS,
    INSERT_RESULT,
    INSERT_SESSION,
    INSERT_SET,
    INSTRUMENT_ROW,
    LOCK_SESSION,
    LOCK_WITH_CONSTANTS,
    MARK_SUBMITTED,
    AnyRow,
    LockedSession,
    SessionLike,
)

INSTRUMENT_KIND_FOR_METHOD = {
    Method.SUPERPOSITION: InstrumentKind.MICROSCOPE,
    Method.RIGHT_ANGLE_MASTER: InstrumentKind.MICROSCOPE,
    Method.COMPARATOR: InstrumentKind.COMPARATOR,
}


@dataclass(frozen=True)
class WrittenReading:
    """One mark's reading as written: a value, a near/far pair or coordinates."""

    mark: str
    value: float | None = None
    near: float | None = None
    far: float | None = None
    x_mm: float | None = None
    y_mm: float | None = None


@dataclass(frozen=True)
class WrittenSet:
    """A reading set as its writer wrote it, for the response and the audit event.

    Plain data: making the ReadingSet and Reading records would cost more than the
    INSERTs, and nothing here needs them.
    """

    id: int
    set_number: int
    revision: int
    replaces_id: int | None
    reason: str | None
    orientation: str | None
    unit: str
    position_deg: int | None
    condition: str | None
    created_by_id: int
    created_at: dt.datetime
    readings: tuple[WrittenReading, ...]


class InCalibration(Protocol):
    """What the calibration check reads of an instrument (a record, or a row of one)."""

    @property
    def name(self) -> str: ...
    @property
    def serial(self) -> str: ...
    @property
    def certificate_number(self) -> str: ...
    @property
    def due_on(self) -> dt.date: ...


@dataclass(frozen=True)
class CurrentCalibration:
    """An instrument's current calibration, read from the columns a row labels current_."""

    name: str
    serial: str
    certificate_number: str
    due_on: dt.date

    @classmethod
    def of(cls, row: AnyRow) -> CurrentCalibration:
        return cls(row.name, row.serial, row.current_certificate_number, row.current_due_on)


def _usable_instrument(
    db: Session, field: str, instrument_id: int, kind: InstrumentKind, on: dt.date
) -> int:
    """The id of the instrument's calibration in force on ``on``, if it may be chosen for
    a new session: of the kind the method needs, in use, and not overdue today."""
    instrument = db.execute(INSTRUMENT_ROW, {"id": instrument_id}).first()
    if instrument is None:
        raise InvalidInput.on(field, "exists", f"there is no instrument {instrument_id}")
    if instrument.kind != kind.value:
        raise InvalidInput.on(
            field,
            "instrument_kind",
            f"{instrument.name} is a {instrument.kind}, not a {kind.value}",
        )
    if not instrument.active:
        raise InvalidInput.on(field, "active", f"{instrument.name} is withdrawn from use")
    check_in_calibration(instrument, field, on)
    check_in_calibration(instrument, field, today())
    in_force = db.execute(CALIBRATION_IN_FORCE, {"instrument_id": instrument_id, "on": on})
    calibration_id = in_force.scalar()
    if calibration_id is None:
        raise InvalidInput.on(
            field,
            "calibration_in_force",
            f"no calibration of {instrument.name} (serial {instrument.serial}) was in force "
            f"on {on.isoformat()}: enter the certificate that covered that day first",
        )
    return int(calibration_id)


def check_in_calibration(instrument: InCalibration, field: str, on: dt.date) -> None:
    if instrument.due_on < on:
        raise InvalidInput.on(
            field,
            "calibration_due",
            f"{instrument.name} (serial {instrument.serial}, certificate "
            f"{instrument.certificate_number}) was due for calibration on "
            f"{instrument.due_on.isoformat()}; it cannot be used on {on.isoformat()}",
        )


@dataclass(frozen=True)
class CalibrationsUsed:
    instrument_calibration_id: int
    master_calibration_id: int | None


def _check_references(
    db: Session,
    *,
    camera_id: int | None,
    method: Method,
    instrument_id: int,
    master_id: int | None,
    specification_id: int,
    performed_on: dt.date,
) -> CalibrationsUsed:
    """Check what a session names, in the order the form shows it, and find the
    calibrations in force on ``performed_on``. ``camera_id`` is None when the camera
    cannot change."""
    found = db.execute(
        CAMERA_AND_SPECIFICATION, {"camera_id": camera_id, "specification_id": specification_id}
    ).one()
    if camera_id is not None and not found.camera_exists:
        raise InvalidInput.on("camera_id", "exists", f"there is no camera body {camera_id}")
    if performed_on > today():
        raise InvalidInput.on("performed_on", "not_future", "cannot be in the future")
    used = _usable_instrument(
        db, "instrument_id", instrument_id, INSTRUMENT_KIND_FOR_METHOD[method], performed_on
    )
    master_used = None
    if method == Method.RIGHT_ANGLE_MASTER:
        if master_id is None:
            raise InvalidInput.on("master_id", "required", "this method needs a right-angle master")
        master_used = _usable_instrument(
            db, "master_id", master_id, InstrumentKind.RIGHT_ANGLE_MASTER, performed_on
        )
    elif master_id is not None:
        raise InvalidInput.on(
            "master_id", "not_used", f"the {method.value} method uses no right-angle master"
        )
    if not found.specification_active:
        raise InvalidInput.on(
            "specification_id", "exists", f"there is no active specification {specification_id}"
        )
    return CalibrationsUsed(used, master_used)


def create_session(db: Session, actor: Principal, data: SessionCreate) -> CalibrationSession:
    performed_on = data.performed_on or today()
    used = _check_references(
        db,
        camera_id=data.camera_id,
        method=data.method,
        instrument_id=data.instrument_id,
        master_id=data.master_id,
        specification_id=data.specification_id,
        performed_on=performed_on,
    )
    now = utcnow()
    # Every column but the id, so that the record returned is the row as written.
    values = {
        **data.model_dump(exclude={"performed_on"}),
        "performed_on": performed_on,
        "instrument_calibration_id": used.instrument_calibration_id,
        "master_calibration_id": used.master_calibration_id,
        "status": SessionStatus.DRAFT.value,
        "performed_by_id": actor.user_id,
        "created_at": now,
        "updated_at": now,
        "submitted_at": None,
    }
    session_id = db.execute(INSERT_SESSION, values).scalar_one()
    session = CalibrationSession(id=session_id, **values)
    event = event_row(actor, "create", "calibration_session", session_id, after=snapshot(session))
    insert_events(db, [event])
    return session


def get_session(db: Session, session_id: int, *, for_update: bool = False) -> CalibrationSession:
    # Writers lock the session row (PostgreSQL) so that concurrent additions to one
    # session queue up; SQLite's BEGIN IMMEDIATE already serialises writers.
    # Under the lock the row is read afresh (populate_existing): a record loaded earlier in
    # the transaction would otherwise keep what it held before the wait.
    session = db.get(
        CalibrationSession, session_id, with_for_update=for_update, populate_existing=for_update
    )
    if session is None:
        raise _no_session(session_id)
    return session


def lock_session(db: Session, session_id: int) -> LockedSession:
    """The session row, locked until the transaction ends, without loading the record."""
    row = db.execute(LOCK_SESSION, {"id": session_id}).first()
    if row is None:
        raise _no_session(session_id)
    return _locked(row)


def _locked(row: AnyRow) -> LockedSession:
    return LockedSession(**{f.name: row._mapping[f.name] for f in fields(LockedSession)})


def _no_session(session_id: int) -> NotFound:
    return NotFound(f"There is no calibration session with id {session_id}.")


def _require_editable(session: SessionLike, what: str) -> None:
    if SessionStatus(session.status) not in EDITABLE_STATUSES:
        raise Conflict(
            f"{session.reference} is {session.status}: {what} is no longer possible. "
            "Correct a reading set with a revision instead."
        )


def update_session(
    db: Session, actor: Principal, session_id: int, data: SessionUpdate
) -> CalibrationSession:
    session = get_session(db, session_id, for_update=True)
    _require_editable(session, "editing it")
    changes = data.model_dump(exclude_unset=True)
    used = _check_references(
        db,
        camera_id=None,
        method=Method(session.method),
        instrument_id=changes.get("instrument_id") or session.instrument_id,
        master_id=changes.get("master_id", session.master_id),
        specification_id=changes.get("specification_id") or session.specification_id,
        performed_on=changes.get("performed_on") or session.performed_on,
    )
    # While a draft, the calibrations follow its date and instruments.
    changes["instrument_calibration_id"] = used.instrument_calibration_id
    changes["master_calibration_id"] = used.master_calibration_id
    return update_audited(
        db, actor, session, changes, "calibration_session", conflict="The session changed."
    )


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


def _is_coordinates(data: ReadingSetCreate) -> bool:
    return data.coordinates_mm is not None


def _check_kind(session: SessionLike, data: ReadingSetCreate) -> None:
    comparator = Method(session.method) == Method.COMPARATOR
    if comparator and not _is_coordinates(data):
        raise InvalidInput.on(
            "coordinates_mm", "required", "a comparator session takes coordinates_mm"
        )
    if not comparator and _is_coordinates(data):
        raise InvalidInput.on(
            "readings", "required", f"a {session.method} session takes plate readings"
        )


def check_marks(db: Session, session: SessionLike, data: ReadingSetCreate) -> None:
    """Comparator coordinates of marks the camera has, in whole pairs of lines."""
    if data.coordinates_mm is None:
        return
    given = data.coordinates_mm.given()
    camera = db.get(CameraBody, session.camera_id)
    assert camera is not None
    layout = camera.fiducial_layout
    has = MARKS_OF_LAYOUT[layout]
    foreign = [m for m in MARK_NAMES if m in given and m not in has]
    if foreign:
        raise InvalidInput.on(
            f"coordinates_mm.{foreign[0]}",
            "camera_mark",
            f"camera {camera.serial} has no mark {foreign[0]}: its marks are {', '.join(has)}",
        )
    for pair in (MARK_NAMES[:4], MARK_NAMES[4:]):
        missing = [m for m in pair if m not in given]
        if 0 < len(missing) < 4:
            raise InvalidInput.on(
                f"coordinates_mm.{missing[0]}",
                "complete_pair",
                f"the lines {pair[0]}–{pair[2]} and {pair[1]}–{pair[3]} need all four of "
                f"{', '.join(pair)}: {', '.join(missing)} missing",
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
        "position_deg": (data.position_deg or 0) if _is_coordinates(data) else None,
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
    _require_editable(session, "adding reading sets")
    _check_kind(session, data)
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
    _check_kind(session, data)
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
        result, stored = _store_result(db, actor, session, reason, requests)
        events.append(stored)
        events.append(_send_back(db, actor, session.id, reason))
    insert_events(db, events)
    return revision, result


def _send_back(db: Session, actor: Principal, session_id: int, reason: str) -> dict[str, Any]:
    """A submitted session whose readings changed goes back to its technician: the
    reviewer may have opened the result it had, and must not approve one they never saw
    (the approval names its result too, ``app.certificates.reviews``). Its audit event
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


def preview(db: Session, session_id: int) -> FiducialReductionResponse:
    return reduce_conditions(session_requests_of(db, get_session(db, session_id)))


def _store_result(
    db: Session,
    actor: Principal,
    session: SessionLike,
    reason: str,
    requests: SessionRequests,
) -> tuple[Result, dict[str, Any]]:
    """Reduce and store a result (as left, with as found beside it if the session has it).
    Its audit event is returned for the caller to insert together with its own, in one
    statement."""
    response = reduce_conditions(requests)
    inputs, digest = conditions_digest(requests)
    values = {
        "algorithm_version": response.algorithm_version,
        "inputs_sha256": digest,
        "inputs": inputs,
        "theta_rad": response.theta_rad,
        "expanded_uncertainty_rad": response.expanded_uncertainty_arcsec / ARCSEC_PER_RAD,
        "coverage_factor": response.coverage_factor,
        "verdict": response.verdict.value,
        "detail": response.model_dump(mode="json"),
        "reason": reason,
        "created_by_id": actor.user_id,
        "created_at": utcnow(),
    }
    stored = db.execute(INSERT_RESULT, {"of_session": session.id, **values}).one()
    result = Result(id=stored.id, session_id=session.id, sequence=stored.sequence, **values)
    event = event_row(
        actor,
        "store_result",
        "calibration_session",
        session.id,
        after={
            "result_id": result.id,
            "sequence": result.sequence,
            "theta_arcsec": response.theta_arcsec,
            "expanded_uncertainty_arcsec": response.expanded_uncertainty_arcsec,
            "verdict": response.verdict.value,
            "inputs_sha256": digest,
            "reason": reason,
            **_as_found_event(response),
        },
    )
    return result, event


def _as_found_event(response: FiducialReductionResponse) -> dict[str, Any]:
    found = response.as_found
    if found is None:
        return {}
    return {
        "as_found": {
            "theta_arcsec": found.theta_arcsec,
            "expanded_uncertainty_arcsec": found.expanded_uncertainty_arcsec,
            "verdict": found.verdict.value,
        }
    }


def _check_still_in_calibration(
    session: LockedSession, instrument: AnyRow, master: AnyRow | None
) -> None:
    """Re-checked at submit: the calibrations the session names cover its day, and no
    instrument has fallen due since the draft was made (a recalibration entered since
    counts: the check of today reads each instrument's current calibration)."""
    used = [("instrument_id", instrument)]
    if master is not None:
        used.append(("master_id", master))
    for field, checked in used:
        check_in_calibration(checked, field, session.performed_on)
        check_in_calibration(CurrentCalibration.of(checked), field, today())


def submit_session(db: Session, actor: Principal, session_id: int) -> Result:
    row = db.execute(LOCK_WITH_CONSTANTS, {"session_id": session_id}).first()
    if row is None:
        raise _no_session(session_id)
    session = _locked(row)
    if SessionStatus(session.status) not in SUBMITTABLE_STATUSES:
        _require_editable(session, "submitting it again")
    master = master_of(db, session)
    # The row holds the instrument's name, serial, certificate and due date too.
    _check_still_in_calibration(session, row, master)
    requests = session_requests(Method(session.method), row, master, current_readings(db, session))
    result, stored = _store_result(db, actor, session, "submitted", requests)
    _mark_submitted(db, session.id, result.created_at)
    submitted = event_row(
        actor,
        "submit",
        "calibration_session",
        session.id,
        before={"status": session.status},
        after={"status": SessionStatus.SUBMITTED.value},
    )
    insert_events(db, [stored, submitted])
    return result


def _mark_submitted(db: Session, session_id: int, at: dt.datetime) -> None:
    # The UPDATE goes past the unit of work: what that holds is written first, and a
    # record of the session loaded earlier in this transaction reloads with the new status.
    db.flush()
    db.execute(
        MARK_SUBMITTED,
        {
            "of_session": session_id,
            "status": SessionStatus.SUBMITTED.value,
            "submitted_at": at,
            "updated_at": at,
        },
    )
    loaded = db.identity_map.get(Session.identity_key(CalibrationSession, session_id))
    if loaded is not None:
        db.expire(loaded)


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


def reading_set_json(reading_set: ReadingSet | WrittenSet) -> dict[str, Any]:
    read = to_reading_set_read(reading_set, current=True)
    return read.model_dump(mode="json", exclude={"current", "created_at"})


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
