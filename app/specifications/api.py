from __future__ import annotations

from fastapi import status

from app.auth.dependencies import Admin, Viewer
from app.deps import Db
from app.pagination import Limit, Offset, PathId
from app.routing import api_router
from app.specifications import service
from app.specifications.schemas import (
    SpecificationCreate,
    SpecificationPage,
    SpecificationRead,
    SpecificationUpdate,
)

router = api_router(prefix="/api/v1/specifications", tags=["specifications"])


@router.post("", status_code=status.HTTP_201_CREATED)
def create_specification(data: SpecificationCreate, db: Db, actor: Admin) -> SpecificationRead:
    return SpecificationRead.model_validate(service.create_specification(db, actor, data))


@router.get("")
def list_specifications(
    db: Db, _: Viewer, include_inactive: bool = False, limit: Limit = 50, offset: Offset = 0
) -> SpecificationPage:
    rows = service.list_specifications(
        db, include_inactive=include_inactive, limit=limit + 1, offset=offset
    )
    return SpecificationPage.of(rows, limit, offset, SpecificationRead.model_validate)


@router.get("/{specification_id}")
def get_specification(specification_id: PathId, db: Db, _: Viewer) -> SpecificationRead:
    return SpecificationRead.model_validate(service.get_specification(db, specification_id))


@router.patch("/{specification_id}")
def update_specification(
    specification_id: PathId, data: SpecificationUpdate, db: Db, actor: Admin
) -> SpecificationRead:
    spec = service.update_specification(db, actor, specification_id, data)
    return SpecificationRead.model_validate(spec)
