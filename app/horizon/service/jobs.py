"""Import jobs as rows: create, lease, progress, finish, and the staleness rule.

Every worker process reads the same row, so progress shows whichever worker a browser's
poll reaches. The worker running a job holds a lease and renews it while it works; a
job whose lease ran out lost its worker (killed, restarted, out of memory) and is
reported, then marked, interrupted: nothing of it was stored (see app.horizon.service.store).
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence
from typing import Any, Literal

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.cameras.models import CameraBody
from app.characters import text_problem
from app.db import Database, utcnow
from app.errors import Conflict, FieldError, InvalidInput, NotFound
from app.horizon.flight_csv import Problem
from app.horizon.models.flights import HorizonFlight
from app.horizon.models.imports import HorizonImportJob
from app.horizon.schemas.imports import ImportCreate, ImportErrorOut, ImportJobRead
from app.horizon.service import leases
from app.horizon.service.cameras import camera_body, list_horizon_cameras

Status = Literal["queued", "running", "succeeded", "failed", "interrupted"]
UNFINISHED = leases.UNFINISHED

# A running worker renews its lease every HEARTBEAT_S; missing three renewals means it
# is gone. A queued job gets longer: its thread starts after the request's commit.
HEARTBEAT_S = 2.0
LEASE = dt.timedelta(seconds=10)
QUEUED_LEASE = dt.timedelta(seconds=30)
# A mount calibration's file is read whole into memory; a flight's is spooled to disk
# and read in chunks, so its limit is only there to bound the disk a stranger can fill.
MAX_FILE_BYTES = 64 * 1024 * 1024
MAX_FLIGHT_FILE_BYTES = 256 * 1024 * 1024

# Where the bar stands at the start of each phase. Reading the first chunk of rows is
# short; then chunks are read, reduced and stored in turn ("writing"), and the bar moves
# with the exposures stored (rows_done) up to PUBLISHING, where the flight is published.
PHASE_START = {
    "queued": 0.0,
    "reading": 0.02,
    "writing": 0.05,
    "succeeded": 1.0,
}
PUBLISHING = 0.99
INTERRUPTED = Problem(
    None,
    None,
    None,
    "the import stopped when the server handling it went away; nothing of the file was "
    "stored: upload it again",
)


def write_lease(exposures: int) -> dt.timedelta:
    """How long removing a failed import's staging may take before its job counts as
    lost (nothing renews the lease meanwhile; writing it renews it all along, LEASE).
    Generous: writing took 0.04 ms (SQLite) and 0.2 ms (PostgreSQL) per exposure of two
    cameras with three points each, and deleting takes a few times that."""
    return dt.timedelta(seconds=30 + exposures / 1000)


def effective_status(job: HorizonImportJob, now: dt.datetime) -> Status:
    if job.status in UNFINISHED and job.lease_expires_at < now:
        return "interrupted"
    status: Status = job.status  # type: ignore[assignment]
    return status


def progress_of(job: HorizonImportJob, status: Status) -> float:
    if status == "succeeded":
        return 1.0
    start = PHASE_START.get(job.phase, 0.0)
    if job.phase == "writing" and job.rows_total:
        share = min(job.rows_done / job.rows_total, 1.0)
        return start + share * (PUBLISHING - start)
    return start


def read_job(job: HorizonImportJob, now: dt.datetime | None = None) -> ImportJobRead:
    status = effective_status(job, now or utcnow())
    errors = job.errors or []
    if status == "interrupted" and not errors:
        errors = [INTERRUPTED.as_dict()]
    return ImportJobRead(
        id=job.id,
        camera_id=job.camera_id,
        status=status,
        phase="interrupted" if status == "interrupted" else job.phase,
        progress=progress_of(job, status),
        filename=job.filename,
        size_bytes=job.size_bytes,
        sha256=job.sha256,
        label=job.label,
        flown_on=job.flown_on,
        film_orientation=job.film_orientation,
        rows_total=job.rows_total,
        rows_done=job.rows_done,
        error_count=max(job.error_count, len(errors)),
        errors=[ImportErrorOut.model_validate(e) for e in errors],
        flight_id=job.flight_id,
        worker=job.worker,
        created_at=job.created_at,
        started_at=job.started_at,
        heartbeat_at=job.heartbeat_at,
        lease_expires_at=job.lease_expires_at,
        finished_at=job.finished_at,
    )


def mark_interrupted(db: Session, now: dt.datetime) -> int:
    """Write down what effective_status already says of every job whose lease ran out
    (``leases.mark_lapsed``: a worker finishing at the same moment either committed
    first or finds its job taken from it and rolls back its flight)."""
    return leases.mark_lapsed(db, HorizonImportJob, now, INTERRUPTED.as_dict())


def create_job(
    db: Session,
    actor: Principal,
    camera_id: int,
    data: ImportCreate,
    *,
    filename: str,
    size_bytes: int,
    sha256: str,
    allow_duplicate: bool = False,
) -> HorizonImportJob:
    """A queued import; a file already imported for this camera (or being imported) is a
    Conflict naming the earlier flight, unless ``allow_duplicate`` says it is intended."""
    camera_body(db, camera_id)
    if not list_horizon_cameras(db, camera_id):
        raise InvalidInput.on(
            "file",
            "horizon_cameras",
            "this camera body has no horizon cameras yet: register them (label, focal "
            "length, mount) before importing a flight",
        )
    if size_bytes == 0:
        raise InvalidInput.on("file", "not_empty", "the file is empty")
    if (refused := text_problem(filename)) is not None:
        raise InvalidInput.on("file", "characters", f"the file's name {refused}")
    if size_bytes > MAX_FLIGHT_FILE_BYTES:
        raise InvalidInput.on("file", "max_size", f"at most {MAX_FLIGHT_FILE_BYTES // 2**20} MB")
    if not allow_duplicate:
        # The camera body's row is locked first, so that two uploads of one file at the
        # same moment queue here and the second sees the first's job (PostgreSQL reads
        # what others committed; SQLite's writers queue already, BEGIN IMMEDIATE).
        db.execute(select(CameraBody.id).where(CameraBody.id == camera_id).with_for_update())
        refuse_duplicate(db, camera_id, sha256)
    now = utcnow()
    mark_interrupted(db, now)
    name = filename[:255] or "flight.csv"
    job = HorizonImportJob(
        camera_id=camera_id,
        requested_by_id=actor.user_id,
        filename=name,
        size_bytes=size_bytes,
        sha256=sha256,
        label=data.label or name.rsplit(".", 1)[0][:100],
        flown_on=data.flown_on,
        film_orientation=data.film_orientation.value,
        point_u_mm=data.point_u_mm,
        estimate_dip=data.estimate_dip,
        refraction_k_u=data.refraction_k_u,
        notes=data.notes,
        status="queued",
        phase="queued",
        created_at=now,
        lease_expires_at=now + QUEUED_LEASE,
    )
    db.add(job)
    db.flush()
    record_event(
        db,
        actor,
        "create",
        "horizon_import_job",
        job.id,
        after={
            "camera_id": camera_id,
            "filename": job.filename,
            "size_bytes": size_bytes,
            "sha256": sha256,
            "flown_on": data.flown_on.isoformat(),
            "film_orientation": job.film_orientation,
        },
    )
    return job


def refuse_duplicate(db: Session, camera_id: int, sha256: str) -> None:
    earlier = db.scalars(
        select(HorizonFlight)
        .where(
            HorizonFlight.camera_id == camera_id,
            HorizonFlight.source_sha256 == sha256,
            HorizonFlight.published,
        )
        .order_by(HorizonFlight.id)
        .limit(1)
    ).first()
    if earlier is not None:
        raise DuplicateFlight(
            f"This file was imported for this camera already, as flight {earlier.reference} "
            f"({earlier.label!r}, flown on {earlier.flown_on.isoformat()}, "
            f"/api/v1/horizon-flights/{earlier.id}). To import it again on purpose, "
            "say so (allow_duplicate=true).",
            flight_id=earlier.id,
        )
    pending = db.scalars(
        select(HorizonImportJob)
        .where(
            HorizonImportJob.camera_id == camera_id,
            HorizonImportJob.sha256 == sha256,
            HorizonImportJob.status.in_(UNFINISHED),
        )
        .limit(1)
    ).first()
    if pending is not None:
        raise DuplicateFlight(
            f"This file is being imported for this camera already (/api/v1/horizon-imports/"
            f"{pending.id}). To import it twice on purpose, say so (allow_duplicate=true).",
            flight_id=None,
        )


class DuplicateFlight(Conflict):
    def __init__(self, detail: str, *, flight_id: int | None) -> None:
        super().__init__(detail, errors=[FieldError("file", "not_imported_before", detail)])
        self.flight_id = flight_id


def get_job(db: Session, job_id: int) -> HorizonImportJob:
    job = db.get(HorizonImportJob, job_id)
    if job is None:
        raise NotFound(f"There is no flight import with id {job_id}.")
    return job


def list_jobs(db: Session, camera_id: int, limit: int = 20) -> list[HorizonImportJob]:
    query = (
        select(HorizonImportJob)
        .where(HorizonImportJob.camera_id == camera_id)
        .order_by(HorizonImportJob.id.desc())
        .limit(limit)
    )
    return list(db.scalars(query))


def _renew(db: Session, job_id: int, lease: dt.timedelta | None, **values: Any) -> bool:
    """Renew the lease of a job this worker still holds; False when it was taken away."""
    return leases.renew_held(db, HorizonImportJob, job_id, lease, **values)


def claim(database: Database, job_id: int) -> bool:
    """Move a queued job to running under this worker's lease; False if it is not queued
    any more (interrupted meanwhile)."""
    return leases.claim(database, HorizonImportJob, job_id, LEASE)


def renew(database: Database, job_id: int, lease: dt.timedelta = LEASE, **values: Any) -> bool:
    with database.transaction() as db:
        return _renew(db, job_id, lease, **values)


def take_for_writing(db: Session, job_id: int) -> bool:
    """First thing in each write transaction of an import: lock the job's row until
    commit, and check that it is still this worker's. Whoever would mark it interrupted
    now waits for the commit, and then finds it finished or its chunk stored (and
    removes the staging)."""
    return _renew(db, job_id, None, phase="writing")


def stage(db: Session, job_id: int, flight_id: int) -> None:
    """Name the unpublished flight the job is writing, in the transaction that made it."""
    _renew(db, job_id, None, staged_flight_id=flight_id)


def succeed(db: Session, job_id: int, flight_id: int, exposures: int) -> None:
    leases.finish(
        db,
        HorizonImportJob,
        job_id,
        "succeeded",
        only_unfinished=False,
        rows_total=exposures,
        rows_done=exposures,
        flight_id=flight_id,
        staged_flight_id=None,
    )


def fail(database: Database, job_id: int, problems: Sequence[Problem], total: int) -> None:
    with database.transaction() as db:
        leases.finish(
            db,
            HorizonImportJob,
            job_id,
            "failed",
            only_unfinished=True,
            errors=[p.as_dict() for p in problems],
            error_count=max(total, len(problems)),
        )
