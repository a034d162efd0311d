"""The lab's signing keys in the browser (admin): the keys with their state, a new
self-signed key, a key imported from a PKCS#12 file, and retirement. The same use cases as
the `camcal keys` commands, so that a lab never needs a terminal to start issuing."""

from __future__ import annotations

import datetime as dt
from collections.abc import Mapping
from typing import Annotated

from fastapi import File, Form, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Admin
from app.auth.principal import Principal
from app.body_limits import accepts_upload
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import FORM_ERROR, FormFields, discard_changes, errors_by_field
from app.laboratory.service import effective_laboratory
from app.pagination import PathId
from app.routing import api_router
from app.schemas import Text
from app.signing import queries, service
from app.web import render

router = api_router(prefix="/signing-keys", include_in_schema=False)

MAX_P12_BYTES = 256 * 1024


def _page(
    request: Request,
    db: Db,
    actor: Principal,
    *,
    errors: Mapping[str, str] | None = None,
    made: str | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    now = dt.datetime.now(dt.UTC)
    keys = queries.list_keys(db)
    return render(
        request,
        "signing/keys.html",
        {
            "keys": [(k, queries.state_text(k, now)) for k in keys],
            "signing_now": queries.signing_key_at(db, now),
            "lab": effective_laboratory(db, request.app.state.settings),
            "errors": errors or {},
            "made": made,
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("")
def keys_page(request: Request, db: Db, actor: Admin) -> HTMLResponse:
    return _page(request, db, actor)


@router.post("")
def create_key(request: Request, db: Db, actor: Admin, fields: FormFields) -> Response:
    settings = request.app.state.settings
    lab = effective_laboratory(db, settings)
    try:
        years = float(fields.get("valid_years") or "5")
    except ValueError:
        return _page(
            request, db, actor, errors={"valid_years": "Enter a number of years."}, status_code=422
        )
    try:
        key, _ = service.create_key(
            db,
            actor,
            name=fields.get("name", ""),
            organisation=lab.name or "camcal",
            country=lab.country or settings.lab_country,
            key_dir=settings.key_dir,
            valid_days=round(years * service.DAYS_PER_YEAR),
        )
    except (InvalidInput, Conflict) as exc:
        # Rolling back removes a key file already written (app.signing.service).
        discard_changes(db)
        errors = errors_by_field(exc)
        return _page(request, db, actor, errors=errors, status_code=422)
    request.app.state.key_ring.reload()
    return _page(request, db, actor, made=key.name)


@router.post("/import")
@accepts_upload(MAX_P12_BYTES)
def import_key(
    request: Request,
    db: Db,
    actor: Admin,
    file: Annotated[UploadFile, File()],
    passphrase: Annotated[str, Form(max_length=1000)] = "",
    name: Annotated[Text, Form(max_length=100)] = "",
) -> Response:
    data = file.file.read(MAX_P12_BYTES + 1)
    if len(data) > MAX_P12_BYTES:
        return _page(
            request,
            db,
            actor,
            errors={"file": "The file is too large for a PKCS#12 key."},
            status_code=413,
        )
    try:
        key, _ = service.import_key(
            db,
            actor,
            data=data,
            passphrase=passphrase,
            key_dir=request.app.state.settings.key_dir,
            name=name.strip() or None,
        )
    except (InvalidInput, Conflict) as exc:
        # Rolling back removes a key file already written (app.signing.service).
        discard_changes(db)
        errors = errors_by_field(exc)
        return _page(request, db, actor, errors=errors, status_code=422)
    request.app.state.key_ring.reload()
    return _page(request, db, actor, made=key.name)


@router.post("/{key_id}/retire")
def retire_key(
    request: Request, db: Db, actor: Admin, key_id: PathId, fields: FormFields
) -> Response:
    reason = fields.get("reason", "")
    if not reason:
        return _page(
            request, db, actor, errors={FORM_ERROR: "Say why the key is retired."}, status_code=422
        )
    try:
        service.retire_key(db, actor, key_id, reason)
    except Conflict as exc:
        discard_changes(db)
        return _page(request, db, actor, errors={FORM_ERROR: exc.detail}, status_code=409)
    return RedirectResponse("/signing-keys", status_code=303)
