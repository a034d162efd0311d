"""A flight import in the browser: the form, the upload that starts it, and its page.

The form posts and answers with a 303 redirect to the import's page, so it works without
JavaScript; htmx only adds the live progress bar (it polls the page's progress block).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from fastapi import File, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Technician, Viewer
from app.auth.principal import Principal
from app.body_limits import accepts_upload
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import FormFields, checkbox, discard_changes, errors_by_field
from app.horizon import uploads
from app.horizon.models.cameras import HorizonCamera
from app.horizon.pages import forms
from app.horizon.service import cameras, importer, jobs
from app.pagination import PathId
from app.reductions.horizon import FilmOrientation
from app.routing import api_router
from app.web import render

router = api_router(include_in_schema=False)


def _import_page(
    request: Request,
    db: Db,
    actor: Principal,
    camera_id: int,
    *,
    values: Mapping[str, Any],
    errors: Mapping[str, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    camera = cameras.camera_body(db, camera_id)
    fitted: list[HorizonCamera] = cameras.list_horizon_cameras(db, camera_id)
    return render(
        request,
        "horizon/import.html",
        {
            "camera": camera,
            "cameras": fitted,
            "values": values,
            "errors": errors or {},
            "labels": forms.IMPORT_LABELS,
            "orientations": forms.ORIENTATIONS,
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/cameras/{camera_id}/horizon/import")
def import_form(request: Request, db: Db, actor: Technician, camera_id: PathId) -> HTMLResponse:
    values = {"film_orientation": FilmOrientation.NEGATIVE.value, "point_u_mm": "0.002"}
    return _import_page(request, db, actor, camera_id, values=values)


@router.post("/cameras/{camera_id}/horizon/import")
@accepts_upload(jobs.MAX_FLIGHT_FILE_BYTES)
def start_import(
    request: Request,
    db: Db,
    actor: Technician,
    camera_id: PathId,
    fields: FormFields,
    file: Annotated[UploadFile | None, File()] = None,
) -> Response:
    upload: uploads.Upload | None = None
    try:
        data = forms.import_create(fields)
        if file is None or not file.filename:
            raise InvalidInput.on("file", "required", "choose the flight file to import")
        upload = uploads.spool(file.file, jobs.MAX_FLIGHT_FILE_BYTES)
        job = jobs.create_job(
            db,
            actor,
            camera_id,
            data,
            filename=file.filename,
            size_bytes=upload.size_bytes,
            sha256=upload.sha256,
            allow_duplicate=checkbox(fields, "allow_duplicate"),
        )
    except BaseException as exc:
        if upload is not None:
            upload.discard()
        if not isinstance(exc, InvalidInput | Conflict):
            raise
        discard_changes(db)
        return _import_page(
            request,
            db,
            actor,
            camera_id,
            values=fields,
            errors=errors_by_field(exc),
            status_code=exc.status,
        )
    assert upload is not None
    importer.start_after_commit(db, request.app.state.database, job.id, upload, actor)
    return RedirectResponse(f"/horizon/imports/{job.id}", status_code=303)


@router.get("/horizon/imports/{job_id}")
def import_progress(request: Request, db: Db, actor: Viewer, job_id: PathId) -> HTMLResponse:
    """The import's page; for htmx only its progress block, polled until it finishes."""
    record = jobs.get_job(db, job_id)
    job = jobs.read_job(record)
    camera = cameras.camera_body(db, record.camera_id)
    return render(
        request,
        "horizon/import_job.html",
        {"job": job, "camera": camera, "finished": job.status not in jobs.UNFINISHED},
        principal=actor,
        block="progress",
    )
