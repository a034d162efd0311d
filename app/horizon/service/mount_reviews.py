"""A mount calibration becomes the camera's mount only when a second person accepts it,
and an earlier accepted one can be made current again.

A mount feeds every later reduction of every flight of the camera: whoever solved it has
checked their own work, so someone else accepts it (four eyes, as a session's review).
Making an earlier calibration current again (a newer one found wrong) needs a reason and
is a revision of the camera like any other change; both are audited.
"""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.models import User
from app.auth.principal import Principal
from app.errors import Conflict, PermissionDenied
from app.horizon.models.cameras import HorizonCamera, HorizonMountCalibration
from app.horizon.models.reviews import HorizonMountAcceptance
from app.horizon.service.cameras import get_horizon_camera, revise_horizon_camera
from app.horizon.service.mounts import get_mount_calibration
from app.records import flush_or_conflict


def acceptances(db: Session, calibration_ids: list[int]) -> dict[int, HorizonMountAcceptance]:
    if not calibration_ids:
        return {}
    rows = db.scalars(
        select(HorizonMountAcceptance).where(
            HorizonMountAcceptance.calibration_id.in_(calibration_ids)
        )
    )
    return {row.calibration_id: row for row in rows}


def acceptance_of(db: Session, calibration_id: int) -> HorizonMountAcceptance | None:
    return acceptances(db, [calibration_id]).get(calibration_id)


def _make_current(
    db: Session,
    actor: Principal,
    camera: HorizonCamera,
    record: HorizonMountCalibration,
    reason: str,
) -> None:
    revise_horizon_camera(
        db,
        actor,
        camera,
        {
            "mount_azimuth_deg": record.azimuth_deg,
            "mount_elevation_deg": record.elevation_deg,
            "mount_roll_deg": record.roll_deg,
            "mount_azimuth_u_arcsec": record.azimuth_u_arcsec,
            "mount_elevation_u_arcsec": record.elevation_u_arcsec,
            "mount_roll_u_arcsec": record.roll_u_arcsec,
            "mount_determined_on": record.calibrated_on,
            "mount_calibration_id": record.id,
        },
        reason,
    )


def accept_mount_calibration(
    db: Session,
    actor: Principal,
    camera_id: int,
    horizon_camera_id: int,
    calibration_id: int,
    comment: str,
    *,
    signed_with_password: bool = False,
) -> HorizonMountAcceptance:
    """Accept a calibration someone else made, and make it the camera's mount. The camera
    page asks for the reviewer's password first (``signed_with_password``); a token is
    the API's proof of who acts. The audit event records which it was."""
    camera = get_horizon_camera(db, camera_id, horizon_camera_id, for_update=True)
    record = get_mount_calibration(db, camera_id, horizon_camera_id, calibration_id)
    if record.created_by_id == actor.user_id:
        raise PermissionDenied(
            f"You made mount calibration {record.id}: a second person must accept it."
        )
    if acceptance_of(db, record.id) is not None:
        raise Conflict(f"Mount calibration {record.id} is accepted already.")
    if camera.retired_at is not None:
        raise Conflict(f"Horizon camera {camera.label!r} is retired: it takes no calibration.")
    acceptance = HorizonMountAcceptance(
        calibration_id=record.id, accepted_by_id=actor.user_id, comment=comment
    )
    db.add(acceptance)
    flush_or_conflict(db, f"Mount calibration {record.id} is accepted already.")
    record_event(
        db,
        actor,
        "accept",
        "horizon_mount_calibration",
        record.id,
        after={
            "acceptance_id": acceptance.id,
            "comment": comment,
            "confirmed_by": "password" if signed_with_password else actor.via,
        },
    )
    _make_current(
        db,
        actor,
        camera,
        record,
        f"mount calibration {record.id} ({record.method}, "
        f"{record.calibrated_on.isoformat()}) accepted",
    )
    return acceptance


def reinstate_mount_calibration(
    db: Session,
    actor: Principal,
    camera_id: int,
    horizon_camera_id: int,
    calibration_id: int,
    reason: str,
    *,
    signed_with_password: bool = False,
) -> HorizonCamera:
    """Make an earlier accepted calibration the camera's mount again, with the reason
    (confirmed as an acceptance is: ``signed_with_password`` on the camera page)."""
    camera = get_horizon_camera(db, camera_id, horizon_camera_id, for_update=True)
    record = get_mount_calibration(db, camera_id, horizon_camera_id, calibration_id)
    if acceptance_of(db, record.id) is None:
        raise Conflict(
            f"Mount calibration {record.id} is not accepted: accept it to make it current."
        )
    if camera.mount_calibration_id == record.id:
        raise Conflict(f"Mount calibration {record.id} is the camera's mount already.")
    before = camera.mount_calibration_id
    _make_current(
        db, actor, camera, record, f"mount calibration {record.id} made current again: {reason}"
    )
    record_event(
        db,
        actor,
        "reinstate",
        "horizon_mount_calibration",
        record.id,
        before={"current_calibration_id": before},
        after={
            "current_calibration_id": record.id,
            "reason": reason,
            "confirmed_by": "password" if signed_with_password else actor.via,
        },
    )
    return camera


def people(db: Session, user_ids: set[int | None]) -> dict[int, str]:
    """The names of the people who made or accepted calibrations, for the pages."""
    ids = [i for i in user_ids if i is not None]
    if not ids:
        return {}
    rows = db.execute(select(User.id, User.name).where(User.id.in_(ids))).all()
    return {int(user_id): str(name) for user_id, name in rows}
