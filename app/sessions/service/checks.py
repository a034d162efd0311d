"""What the writes check before they write: that the instruments a session names are of the
right kind and in calibration on the day, and that a reading set fits its session's method
and the camera's marks."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from typing import Protocol

from sqlalchemy.orm import Session

from app.cameras.fiducial_numbering import MARK_NAMES, MARKS_OF_LAYOUT
from app.cameras.models import CameraBody
from app.errors import Conflict, InvalidInput
from app.instruments.schemas import InstrumentKind
from app.instruments.service import today
from app.reductions.fiducial import Method
from app.sessions.schemas import (
    EDITABLE_STATUSES,
    ReadingSetCreate,
    SessionStatus,
)
from app.sessions.statements import (
    CALIBRATION_IN_FORCE,
    CAMERA_AND_SPECIFICATION,
    INSTRUMENT_ROW,
    AnyRow,
    SessionLike,
)

INSTRUMENT_KIND_FOR_METHOD = {
    Method.SUPERPOSITION: InstrumentKind.MICROSCOPE,
    Method.RIGHT_ANGLE_MASTER: InstrumentKind.MICROSCOPE,
    Method.COMPARATOR: InstrumentKind.COMPARATOR,
}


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


def check_references(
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


def require_editable(session: SessionLike, what: str) -> None:
    if SessionStatus(session.status) not in EDITABLE_STATUSES:
        raise Conflict(
            f"{session.reference} is {session.status}: {what} is no longer possible. "
            "Correct a reading set with a revision instead."
        )


def is_coordinates(data: ReadingSetCreate) -> bool:
    return data.coordinates_mm is not None


def check_kind(session: SessionLike, data: ReadingSetCreate) -> None:
    comparator = Method(session.method) == Method.COMPARATOR
    if comparator and not is_coordinates(data):
        raise InvalidInput.on(
            "coordinates_mm", "required", "a comparator session takes coordinates_mm"
        )
    if not comparator and is_coordinates(data):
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
