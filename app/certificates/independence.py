"""Who may review a session: nobody who took part in producing its result."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.errors import PermissionDenied
from app.sessions.models import CalibrationSession, Result
from app.sessions.queries.records import all_reading_sets, current_result, current_sets


def require_independent(db: Session, actor: Principal, session: CalibrationSession) -> Result:
    """The session's current result, provided ``actor`` took no part in producing it.

    Independence means more than not being the session's technician: whoever entered a
    reading set the result uses, or stored the result (a correction after submission),
    has checked their own work.
    """
    result = current_result(db, session.id)
    if actor.user_id == session.performed_by_id:
        raise PermissionDenied(
            f"You performed {session.reference}: a second person must review it."
        )
    entered = {s.created_by_id for s in current_sets(all_reading_sets(db, session.id))}
    if actor.user_id in entered or actor.user_id == result.created_by_id:
        raise PermissionDenied(
            f"You entered readings or a result of {session.reference}: a reviewer who took "
            "no part in it must review it."
        )
    return result
