from __future__ import annotations

from fastapi import status

from app.auth.dependencies import Technician, Viewer
from app.cameras import service
from app.cameras.schemas import CameraBodyCreate, CameraBodyPage, CameraBodyRead, CameraBodyUpdate
from app.deps import Db
from app.pagination import Limit, Offset, PathId, QueryId, SearchText
from app.routing import api_router

router = api_router(prefix="/api/v1/cameras", tags=["cameras"])


@router.post("", status_code=status.HTTP_201_CREATED)
def create_camera(data: CameraBodyCreate, db: Db, actor: Technician) -> CameraBodyRead:
    return CameraBodyRead.model_validate(service.create_camera(db, actor, data))


@router.get("")
def list_cameras(
    db: Db,
    _: Viewer,
    serial: SearchText | None = None,
    customer_id: QueryId | None = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> CameraBodyPage:
    rows = service.list_cameras(
        db, serial=serial, customer_id=customer_id, limit=limit + 1, offset=offset
    )
    return CameraBodyPage.of(rows, limit, offset, CameraBodyRead.model_validate)


@router.get("/{camera_id}")
def get_camera(camera_id: PathId, db: Db, _: Viewer) -> CameraBodyRead:
    return CameraBodyRead.model_validate(service.get_camera(db, camera_id))


@router.patch("/{camera_id}")
def update_camera(
    camera_id: PathId, data: CameraBodyUpdate, db: Db, actor: Technician
) -> CameraBodyRead:
    return CameraBodyRead.model_validate(service.update_camera(db, actor, camera_id, data))
