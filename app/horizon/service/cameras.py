"""Horizon cameras on a camera body: register, list, read, correct and retire, each
change kept as a revision; their reduction form."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.audit.service import changed, record_event, snapshot
from app.auth.principal import Principal
from app.cameras.models import CameraBody
from app.db import utcnow
from app.errors import Conflict, NotFound
from app.horizon.models.cameras import HorizonCamera, HorizonCameraRevision
from app.horizon.schemas.cameras import (
    HorizonCameraCreate,
    HorizonCameraRead,
    HorizonCameraUpdate,
    MountOut,
)
from app.records import create_audited, flush_or_conflict, get_or_404, refuse_null_for_required
from app.reductions import horizon

# The columns a revision copies from its camera.
REVISED = (
    "label",
    "serial",
    "focal_length_mm",
    "focal_length_u_mm",
    "mount_azimuth_deg",
    "mount_elevation_deg",
    "mount_roll_deg",
    "mount_azimuth_u_arcsec",
    "mount_elevation_u_arcsec",
    "mount_roll_u_arcsec",
    "mount_determined_on",
    "mount_calibration_id",
    "notes",
)


def camera_body(db: Session, camera_id: int) -> CameraBody:
    return get_or_404(db, CameraBody, camera_id, "camera body")


def _label_taken(label: str) -> str:
    return f"This camera body already has a horizon camera in service labelled {label!r}."


def _append_revision(
    db: Session, actor: Principal, camera: HorizonCamera, reason: str
) -> HorizonCameraRevision:
    revision = HorizonCameraRevision(
        horizon_camera_id=camera.id,
        revision=camera.revision,
        retired=camera.retired_at is not None,
        reason=reason,
        created_by_id=actor.user_id,
        **{name: getattr(camera, name) for name in REVISED},
    )
    db.add(revision)
    db.flush()
    return revision


def create_horizon_camera(
    db: Session, actor: Principal, camera_id: int, data: HorizonCameraCreate
) -> HorizonCamera:
    camera_body(db, camera_id)
    u = data.mount_u_arcsec
    record = HorizonCamera(
        camera_id=camera_id,
        label=data.label,
        serial=data.serial,
        focal_length_mm=data.focal_length_mm,
        focal_length_u_mm=data.focal_length_u_mm,
        mount_azimuth_deg=data.mount_deg.azimuth,
        mount_elevation_deg=data.mount_deg.elevation,
        mount_roll_deg=data.mount_deg.roll,
        mount_azimuth_u_arcsec=u.azimuth if u else None,
        mount_elevation_u_arcsec=u.elevation if u else None,
        mount_roll_u_arcsec=u.roll if u else None,
        mount_determined_on=data.mount_determined_on,
        notes=data.notes,
        revision=1,
    )
    create_audited(db, actor, record, "horizon_camera", conflict=_label_taken(data.label))
    _append_revision(db, actor, record, "registered")
    return record


def revise_horizon_camera(
    db: Session,
    actor: Principal,
    camera: HorizonCamera,
    changes: Mapping[str, Any],
    reason: str,
    *,
    action: str = "update",
) -> HorizonCamera:
    """Apply ``changes`` as the camera's next revision, audited with the reason. A change
    that changes nothing makes no revision. The camera must be locked by the caller."""
    if camera.retired_at is not None:
        raise Conflict(f"Horizon camera {camera.label!r} is retired: it can no longer change.")
    refuse_null_for_required(camera, changes)
    before = snapshot(camera)
    for key, value in changes.items():
        setattr(camera, key, value)
    diff = changed(before, snapshot(camera))
    diff.pop("updated_at", None)
    if not diff:
        return camera
    camera.revision += 1
    flush_or_conflict(db, _label_taken(camera.label))
    revision = _append_revision(db, actor, camera, reason)
    record_event(
        db,
        actor,
        action,
        "horizon_camera",
        camera.id,
        before={k: before.get(k) for k in diff} | {"revision": before["revision"]},
        after=diff | {"revision": revision.revision, "reason": reason},
    )
    return camera


def update_horizon_camera(
    db: Session,
    actor: Principal,
    camera_id: int,
    horizon_camera_id: int,
    data: HorizonCameraUpdate,
) -> HorizonCamera:
    """Correct the fields given (a mount given is an entered one), or retire."""
    camera = get_horizon_camera(db, camera_id, horizon_camera_id, for_update=True)
    given = data.model_fields_set - {"reason", "retired"}
    changes: dict[str, Any] = {
        name: getattr(data, name)
        for name in (
            "label",
            "serial",
            "focal_length_mm",
            "focal_length_u_mm",
            "mount_determined_on",
            "notes",
        )
        if name in given
    }
    if "notes" in changes and changes["notes"] is None:
        changes["notes"] = ""
    if data.mount_deg is not None:
        entered = {
            "mount_azimuth_deg": data.mount_deg.azimuth,
            "mount_elevation_deg": data.mount_deg.elevation,
            "mount_roll_deg": data.mount_deg.roll,
        }
        if any(getattr(camera, k) != v for k, v in entered.items()):
            changes |= entered | {"mount_calibration_id": None}
    if "mount_u_arcsec" in given:
        u = data.mount_u_arcsec
        changes |= {
            "mount_azimuth_u_arcsec": u.azimuth if u else None,
            "mount_elevation_u_arcsec": u.elevation if u else None,
            "mount_roll_u_arcsec": u.roll if u else None,
        }
    if data.retired:
        changes["retired_at"] = utcnow()
    action = "retire" if data.retired else "update"
    return revise_horizon_camera(db, actor, camera, changes, data.reason, action=action)


def retire_horizon_camera(
    db: Session, actor: Principal, camera_id: int, horizon_camera_id: int, reason: str
) -> HorizonCamera:
    camera = get_horizon_camera(db, camera_id, horizon_camera_id, for_update=True)
    changes = {"retired_at": utcnow()}
    return revise_horizon_camera(db, actor, camera, changes, reason, action="retire")


def list_horizon_cameras(
    db: Session, camera_id: int, *, include_retired: bool = False
) -> list[HorizonCamera]:
    """The body's horizon cameras in service (what an import may use); with
    ``include_retired``, the retired ones too."""
    camera_body(db, camera_id)
    query = select(HorizonCamera).where(HorizonCamera.camera_id == camera_id)
    if not include_retired:
        query = query.where(HorizonCamera.retired_at.is_(None))
    return list(db.scalars(query.order_by(HorizonCamera.label, HorizonCamera.id)))


def list_revisions(
    db: Session, camera_id: int, horizon_camera_id: int
) -> list[HorizonCameraRevision]:
    """The camera's revisions, newest first."""
    get_horizon_camera(db, camera_id, horizon_camera_id)
    query = (
        select(HorizonCameraRevision)
        .where(HorizonCameraRevision.horizon_camera_id == horizon_camera_id)
        .order_by(HorizonCameraRevision.revision.desc())
    )
    return list(db.scalars(query))


def get_horizon_camera(
    db: Session, camera_id: int, horizon_camera_id: int, *, for_update: bool = False
) -> HorizonCamera:
    query = select(HorizonCamera).where(
        HorizonCamera.id == horizon_camera_id, HorizonCamera.camera_id == camera_id
    )
    if for_update:
        query = query.with_for_update()
    found = db.scalar(query)
    if found is None:
        raise NotFound(
            f"Camera body {camera_id} has no horizon camera with id {horizon_camera_id}."
        )
    return found


def reduction_camera(camera: HorizonCamera) -> horizon.HorizonCamera:
    return horizon.HorizonCamera(
        label=camera.label,
        focal_length_mm=camera.focal_length_mm,
        azimuth_deg=camera.mount_azimuth_deg,
        elevation_deg=camera.mount_elevation_deg,
        roll_deg=camera.mount_roll_deg,
        mount_u_arcsec=(
            camera.mount_azimuth_u_arcsec,
            camera.mount_elevation_u_arcsec,
            camera.mount_roll_u_arcsec,
        ),
        focal_length_u_mm=camera.focal_length_u_mm,
    )


def read_horizon_camera(camera: HorizonCamera) -> HorizonCameraRead:
    return HorizonCameraRead(
        id=camera.id,
        camera_id=camera.camera_id,
        label=camera.label,
        serial=camera.serial,
        focal_length_mm=camera.focal_length_mm,
        focal_length_u_mm=camera.focal_length_u_mm,
        mount_deg=MountOut(
            azimuth=camera.mount_azimuth_deg,
            elevation=camera.mount_elevation_deg,
            roll=camera.mount_roll_deg,
        ),
        mount_u_arcsec=MountOut(
            azimuth=camera.mount_azimuth_u_arcsec,
            elevation=camera.mount_elevation_u_arcsec,
            roll=camera.mount_roll_u_arcsec,
        ),
        mount_determined_on=camera.mount_determined_on,
        mount_calibration_id=camera.mount_calibration_id,
        notes=camera.notes,
        revision=camera.revision,
        retired=camera.retired_at is not None,
        retired_at=camera.retired_at,
        created_at=camera.created_at,
        updated_at=camera.updated_at,
    )
