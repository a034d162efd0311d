"""Reducing a stored flight again, in a thread of the worker that accepted the request.

As an import is (app.horizon.service.importer): the stored exposures are read a chunk at a time
with their points, reduced with the batch numerics, and their results staged into an
unpublished result set (app.horizon.service.store), each chunk in a short write transaction of
its own, so that neither memory nor the write lock grows with the flight; the set is
published in one short transaction at the end, whole, with the next number of the
flight. Reading and reducing the next chunks run in a thread of their own while the
database stores this one. A failure removes the staging before it says so; a worker
that stopped leaves it to the sweep (app.horizon.service.staging). The progress lives in the
job's row (app.horizon.service.reduction_jobs), never in this process.
"""

from __future__ import annotations

import logging
import re
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import closing
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sqlalchemy import ClauseElement, event, select, update
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.calculations.horizon_checks import check_finite
from app.db import Database
from app.errors import InvalidInput
from app.horizon.chunks import read_ahead
from app.horizon.models.cameras import HorizonCamera
from app.horizon.models.flights import (
    HorizonExposure,
    HorizonFlight,
    HorizonPoint,
    HorizonReduction,
)
from app.horizon.queries.flights import get_flight
from app.horizon.service import reduction_jobs, staging
from app.horizon.service.cameras import reduction_camera
from app.horizon.service.result_sets import get_result_set
from app.horizon.service.store import FlightDetails, begin_result_set, stage_results
from app.reductions import horizon

log = logging.getLogger(__name__)

# Exposures read, reduced and staged (in one write transaction) at first; then each
# chunk is sized so that its write transaction takes about TARGET_WRITE_S, whatever the
# machine's load: on SQLite every other writer waits for it (the import's 500 rows gave
# other writers a p99 of 65–130 ms), on PostgreSQL nobody does, and fewer, longer
# chunks cost less. A stored exposure writes three rows (its result and each camera's):
# the smallest chunk writes a third of the rows of an import's (500 rows of ten).
CHUNK_EXPOSURES = 1000
MIN_CHUNK_EXPOSURES = 500
MAX_CHUNK_EXPOSURES = 20_000
TARGET_WRITE_S = {"sqlite": 0.06, "postgresql": 0.5}
# As app.horizon.importer.SQLITE_PAUSE_S: let a waiting writer in after each chunk.
SQLITE_PAUSE_S = 0.004


class _Sizer:
    """The size of the next chunk to read, from how long the last writes took."""

    def __init__(self, dialect: str, first: int) -> None:
        self.target_s = TARGET_WRITE_S.get(dialect, 0.1)
        self.exposures = first

    def wrote(self, exposures: int, took_s: float) -> None:
        if exposures < self.exposures // 2:
            return  # the flight's last, short chunk says nothing of the rate
        wanted = exposures * self.target_s / max(took_s, 1e-3)
        # Halfway there each time: one slow write (another process) does not halve it.
        size = (self.exposures + wanted) / 2
        low = min(MIN_CHUNK_EXPOSURES, MAX_CHUNK_EXPOSURES)
        self.exposures = int(min(max(size, low), MAX_CHUNK_EXPOSURES))


class _JobLostError(Exception):
    """The job was marked interrupted meanwhile: its set must not be published."""


class _ReductionError(Exception):
    def __init__(self, errors: list[dict[str, Any]]) -> None:
        super().__init__(errors[0]["message"] if errors else "")
        self.errors = errors


def start_after_commit(db: Session, database: Database, job_id: int, actor: Principal) -> None:
    """Run the job once the request's transaction has committed its row (and never if it
    rolls back): the thread must find its job."""

    def start(_session: Session) -> None:
        threading.Thread(
            target=run_job,
            args=(database, job_id, actor),
            name=f"horizon-reduction-{job_id}",
            daemon=True,
        ).start()

    event.listen(db, "after_commit", start, once=True)


@dataclass(frozen=True)
class Plan:
    """What the job reduces with, read once at its start."""

    flight_id: int
    exposures: int
    altitude_scale: float
    film_orientation: str
    cameras: list[HorizonCamera]
    details: FlightDetails
    refraction_k_u: float | None
    reason: str


def _plan(database: Database, job_id: int) -> Plan:
    with database.transaction(write=False) as db:
        job = reduction_jobs.get_job(db, job_id)
        flight = get_flight(db, job.flight_id)
        previous = get_result_set(db, flight.id, None)
        cameras = reduction_jobs.set_cameras(db, previous)
        for camera in cameras:
            db.expunge(camera)
    point_u_mm = job.point_u_mm
    if point_u_mm is None:
        point_u_mm = previous.point_u_mm if previous is not None else 0.002
    estimate_dip = job.estimate_dip
    if estimate_dip is None:
        estimate_dip = previous.estimate_dip if previous is not None else False
    refraction_k_u = job.refraction_k_u
    if refraction_k_u is None and previous is not None:
        refraction_k_u = previous.refraction_k_u
    details = FlightDetails(
        camera_id=flight.camera_id,
        label=flight.label,
        flown_on=flight.flown_on,
        film_orientation=flight.film_orientation,
        point_u_mm=point_u_mm,
        estimate_dip=estimate_dip,
        source_filename=flight.source_filename,
        source_sha256=flight.source_sha256,
        notes=flight.notes,
        refraction_k_u=refraction_k_u,
    )
    scale = horizon.METRES_PER_FOOT if flight.altitude_unit == "ft" else 1.0
    return Plan(
        flight.id,
        flight.exposure_count,
        scale,
        flight.film_orientation,
        cameras,
        details,
        refraction_k_u,
        job.reason,
    )


def _columns(db: Session, statement: ClauseElement, width: int) -> list[tuple[Any, ...]]:
    """The statement's result as columns, read by the driver itself in the session's
    transaction: building the ORM's row objects for millions of points costs several
    times the read (as app.horizon.service.bulk writes through the driver)."""
    connection = db.connection()
    sql = str(statement.compile(dialect=connection.dialect, compile_kwargs={"literal_binds": True}))
    driver = connection.connection.driver_connection
    assert driver is not None
    cursor = driver.cursor()
    try:
        cursor.execute(sql)
        rows: Sequence[Sequence[Any]] = cursor.fetchall()
    finally:
        cursor.close()
    if not rows:
        return [() for _ in range(width)]
    return list(zip(*rows, strict=True))


def _floats(column: tuple[Any, ...]) -> NDArray[np.float64]:
    """Floats, NULL as NaN (not given)."""
    return np.asarray(column, dtype=np.float64)


@dataclass
class Piece:
    """A chunk of stored exposures (flight order), reduced."""

    exposure_ids: list[int]
    result: horizon.HorizonBatchResult


def read_chunk(
    db: Session, plan: Plan, first: int, last: int
) -> tuple[list[int], horizon.ExposureBatch]:
    """Exposures ``first`` … ``last`` (their sequence) as the import reduced them: arrays
    in flight order, every camera of the set at its column (NaN-padded)."""
    in_chunk = (HorizonExposure.flight_id == plan.flight_id) & HorizonExposure.sequence.between(
        first, last
    )
    exposures = (
        select(
            HorizonExposure.id,
            HorizonExposure.frame_id,
            HorizonExposure.altitude,
            HorizonExposure.heading_deg,
            HorizonExposure.asp_kappa_deg,
            HorizonExposure.altitude_u,
        )
        .where(in_chunk)
        .order_by(HorizonExposure.sequence)
    )
    ids_col, frames, altitude, heading, kappa, altitude_u = _columns(db, exposures, 6)
    n = len(ids_col)
    points = (
        select(
            HorizonPoint.exposure_id,
            HorizonPoint.horizon_camera_id,
            HorizonPoint.point_index,
            HorizonPoint.x_mm,
            HorizonPoint.y_mm,
        )
        .join(HorizonExposure, HorizonExposure.id == HorizonPoint.exposure_id)
        .where(in_chunk)
    )
    exposure_of, camera_of, index_of, x_mm, y_mm = _columns(db, points, 5)
    ids = np.asarray(ids_col, dtype=np.int64)
    order = np.argsort(ids)
    row_of = order[np.searchsorted(ids[order], np.asarray(exposure_of, dtype=np.int64))]
    camera_ids = np.asarray(camera_of, dtype=np.int64)
    index = np.asarray(index_of, dtype=np.int64)
    xy = np.column_stack([np.asarray(x_mm, dtype=np.float64), np.asarray(y_mm, dtype=np.float64)])
    points_mm: dict[str, NDArray[np.float64]] = {}
    for camera in plan.cameras:
        mine = camera_ids == camera.id
        width = int(index[mine].max()) + 1 if mine.any() else 1
        array = np.full((n, width, 2), np.nan)
        array[row_of[mine], index[mine]] = xy[mine]
        points_mm[camera.label] = array
    batch = horizon.ExposureBatch(
        ids=tuple(frames),
        altitude_m=_floats(altitude) * plan.altitude_scale,
        heading_deg=_floats(heading),
        asp_kappa_deg=_floats(kappa),
        points_mm=points_mm,
        altitude_u_m=_floats(altitude_u) * plan.altitude_scale if n else None,
    )
    return [int(i) for i in ids_col], batch


def _located(frames: Sequence[str], errors: Sequence[tuple[str, str]]) -> list[dict[str, Any]]:
    """The reduction's problems, each exposure named by its frame."""

    def frame(match: re.Match[str]) -> str:
        i = int(match[1])
        return f"exposure {frames[i]!r}" if i < len(frames) else match[0]

    return [
        {"field": re.sub(r"^exposures\[(\d+)\]", frame, field), "message": message}
        for field, message in errors
    ]


def reduce_chunk(plan: Plan, ids: list[int], batch: horizon.ExposureBatch) -> Piece:
    frames = [str(f) for f in batch.ids]
    try:
        result = horizon.reduce_batch(
            [reduction_camera(c) for c in plan.cameras],
            batch,
            plan.film_orientation,
            point_u_mm=plan.details.point_u_mm,
            estimate_dip=plan.details.estimate_dip,
            refraction_u=plan.refraction_k_u,
        )
        check_finite(result)
    except horizon.HorizonInputError as exc:
        raise _ReductionError(_located(frames, exc.errors)) from exc
    except InvalidInput as exc:
        raise _ReductionError(_located(frames, [(e.field, e.message) for e in exc.errors])) from exc
    return Piece(ids, result)


def _pieces(database: Database, plan: Plan, sizer: _Sizer) -> Iterator[Piece]:
    first = 1
    while first <= plan.exposures:
        last = first + sizer.exposures - 1
        with database.transaction(write=False) as db:
            ids, batch = read_chunk(db, plan, first, last)
        yield reduce_chunk(plan, ids, batch)
        first = last + 1


@dataclass
class _Staged:
    reduction_id: int
    used: list[tuple[int, str]]
    exposures: int = 0


def run_job(database: Database, job_id: int, actor: Principal) -> None:
    """Reduce the flight of job ``job_id`` again. Never raises: every outcome is in the
    job's row; nothing of a job that fails is left visible."""
    staged: _Staged | None = None
    try:
        if not reduction_jobs.claim(database, job_id):
            return
        plan = _plan(database, job_id)
        if not plan.cameras or plan.exposures == 0:
            raise _ReductionError(
                [{"field": None, "message": "the flight has no exposures or cameras to reduce"}]
            )
        pause_s = SQLITE_PAUSE_S if database.dialect == "sqlite" else 0.0
        sizer = _Sizer(database.dialect, CHUNK_EXPOSURES)
        with closing(read_ahead(_pieces(database, plan, sizer))) as pieces:
            for piece in pieces:
                if staged is None:
                    staged = _begin(database, job_id, actor, plan, piece)
                n = len(piece.exposure_ids)
                began = time.perf_counter()
                with database.transaction() as db:
                    done = staged.exposures + n
                    if not reduction_jobs.take_for_writing(
                        db, job_id, phase="writing", rows_done=done
                    ):
                        raise _JobLostError
                    labels = set(piece.result.per_camera)
                    used = [u for u in staged.used if u[1] in labels]
                    stage_results(db, staged.reduction_id, used, piece.exposure_ids, piece.result)
                sizer.wrote(n, time.perf_counter() - began)
                staged.exposures = done
                if pause_s:
                    time.sleep(pause_s)
        assert staged is not None
        with database.transaction() as db:
            if not reduction_jobs.take_for_writing(db, job_id, phase="publishing"):
                raise _JobLostError
            publish(db, actor, plan, staged.reduction_id)
            reduction_jobs.succeed(db, job_id, staged.reduction_id, staged.exposures)
    except _JobLostError:
        log.info("re-reduction job %s was interrupted meanwhile; no set was published", job_id)
        if staged is not None:
            _discard(database, job_id)
    except _ReductionError as exc:
        _fail(database, job_id, exc.errors, staged)
    except Exception:
        log.exception("re-reduction job %s failed", job_id)
        message = (
            "the re-reduction failed unexpectedly (the server log says why); no new result "
            "set was stored"
        )
        _fail(database, job_id, [{"field": None, "message": message}], staged)


def _begin(database: Database, job_id: int, actor: Principal, plan: Plan, first: Piece) -> _Staged:
    """The unpublished set, named in the job's row in the same transaction, so that
    whoever finds the job abandoned finds its staging too. Numbered minus the job's id
    until published (the flight's numbers are unique, and given at publishing)."""
    with database.transaction() as db:
        if not reduction_jobs.take_for_writing(db, job_id, phase="writing"):
            raise _JobLostError
        reduction_id, used = begin_result_set(
            db,
            actor,
            plan.flight_id,
            -job_id,
            plan.details,
            plan.cameras,
            first.result,
            reason=plan.reason,
        )
        reduction_jobs.take_for_writing(db, job_id, staged_reduction_id=reduction_id)
        return _Staged(reduction_id, used)


def publish(db: Session, actor: Principal, plan: Plan, reduction_id: int) -> HorizonReduction:
    """Give the staged set the flight's next number and make it visible, in one short
    write; audited (who, why, and what it was reduced with). The flight's row is locked
    first (PostgreSQL; SQLite's write lock does it), so two sets published at once take
    two numbers."""
    db.execute(select(HorizonFlight.id).where(HorizonFlight.id == plan.flight_id).with_for_update())
    newest = get_result_set(db, plan.flight_id, None)
    sequence = (newest.sequence if newest is not None else 0) + 1
    db.execute(
        update(HorizonReduction)
        .where(HorizonReduction.id == reduction_id, HorizonReduction.published.is_(False))
        .values(sequence=sequence, published=True)
        .execution_options(synchronize_session=False)
    )
    reduction = db.get(HorizonReduction, reduction_id, populate_existing=True)
    assert reduction is not None and reduction.published
    record_event(
        db,
        actor,
        "reduce",
        "horizon_flight",
        plan.flight_id,
        after={
            "reduction_id": reduction.id,
            "set": sequence,
            "reason": plan.reason,
            "algorithm_version": reduction.algorithm_version,
            "inputs_sha256": reduction.inputs_sha256,
            "cameras": [
                {
                    "horizon_camera_id": c.id,
                    "label": c.label,
                    "revision": c.revision,
                    "mount_calibration_id": c.mount_calibration_id,
                }
                for c in plan.cameras
            ],
        },
    )
    return reduction


def _discard(database: Database, job_id: int) -> None:
    try:
        staging.discard_for_reduction_job(database, job_id)
    except SQLAlchemyError:
        # The sweep (app.horizon.service.staging) finds the staging later and removes it.
        log.exception("could not remove the staging of re-reduction job %s", job_id)


def _fail(
    database: Database, job_id: int, errors: list[dict[str, Any]], staged: _Staged | None
) -> None:
    """Remove what was staged, then say the job failed: a job that reads failed has left
    nothing. The lease is stretched for the removal, which nothing renews."""
    try:
        if staged is not None:
            reduction_jobs.renew(database, job_id, staging.removal_lease(staged.exposures))
            _discard(database, job_id)
        reduction_jobs.fail(database, job_id, errors)
    except SQLAlchemyError:
        log.exception("could not record the failure of re-reduction job %s", job_id)
