"""Reducing a stored flight again in the browser: the form on the flight's page starts a
job, whose page shows its progress (htmx polls its progress block, as an import's) and,
once published, leads to the new result set."""

from __future__ import annotations

from fastapi import Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app.auth.dependencies import Technician, Viewer
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import FormFields, discard_changes, errors_by_field, filled, validate
from app.horizon.pages.flights import flight_page_with
from app.horizon.queries import flights
from app.horizon.schemas.flights import ReductionCreate
from app.horizon.service import cameras as service
from app.horizon.service import jobs, reducer, reduction_jobs
from app.pagination import PathId
from app.routing import api_router
from app.web import render

router = api_router(include_in_schema=False)


@router.post("/horizon/flights/{flight_id}/reductions")
def reduce_flight_again(
    request: Request, db: Db, actor: Technician, flight_id: PathId, fields: FormFields
) -> Response:
    """Reduce the flight again with the cameras and mounts in force now (a new set), in
    the background: to the job's page."""
    try:
        # A setting left blank is the newest set's, as the API's ReductionCreate has it.
        data = validate(ReductionCreate, filled(fields, ("reason", "point_u_mm", "refraction_k_u")))
        job = reduction_jobs.create_job(db, actor, flight_id, data)
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        errors = errors_by_field(exc)
        if "reason" in errors:
            errors["reason"] = "Say why the flight is reduced again."
        return flight_page_with(
            request,
            db,
            actor,
            flight_id,
            reduce_errors=errors,
            reduce_values=fields,
            status_code=422,
        )
    reducer.start_after_commit(db, request.app.state.database, job.id, actor)
    return RedirectResponse(f"/horizon/reductions/{job.id}", status_code=303)


@router.get("/horizon/reductions/{job_id}")
def reduction_progress(request: Request, db: Db, actor: Viewer, job_id: PathId) -> HTMLResponse:
    """The re-reduction's page; for htmx only its progress block, polled until it ends."""
    record = reduction_jobs.get_job(db, job_id)
    job = reduction_jobs.read_job(record, reduction_jobs.set_number(db, record))
    flight = flights.get_flight(db, record.flight_id)
    return render(
        request,
        "horizon/reduction_job.html",
        {
            "job": job,
            "flight": flight,
            "camera": service.camera_body(db, flight.camera_id),
            "finished": job.status not in jobs.UNFINISHED,
        },
        principal=actor,
        block="progress",
    )
