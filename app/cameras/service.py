from __future__ import annotations

from collections.abc import Mapping

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.cameras.fiducial_numbering import numbering_problem
from app.cameras.models import CameraBody
from app.cameras.schemas import PRINCIPAL_POINT_FIELDS, CameraBodyCreate, CameraBodyUpdate
from app.customers.models import Customer
from app.errors import Conflict, InvalidInput
from app.records import create_audited, get_or_404, update_audited
from app.sessions.models import CalibrationSession, session_reference
from app.sessions.schemas import SessionStatus


def _stored_numbering(
    layout: str, numbering: Mapping[int, str] | Mapping[str, str] | None
) -> dict[str, str] | None:
    """The numbering as stored (JSON keys are strings), or InvalidInput if it does not fit."""
    if numbering is None:
        return None
    by_number = {int(k): v for k, v in numbering.items()}
    problem = numbering_problem(layout, by_number)
    if problem is not None:
        raise InvalidInput.on("fiducial_numbering", "fits_layout", problem)
    return {str(k): by_number[k] for k in sorted(by_number)}


def _check_principal_point(values: Mapping[str, object]) -> None:
    """All four fields of the principal point, or none: the first one missing is named."""
    given = [values.get(name) is not None for name in PRINCIPAL_POINT_FIELDS]
    if any(given) and not all(given):
        missing = PRINCIPAL_POINT_FIELDS[given.index(False)]
        raise InvalidInput.on(
            missing,
            "principal_point_complete",
            "a principal point is stated with both coordinates, its uncertainty and its "
            "source, or not at all",
        )


def _check_customer(db: Session, customer_id: int | None) -> None:
    if customer_id is not None and db.get(Customer, customer_id) is None:
        raise InvalidInput.on("customer_id", "exists", f"there is no customer {customer_id}")


def create_camera(db: Session, actor: Principal, data: CameraBodyCreate) -> CameraBody:
    _check_customer(db, data.customer_id)
    _check_principal_point(data.model_dump(include=set(PRINCIPAL_POINT_FIELDS)))
    fields = data.model_dump()
    fields["fiducial_numbering"] = _stored_numbering(data.fiducial_layout, data.fiducial_numbering)
    return create_audited(
        db,
        actor,
        CameraBody(**fields),
        "camera_body",
        conflict=f"A camera body with serial {data.serial!r} is already registered.",
    )


def get_camera(db: Session, camera_id: int) -> CameraBody:
    return get_or_404(db, CameraBody, camera_id, "camera body")


def list_cameras(
    db: Session, *, serial: str | None, customer_id: int | None, limit: int, offset: int
) -> list[CameraBody]:
    query = select(CameraBody).order_by(CameraBody.serial)
    if serial:
        query = query.where(CameraBody.serial.ilike(f"%{serial}%"))
    if customer_id is not None:
        query = query.where(CameraBody.customer_id == customer_id)
    return list(db.scalars(query.limit(limit).offset(offset)))


def camera_choices(db: Session, *, limit: int) -> list[tuple[int, str, str, str]]:
    """(id, serial, make, model) of the cameras list_cameras gives unfiltered, for a
    picker: columns, not records (the wizard draws them on every visit)."""
    rows = db.execute(
        select(CameraBody.id, CameraBody.serial, CameraBody.make, CameraBody.model)
        .order_by(CameraBody.serial)
        .limit(limit)
    )
    return [(int(i), str(serial), str(make), str(model)) for i, serial, make, model in rows]


def awaiting_review(db: Session, camera_id: int) -> list[str]:
    """The references of the camera's sessions submitted and not yet reviewed."""
    ids = db.scalars(
        select(CalibrationSession.id)
        .where(
            CalibrationSession.camera_id == camera_id,
            CalibrationSession.status == SessionStatus.SUBMITTED.value,
        )
        .order_by(CalibrationSession.id)
    )
    return [session_reference(i) for i in ids]


def edit_refusal(db: Session, camera_id: int) -> str | None:
    """Why the camera cannot be edited now, or None. A certificate is assembled from the
    camera record when it is approved: an edit while a session waits for review would put
    on the certificate what the reviewer never saw."""
    waiting = awaiting_review(db, camera_id)
    if not waiting:
        return None
    sessions = ", ".join(waiting)
    return (
        f"This camera cannot be edited while {sessions} "
        f"{'waits' if len(waiting) == 1 else 'wait'} for review: the certificate is made from "
        "the camera record the reviewer sees. Ask the reviewer to approve or return "
        f"{'it' if len(waiting) == 1 else 'them'} first."
    )


def update_camera(
    db: Session, actor: Principal, camera_id: int, data: CameraBodyUpdate
) -> CameraBody:
    camera = get_camera(db, camera_id)
    refusal = edit_refusal(db, camera_id)
    if refusal is not None:
        raise Conflict(refusal)
    changes = data.model_dump(exclude_unset=True)
    if "customer_id" in changes:
        _check_customer(db, changes["customer_id"])
    s_ac = changes.get("s_ac_mm", camera.s_ac_mm)
    s_bd = changes.get("s_bd_mm", camera.s_bd_mm)
    if (s_ac is None) != (s_bd is None):
        raise InvalidInput.on(
            "s_ac_mm" if s_ac is None else "s_bd_mm",
            "both_diagonals",
            "give both diagonals s_ac_mm and s_bd_mm, or neither",
        )
    _check_principal_point(
        {name: changes.get(name, getattr(camera, name)) for name in PRINCIPAL_POINT_FIELDS}
    )
    if "fiducial_numbering" in changes or "fiducial_layout" in changes:
        changes["fiducial_numbering"] = _stored_numbering(
            changes.get("fiducial_layout", camera.fiducial_layout),
            changes.get("fiducial_numbering", camera.fiducial_numbering),
        )
    return update_audited(
        db, actor, camera, changes, "camera_body", conflict="Another camera has that serial."
    )
