"""REST routes: the laboratory's settings (read by anyone signed in, set by an admin)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request
from fastapi.responses import Response

from app.auth.dependencies import Admin, Viewer
from app.deps import Db, short_read
from app.errors import InvalidInput, NotFound
from app.laboratory import service
from app.laboratory.schemas import LaboratoryRead, LaboratoryUpdate
from app.openapi import EXTRA_ERRORS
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


@router.get(
    "/logo",
    response_class=Response,
    responses={200: {"content": {"image/png": {}, "image/svg+xml": {}}}},
    # No logo set: a 404, though the path has no id.
    openapi_extra={EXTRA_ERRORS: [404]},
)
@short_read
def get_logo(db: Db, _: Viewer) -> Response:
    """The logo printed on certificates, as uploaded."""
    logo = service.logo_of(db)
    if logo is None:
        raise NotFound("The laboratory has no logo.")
    data, media_type = logo
    # An SVG opened on its own is a document: it may not run or fetch anything.
    headers = {"Content-Security-Policy": "default-src 'none'; style-src 'unsafe-inline'; sandbox"}
    return Response(data, media_type=media_type, headers=headers)


async def logo_body(request: Request) -> bytes:
    """The request body, read no further than one byte past the logo's size limit."""
    data = bytearray()
    async for chunk in request.stream():
        data += chunk
        if len(data) > service.MAX_LOGO_BYTES:
            break
    return bytes(data)


LOGO_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "image/png": {"schema": {"type": "string", "format": "binary"}},
            "image/svg+xml": {"schema": {"type": "string", "format": "binary"}},
        },
    }
}


@router.put("/logo", openapi_extra=LOGO_BODY)
def put_logo(
    request: Request, db: Db, actor: Admin, data: Annotated[bytes, Depends(logo_body)]
) -> LaboratoryRead:
    """Set the logo printed on certificates: the body is the PNG or SVG file itself (at
    most 256 KiB). Its content decides its type; an SVG with scripts, event handlers or
    references to other files is refused."""
    if not data:
        raise InvalidInput.on("body", "empty", "send the PNG or SVG file as the request body")
    service.set_logo(db, actor, data)
    return service.effective_laboratory(db, request.app.state.settings)


@router.delete("/logo")
def delete_logo(request: Request, db: Db, actor: Admin) -> LaboratoryRead:
    """Remove the logo: certificates issued from now on carry none."""
    service.set_logo(db, actor, None)
    return service.effective_laboratory(db, request.app.state.settings)
