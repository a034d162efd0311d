"""REST routes of the horizon records: horizon cameras and their mount calibrations
under a camera body, flight imports, flights and their results (JSON and CSV)."""

from __future__ import annotations

import datetime as dt
from typing import Annotated, Any

from fastapi import File, Form, Query, Request, Response, UploadFile, status

from app.auth.dependencies import Admin, Technician, Viewer
from app.body_limits import accepts_upload
from app.deps import Db
from app.forms import validate
from app.horizon import uploads
from app.horizon.queries import export, flights
from app.horizon.schemas.cameras import (
    HorizonCameraCreate,
    HorizonCameraList,
    HorizonCameraRead,
    HorizonCameraRetire,
    HorizonCameraRevisionList,
    HorizonCameraRevisionRead,
    HorizonCameraUpdate,
    MountCalibrationCreate,
    MountCalibrationList,
    MountCalibrationRead,
)
from app.horizon.schemas.flights import (
    FlightPage,
    FlightRead,
    FlightResultsPage,
    ReductionCreate,
    ReductionJobRead,
    ReductionList,
    ReductionRead,
)
from app.horizon.schemas.imports import ImportCreate, ImportJobRead
from app.horizon.service import (
    cameras,
    importer,
    jobs,
    mount_reviews,
    mounts,
    reducer,
    reduction_jobs,
    result_sets,
)
from app.pagination import Limit, Offset, PathId
from app.reductions.horizon import FilmOrientation
from app.routing import api_router

router = api_router(prefix="/api/v1", tags=["horizon"])

ResultsLimit = Annotated[int, Query(ge=1, le=5000, description="Exposures per page.")]
ResultSet = Annotated[
    int | None,
    Query(alias="set", ge=1, description="The result set (its number); the newest if left out."),
]
CSV_RESPONSE: dict[int | str, dict[str, Any]] = {
    200: {"description": "One row per exposure", "content": {"text/csv": {}}}
}


@router.post("/cameras/{camera_id}/horizon-cameras", status_code=status.HTTP_201_CREATED)
def create_horizon_camera(
    camera_id: PathId, data: HorizonCameraCreate, db: Db, actor: Technician
) -> HorizonCameraRead:
    """Register a horizon camera on a camera body, with its mount as known now."""
    camera = cameras.create_horizon_camera(db, actor, camera_id, data)
    return cameras.read_horizon_camera(camera)


@router.get("/cameras/{camera_id}/horizon-cameras")
def list_horizon_cameras(camera_id: PathId, db: Db, _: Viewer) -> HorizonCameraList:
    listed = cameras.list_horizon_cameras(db, camera_id, include_retired=True)
    return HorizonCameraList(items=[cameras.read_horizon_camera(c) for c in listed])


@router.get("/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}")
def get_horizon_camera(
    camera_id: PathId, horizon_camera_id: PathId, db: Db, _: Viewer
) -> HorizonCameraRead:
    return cameras.read_horizon_camera(cameras.get_horizon_camera(db, camera_id, horizon_camera_id))


@router.patch("/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}")
def update_horizon_camera(
    camera_id: PathId,
    horizon_camera_id: PathId,
    data: HorizonCameraUpdate,
    db: Db,
    actor: Technician,
) -> HorizonCameraRead:
    """Correct a horizon camera (the fields given), with the reason why: a new revision,
    the old ones kept. Flights keep the values they were reduced with; reduce a flight
    again to use the correction. ``retired: true`` retires the camera."""
    camera = cameras.update_horizon_camera(db, actor, camera_id, horizon_camera_id, data)
    return cameras.read_horizon_camera(camera)


@router.post("/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}/retire")
def retire_horizon_camera(
    camera_id: PathId,
    horizon_camera_id: PathId,
    data: HorizonCameraRetire,
    db: Db,
    actor: Technician,
) -> HorizonCameraRead:
    """Take a horizon camera out of service: offered for no new import, its label free
    for a new camera; the flights that used it keep it."""
    camera = cameras.retire_horizon_camera(db, actor, camera_id, horizon_camera_id, data.reason)
    return cameras.read_horizon_camera(camera)


@router.get("/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}/revisions")
def list_horizon_camera_revisions(
    camera_id: PathId, horizon_camera_id: PathId, db: Db, _: Viewer
) -> HorizonCameraRevisionList:
    """Every state the camera has had, newest first, with who changed it and why."""
    revisions = cameras.list_revisions(db, camera_id, horizon_camera_id)
    return HorizonCameraRevisionList(
        items=[HorizonCameraRevisionRead.model_validate(r) for r in revisions]
    )


@router.post(
    "/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}/mount-calibrations",
    status_code=status.HTTP_201_CREATED,
)
@accepts_upload(jobs.MAX_FILE_BYTES)
def create_mount_calibration(
    camera_id: PathId,
    horizon_camera_id: PathId,
    data: MountCalibrationCreate,
    db: Db,
    actor: Admin,
) -> MountCalibrationRead:
    """Solve the mount from exposures of known vertical. It becomes the camera's mount
    when a second person accepts it (…/mount-calibrations/{id}/accept).

    Admin only: like an instrument's calibration, a mount feeds every later reduction.
    """
    camera = cameras.get_horizon_camera(db, camera_id, horizon_camera_id)
    record = mounts.create_mount_calibration(db, actor, camera_id, horizon_camera_id, data)
    return mounts.read_mount_calibration(record, camera.mount_calibration_id)


@router.get("/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}/mount-calibrations")
def list_mount_calibrations(
    camera_id: PathId, horizon_camera_id: PathId, db: Db, _: Viewer
) -> MountCalibrationList:
    camera = cameras.get_horizon_camera(db, camera_id, horizon_camera_id)
    records = mounts.list_mount_calibrations(db, camera_id, horizon_camera_id)
    accepted = mount_reviews.acceptances(db, [r.id for r in records])
    return MountCalibrationList(
        items=[
            mounts.read_mount_calibration(r, camera.mount_calibration_id, accepted.get(r.id))
            for r in records
        ]
    )


@router.get(
    "/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}/mount-calibrations/{calibration_id}"
)
def get_mount_calibration(
    camera_id: PathId, horizon_camera_id: PathId, calibration_id: PathId, db: Db, _: Viewer
) -> MountCalibrationRead:
    camera = cameras.get_horizon_camera(db, camera_id, horizon_camera_id)
    record = mounts.get_mount_calibration(db, camera_id, horizon_camera_id, calibration_id)
    acceptance = mount_reviews.acceptance_of(db, record.id)
    return mounts.read_mount_calibration(record, camera.mount_calibration_id, acceptance)


@router.post("/cameras/{camera_id}/horizon-flights", status_code=status.HTTP_202_ACCEPTED)
@accepts_upload(jobs.MAX_FLIGHT_FILE_BYTES)
def import_flight(
    camera_id: PathId,
    request: Request,
    response: Response,
    db: Db,
    actor: Technician,
    file: Annotated[UploadFile, File(description="The flight file (docs/horizon-import.md).")],
    flown_on: Annotated[dt.date, Form()],
    label: Annotated[str, Form(max_length=100)] = "",
    film_orientation: Annotated[FilmOrientation, Form()] = FilmOrientation.NEGATIVE,
    point_u_mm: Annotated[float, Form(gt=0.0, lt=1.0)] = 0.002,
    estimate_dip: Annotated[bool, Form()] = False,
    refraction_k_u: Annotated[float | None, Form(ge=0.0, lt=1.0)] = None,
    notes: Annotated[str, Form(max_length=10_000)] = "",
    allow_duplicate: Annotated[
        bool,
        Query(description="Import a file already imported for this camera, on purpose."),
    ] = False,
) -> ImportJobRead:
    """Import a flight from a CSV file. The import runs in the background: follow the
    job at the Location given (status, progress, and every bad row by line and column).
    The flight is stored whole, with its results, or not at all. A file already imported
    for this camera (the same SHA-256) is refused with 409 naming the earlier flight,
    unless ``allow_duplicate=true``."""
    data = validate(
        ImportCreate,
        {
            "flown_on": flown_on,
            "label": label,
            "film_orientation": film_orientation,
            "point_u_mm": point_u_mm,
            "estimate_dip": estimate_dip,
            "refraction_k_u": refraction_k_u,
            "notes": notes,
        },
    )
    upload = uploads.spool(file.file, jobs.MAX_FLIGHT_FILE_BYTES)
    try:
        job = jobs.create_job(
            db,
            actor,
            camera_id,
            data,
            filename=file.filename or "",
            size_bytes=upload.size_bytes,
            sha256=upload.sha256,
            allow_duplicate=allow_duplicate,
        )
    except BaseException:
        upload.discard()
        raise
    importer.start_after_commit(db, request.app.state.database, job.id, upload, actor)
    response.headers["Location"] = f"/api/v1/horizon-imports/{job.id}"
    return jobs.read_job(job)


@router.get("/horizon-imports/{job_id}")
def get_import(job_id: PathId, db: Db, _: Viewer) -> ImportJobRead:
    """An import's state: queued, running (with its progress), succeeded (with the
    flight), failed (with every problem by line and column) or interrupted."""
    return jobs.read_job(jobs.get_job(db, job_id))


@router.get("/cameras/{camera_id}/horizon-flights")
def list_flights(
    camera_id: PathId, db: Db, _: Viewer, limit: Limit = 50, offset: Offset = 0
) -> FlightPage:
    rows = flights.list_flights(db, camera_id, limit=limit + 1, offset=offset)
    newest = flights.latest_reductions(db, [f.id for f in rows[:limit]])
    return FlightPage.of(rows, limit, offset, lambda f: flights.read_flight(f, newest.get(f.id)))


@router.get("/horizon-flights/{flight_id}")
def get_flight(flight_id: PathId, db: Db, _: Viewer) -> FlightRead:
    flight = flights.get_flight(db, flight_id)
    return flights.read_flight(flight, flights.latest_reduction(db, flight_id))


@router.post("/horizon-flights/{flight_id}/reductions", status_code=status.HTTP_202_ACCEPTED)
def reduce_flight_again(
    flight_id: PathId,
    data: ReductionCreate,
    request: Request,
    response: Response,
    db: Db,
    actor: Technician,
) -> ReductionJobRead:
    """Reduce a stored flight again: a new result set from its stored exposures with the
    horizon cameras (current revisions), mounts (current calibrations) and the dip
    settings in force now; the earlier sets stay and remain selectable (…/results?set=N).
    It runs in the background: follow the job at the Location given (status, progress);
    once it has succeeded the new set is the flight's newest (``reduction_id``, ``set``).
    Stored whole or not at all; a flight whose cameras now share a label is refused at
    once (409)."""
    job = reduction_jobs.create_job(db, actor, flight_id, data)
    reducer.start_after_commit(db, request.app.state.database, job.id, actor)
    response.headers["Location"] = f"/api/v1/horizon-reductions/{job.id}"
    return reduction_jobs.read_job(job)


@router.get("/horizon-reductions/{job_id}")
def get_reduction_job(job_id: PathId, db: Db, _: Viewer) -> ReductionJobRead:
    """A re-reduction's state: queued, running (with its progress), succeeded (with the
    new set), failed (with what stopped it; nothing stored) or interrupted."""
    job = reduction_jobs.get_job(db, job_id)
    return reduction_jobs.read_job(job, reduction_jobs.set_number(db, job))


@router.get("/horizon-flights/{flight_id}/reductions")
def list_flight_reductions(flight_id: PathId, db: Db, _: Viewer) -> ReductionList:
    """The flight's result sets, newest first, each with what it was reduced with."""
    sets = result_sets.list_result_sets(db, flight_id)
    return ReductionList(items=[ReductionRead.model_validate(r) for r in sets])


@router.get("/horizon-flights/{flight_id}/results")
def flight_results(
    flight_id: PathId,
    db: Db,
    _: Viewer,
    limit: ResultsLimit = 500,
    offset: Offset = 0,
    set_: ResultSet = None,
) -> FlightResultsPage:
    """The exposures in flight order, each with its points and its result (of the newest
    result set, or of set N with ``?set=N``), in the stateless reduction's shape."""
    flight = flights.get_flight(db, flight_id)
    reduction = result_sets.get_result_set(db, flight_id, set_)
    items = flights.exposures(db, flight, reduction, offset + 1, offset + limit)
    return FlightResultsPage.model_validate(
        {
            "flight_id": flight.id,
            "reduction_id": None if reduction is None else reduction.id,
            "set": None if reduction is None else reduction.sequence,
            "newest_set": result_sets.newest_sequence(db, flight_id),
            "changed_since": [] if reduction is None else result_sets.changed_since(db, reduction),
            "algorithm_version": None if reduction is None else reduction.algorithm_version,
            "items": items,
            "limit": limit,
            "offset": offset,
            "next_offset": offset + limit if offset + limit < flight.exposure_count else None,
        }
    )


@router.get(
    "/horizon-flights/{flight_id}/results.csv", response_class=Response, responses=CSV_RESPONSE
)
def flight_results_csv(flight_id: PathId, db: Db, _: Viewer, set_: ResultSet = None) -> Response:
    flight = flights.get_flight(db, flight_id)
    reduction = result_sets.get_result_set(db, flight_id, set_)
    suffix = "" if reduction is None else f"-set{reduction.sequence}"
    return Response(
        export.results_csv(db, flight, reduction),
        media_type="text/csv; charset=utf-8",
        headers={
            "Content-Disposition": f'attachment; filename="{flight.reference}{suffix}-results.csv"'
        },
    )
