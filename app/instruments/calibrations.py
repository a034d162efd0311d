"""An instrument's calibration history: record a calibration (or a correction of one),
find the one in force on a day, and keep its certificate file.

The records are append-only; the instrument row mirrors the current one (the latest
calibration date, then the latest entered) so that lists sort by due date without a join.
"""

from __future__ import annotations

import datetime as dt
import hashlib
from typing import Any

from sqlalchemy import Select, exists, select
from sqlalchemy.orm import Session, aliased

from app.audit.service import record_event, snapshot
from app.auth.principal import Principal
from app.errors import Conflict, FieldError, InvalidInput, NotFound
from app.instruments.models import Instrument, InstrumentCalibration, InstrumentCalibrationFile
from app.instruments.schemas import (
    CALIBRATION_CONSTANTS,
    CALIBRATION_FIELDS,
    COMPARATOR_CALIBRATION,
    CONSTANTS_BY_KIND,
    REQUIRED_BY_KIND,
    CalibrationCreate,
    CalibrationFileRead,
    CalibrationRead,
    InstrumentKind,
    unpaired_uncertainties,
)
from app.records import update_audited

MAX_FILE_BYTES = 20 * 1024 * 1024
"""A calibration certificate as a file: a scanned PDF of a few pages, a DCC."""

# What a certificate file may be, told by its first bytes, never by its name or the
# type the client claims.
MAGIC = (
    (b"%PDF-", "application/pdf"),
    (b"\x89PNG\r\n\x1a\n", "image/png"),
    (b"\xff\xd8\xff", "image/jpeg"),
    (b"<?xml", "application/xml"),
)


def _not_replaced() -> Any:
    later = aliased(InstrumentCalibration)
    return ~exists().where(later.replaces_id == InstrumentCalibration.id)


def _of_instrument(instrument_id: int) -> Select[InstrumentCalibration]:
    return select(InstrumentCalibration).where(InstrumentCalibration.instrument_id == instrument_id)


def current_calibration(db: Session, instrument_id: int) -> InstrumentCalibration | None:
    """The calibration a new session would use today: the latest by date, then by entry."""
    return db.scalars(
        _of_instrument(instrument_id)
        .where(_not_replaced())
        .order_by(InstrumentCalibration.calibrated_on.desc(), InstrumentCalibration.id.desc())
        .limit(1)
    ).first()


def calibration_in_force(
    db: Session, instrument_id: int, on: dt.date
) -> InstrumentCalibration | None:
    """The calibration valid on ``on`` (calibrated on or before it, due on or after it),
    the latest of them if certificates overlap; None if the instrument was not in
    calibration that day."""
    return db.scalars(
        _of_instrument(instrument_id)
        .where(
            _not_replaced(),
            InstrumentCalibration.calibrated_on <= on,
            InstrumentCalibration.due_on >= on,
        )
        .order_by(InstrumentCalibration.calibrated_on.desc(), InstrumentCalibration.id.desc())
        .limit(1)
    ).first()


def history(db: Session, instrument_id: int) -> list[InstrumentCalibration]:
    """Every calibration of the instrument, the newest first."""
    return list(
        db.scalars(
            _of_instrument(instrument_id).order_by(
                InstrumentCalibration.calibrated_on.desc(), InstrumentCalibration.id.desc()
            )
        )
    )


def get_calibration(db: Session, instrument_id: int, calibration_id: int) -> InstrumentCalibration:
    calibration = db.get(InstrumentCalibration, calibration_id)
    if calibration is None or calibration.instrument_id != instrument_id:
        raise NotFound(f"Instrument {instrument_id} has no calibration with id {calibration_id}.")
    return calibration


def check_for_kind(kind: InstrumentKind, values: dict[str, Any]) -> None:
    """A calibration states what its kind needs, each value with its uncertainty, and
    nothing of another kind; its due date is not before its date."""
    errors = [
        FieldError(name, "required", f"a {kind.value} calibration needs {name}")
        for name in REQUIRED_BY_KIND[kind]
        if values.get(name) is None
    ]
    errors += [
        FieldError(name, "not_for_kind", f"a {kind.value} has no {name}")
        for name in CALIBRATION_CONSTANTS
        if name not in CONSTANTS_BY_KIND[kind] and values.get(name) is not None
    ]
    errors += [
        FieldError(COMPARATOR_CALIBRATION[name], "required", f"{name} needs its uncertainty too")
        for name in unpaired_uncertainties(values)
    ]
    if values["due_on"] < values["calibrated_on"]:
        errors.append(FieldError("due_on", "after_calibration", "must not be before calibrated_on"))
    if errors:
        raise InvalidInput("; ".join(f"{e.field}: {e.message}" for e in errors), errors=errors)


def first_calibration(instrument: Instrument, issuer: str | None = None) -> InstrumentCalibration:
    """The record of the calibration an instrument is registered with."""
    return InstrumentCalibration(
        instrument_id=instrument.id,
        issuer=issuer,
        reason="registered with the instrument",
        **{name: getattr(instrument, name) for name in CALIBRATION_FIELDS},
    )


def record_calibration(
    db: Session, actor: Principal, instrument: Instrument, data: CalibrationCreate
) -> InstrumentCalibration:
    """A new calibration of ``instrument``. Sessions already made keep the calibration
    they used; it becomes the instrument's current one unless it is older than that."""
    values = data.model_dump()
    check_for_kind(InstrumentKind(instrument.kind), values)
    return _insert(db, actor, instrument, values, replaces=None)


def correct_current(
    db: Session, actor: Principal, instrument: Instrument, changes: dict[str, Any]
) -> InstrumentCalibration | None:
    """A correction of the current calibration (an edit of the instrument's calibration
    fields): a new record naming the one it replaces; None if nothing changed."""
    current = current_calibration(db, instrument.id)
    assert current is not None, "every instrument has a calibration"
    wanted = {name: changes.get(name, getattr(current, name)) for name in CALIBRATION_FIELDS}
    if all(getattr(current, name) == value for name, value in wanted.items()):
        return None
    values = {**wanted, "issuer": current.issuer, "reason": "corrected on the instrument"}
    return _insert(db, actor, instrument, values, replaces=current)


def _insert(
    db: Session,
    actor: Principal,
    instrument: Instrument,
    values: dict[str, Any],
    *,
    replaces: InstrumentCalibration | None,
) -> InstrumentCalibration:
    current = current_calibration(db, instrument.id)
    calibration = InstrumentCalibration(
        instrument_id=instrument.id,
        replaces_id=replaces.id if replaces else None,
        created_by_id=actor.user_id,
        **values,
    )
    db.add(calibration)
    db.flush()
    becomes_current = (
        current is None
        or replaces is not None
        or (calibration.calibrated_on, calibration.id) >= (current.calibrated_on, current.id)
    )
    record_event(
        db,
        actor,
        "correct_calibration" if replaces else "add_calibration",
        "instrument",
        instrument.id,
        after={**snapshot(calibration), "current": becomes_current},
    )
    # A correction comes from an edit of the instrument, whose audited update mirrors it.
    if becomes_current and replaces is None:
        update_audited(
            db,
            actor,
            instrument,
            {name: getattr(calibration, name) for name in CALIBRATION_FIELDS},
            "instrument",
            conflict="Another instrument clashes.",
        )
    return calibration


def media_type_of(data: bytes) -> str | None:
    head = data[:16].lstrip()
    return next((media for magic, media in MAGIC if head.startswith(magic)), None)


def attach_file(
    db: Session,
    actor: Principal,
    calibration: InstrumentCalibration,
    file_name: str,
    data: bytes,
) -> InstrumentCalibrationFile:
    """Keep the certificate of ``calibration`` as a file: once, as received."""
    if not data:
        raise InvalidInput.on("file", "empty", "the file is empty")
    if len(data) > MAX_FILE_BYTES:
        raise InvalidInput.on(
            "file", "max_size", f"a certificate file may be at most {MAX_FILE_BYTES} bytes"
        )
    media_type = media_type_of(data)
    if media_type is None:
        raise InvalidInput.on(
            "file", "file_type", "send the certificate as a PDF, PNG, JPEG or XML (DCC) file"
        )
    if file_of(db, calibration.id) is not None:
        raise Conflict(
            f"Calibration {calibration.certificate_number} already has its certificate file; "
            "a file once kept is not replaced."
        )
    kept = InstrumentCalibrationFile(
        calibration_id=calibration.id,
        file_name=(file_name.strip() or "certificate")[-200:],
        media_type=media_type,
        size_bytes=len(data),
        sha256=hashlib.sha256(data).hexdigest(),
        data=data,
        uploaded_by_id=actor.user_id,
    )
    db.add(kept)
    db.flush()
    record_event(
        db,
        actor,
        "attach_calibration_file",
        "instrument",
        calibration.instrument_id,
        after={
            "calibration_id": calibration.id,
            "file_name": kept.file_name,
            "size_bytes": kept.size_bytes,
            "sha256": kept.sha256,
        },
    )
    return kept


def file_of(db: Session, calibration_id: int) -> InstrumentCalibrationFile | None:
    return db.scalars(
        select(InstrumentCalibrationFile).where(
            InstrumentCalibrationFile.calibration_id == calibration_id
        )
    ).first()


def _file_facts(db: Session, ids: list[int]) -> dict[int, CalibrationFileRead]:
    # Not the bytes: a history page lists files, it does not load them.
    rows = db.execute(
        select(
            InstrumentCalibrationFile.calibration_id,
            InstrumentCalibrationFile.file_name,
            InstrumentCalibrationFile.media_type,
            InstrumentCalibrationFile.size_bytes,
            InstrumentCalibrationFile.sha256,
            InstrumentCalibrationFile.uploaded_at,
        ).where(InstrumentCalibrationFile.calibration_id.in_(ids))
    )
    return {row.calibration_id: CalibrationFileRead.model_validate(row) for row in rows}


def to_reads(db: Session, calibrations: list[InstrumentCalibration]) -> list[CalibrationRead]:
    if not calibrations:
        return []
    ids = [c.id for c in calibrations]
    files = _file_facts(db, ids)
    replaced = {c.replaces_id for c in calibrations if c.replaces_id is not None}
    current = current_calibration(db, calibrations[0].instrument_id)
    return [
        CalibrationRead.model_validate(
            {
                **snapshot(c),
                "replaced": c.id in replaced,
                "current": current is not None and c.id == current.id,
                "file": files.get(c.id),
            }
        )
        for c in calibrations
    ]
