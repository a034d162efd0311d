from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.errors import InvalidInput
from app.instruments import calibrations
from app.instruments.models import Instrument
from app.instruments.schemas import (
    COMPARATOR_CALIBRATION,
    REQUIRED_BY_KIND,
    CalibrationStatus,
    InstrumentCreate,
    InstrumentKind,
    InstrumentRead,
    InstrumentUpdate,
    unpaired_uncertainties,
)
from app.records import create_audited, get_or_404, update_audited

_CALIBRATION_NAMES = tuple(COMPARATOR_CALIBRATION) + tuple(COMPARATOR_CALIBRATION.values())


def today() -> dt.date:
    return dt.datetime.now(dt.UTC).date()


def calibration_status(
    instrument: Instrument, on: dt.date, due_soon_days: int
) -> CalibrationStatus:
    if instrument.due_on < on:
        return CalibrationStatus.OVERDUE
    if instrument.due_on <= on + dt.timedelta(days=due_soon_days):
        return CalibrationStatus.DUE_SOON
    return CalibrationStatus.VALID


def to_read(instrument: Instrument, due_soon_days: int) -> InstrumentRead:
    status = calibration_status(instrument, today(), due_soon_days)
    return InstrumentRead.model_validate(
        {
            **{
                c: getattr(instrument, c)
                for c in InstrumentRead.model_fields
                if c != "calibration_status"
            },
            "calibration_status": status,
        }
    )


def create_instrument(db: Session, actor: Principal, data: InstrumentCreate) -> Instrument:
    """The instrument and its first calibration record, in one audited write."""
    instrument = create_audited(
        db,
        actor,
        Instrument(**data.model_dump(exclude={"issuer"})),
        "instrument",
        conflict=f"A {data.kind.value} with serial {data.serial!r} is already registered.",
    )
    db.add(calibrations.first_calibration(instrument, data.issuer))
    db.flush()
    return instrument


def get_instrument(db: Session, instrument_id: int) -> Instrument:
    return get_or_404(db, Instrument, instrument_id, "instrument")


def list_instruments(
    db: Session,
    *,
    kind: InstrumentKind | None,
    due_before: dt.date | None,
    limit: int,
    offset: int,
) -> list[Instrument]:
    query = select(Instrument).order_by(Instrument.due_on, Instrument.id)
    if kind is not None:
        query = query.where(Instrument.kind == kind.value)
    if due_before is not None:
        query = query.where(Instrument.due_on < due_before)
    return list(db.scalars(query.limit(limit).offset(offset)))


@dataclass(frozen=True)
class InstrumentChoice:
    """What a picker shows of an instrument (the wizard's): columns, not a record."""

    id: int
    kind: str
    name: str
    serial: str
    certificate_number: str
    due_on: dt.date
    active: bool


def instrument_choices(db: Session, *, limit: int) -> list[InstrumentChoice]:
    """The instruments list_instruments gives unfiltered (due first), as picker lines:
    the wizard draws them on every visit, and whole records cost several times more."""
    rows = db.execute(
        select(
            Instrument.id, Instrument.kind, Instrument.name, Instrument.serial,
            Instrument.certificate_number, Instrument.due_on, Instrument.active,
        )
        .order_by(Instrument.due_on, Instrument.id)
        .limit(limit)
    )  # fmt: skip
    return [InstrumentChoice(*row) for row in rows]


def update_instrument(
    db: Session, actor: Principal, instrument_id: int, data: InstrumentUpdate
) -> Instrument:
    instrument = get_instrument(db, instrument_id)
    changes = data.model_dump(exclude_unset=True)
    for name in REQUIRED_BY_KIND[InstrumentKind(instrument.kind)]:
        if name in changes and changes[name] is None:
            raise InvalidInput.on(name, "required", f"a {instrument.kind} needs {name}")
    unpaired = unpaired_uncertainties(
        {name: changes.get(name, getattr(instrument, name)) for name in _CALIBRATION_NAMES}
    )
    if unpaired:
        raise InvalidInput.on(
            COMPARATOR_CALIBRATION[unpaired[0]],
            "required",
            f"{unpaired[0]} needs its standard uncertainty too",
        )
    calibrated_on = changes.get("calibrated_on", instrument.calibrated_on)
    due_on = changes.get("due_on", instrument.due_on)
    if due_on < calibrated_on:
        raise InvalidInput.on("due_on", "after_calibration", "must not be before calibrated_on")
    # The calibration fields are the current calibration's: a change is its correction,
    # a record of its own, and the sessions that used the old values keep them.
    calibrations.correct_current(db, actor, instrument, changes)
    return update_audited(
        db, actor, instrument, changes, "instrument", conflict="Another instrument clashes."
    )
