"""Horizon cameras on a camera body: register, list, read; their reduction form."""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.cameras.models import CameraBody
from app.errors import NotFound
from app.horizon.models import HorizonCamera
from app.horizon.schemas import HorizonCameraCreate, HorizonCameraRead, MountOut
from app.records import create_audited, get_or_404
from app.reductions import horizon


def camera_body(db: Session, camera_id: int) -> CameraBody:
    return get_or_404(db, CameraBody, camera_id, "camera body")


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
        mount_azimuth_deg=data.mount_deg.azimuth,
        mount_elevation_deg=data.mount_deg.elevation,
        mount_roll_deg=data.mount_deg.roll,
        mount_azimuth_u_arcsec=u.azimuth if u else None,
        mount_elevation_u_arcsec=u.elevation if u else None,
        mount_roll_u_arcsec=u.roll if u else None,
        mount_determined_on=data.mount_determined_on,
        notes=data.notes,
    )
    return create_audited(
        db,
        actor,
        record,
        "horizon_camera",
        conflict=f"This camera body already has a horizon camera labelled {data.label!r}.",
    )


def list_horizon_cameras(db: Session, camera_id: int) -> list[HorizonCamera]:
    camera_body(db, camera_id)
    query = select(HorizonCamera).where(HorizonCamera.camera_id == camera_id)
    return list(db.scalars(query.order_by(HorizonCamera.label)))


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
    )


def read_horizon_camera(camera: HorizonCamera) -> HorizonCameraRead:
    return HorizonCameraRead(
        id=camera.id,
        camera_id=camera.camera_id,
        label=camera.label,
        serial=camera.serial,
        focal_length_mm=camera.focal_length_mm,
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
        created_at=camera.created_at,
        updated_at=camera.updated_at,
    )
