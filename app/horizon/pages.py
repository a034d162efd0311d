"""Horizon cameras, flight imports and flights in the browser.

Every form posts and answers with a 303 redirect, so it works without JavaScript; htmx
only adds the live progress bar (it polls the progress block of the import's page).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import File, Query, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from markupsafe import Markup

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Admin, Technician, Viewer
from app.auth.principal import Principal
from app.body_limits import accepts_upload
from app.db import utcnow
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import FormFields, checkbox, discard_changes, errors_by_field, validate
from app.horizon import (
    exposure_views,
    flight_plot,
    flight_series,
    flights,
    forms,
    importer,
    jobs,
    mount_reviews,
    mounts,
    plots,
    reports,
    result_sets,
    service,
    uploads,
)
from app.horizon.models import HorizonCamera
from app.horizon.schemas import HorizonCameraRetire, ReductionCreate
from app.pagination import Offset, PathId
from app.reductions.horizon import FilmOrientation
from app.routing import api_router
from app.schemas import IdentifierText
from app.web import render

router = api_router(include_in_schema=False)

RESULTS_PER_PAGE = 100


def _cameras_context(db: Db, camera_id: int) -> dict[str, Any]:
    camera = service.camera_body(db, camera_id)
    cameras = service.list_horizon_cameras(db, camera_id, include_retired=True)
    calibrations = {c.id: mounts.list_mount_calibrations(db, camera_id, c.id) for c in cameras}
    accepted = mount_reviews.acceptances(db, [k.id for cs in calibrations.values() for k in cs])
    now = utcnow()
    imports = [jobs.read_job(j, now) for j in jobs.list_jobs(db, camera_id, limit=10)]
    return {
        "camera": camera,
        "cameras": cameras,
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
        service.create_horizon_camera(db, actor, camera_id, forms.camera_create(fields))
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
    service.get_horizon_camera(db, camera_id, horizon_camera_id)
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
    camera = service.camera_body(db, camera_id)
    cameras: list[HorizonCamera] = service.list_horizon_cameras(db, camera_id)
    return render(
        request,
        "horizon/import.html",
        {
            "camera": camera,
            "cameras": cameras,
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
    camera = service.camera_body(db, record.camera_id)
    return render(
        request,
        "horizon/import_job.html",
        {"job": job, "camera": camera, "finished": job.status not in jobs.UNFINISHED},
        principal=actor,
        block="progress",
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
    horizon_camera = service.get_horizon_camera(db, camera_id, horizon_camera_id)
    return render(
        request,
        "horizon/camera.html",
        {
            "camera": service.camera_body(db, camera_id),
            "c": horizon_camera,
            "revisions": service.list_revisions(db, camera_id, horizon_camera_id),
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
        service.update_horizon_camera(db, actor, camera_id, horizon_camera_id, data)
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
        service.retire_horizon_camera(db, actor, camera_id, horizon_camera_id, data.reason)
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


@dataclass(frozen=True)
class FlightView:
    """What the flight page was asked to show: the plot's range, cameras and tolerance,
    and the exposures' filter."""

    offset: int = 0
    set_: int | None = None
    first: int | None = None
    last: int | None = None
    cameras: bool = False
    tolerance_deg: float = flight_series.DEFAULT_TILT_TOLERANCE_DEG
    warning: str | None = None
    frame: str | None = None


def flight_page_with(
    request: Request,
    db: Db,
    actor: Principal,
    flight_id: int,
    *,
    view: FlightView | None = None,
    reduced: bool = False,
    reduce_error: str | None = None,
    report_error: str | None = None,
    password_errors: Mapping[int, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    view = view or FlightView()
    flight = flights.get_flight(db, flight_id)
    reduction = result_sets.get_result_set(db, flight_id, view.set_)
    newest = result_sets.newest_sequence(db, flight_id)
    report_list = [reports.read_report(db, r) for r in reports.list_reports(db, flight_id)]
    report_people: set[int | None] = {r.created_by_id for r in report_list}
    report_people |= {r.approved_by_id for r in report_list}
    listing = exposure_views.listing(
        db, flight, reduction, view.offset, RESULTS_PER_PAGE, view.warning, view.frame
    )
    context: dict[str, Any] = {
        "flight": flight,
        "camera": service.camera_body(db, flight.camera_id),
        "reduction": reduction,
        "newest_set": newest,
        "sets": result_sets.list_result_sets(db, flight_id),
        "set_query": ""
        if reduction is None or reduction.sequence == newest
        else f"&set={reduction.sequence}",
        "reduced": reduced,
        "reduce_error": reduce_error,
        "report_error": report_error,
        "password_errors": password_errors or {},
        "view": view,
        "listing": listing,
        "offset": listing.offset,
        "per_page": RESULTS_PER_PAGE,
        "advice": forms.WARNING_ADVICE,
        "rows": listing.rows,
        "reports": report_list,
        "people": mount_reviews.people(db, report_people),
    }
    if reduction is not None:
        s = flights.series(db, reduction)
        series = flight_series.load_series(db, reduction, per_camera=view.cameras)
        context |= {
            "changed_since": result_sets.changed_since(db, reduction),
            "flight_plot": Markup(
                flight_plot.flight_plot_svg(
                    series,
                    view.tolerance_deg,
                    first=view.first,
                    last=view.last,
                    cameras=view.cameras,
                    title=f"{flight.reference}: attitude",
                )
            ),
            "summary": flight_series.summarise(series, view.tolerance_deg),
            "disagreement_plot": Markup(
                plots.disagreement_svg(s.sequence, s.frames, s.disagreement_deg)
            ),
            "disagreement": flights.disagreement(s.disagreement_deg),
            "computed": sum(1 for v in s.roll_deg if v is not None),
            "warning_counts": flights.warning_counts(db, reduction),
            "per_camera": flights.per_camera_summary(db, reduction),
            "uncertainty": flights.uncertainty_summary(db, reduction),
        }
    return render(
        request,
        "horizon/flight.html",
        context,
        principal=actor,
        block="results",
        status_code=status_code,
    )


@router.get("/horizon/flights/{flight_id}")
def flight_page(
    request: Request,
    db: Db,
    actor: Viewer,
    flight_id: PathId,
    offset: Offset = 0,
    set_: Annotated[int | None, Query(alias="set", ge=1)] = None,
    reduced: bool = False,
    first: Annotated[int | None, Query(ge=1)] = None,
    last: Annotated[int | None, Query(ge=1)] = None,
    cameras: bool = False,
    tolerance_deg: Annotated[float, Query(gt=0, le=45)] = flight_series.DEFAULT_TILT_TOLERANCE_DEG,
    warning: Annotated[IdentifierText | None, Query(max_length=40)] = None,
    frame: Annotated[IdentifierText | None, Query(max_length=40)] = None,
) -> HTMLResponse:
    """The flight with one result set: the newest, or set N with ``?set=N``; the plot of
    exposures ``first`` … ``last``, with each camera's own traces with ``cameras``; the
    exposures with one ``warning``, or the page holding ``frame``."""
    view = FlightView(
        offset, set_, first, last, cameras, tolerance_deg, warning or None, frame or None
    )
    return flight_page_with(request, db, actor, flight_id, view=view, reduced=reduced)


@router.post("/horizon/flights/{flight_id}/reductions")
def reduce_flight_again(
    request: Request, db: Db, actor: Technician, flight_id: PathId, fields: FormFields
) -> Response:
    """Reduce the flight again with the cameras and mounts in force now (a new set)."""
    try:
        data = validate(ReductionCreate, {"reason": fields.get("reason", "")})
        computed = result_sets.compute_again(request.app.state.database, flight_id, data)
        result_sets.store_again(db, actor, computed, data.reason)
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        message = (
            "Say why the flight is reduced again."
            if isinstance(exc, InvalidInput) and exc.errors and exc.errors[0].field == "reason"
            else exc.detail
        )
        return flight_page_with(
            request, db, actor, flight_id, reduce_error=message, status_code=422
        )
    return RedirectResponse(f"/horizon/flights/{flight_id}?reduced=1", status_code=303)
