"""Submit a session: check that its instruments are still in calibration, reduce its current
readings and store the result with its canonical inputs."""

from __future__ import annotations

import datetime as dt
from typing import Any

from sqlalchemy.orm import Session

from app.audit.service import event_row, insert_events
from app.auth.principal import Principal
from app.db import utcnow
from app.instruments.service import today
from app.reductions.angles import ARCSEC_PER_RAD
from app.reductions.fiducial import Method
from app.reductions.fiducial_record import FiducialRecord, record_json
from app.sessions.conditions import (
    SessionRequests,
    conditions_digest,
    reduce_conditions,
)
from app.sessions.models import (
    CalibrationSession,
    Result,
)
from app.sessions.queries.records import no_session
from app.sessions.queries.reduction_inputs import (
    current_readings,
    master_of,
    session_requests,
)
from app.sessions.schemas import (
    SUBMITTABLE_STATUSES,
    SessionStatus,
)
from app.sessions.service.checks import CurrentCalibration, check_in_calibration, require_editable
from app.sessions.service.drafts import locked_row
from app.sessions.statements import (
    INSERT_RESULT,
    LOCK_WITH_CONSTANTS,
    MARK_SUBMITTED,
    AnyRow,
    LockedSession,
    SessionLike,
)


def store_result(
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
        "detail": record_json(response),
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


def _as_found_event(response: FiducialRecord) -> dict[str, Any]:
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
        raise no_session(session_id)
    session = locked_row(row)
    if SessionStatus(session.status) not in SUBMITTABLE_STATUSES:
        require_editable(session, "submitting it again")
    master = master_of(db, session)
    # The row holds the instrument's name, serial, certificate and due date too.
    _check_still_in_calibration(session, row, master)
    requests = session_requests(Method(session.method), row, master, current_readings(db, session))
    result, stored = store_result(db, actor, session, "submitted", requests)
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
