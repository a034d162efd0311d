"""Running a flight import in a thread of the worker that accepted the upload.

Parsing, checking and reducing happen outside any write transaction, so a long file
never holds the database's write lock; the flight, its exposures and results are then
written in one transaction (app.horizon.store), so that it is whole or absent. The
progress lives in the job's row (app.horizon.jobs), never in this process.
"""

from __future__ import annotations

import logging
import threading
import time

from sqlalchemy import event
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.calculations.horizon_service import check_finite
from app.db import Database
from app.errors import InvalidInput
from app.horizon import jobs
from app.horizon.flight_csv import FlightFile, FlightFileError, Problem, count_rows, parse_flight
from app.horizon.models import HorizonCamera, HorizonImportJob
from app.horizon.service import list_horizon_cameras, reduction_camera
from app.horizon.store import FlightDetails, store_flight
from app.reductions import horizon

log = logging.getLogger(__name__)

# How often the progress is written: often enough for a smooth bar, rarely enough that
# the small write transactions do not crowd other writers.
PROGRESS_S = 0.5


class _JobLostError(Exception):
    """The job was marked interrupted meanwhile: its result must not be stored."""


class _Ticker:
    """Writes the job's progress and renews its lease from a thread of its own, so that
    the parse loop never waits on the database."""

    def __init__(self, database: Database, job_id: int, rows_total: int) -> None:
        self.database = database
        self.job_id = job_id
        self.rows_total = rows_total
        self.rows_done = 0
        self.phase = "reading"
        self.lost = False
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._run, name=f"horizon-import-{job_id}-lease", daemon=True
        )

    def __enter__(self) -> _Ticker:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def rows(self, done: int) -> None:
        self.rows_done = done

    def _run(self) -> None:
        written: tuple[str, int] | None = None
        renewed = 0.0
        while not self._stop.wait(PROGRESS_S):
            state = (self.phase, self.rows_done)
            if state == written and time.monotonic() - renewed < jobs.HEARTBEAT_S:
                continue
            try:
                held = jobs.renew(
                    self.database,
                    self.job_id,
                    phase=state[0],
                    rows_done=state[1],
                    rows_total=self.rows_total,
                )
            except SQLAlchemyError:
                # The database is away: if it stays away the lease runs out, as it should.
                log.warning("could not renew the lease of import job %s", self.job_id)
                continue
            if not held:
                self.lost = True
                return
            written, renewed = state, time.monotonic()


def start_after_commit(
    db: Session, database: Database, job_id: int, content: bytes, actor: Principal
) -> None:
    """Run the job once the request's transaction has committed its row (and never if it
    rolls back): the thread must find the job it is given."""

    def start(_session: Session) -> None:
        threading.Thread(
            target=run_job,
            args=(database, job_id, content, actor),
            name=f"horizon-import-{job_id}",
            daemon=True,
        ).start()

    event.listen(db, "after_commit", start, once=True)


def _load(database: Database, job_id: int) -> tuple[HorizonImportJob, list[HorizonCamera]]:
    with database.transaction(write=False) as db:
        job = jobs.get_job(db, job_id)
        return job, list_horizon_cameras(db, job.camera_id)


def run_job(database: Database, job_id: int, content: bytes, actor: Principal) -> None:
    """Import ``content`` as job ``job_id``. Never raises: every outcome is in the row."""
    parsed: FlightFile | None = None
    try:
        if not jobs.claim(database, job_id):
            return
        job, cameras = _load(database, job_id)
        with _Ticker(database, job_id, count_rows(content)) as ticker:
            parsed = parse_flight(content, [c.label for c in cameras], progress=ticker.rows)
            ticker.rows_total = ticker.rows_done = len(parsed)
            ticker.phase = "reducing"
            used = [c for c in cameras if c.label in parsed.points_mm]
            result = horizon.reduce_batch(
                [reduction_camera(c) for c in used],
                parsed.batch(),
                job.film_orientation,
                point_u_mm=job.point_u_mm,
                estimate_dip=job.estimate_dip,
            )
            check_finite(result)
        if ticker.lost or not jobs.renew(
            database, job_id, jobs.write_lease(len(parsed)), phase="writing"
        ):
            return
        details = FlightDetails(
            camera_id=job.camera_id,
            label=job.label,
            flown_on=job.flown_on,
            film_orientation=job.film_orientation,
            point_u_mm=job.point_u_mm,
            estimate_dip=job.estimate_dip,
            source_filename=job.filename,
            source_sha256=job.sha256,
            notes=job.notes,
        )
        with database.transaction() as db:
            if not jobs.take_for_writing(db, job_id):
                raise _JobLostError
            flight = store_flight(db, actor, details, parsed, used, result)
            jobs.succeed(db, job_id, flight.id, len(parsed))
    except _JobLostError:
        log.info("import job %s was interrupted meanwhile; its flight was not stored", job_id)
    except FlightFileError as exc:
        _fail(database, job_id, exc.problems, exc.total)
    except horizon.HorizonInputError as exc:
        assert parsed is not None
        problems = [parsed.locate(field, message) for field, message in exc.errors]
        _fail(database, job_id, problems, len(problems))
    except InvalidInput as exc:
        assert parsed is not None
        problems = [parsed.locate(e.field, e.message) for e in exc.errors]
        _fail(database, job_id, problems, len(problems))
    except Exception:
        log.exception("import job %s failed", job_id)
        problem = Problem(
            None,
            None,
            None,
            "the import failed unexpectedly (the server log says why); "
            "nothing of the file was stored",
        )
        _fail(database, job_id, [problem], 1)


def _fail(
    database: Database, job_id: int, problems: tuple[Problem, ...] | list[Problem], total: int
) -> None:
    try:
        jobs.fail(database, job_id, problems, total)
    except SQLAlchemyError:
        # Its lease will run out, and the job will read as interrupted.
        log.exception("could not record the failure of import job %s", job_id)
