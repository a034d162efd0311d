"""Re-reduction jobs as rows: create (with the checks a request answers at once), lease,
progress, finish, and the staleness rule, as import jobs have (app.horizon.service.jobs).

The worker running a job holds a lease and renews it in every write of a chunk; a job
whose lease ran out lost its worker and is reported, then marked, interrupted: its staged
set was never published, and the sweep removes it (app.horizon.service.staging).
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.db import Database, utcnow
from app.errors import Conflict, NotFound
from app.horizon.models.cameras import HorizonCamera
from app.horizon.models.flights import HorizonReduction
from app.horizon.models.reduction_jobs import HorizonReductionJob
from app.horizon.queries.flights import get_flight
from app.horizon.schemas.flights import ReductionCreate, ReductionJobError, ReductionJobRead
from app.horizon.service import leases
from app.horizon.service.jobs import LEASE, QUEUED_LEASE, UNFINISHED, Status
from app.horizon.service.result_sets import get_result_set

# Where the bar stands: reading the flight's cameras and first chunk is short; then the
# bar moves with the exposures staged up to PUBLISHING.
READING = 0.02
PUBLISHING = 0.99
INTERRUPTED = {
    "field": None,
    "message": "the re-reduction stopped when the server running it went away; no new "
    "result set was stored: reduce the flight again",
}


def set_cameras(db: Session, previous: HorizonReduction | None) -> list[HorizonCamera]:
    """The horizon cameras the flight's sets use, as they are now, in the order the newest
    set used them (the order of the sums; retired cameras too: they took the film). The
    import's set names every camera with columns in the file, so every camera with points."""
    if previous is None:
        return []
    order = [c.horizon_camera_id for c in previous.cameras]
    found = {c.id: c for c in db.scalars(select(HorizonCamera).where(HorizonCamera.id.in_(order)))}
    cameras = [found[i] for i in order if i in found]
    labels = [c.label for c in cameras]
    clash = sorted({label for label in labels if labels.count(label) > 1})
    if clash:
        raise Conflict(
            f"Horizon cameras of this flight now share the label {clash[0]!r}: correct one "
            "of them before reducing the flight again."
        )
    return cameras


def create_job(
    db: Session, actor: Principal, flight_id: int, data: ReductionCreate
) -> HorizonReductionJob:
    """A queued re-reduction of a published flight, audited; refused at once (404, 409)
    when the flight is not there or its cameras now share a label."""
    flight = get_flight(db, flight_id)
    set_cameras(db, get_result_set(db, flight_id, None))
    now = utcnow()
    mark_interrupted(db, now)
    job = HorizonReductionJob(
        flight_id=flight.id,
        requested_by_id=actor.user_id,
        reason=data.reason,
        point_u_mm=data.point_u_mm,
        estimate_dip=data.estimate_dip,
        refraction_k_u=data.refraction_k_u,
        status="queued",
        phase="queued",
        rows_total=flight.exposure_count,
        rows_done=0,
        error_count=0,
        created_at=now,
        lease_expires_at=now + QUEUED_LEASE,
    )
    db.add(job)
    db.flush()
    record_event(
        db,
        actor,
        "create",
        "horizon_reduction_job",
        job.id,
        after={
            "flight_id": flight.id,
            "reason": data.reason,
            "point_u_mm": data.point_u_mm,
            "estimate_dip": data.estimate_dip,
            "refraction_k_u": data.refraction_k_u,
        },
    )
    return job


def get_job(db: Session, job_id: int) -> HorizonReductionJob:
    job = db.get(HorizonReductionJob, job_id)
    if job is None:
        raise NotFound(f"There is no re-reduction with id {job_id}.")
    return job


def list_jobs(db: Session, flight_id: int, limit: int = 5) -> list[HorizonReductionJob]:
    query = (
        select(HorizonReductionJob)
        .where(HorizonReductionJob.flight_id == flight_id)
        .order_by(HorizonReductionJob.id.desc())
        .limit(limit)
    )
    return list(db.scalars(query))


def effective_status(job: HorizonReductionJob, now: dt.datetime) -> Status:
    if job.status in UNFINISHED and job.lease_expires_at < now:
        return "interrupted"
    status: Status = job.status  # type: ignore[assignment]
    return status


def progress_of(job: HorizonReductionJob, status: Status) -> float:
    if status == "succeeded":
        return 1.0
    if job.phase == "writing" and job.rows_total:
        share = min(job.rows_done / job.rows_total, 1.0)
        return READING + share * (PUBLISHING - READING)
    return READING if job.phase == "reading" else 0.0


def read_job(
    job: HorizonReductionJob, sequence: int | None = None, now: dt.datetime | None = None
) -> ReductionJobRead:
    """The job as the API shows it; ``sequence``: its published set's number."""
    status = effective_status(job, now or utcnow())
    errors = job.errors or []
    if status == "interrupted" and not errors:
        errors = [INTERRUPTED]
    return ReductionJobRead(
        id=job.id,
        flight_id=job.flight_id,
        status=status,
        phase="interrupted" if status == "interrupted" else job.phase,
        progress=progress_of(job, status),
        reason=job.reason,
        rows_total=job.rows_total,
        rows_done=job.rows_done,
        error_count=max(job.error_count, len(errors)),
        errors=[ReductionJobError.model_validate(e) for e in errors],
        reduction_id=job.reduction_id,
        set=sequence,
        requested_by_id=job.requested_by_id,
        worker=job.worker,
        created_at=job.created_at,
        started_at=job.started_at,
        heartbeat_at=job.heartbeat_at,
        lease_expires_at=job.lease_expires_at,
        finished_at=job.finished_at,
    )


def set_number(db: Session, job: HorizonReductionJob) -> int | None:
    if job.reduction_id is None:
        return None
    return db.scalar(
        select(HorizonReduction.sequence).where(HorizonReduction.id == job.reduction_id)
    )


def mark_interrupted(db: Session, now: dt.datetime) -> int:
    """Write down what effective_status says of every job whose lease ran out, as
    import jobs are (``leases.mark_lapsed``)."""
    return leases.mark_lapsed(db, HorizonReductionJob, now, INTERRUPTED)


def claim(database: Database, job_id: int) -> bool:
    """Move a queued job to running under this worker's lease; False if it is not queued
    any more (interrupted meanwhile)."""
    return leases.claim(database, HorizonReductionJob, job_id, LEASE)


def take_for_writing(db: Session, job_id: int, **values: Any) -> bool:
    """First thing in each write transaction of a job: lock its row until commit, renew
    its lease (with ``values``: its progress) and check that it is still this worker's.
    Whoever would mark it interrupted waits for the commit."""
    return leases.renew_held(db, HorizonReductionJob, job_id, LEASE, **values)


def renew(database: Database, job_id: int, lease: dt.timedelta = LEASE) -> bool:
    with database.transaction() as db:
        return leases.renew_held(db, HorizonReductionJob, job_id, lease)


def succeed(db: Session, job_id: int, reduction_id: int, exposures: int) -> None:
    leases.finish(
        db,
        HorizonReductionJob,
        job_id,
        "succeeded",
        only_unfinished=False,
        rows_done=exposures,
        reduction_id=reduction_id,
        staged_reduction_id=None,
    )


def fail(database: Database, job_id: int, errors: Sequence[dict[str, Any]]) -> None:
    with database.transaction() as db:
        leases.finish(
            db,
            HorizonReductionJob,
            job_id,
            "failed",
            only_unfinished=True,
            errors=list(errors),
            error_count=len(errors),
        )
