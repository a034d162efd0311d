from __future__ import annotations

import datetime as dt
from typing import Annotated

from fastapi import Depends, Request, status
from fastapi.responses import Response

from app.auth.dependencies import Admin, Viewer
from app.body_limits import accepts_upload
from app.deps import Db, short_read
from app.errors import NotFound
from app.instruments import calibrations, service
from app.instruments.schemas import (
    CalibrationCreate,
    CalibrationList,
    CalibrationRead,
    InstrumentCreate,
    InstrumentKind,
    InstrumentPage,
    InstrumentRead,
    InstrumentUpdate,
)
from app.pagination import Limit, Offset, PathId
from app.routing import api_router
from app.schemas import Text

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


@router.get("/{instrument_id}/calibrations")
def list_calibrations(instrument_id: PathId, db: Db, _: Viewer) -> CalibrationList:
    """Every calibration of the instrument, the newest first: ``current`` is the one a
    new session uses today, ``replaced`` one a later record corrects."""
    service.get_instrument(db, instrument_id)
    items = calibrations.to_reads(db, calibrations.history(db, instrument_id))
    return CalibrationList(items=items)


@router.post("/{instrument_id}/calibrations", status_code=status.HTTP_201_CREATED)
def create_calibration(
    instrument_id: PathId, data: CalibrationCreate, db: Db, actor: Admin
) -> CalibrationRead:
    """Record a calibration (a recalibration, or an older one entered for the record).
    Sessions already made keep the calibration they used."""
    instrument = service.get_instrument(db, instrument_id)
    calibration = calibrations.record_calibration(db, actor, instrument, data)
    return calibrations.to_reads(db, [calibration])[0]


async def certificate_body(request: Request) -> bytes:
    """The request body, read no further than one byte past the file's size limit."""
    data = bytearray()
    async for chunk in request.stream():
        data += chunk
        if len(data) > calibrations.MAX_FILE_BYTES:
            break
    return bytes(data)


FILE_TYPES = ("application/pdf", "image/png", "image/jpeg", "application/xml")
FILE_BODY = {
    "requestBody": {
        "required": True,
        "content": {t: {"schema": {"type": "string", "format": "binary"}} for t in FILE_TYPES},
    }
}


@router.put("/{instrument_id}/calibrations/{calibration_id}/file", openapi_extra=FILE_BODY)
@accepts_upload(calibrations.MAX_FILE_BYTES)
def put_calibration_file(
    instrument_id: PathId,
    calibration_id: PathId,
    db: Db,
    actor: Admin,
    data: Annotated[bytes, Depends(certificate_body)],
    file_name: Text = "certificate",
) -> CalibrationRead:
    """Keep the calibration's certificate: the body is the file itself (PDF, PNG, JPEG or
    XML, at most 20 MiB; its first bytes decide its type). Once kept it is not replaced."""
    calibration = calibrations.get_calibration(db, instrument_id, calibration_id)
    calibrations.attach_file(db, actor, calibration, file_name, data)
    return calibrations.to_reads(db, [calibration])[0]


@router.get(
    "/{instrument_id}/calibrations/{calibration_id}/file",
    response_class=Response,
    responses={200: {"content": {t: {} for t in FILE_TYPES}}},
)
@short_read
def get_calibration_file(
    instrument_id: PathId, calibration_id: PathId, db: Db, _: Viewer
) -> Response:
    """The calibration's certificate as it was kept."""
    calibration = calibrations.get_calibration(db, instrument_id, calibration_id)
    return file_response(db, calibration.id)


def file_response(db: Db, calibration_id: int) -> Response:
    kept = calibrations.file_of(db, calibration_id)
    if kept is None:
        raise NotFound("This calibration has no certificate file.")
    # Opened on its own, a kept file may not run or fetch anything.
    headers = {
        "Content-Security-Policy": "default-src 'none'; sandbox",
        "Content-Disposition": f'attachment; filename="calibration-{calibration_id}"'
        f"{EXTENSIONS[kept.media_type]}",
    }
    return Response(kept.data, media_type=kept.media_type, headers=headers)


EXTENSIONS = {
    "application/pdf": ".pdf",
    "image/png": ".png",
    "image/jpeg": ".jpg",
    "application/xml": ".xml",
}
