from __future__ import annotations

import datetime as dt

from fastapi import Request, status

from app.auth.dependencies import Admin, Viewer
from app.deps import Db
from app.instruments import service
from app.instruments.schemas import (
    InstrumentCreate,
    InstrumentKind,
    InstrumentPage,
    InstrumentRead,
    InstrumentUpdate,
)
from app.pagination import Limit, Offset, PathId
from app.routing import api_router

router = api_router(prefix="/api/v1/instruments", tags=["instruments"])


def _due_soon_days(request: Request) -> int:
    days: int = request.app.state.settings.instrument_due_soon_days
    return days


@router.post("", status_code=status.HTTP_201_CREATED)
def create_instrument(
    data: InstrumentCreate, request: Request, db: Db, actor: Admin
) -> InstrumentRead:
    return service.to_read(service.create_instrument(db, actor, data), _due_soon_days(request))


@router.get("")
def list_instruments(
    request: Request,
    db: Db,
    _: Viewer,
    kind: InstrumentKind | None = None,
    due_before: dt.date | None = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> InstrumentPage:
    rows = service.list_instruments(
        db, kind=kind, due_before=due_before, limit=limit + 1, offset=offset
    )
    days = _due_soon_days(request)
    return InstrumentPage.of(rows, limit, offset, lambda i: service.to_read(i, days))


@router.get("/{instrument_id}")
def get_instrument(instrument_id: PathId, request: Request, db: Db, _: Viewer) -> InstrumentRead:
    return service.to_read(service.get_instrument(db, instrument_id), _due_soon_days(request))


@router.patch("/{instrument_id}")
def update_instrument(
    instrument_id: PathId, data: InstrumentUpdate, request: Request, db: Db, actor: Admin
) -> InstrumentRead:
    instrument = service.update_instrument(db, actor, instrument_id, data)
    return service.to_read(instrument, _due_soon_days(request))
