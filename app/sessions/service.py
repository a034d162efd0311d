"""Use cases of a calibration session: create, edit while a draft, add and correct reading
sets, submit, and read results. Services flush; the request commits."""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.audit.service import record_event, snapshot
from app.auth.principal import Principal
from app.calculations.fiducial_schemas import (
    Coordinates,
    FiducialReductionRequest,
    FiducialReductionResponse,
    NearFar,
    Readings,
    ReadingSetIn,
)
from app.calculations.fiducial_service import inputs_digest, reduce_request
from app.cameras.models import CameraBody
from app.errors import Conflict, InvalidInput, NotFound
from app.instruments.models import Instrument
from app.instruments.schemas import InstrumentKind
from app.instruments.service import today
from app.records import update_audited
from app.reductions import fiducial
from app.reductions.angles import ARCSEC_PER_RAD
from app.reductions.fiducial import MARKS, Method
from app.sessions.models import CalibrationSession, Reading, ReadingSet, Result
from app.sessions.schemas import (
    EDITABLE_STATUSES,
    ReadingSetCreate,
    ReadingSetRead,
    ReadingSetRevise,
    SessionCreate,
    SessionStatus,
    SessionUpdate,
)
from app.specifications.models import Specification

INSTRUMENT_KIND_FOR_METHOD = {
    Method.SUPERPOSITION: InstrumentKind.MICROSCOPE,
    Method.RIGHT_ANGLE_MASTER: InstrumentKind.MICROSCOPE,
    Method.COMPARATOR: InstrumentKind.COMPARATOR,
}


def _usable_instrument(
    db: Session, field: str, instrument_id: int, kind: InstrumentKind, on: dt.date
) -> Instrument:
    instrument = db.get(Instrument, instrument_id)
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
    return instrument


def check_in_calibration(instrument: Instrument, field: str, on: dt.date) -> None:
    if instrument.due_on < on:
        raise InvalidInput.on(
            field,
            "calibration_due",
            f"{instrument.name} (serial {instrument.serial}, certificate "
            f"{instrument.certificate_number}) was due for calibration on "
            f"{instrument.due_on.isoformat()}; it cannot be used on {on.isoformat()}",
        )


def _check_references(
    db: Session,
    *,
    method: Method,
    instrument_id: int,
    master_id: int | None,
    specification_id: int,
    performed_on: dt.date,
) -> None:
    _usable_instrument(
        db, "instrument_id", instrument_id, INSTRUMENT_KIND_FOR_METHOD[method], performed_on
    )
    if method == Method.RIGHT_ANGLE_MASTER:
        if master_id is None:
            raise InvalidInput.on("master_id", "required", "this method needs a right-angle master")
        _usable_instrument(
            db, "master_id", master_id, InstrumentKind.RIGHT_ANGLE_MASTER, performed_on
        )
    elif master_id is not None:
        raise InvalidInput.on(
            "master_id", "not_used", f"the {method.value} method uses no right-angle master"
        )
    spec = db.get(Specification, specification_id)
    if spec is None or not spec.active:
        raise InvalidInput.on(
            "specification_id", "exists", f"there is no active specification {specification_id}"
        )


def _check_performed_on(on: dt.date) -> None:
    if on > today():
        raise InvalidInput.on("performed_on", "not_future", "cannot be in the future")


def create_session(db: Session, actor: Principal, data: SessionCreate) -> CalibrationSession:
    if db.get(CameraBody, data.camera_id) is None:
        raise InvalidInput.on("camera_id", "exists", f"there is no camera body {data.camera_id}")
    performed_on = data.performed_on or today()
    _check_performed_on(performed_on)
    _check_references(
        db,
        method=data.method,
        instrument_id=data.instrument_id,
        master_id=data.master_id,
        specification_id=data.specification_id,
        performed_on=performed_on,
    )
    session = CalibrationSession(
        **data.model_dump(exclude={"performed_on"}),
        performed_on=performed_on,
        status=SessionStatus.DRAFT.value,
        performed_by_id=actor.user_id,
    )
    db.add(session)
    db.flush()
    record_event(db, actor, "create", "calibration_session", session.id, after=snapshot(session))
    return session


def get_session(db: Session, session_id: int, *, for_update: bool = False) -> CalibrationSession:
    # Writers lock the session row (PostgreSQL) so that concurrent additions to one
    # session queue up; SQLite's BEGIN IMMEDIATE already serialises writers.
    session = db.get(CalibrationSession, session_id, with_for_update=for_update)
    if session is None:
        raise NotFound(f"There is no calibration session with id {session_id}.")
    return session


def _require_editable(session: CalibrationSession, what: str) -> None:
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
    performed_on = changes.get("performed_on") or session.performed_on
    _check_performed_on(performed_on)
    _check_references(
        db,
        method=Method(session.method),
        instrument_id=changes.get("instrument_id") or session.instrument_id,
        master_id=changes.get("master_id", session.master_id),
        specification_id=changes.get("specification_id") or session.specification_id,
        performed_on=performed_on,
    )
    return update_audited(
        db, actor, session, changes, "calibration_session", conflict="The session changed."
    )


def list_sessions(
    db: Session,
    *,
    camera_serial: str | None,
    camera_id: int | None,
    status: SessionStatus | None,
    performed_from: dt.date | None,
    performed_to: dt.date | None,
    limit: int,
    offset: int,
) -> list[tuple[CalibrationSession, str]]:
    query = select(CalibrationSession, CameraBody.serial).join(
        CameraBody, CameraBody.id == CalibrationSession.camera_id
    )
    if camera_serial:
        query = query.where(CameraBody.serial == camera_serial)
    if camera_id is not None:
        query = query.where(CalibrationSession.camera_id == camera_id)
    if status is not None:
        query = query.where(CalibrationSession.status == status.value)
    if performed_from is not None:
        query = query.where(CalibrationSession.performed_on >= performed_from)
    if performed_to is not None:
        query = query.where(CalibrationSession.performed_on <= performed_to)
    query = query.order_by(CalibrationSession.created_at.desc(), CalibrationSession.id.desc())
    return [(s, serial) for s, serial in db.execute(query.limit(limit).offset(offset))]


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


def _check_kind(session: CalibrationSession, data: ReadingSetCreate) -> None:
    comparator = Method(session.method) == Method.COMPARATOR
    if comparator and not _is_coordinates(data):
        raise InvalidInput.on(
            "coordinates_mm", "required", "a comparator session takes coordinates_mm"
        )
    if not comparator and _is_coordinates(data):
        raise InvalidInput.on(
            "readings", "required", f"a {session.method} session takes plate readings"
        )


def _readings_rows(data: ReadingSetCreate) -> list[Reading]:
    rows: list[Reading] = []
    for position, mark in enumerate(MARKS):
        if data.coordinates_mm is not None:
            x, y = getattr(data.coordinates_mm, mark)
            rows.append(Reading(mark=mark, position=position, x_mm=x, y_mm=y))
            continue
        assert data.readings is not None
        value = getattr(data.readings, mark)
        if isinstance(value, NearFar):
            rows.append(Reading(mark=mark, position=position, near=value.near, far=value.far))
        else:
            rows.append(Reading(mark=mark, position=position, value=value))
    return rows


def _new_set(
    session: CalibrationSession,
    actor: Principal,
    data: ReadingSetCreate,
    *,
    set_number: int,
    revision: int,
    replaces: ReadingSet | None,
    reason: str | None,
) -> ReadingSet:
    return ReadingSet(
        session_id=session.id,
        set_number=set_number,
        revision=revision,
        replaces_id=replaces.id if replaces else None,
        reason=reason,
        orientation=data.orientation.value if data.orientation else None,
        unit=data.unit.value,
        created_by_id=actor.user_id,
        readings=_readings_rows(data),
    )


def add_reading_set(
    db: Session, actor: Principal, session_id: int, data: ReadingSetCreate
) -> ReadingSet:
    session = get_session(db, session_id, for_update=True)
    _require_editable(session, "adding reading sets")
    _check_kind(session, data)
    # The highest set number is all this needs: loading the sets and their readings
    # would cost more than the rest of the request.
    last = db.scalar(
        select(func.max(ReadingSet.set_number)).where(ReadingSet.session_id == session_id)
    )
    if _is_coordinates(data) and last is not None:
        raise Conflict(
            f"{session.reference} already holds its coordinate set; correct it with a revision."
        )
    number = (last or 0) + 1
    reading_set = _new_set(
        session, actor, data, set_number=number, revision=1, replaces=None, reason=None
    )
    db.add(reading_set)
    # The session row is locked (or SQLite holds the write lock): no concurrent clash.
    db.flush()
    record_event(
        db,
        actor,
        "add_reading_set",
        "calibration_session",
        session.id,
        after=reading_set_json(reading_set),
    )
    return reading_set


def revise_reading_set(
    db: Session, actor: Principal, session_id: int, set_number: int, data: ReadingSetRevise
) -> tuple[ReadingSet, Result | None]:
    """A correction: a new revision naming the one it replaces. The old stays readable.
    On a submitted session the result is reduced again and stored as a new result."""
    session = get_session(db, session_id, for_update=True)
    if SessionStatus(session.status) == SessionStatus.APPROVED:
        raise Conflict(
            f"{session.reference} is approved: a correction needs an amended certificate."
        )
    _check_kind(session, data)
    history = all_reading_sets(db, session_id)
    latest = next((s for s in current_sets(history) if s.set_number == set_number), None)
    if latest is None:
        raise NotFound(f"{session.reference} has no reading set {set_number}.")
    revision = _new_set(
        session,
        actor,
        data,
        set_number=set_number,
        revision=latest.revision + 1,
        replaces=latest,
        reason=data.reason,
    )
    db.add(revision)
    # The session row is locked (or SQLite holds the write lock): no concurrent clash.
    db.flush()
    record_event(
        db,
        actor,
        "revise_reading_set",
        "calibration_session",
        session.id,
        before=reading_set_json(latest),
        after=reading_set_json(revision),
    )
    result = None
    if SessionStatus(session.status) == SessionStatus.SUBMITTED:
        result = _store_result(db, actor, session, f"correction of set {set_number}: {data.reason}")
    return revision, result


def reduction_request(db: Session, session: CalibrationSession) -> FiducialReductionRequest:
    """The session's current readings and constants as one reduction request."""
    camera = db.get(CameraBody, session.camera_id)
    instrument = db.get(Instrument, session.instrument_id)
    spec = db.get(Specification, session.specification_id)
    assert camera is not None and instrument is not None and spec is not None
    master = db.get(Instrument, session.master_id) if session.master_id else None
    sets = current_sets(all_reading_sets(db, session.id))
    method = Method(session.method)
    body: dict[str, Any] = {
        "method": method,
        "s_mm": camera.fiducial_distance_mm,
        "s_ac_mm": camera.s_ac_mm,
        "s_bd_mm": camera.s_bd_mm,
        "tolerance_arcsec": spec.tolerance_arcsec,
        "decision_rule": spec.decision_rule,
    }
    if method == Method.COMPARATOR:
        body["reading_u_mm"] = instrument.coordinate_u_mm
        if sets:
            body["coordinates_mm"] = Coordinates.model_validate(_coordinates(sets[-1]))
    else:
        body["division_mm"] = instrument.division_mm
        body["division_u_mm"] = instrument.division_u_mm or 0.0
        body["reading_u_div"] = instrument.reading_u_div
        body["sets"] = [_reading_set_in(s) for s in sets]
    if master is not None:
        body["master_deviation_arcsec"] = master.deviation_arcsec or 0.0
        body["master_u_arcsec"] = master.deviation_u_arcsec or 0.0
    return FiducialReductionRequest.model_validate(body)


def _coordinates(reading_set: ReadingSet) -> dict[str, tuple[float, float]]:
    return {r.mark: (float(r.x_mm or 0.0), float(r.y_mm or 0.0)) for r in reading_set.readings}


def _reading_values(reading_set: ReadingSet) -> dict[str, float | NearFar]:
    out: dict[str, float | NearFar] = {}
    for r in reading_set.readings:
        if r.value is not None:
            out[r.mark] = r.value
        else:
            assert r.near is not None and r.far is not None
            out[r.mark] = NearFar(near=r.near, far=r.far)
    return out


def _reading_set_in(reading_set: ReadingSet) -> ReadingSetIn:
    assert reading_set.orientation is not None, "plate readings always carry an orientation"
    return ReadingSetIn(
        orientation=fiducial.Orientation(reading_set.orientation),
        unit=fiducial.ReadingUnit(reading_set.unit),
        readings=Readings.model_validate(_reading_values(reading_set)),
    )


def preview(db: Session, session_id: int) -> FiducialReductionResponse:
    return reduce_request(reduction_request(db, get_session(db, session_id)))


def _store_result(
    db: Session, actor: Principal, session: CalibrationSession, reason: str
) -> Result:
    request = reduction_request(db, session)
    response = reduce_request(request)
    inputs, digest = inputs_digest(request)
    sequence = (
        db.scalar(select(func.max(Result.sequence)).where(Result.session_id == session.id)) or 0
    ) + 1
    result = Result(
        session_id=session.id,
        sequence=sequence,
        algorithm_version=response.algorithm_version,
        inputs_sha256=digest,
        inputs=inputs,
        theta_rad=response.theta_rad,
        expanded_uncertainty_rad=response.expanded_uncertainty_arcsec / ARCSEC_PER_RAD,
        coverage_factor=response.coverage_factor,
        verdict=response.verdict.value,
        detail=response.model_dump(mode="json"),
        reason=reason,
        created_by_id=actor.user_id,
    )
    db.add(result)
    # The session row is locked (or SQLite holds the write lock): no concurrent clash.
    db.flush()
    record_event(
        db,
        actor,
        "store_result",
        "calibration_session",
        session.id,
        after={
            "result_id": result.id,
            "sequence": sequence,
            "theta_arcsec": response.theta_arcsec,
            "expanded_uncertainty_arcsec": response.expanded_uncertainty_arcsec,
            "verdict": response.verdict.value,
            "inputs_sha256": digest,
            "reason": reason,
        },
    )
    return result


def submit_session(db: Session, actor: Principal, session_id: int) -> Result:
    session = get_session(db, session_id, for_update=True)
    _require_editable(session, "submitting it again")
    # Re-checked at submit: an instrument may have fallen due since the draft was made.
    on = session.performed_on
    instrument = db.get(Instrument, session.instrument_id)
    assert instrument is not None
    check_in_calibration(instrument, "instrument_id", on)
    check_in_calibration(instrument, "instrument_id", today())
    if session.master_id is not None:
        master = db.get(Instrument, session.master_id)
        assert master is not None
        check_in_calibration(master, "master_id", on)
        check_in_calibration(master, "master_id", today())
    before = {"status": session.status}
    result = _store_result(db, actor, session, "submitted")
    session.status = SessionStatus.SUBMITTED.value
    session.submitted_at = result.created_at
    db.flush()
    record_event(
        db,
        actor,
        "submit",
        "calibration_session",
        session.id,
        before=before,
        after={"status": session.status},
    )
    return result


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


def reading_set_json(reading_set: ReadingSet) -> dict[str, Any]:
    read = to_reading_set_read(reading_set, current=True)
    return read.model_dump(mode="json", exclude={"current", "created_at"})


def to_reading_set_read(reading_set: ReadingSet, *, current: bool) -> ReadingSetRead:
    comparator = any(r.x_mm is not None for r in reading_set.readings)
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
        readings=None if comparator else _reading_values(reading_set),
        coordinates_mm=_coordinates(reading_set) if comparator else None,
        current=current,
        created_by_id=reading_set.created_by_id,
        created_at=reading_set.created_at or dt.datetime.now(dt.UTC),
    )


def reading_set_history(db: Session, session_id: int) -> list[ReadingSetRead]:
    get_session(db, session_id)
    history = all_reading_sets(db, session_id)
    current_ids = {s.id for s in current_sets(history)}
    return [to_reading_set_read(s, current=s.id in current_ids) for s in history]
