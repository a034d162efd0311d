"""The prebuilt SQL of the session writers' hot paths, and what they read back.

Creating a session, adding a set and submitting are what a lab does all day, so they
write with these Core statements instead of the unit of work, reading only the columns
they use. Each is built once, with bind parameters: building a statement and its cache key
costs more than running it on SQLite.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, fields
from typing import Any

from sqlalchemy import Row, Table, bindparam, exists, func, insert, select, update

from app.cameras.models import CameraBody
from app.db import Base
from app.instruments.models import Instrument, InstrumentCalibration
from app.sessions.models import (
    CalibrationSession,
    Reading,
    ReadingSet,
    Result,
    session_reference,
)
from app.specifications.models import Specification


@dataclass(frozen=True)
class LockedSession:
    """What the writers need of a session row, read under the row lock."""

    id: int
    status: str
    method: str
    performed_on: dt.date
    camera_id: int
    instrument_id: int
    master_id: int | None
    specification_id: int
    instrument_calibration_id: int
    master_calibration_id: int | None

    @property
    def reference(self) -> str:
        return session_reference(self.id)


# A row of one of the queries below, read by column name.
AnyRow = Row[*tuple[Any, ...]]

# A session as a use case reads it: locked by a writer, or loaded through the ORM.
SessionLike = CalibrationSession | LockedSession


def table_of(model: type[Base]) -> Table:
    table = model.__table__
    assert isinstance(table, Table)
    return table


SESSION = table_of(CalibrationSession)
SET = table_of(ReadingSet)
READING = table_of(Reading)
RESULT = table_of(Result)
INSTRUMENT = table_of(Instrument)
CALIBRATION = table_of(InstrumentCalibration)
CAMERA = table_of(CameraBody)
SPECIFICATION = table_of(Specification)

# The statements of the hot paths are built once, with bind parameters: building a
# statement and its cache key costs more than running it on SQLite.
CAMERA_AND_SPECIFICATION = select(
    select(CAMERA.c.id)
    .where(CAMERA.c.id == bindparam("camera_id"))
    .exists()
    .label("camera_exists"),
    select(SPECIFICATION.c.active)
    .where(SPECIFICATION.c.id == bindparam("specification_id"))
    .scalar_subquery()
    .label("specification_active"),
)
INSTRUMENT_ROW = select(
    *(
        INSTRUMENT.c[name]
        for name in (
            "kind",
            "name",
            "active",
            "serial",
            "certificate_number",
            "due_on",
            "deviation_arcsec",
            "deviation_u_arcsec",
        )
    )
).where(INSTRUMENT.c.id == bindparam("id"))
INSERT_SESSION = insert(SESSION).returning(SESSION.c.id)
# Writers lock the session row (PostgreSQL) so that concurrent additions to one session
# queue up; SQLite's BEGIN IMMEDIATE already serialises writers. The lock is a statement
# of its own: a read of the session's sets or results in the same statement would see
# them as they were before the wait, not as the writer it waited for left them.
LOCK_SESSION = (
    select(*(SESSION.c[f.name] for f in fields(LockedSession)))
    .where(SESSION.c.id == bindparam("id"))
    .with_for_update()
)
HAS_SETS = select(exists().where(SET.c.session_id == bindparam("session_id")))
INSERT_SET = (
    insert(SET).values(session_id=bindparam("of_session")).returning(SET.c.id, SET.c.set_number)
)
# A new set takes the next number in the INSERT itself: the session row is locked (or
# SQLite holds the write lock), so no other writer can take it in between.
INSERT_NEXT_SET = INSERT_SET.values(
    set_number=select(func.coalesce(func.max(SET.c.set_number), 0) + 1)
    .where(SET.c.session_id == bindparam("of_session"))
    .scalar_subquery()
)
# Readings' ids are not read back (nothing uses them), so SQLite takes the four rows in
# one executemany instead of one INSERT ... RETURNING each.
INSERT_READINGS = insert(READING)
# The constants are those of the calibration the session names, never the instrument's
# newest; the instrument's own due date is read too, for the check of today.
REDUCTION_CONSTANTS = (
    select(
        CAMERA.c.fiducial_distance_mm,
        CAMERA.c.fiducial_distance_u_mm,
        CAMERA.c.s_ac_mm,
        CAMERA.c.s_bd_mm,
        CAMERA.c.principal_point_x_mm,
        CAMERA.c.principal_point_y_mm,
        CAMERA.c.principal_point_u_mm,
        CAMERA.c.principal_point_source,
        SPECIFICATION.c.tolerance_arcsec,
        SPECIFICATION.c.corner_tolerance_arcsec,
        SPECIFICATION.c.centre_tolerance_um,
        SPECIFICATION.c.decision_rule,
        INSTRUMENT.c.name,
        INSTRUMENT.c.serial,
        INSTRUMENT.c.certificate_number.label("current_certificate_number"),
        INSTRUMENT.c.due_on.label("current_due_on"),
        CALIBRATION.c.certificate_number,
        CALIBRATION.c.due_on,
        CALIBRATION.c.division_mm,
        CALIBRATION.c.division_u_mm,
        CALIBRATION.c.reading_u_div,
        CALIBRATION.c.coordinate_u_mm,
        CALIBRATION.c.scale_error_ppm,
        CALIBRATION.c.scale_error_u_ppm,
        CALIBRATION.c.squareness_arcsec,
        CALIBRATION.c.squareness_u_arcsec,
    )
    .select_from(SESSION)
    .join(CAMERA, CAMERA.c.id == SESSION.c.camera_id)
    .join(SPECIFICATION, SPECIFICATION.c.id == SESSION.c.specification_id)
    .join(INSTRUMENT, INSTRUMENT.c.id == SESSION.c.instrument_id)
    .join(CALIBRATION, CALIBRATION.c.id == SESSION.c.instrument_calibration_id)
    .where(SESSION.c.id == bindparam("session_id"))
)
# The master's calibration as the session names it, and its own current due date.
MASTER_CALIBRATION_ROW = (
    select(
        INSTRUMENT.c.name,
        INSTRUMENT.c.serial,
        INSTRUMENT.c.certificate_number.label("current_certificate_number"),
        INSTRUMENT.c.due_on.label("current_due_on"),
        CALIBRATION.c.certificate_number,
        CALIBRATION.c.due_on,
        CALIBRATION.c.deviation_arcsec,
        CALIBRATION.c.deviation_u_arcsec,
    )
    .join_from(CALIBRATION, INSTRUMENT, INSTRUMENT.c.id == CALIBRATION.c.instrument_id)
    .where(CALIBRATION.c.id == bindparam("id"))
)
_LATER = CALIBRATION.alias("later")
# The calibration valid on a day (the latest if certificates overlap), not corrected.
CALIBRATION_IN_FORCE = (
    select(CALIBRATION.c.id)
    .where(
        CALIBRATION.c.instrument_id == bindparam("instrument_id"),
        CALIBRATION.c.calibrated_on <= bindparam("on"),
        CALIBRATION.c.due_on >= bindparam("on"),
        ~exists().where(_LATER.c.replaces_id == CALIBRATION.c.id),
    )
    .order_by(CALIBRATION.c.calibrated_on.desc(), CALIBRATION.c.id.desc())
    .limit(1)
)
# Submit locks the session and reads its constants in one statement. Only the session
# row is locked (OF): other sessions share the camera, specification and instrument,
# which are read as committed before any wait for the lock, as if just before it.
LOCK_WITH_CONSTANTS = REDUCTION_CONSTANTS.add_columns(
    *LOCK_SESSION.selected_columns
).with_for_update(of=SESSION)
READINGS_OF_SESSION = (
    select(
        SET.c.set_number,
        SET.c.revision,
        SET.c.orientation,
        SET.c.unit,
        SET.c.position_deg,
        SET.c.condition,
        READING.c.mark,
        READING.c.value,
        READING.c.near,
        READING.c.far,
        READING.c.x_mm,
        READING.c.y_mm,
    )
    .join_from(SET, READING, READING.c.reading_set_id == SET.c.id)
    .where(SET.c.session_id == bindparam("session_id"))
    .order_by(SET.c.set_number, SET.c.revision, READING.c.position)
)
INSERT_RESULT = (
    insert(RESULT)
    .values(
        session_id=bindparam("of_session"),
        # The next sequence number, in the INSERT itself: the session row is locked (or
        # SQLite holds the write lock), so no other writer can take it in between.
        sequence=select(func.coalesce(func.max(RESULT.c.sequence), 0) + 1)
        .where(RESULT.c.session_id == bindparam("of_session"))
        .scalar_subquery(),
    )
    .returning(RESULT.c.id, RESULT.c.sequence)
)
MARK_SUBMITTED = update(SESSION).where(SESSION.c.id == bindparam("of_session"))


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
