"""Create a calibration session, edit it while it is a draft, and lock its row for the
writers that extend it."""

from __future__ import annotations

from dataclasses import fields

from sqlalchemy.orm import Session

from app.audit.service import event_row, insert_events, snapshot
from app.auth.principal import Principal
from app.db import utcnow
from app.instruments.service import today
from app.records import update_audited
from app.reductions.fiducial import Method
from app.sessions.models import (
    CalibrationSession,
)
from app.sessions.queries.records import get_session, no_session
from app.sessions.schemas import (
    SessionCreate,
    SessionStatus,
    SessionUpdate,
)
from app.sessions.service.checks import check_references, require_editable
from app.sessions.statements import (
    INSERT_SESSION,
    LOCK_SESSION,
    AnyRow,
    LockedSession,
)


def create_session(db: Session, actor: Principal, data: SessionCreate) -> CalibrationSession:
    performed_on = data.performed_on or today()
    used = check_references(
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


def lock_session(db: Session, session_id: int) -> LockedSession:
    """The session row, locked until the transaction ends, without loading the record."""
    row = db.execute(LOCK_SESSION, {"id": session_id}).first()
    if row is None:
        raise no_session(session_id)
    return locked_row(row)


def locked_row(row: AnyRow) -> LockedSession:
    return LockedSession(**{f.name: row._mapping[f.name] for f in fields(LockedSession)})


def update_session(
    db: Session, actor: Principal, session_id: int, data: SessionUpdate
) -> CalibrationSession:
    session = get_session(db, session_id, for_update=True)
    require_editable(session, "editing it")
    changes = data.model_dump(exclude_unset=True)
    used = check_references(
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
