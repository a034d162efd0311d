"""REST routes: the laboratory's settings (read by anyone signed in, set by an admin)."""

from __future__ import annotations

from fastapi import Request

from app.auth.dependencies import Admin, Viewer
from app.deps import Db
from app.laboratory import service
from app.laboratory.schemas import LaboratoryRead, LaboratoryUpdate
from app.routing import api_router

router = api_router(prefix="/api/v1/laboratory", tags=["laboratory"])


@router.get("")
def get_laboratory(request: Request, db: Db, _: Viewer) -> LaboratoryRead:
    """The settings in effect, where each comes from, and what issuing still needs."""
    return service.effective_laboratory(db, request.app.state.settings)


@router.put("")
def put_laboratory(
    data: LaboratoryUpdate, request: Request, db: Db, actor: Admin
) -> LaboratoryRead:
    """Replace the settings; one left out or blank falls back to its environment default.
    The logo is set on the Laboratory page and kept here."""
    service.update_laboratory(db, actor, data)
    return service.effective_laboratory(db, request.app.state.settings)
