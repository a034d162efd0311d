"""A camera body's horizon cameras in the browser: the list with their mount
calibrations and imports, one horizon camera with its history, registering, correcting
and retiring one, and solving a mount calibration from a stand file.

Every form posts and answers with a 303 redirect, so it works without JavaScript.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from fastapi import File, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Admin, Technician, Viewer
from app.auth.principal import Principal
from app.body_limits import accepts_upload
from app.db import utcnow
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import FormFields, discard_changes, errors_by_field, validate
from app.horizon.pages import forms
from app.horizon.queries import flights
from app.horizon.schemas.cameras import HorizonCameraRetire
from app.horizon.service import cameras, jobs, mount_reviews, mounts
from app.pagination import PathId
from app.routing import api_router
from app.web import render

router = api_router(include_in_schema=False)


def _cameras_context(db: Db, camera_id: int) -> dict[str, Any]:
    camera = cameras.camera_body(db, camera_id)
    fitted = cameras.list_horizon_cameras(db, camera_id, include_retired=True)
    calibrations = {c.id: mounts.list_mount_calibrations(db, camera_id, c.id) for c in fitted}
    accepted = mount_reviews.acceptances(db, [k.id for cs in calibrations.values() for k in cs])
    now = utcnow()
    imports = [jobs.read_job(j, now) for j in jobs.list_jobs(db, camera_id, limit=10)]
    return {
        "camera": camera,
        "cameras": fitted,
        "calibrations": calibrations,
        "flights": flights.list_flights(db, camera_id, limit=50, offset=0),
        "imports": imports,
        "labels": forms.CAMERA_LABELS,
        "accepted": accepted,
        "people": mount_reviews.people(db, {a.accepted_by_id for a in accepted.values()}),
    }


def cameras_page(
    request: Request,
    db: Db,
    actor: Principal,
    camera_id: int,
    *,
    values: Mapping[str, Any] | None = None,
    errors: Mapping[str, str] | None = None,
    saved: bool = False,
    calibration: Mapping[str, Any] | None = None,
    review_errors: Mapping[int, str] | None = None,
    password_errors: Mapping[int, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    context = _cameras_context(db, camera_id)
    return render(
        request,
        "horizon/cameras.html",
        {
            **context,
            "values": values or {},
            "errors": errors or {},
            "saved": saved,
            "calibration": calibration or {},
            "review_errors": review_errors or {},
            "password_errors": password_errors or {},
            "methods": forms.METHODS,
            "orientations": forms.ORIENTATIONS,
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/cameras/{camera_id}/horizon")
def horizon_cameras(
    request: Request, db: Db, actor: Viewer, camera_id: PathId, saved: bool = False
) -> HTMLResponse:
    return cameras_page(request, db, actor, camera_id, saved=saved)


@router.post("/cameras/{camera_id}/horizon/cameras")
def create_horizon_camera(
    request: Request, db: Db, actor: Technician, camera_id: PathId, fields: FormFields
) -> Response:
    try:
        cameras.create_horizon_camera(db, actor, camera_id, forms.camera_create(fields))
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        errors = errors_by_field(exc, unplaced="label")
        return cameras_page(
            request, db, actor, camera_id, values=fields, errors=errors, status_code=422
        )
    return RedirectResponse(f"/cameras/{camera_id}/horizon?saved=1", status_code=303)


@router.post("/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}/calibrations")
@accepts_upload(jobs.MAX_FILE_BYTES)
def calibrate_mount(
    request: Request,
    db: Db,
    actor: Admin,
    camera_id: PathId,
    horizon_camera_id: PathId,
    fields: FormFields,
    file: Annotated[UploadFile | None, File()] = None,
) -> Response:
    """Solve and store a mount calibration from a file of stand exposures (admin)."""
    cameras.get_horizon_camera(db, camera_id, horizon_camera_id)
    content = file.file.read(jobs.MAX_FILE_BYTES) if file is not None and file.filename else b""
    try:
        data, stand = forms.mount_calibration_create(fields, content)
        try:
            record = mounts.create_mount_calibration(db, actor, camera_id, horizon_camera_id, data)
        except InvalidInput as exc:
            raise forms.calibration_refusal(exc, stand) from exc
    except forms.CalibrationRefusal as refusal:
        discard_changes(db)
        calibration = {
            "camera_id": horizon_camera_id,
            "values": fields,
            "errors": refusal.fields,
            "problems": refusal.problems,
        }
        return cameras_page(request, db, actor, camera_id, calibration=calibration, status_code=422)
    return RedirectResponse(
        f"/cameras/{camera_id}/horizon?saved=1#calibration-{record.id}", status_code=303
    )


def _camera_page(
    request: Request,
    db: Db,
    actor: Principal,
    camera_id: int,
    horizon_camera_id: int,
    *,
    values: Mapping[str, Any] | None = None,
    errors: Mapping[str, str] | None = None,
    retire_errors: Mapping[str, str] | None = None,
    saved: bool = False,
    status_code: int = 200,
) -> HTMLResponse:
    horizon_camera = cameras.get_horizon_camera(db, camera_id, horizon_camera_id)
    return render(
        request,
        "horizon/camera.html",
        {
            "camera": cameras.camera_body(db, camera_id),
            "c": horizon_camera,
            "revisions": cameras.list_revisions(db, camera_id, horizon_camera_id),
            "values": values if values is not None else forms.camera_values(horizon_camera),
            "errors": errors or {},
            "retire_errors": retire_errors or {},
            "labels": forms.CAMERA_LABELS,
            "saved": saved,
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}")
def horizon_camera_page(
    request: Request,
    db: Db,
    actor: Viewer,
    camera_id: PathId,
    horizon_camera_id: PathId,
    saved: bool = False,
) -> HTMLResponse:
    """A horizon camera, its history, and (for technicians) its correction and retirement."""
    return _camera_page(request, db, actor, camera_id, horizon_camera_id, saved=saved)


@router.post("/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}")
def correct_horizon_camera(
    request: Request,
    db: Db,
    actor: Technician,
    camera_id: PathId,
    horizon_camera_id: PathId,
    fields: FormFields,
) -> Response:
    try:
        data = forms.camera_update(fields)
        cameras.update_horizon_camera(db, actor, camera_id, horizon_camera_id, data)
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        errors = errors_by_field(exc, unplaced="label")
        return _camera_page(
            request,
            db,
            actor,
            camera_id,
            horizon_camera_id,
            values=fields,
            errors=errors,
            status_code=422,
        )
    return RedirectResponse(
        f"/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}?saved=1", status_code=303
    )


@router.post("/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}/retire")
def retire_horizon_camera(
    request: Request,
    db: Db,
    actor: Technician,
    camera_id: PathId,
    horizon_camera_id: PathId,
    fields: FormFields,
) -> Response:
    try:
        data = validate(HorizonCameraRetire, {"reason": fields.get("reason", "")})
        cameras.retire_horizon_camera(db, actor, camera_id, horizon_camera_id, data.reason)
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        message = "say why the camera is retired" if isinstance(exc, InvalidInput) else exc.detail
        return _camera_page(
            request,
            db,
            actor,
            camera_id,
            horizon_camera_id,
            retire_errors={"reason": message},
            status_code=422,
        )
    return RedirectResponse(
        f"/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}?saved=1", status_code=303
    )
