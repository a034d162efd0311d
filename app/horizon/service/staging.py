"""The staging of flight imports and re-reductions that did not publish: found, and
removed.

An import stages its flight unpublished (app.horizon.service.store) and names it in its job's
row. A job that failed, or whose lease ran out (its worker stopped), leaves staging that
no reader sees; ``sweep`` marks such jobs interrupted and deletes their staging, in short
transactions, so that neither the lapse nor the cleaning holds up other writers. Every
worker process sweeps every few seconds (``Sweeper``), and an import's own failure
discards its staging at once. A re-reduction stages its new result set the same way
(app.horizon.service.reducer), named in its job's row, and is swept alike.
"""

from __future__ import annotations

import datetime as dt
import logging
import threading
from collections.abc import Sequence

from sqlalchemy import select, text, update
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from app.db import Database, utcnow
from app.horizon.models.flights import HorizonExposure, HorizonReduction
from app.horizon.models.imports import HorizonImportJob
from app.horizon.models.reduction_jobs import HorizonReductionJob
from app.horizon.service import jobs, reduction_jobs

log = logging.getLogger(__name__)

# Frames looked up per query when checking a chunk against the ones staged before it.
LOOKUP_BATCH = 500


def staged_frames(db: Session, flight_id: int, frames: Sequence[str]) -> dict[str, int]:
    """Which of ``frames`` the flight has already, and on which line of the file."""
    found: dict[str, int] = {}
    for lo in range(0, len(frames), LOOKUP_BATCH):
        query = select(HorizonExposure.frame_id, HorizonExposure.source_line).where(
            HorizonExposure.flight_id == flight_id,
            HorizonExposure.frame_id.in_(frames[lo : lo + LOOKUP_BATCH]),
        )
        found.update((frame, line) for frame, line in db.execute(query))
    return found


# Rows deleted per transaction when a staged flight is discarded: each transaction stays
# short, so other writers are not held up by the cleaning either.
DISCARD_BATCH = 5000


def discard_staged(database: Database, flight_id: int) -> None:
    """Delete an unpublished flight and everything staged under it, in short
    transactions (the database refuses this for a published flight). Safe to repeat,
    and to resume after an interruption."""
    with database.transaction(write=False) as db:
        reductions = list(
            db.scalars(select(HorizonReduction.id).where(HorizonReduction.flight_id == flight_id))
        )
    for reduction_id in reductions:
        _discard_results(database, reduction_id)
    some_exposures = "SELECT id FROM horizon_exposure WHERE flight_id = :owner ORDER BY id LIMIT :n"
    _delete_batches(
        database,
        [
            "DELETE FROM horizon_reduction_camera WHERE reduction_id IN "
            "(SELECT id FROM horizon_reduction WHERE flight_id = :owner)",
            "DELETE FROM horizon_reduction WHERE flight_id = :owner",
            f"DELETE FROM horizon_point WHERE exposure_id IN ({some_exposures})",
            f"DELETE FROM horizon_exposure WHERE id IN ({some_exposures})",
        ],
        flight_id,
    )
    with database.transaction() as db:
        db.execute(
            text("DELETE FROM horizon_flight WHERE id = :owner AND NOT published"),
            {"owner": flight_id},
        )


def _discard_results(database: Database, reduction_id: int) -> None:
    some_results = "SELECT id FROM horizon_result WHERE reduction_id = :owner ORDER BY id LIMIT :n"
    _delete_batches(
        database,
        [
            f"DELETE FROM horizon_camera_result WHERE result_id IN ({some_results})",
            f"DELETE FROM horizon_result_warning WHERE result_id IN ({some_results})",
            f"DELETE FROM horizon_result WHERE id IN ({some_results})",
        ],
        reduction_id,
    )


def discard_staged_set(database: Database, reduction_id: int) -> None:
    """Delete an unpublished result set of a stored flight and its results, in short
    transactions (the database refuses this for a published set). Safe to repeat."""
    _discard_results(database, reduction_id)
    with database.transaction() as db:
        db.execute(
            text("DELETE FROM horizon_reduction_camera WHERE reduction_id = :owner"),
            {"owner": reduction_id},
        )
        db.execute(
            text("DELETE FROM horizon_reduction WHERE id = :owner AND NOT published"),
            {"owner": reduction_id},
        )


def removal_lease(exposures: int) -> dt.timedelta:
    """How long removing a failed job's staging may take (app.horizon.jobs.write_lease)."""
    return jobs.write_lease(exposures)


def _delete_batches(database: Database, statements: Sequence[str], owner: int) -> None:
    """Run ``statements`` in one transaction, again and again, until the last of them
    deletes nothing."""
    while True:
        with database.transaction() as db:
            deleted = 0
            for statement in statements:
                outcome = db.execute(text(statement), {"owner": owner, "n": DISCARD_BATCH})
                deleted = int(outcome.rowcount)  # type: ignore[attr-defined]
        if deleted == 0:
            return


def discard_for_job(database: Database, job_id: int) -> None:
    """Delete the staging of a job that will not publish, then forget it."""
    with database.transaction(write=False) as db:
        flight_id = db.scalar(
            select(HorizonImportJob.staged_flight_id).where(HorizonImportJob.id == job_id)
        )
    if flight_id is None:
        return
    discard_staged(database, flight_id)
    with database.transaction() as db:
        db.execute(
            update(HorizonImportJob)
            .where(HorizonImportJob.id == job_id)
            .values(staged_flight_id=None)
            .execution_options(synchronize_session=False)
        )


def discard_for_reduction_job(database: Database, job_id: int) -> None:
    """Delete the staged set of a re-reduction that will not publish, then forget it."""
    with database.transaction(write=False) as db:
        reduction_id = db.scalar(
            select(HorizonReductionJob.staged_reduction_id).where(HorizonReductionJob.id == job_id)
        )
    if reduction_id is None:
        return
    discard_staged_set(database, reduction_id)
    with database.transaction() as db:
        db.execute(
            update(HorizonReductionJob)
            .where(HorizonReductionJob.id == job_id)
            .values(staged_reduction_id=None)
            .execution_options(synchronize_session=False)
        )


def _sweep_reductions(database: Database, now: dt.datetime) -> int:
    with database.transaction(write=False) as db:
        lapsed = db.scalar(
            select(HorizonReductionJob.id)
            .where(
                HorizonReductionJob.status.in_(jobs.UNFINISHED),
                HorizonReductionJob.lease_expires_at < now,
            )
            .limit(1)
        )
    if lapsed is not None:
        with database.transaction() as db:
            reduction_jobs.mark_interrupted(db, now)
    with database.transaction(write=False) as db:
        left = list(
            db.scalars(
                select(HorizonReductionJob.id).where(
                    HorizonReductionJob.staged_reduction_id.is_not(None),
                    HorizonReductionJob.status.not_in(jobs.UNFINISHED),
                )
            )
        )
    for job_id in left:
        discard_for_reduction_job(database, job_id)
    return len(left)


def sweep(database: Database) -> int:
    """Mark the jobs whose lease ran out interrupted and remove the staging of every
    finished job that left some; how many jobs were cleaned. Reads first, so that an idle
    sweep never takes the write lock."""
    now = utcnow()
    with database.transaction(write=False) as db:
        lapsed = db.scalar(
            select(HorizonImportJob.id)
            .where(
                HorizonImportJob.status.in_(jobs.UNFINISHED),
                HorizonImportJob.lease_expires_at < now,
            )
            .limit(1)
        )
    if lapsed is not None:
        with database.transaction() as db:
            jobs.mark_interrupted(db, now)
    with database.transaction(write=False) as db:
        left = list(
            db.scalars(
                select(HorizonImportJob.id).where(
                    HorizonImportJob.staged_flight_id.is_not(None),
                    HorizonImportJob.status.not_in(jobs.UNFINISHED),
                )
            )
        )
    for job_id in left:
        discard_for_job(database, job_id)
    return len(left) + _sweep_reductions(database, now)


class Sweeper:
    """Sweeps every ``every_s`` seconds in a thread of this process, until stopped."""

    def __init__(self, database: Database, every_s: float) -> None:
        self.database = database
        self.every_s = every_s
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._run, name="horizon-import-sweeper", daemon=True
        )

    def start(self) -> None:
        if self.every_s > 0:
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def _run(self) -> None:
        while not self._stop.wait(self.every_s):
            try:
                sweep(self.database)
            except SQLAlchemyError:
                log.warning("could not sweep abandoned flight imports", exc_info=True)
