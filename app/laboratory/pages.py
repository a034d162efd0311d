"""The admin's Laboratory page: the identity printed on every certificate."""

from __future__ import annotations

import base64
from collections.abc import Mapping
from typing import Annotated, Any

from fastapi import File, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app.audit.service import trail_of
from app.auth.dependencies import Admin
from app.auth.principal import Principal
from app.deps import Db
from app.errors import InvalidInput
from app.forms import FormFields, checkbox, discard_changes, errors_by_field, validate
from app.laboratory import service
from app.laboratory.models import THE_LABORATORY
from app.laboratory.schemas import SETTINGS_FIELDS, LaboratoryUpdate
from app.routing import api_router
from app.web import render

router = api_router(prefix="/laboratory", include_in_schema=False)


def _values(db: Db) -> dict[str, str]:
    row = service.stored_laboratory(db)
    values = {name: (getattr(row, name) or "") if row else "" for name in SETTINGS_FIELDS}
    values["loopback_confirmed"] = "on" if row and row.loopback_confirmed else ""
    return values


def _page(
    request: Request,
    db: Db,
    actor: Principal,
    *,
    values: Mapping[str, Any],
    errors: Mapping[str, str] | None = None,
    saved: bool = False,
    status_code: int = 200,
) -> HTMLResponse:
    return render(
        request,
        "laboratory/form.html",
        {
            "values": values,
            "errors": errors or {},
            "labels": service.LABELS,
            "lab": service.effective_laboratory(db, request.app.state.settings),
            "saved": saved,
            "max_logo_kb": service.MAX_LOGO_BYTES // 1024,
            "logo_src": _logo_src(db),
            "trail": trail_of(db, "laboratory", THE_LABORATORY),
        },
        principal=actor,
        status_code=status_code,
    )


def _logo_src(db: Db) -> str | None:
    # Shown as an <img> from a data: URI: a browser runs no script of an image, and the
    # logo needs no route of its own.
    logo = service.logo_of(db)
    if logo is None:
        return None
    data, media_type = logo
    return f"data:{media_type};base64,{base64.b64encode(data).decode()}"


@router.get("")
def laboratory_page(request: Request, db: Db, actor: Admin, saved: bool = False) -> HTMLResponse:
    return _page(request, db, actor, values=_values(db), saved=saved)


def _read_logo(upload: UploadFile | None) -> bytes | None:
    if upload is None or not upload.filename:
        return None
    # One byte over the limit is enough to refuse it; the rest is never read.
    data = upload.file.read(service.MAX_LOGO_BYTES + 1)
    if not data:
        raise InvalidInput.on("logo", "empty", "the file is empty")
    return data


@router.post("")
def save_laboratory(
    request: Request,
    db: Db,
    actor: Admin,
    fields: FormFields,
    logo: Annotated[UploadFile | None, File()] = None,
) -> Response:
    posted = {name: fields.get(name, "") for name in SETTINGS_FIELDS}
    try:
        data = validate(
            LaboratoryUpdate,
            {
                **{k: v for k, v in posted.items() if v},
                "loopback_confirmed": checkbox(fields, "loopback_confirmed"),
            },
        )
        service.update_laboratory(db, actor, data)
        new_logo = _read_logo(logo)
        if new_logo is not None:
            service.set_logo(db, actor, new_logo)
        elif checkbox(fields, "remove_logo"):
            service.set_logo(db, actor, None)
    except InvalidInput as exc:
        discard_changes(db)
        values = {**posted, "loopback_confirmed": fields.get("loopback_confirmed", "")}
        return _page(
            request, db, actor, values=values, errors=errors_by_field(exc), status_code=422
        )
    return RedirectResponse("/laboratory?saved=1", status_code=303)
