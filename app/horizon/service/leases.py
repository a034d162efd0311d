"""The lease a worker holds on a job's row, for both kinds of horizon job (an import, a
re-reduction): claimed when its thread starts, renewed while it works, and lapsed when
its worker went away, which the sweep then writes down as interrupted.

The rows are the truth, not the process: every worker reads the same row, and each
change here is one UPDATE on a condition (queued, running, lapsed), so two workers, or a
worker and the sweep, can never both win.
"""

from __future__ import annotations

import datetime as dt
import os
import socket
from typing import Any

from sqlalchemy import update
from sqlalchemy.orm import Session

from app.db import Database, utcnow
from app.horizon.models.imports import HorizonImportJob
from app.horizon.models.reduction_jobs import HorizonReductionJob

UNFINISHED = ("queued", "running")

JobTable = type[HorizonImportJob] | type[HorizonReductionJob]


def _changed_one(db: Session, statement: Any) -> bool:
    outcome = db.execute(statement.execution_options(synchronize_session=False))
    return int(outcome.rowcount) == 1  # type: ignore[attr-defined]


def claim(database: Database, table: JobTable, job_id: int, lease: dt.timedelta) -> bool:
    """Move a queued job to running under this worker's lease; False if it is not queued
    any more (interrupted meanwhile)."""
    now = utcnow()
    with database.transaction() as db:
        return _changed_one(
            db,
            update(table)
            .where(table.id == job_id, table.status == "queued", table.lease_expires_at >= now)
            .values(
                status="running",
                phase="reading",
                worker=f"{socket.gethostname()}:{os.getpid()}"[:100],
                started_at=now,
                heartbeat_at=now,
                lease_expires_at=now + lease,
            ),
        )


def renew_held(
    db: Session, table: JobTable, job_id: int, lease: dt.timedelta | None, **values: Any
) -> bool:
    """Renew the lease (unless ``lease`` is None) and write ``values`` on a job this worker
    still holds, in the caller's transaction, locking its row until commit; False when
    it was taken away."""
    if lease is not None:
        now = utcnow()
        values.update(heartbeat_at=now, lease_expires_at=now + lease)
    return _changed_one(
        db,
        update(table).where(table.id == job_id, table.status == "running").values(**values),
    )


def finish(
    db: Session, table: JobTable, job_id: int, status: str, *, only_unfinished: bool, **values: Any
) -> None:
    """End a job as ``status`` (its phase too), stamped now, with ``values``; with
    ``only_unfinished``, not one that has already ended (the sweep's interruption stays)."""
    now = utcnow()
    condition = table.id == job_id
    if only_unfinished:
        condition = condition & table.status.in_(UNFINISHED)
    db.execute(
        update(table)
        .where(condition)
        .values(status=status, phase=status, finished_at=now, heartbeat_at=now, **values)
        .execution_options(synchronize_session=False)
    )


def mark_lapsed(db: Session, table: JobTable, now: dt.datetime, error: dict[str, Any]) -> int:
    """Write down what the jobs' effective status already says of every job whose lease
    ran out: interrupted, with ``error``. Atomic (one UPDATE on the lease condition): a
    worker finishing at the same moment either committed first, and its job is no longer
    unfinished, or finds its job taken from it and rolls back."""
    outcome = db.execute(
        update(table)
        .where(table.status.in_(UNFINISHED), table.lease_expires_at < now)
        .values(
            status="interrupted",
            phase="interrupted",
            finished_at=now,
            errors=[error],
            error_count=1,
        )
        .execution_options(synchronize_session=False)
    )
    return int(outcome.rowcount)  # type: ignore[attr-defined]
