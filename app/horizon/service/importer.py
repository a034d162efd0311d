"""Running a flight import in a thread of the worker that accepted the upload.

The file is spooled to disk as it is received, then read in chunks of rows: each chunk is
parsed, checked, reduced and staged (app.horizon.service.store) in a short transaction of its
own, so neither the memory nor the write lock grows with the file. The flight is
published in one short transaction at the end, whole; a file with a problem anywhere is
read to its end for every problem, and its staging discarded. The progress lives in the
job's row (app.horizon.service.jobs), never in this process.
"""

from __future__ import annotations

import io
import logging
import threading
import time
from collections.abc import Iterator
from contextlib import closing, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from sqlalchemy import event, text
from sqlalchemy.exc import IntegrityError, SQLAlchemyError
from sqlalchemy.orm import Session, SessionTransaction

from app.auth.principal import Principal
from app.calculations.horizon_checks import check_finite
from app.db import Database
from app.errors import InvalidInput
from app.horizon.chunks import Chunk, chunks, read_ahead
from app.horizon.flight_csv import (
    FRAME,
    MAX_PROBLEMS,
    FlightFile,
    FlightFileError,
    Problem,
    parse_flight,
)
from app.horizon.models.cameras import HorizonCamera
from app.horizon.models.imports import HorizonImportJob
from app.horizon.service import jobs, staging
from app.horizon.service.cameras import list_horizon_cameras, reduction_camera
from app.horizon.service.store import FlightDetails, Staging, begin_staging, publish, stage_chunk
from app.horizon.uploads import Upload, count_lines
from app.reductions import horizon

log = logging.getLogger(__name__)

# How often the progress is written: often enough for a smooth bar, rarely enough that
# the small write transactions do not crowd other writers.
PROGRESS_S = 0.5
# Rows parsed, reduced and staged (in one write transaction) at a time: bounds the
# import's memory and how long another writer waits for the lock. On SQLite, with a
# busy two-core machine, another writer's p99 wait was 311 ms with 1000 rows and 160 ms
# with 500 (bench/import_benchmark.py).
CHUNK_ROWS = 500
# PostgreSQL locks rows, not the database: a longer chunk holds up no other writer, and
# fewer statements and commits do the same work.
CHUNK_ROWS_POSTGRESQL = 2000
# SQLite has one write lock, and the import would take it again the moment it let go,
# before a writer polling for it (every 2 ms at most, app.sqlite_write_lock) noticed: it
# lets go for this long after each chunk. PostgreSQL locks rows; it needs no pause.
SQLITE_PAUSE_S = 0.004


class _JobLostError(Exception):
    """The job was marked interrupted meanwhile: its result must not be stored."""


class _Ticker:
    """Writes the job's progress and renews its lease from a thread of its own, so that
    the import never waits on the database for it."""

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
                    rows_total=max(self.rows_total, state[1]),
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
    db: Session, database: Database, job_id: int, upload: Upload, actor: Principal
) -> None:
    """Run the job once the request's transaction has committed its row (and never if it
    rolls back, when the spooled file is removed): the thread must find its job."""
    started = ended = False

    def start(_session: Session) -> None:
        nonlocal started
        started = True
        threading.Thread(
            target=_run_and_discard,
            args=(database, job_id, upload, actor),
            name=f"horizon-import-{job_id}",
            daemon=True,
        ).start()

    def end(_session: Session, transaction: SessionTransaction) -> None:
        # Savepoints end too; only the request's own transaction decides. A listener
        # cannot remove itself while the event runs, so it stays, and does nothing.
        nonlocal ended
        if transaction.parent is None and not ended:
            ended = True
            if not started:
                upload.discard()

    event.listen(db, "after_commit", start, once=True)
    event.listen(db, "after_transaction_end", end)


def _run_and_discard(database: Database, job_id: int, upload: Upload, actor: Principal) -> None:
    try:
        run_job(database, job_id, upload.path, actor)
    finally:
        upload.discard()


def _load(database: Database, job_id: int) -> tuple[HorizonImportJob, list[HorizonCamera]]:
    with database.transaction(write=False) as db:
        job = jobs.get_job(db, job_id)
        return job, list_horizon_cameras(db, job.camera_id)


@contextmanager
def _opened(source: bytes | Path) -> Iterator[BinaryIO]:
    if isinstance(source, bytes):
        yield io.BytesIO(source)
        return
    with source.open("rb") as stream:
        yield stream


class _Problems:
    """Every problem of the file, the first MAX_PROBLEMS kept."""

    def __init__(self) -> None:
        self.kept: list[Problem] = []
        self.total = 0
        # A problem of the header or of the file as a whole: every chunk would repeat it.
        self.whole_file = False

    def add(
        self,
        problems: list[Problem] | tuple[Problem, ...],
        total: int,
        header_line: int | None = None,
    ) -> None:
        self.kept += problems[: MAX_PROBLEMS - len(self.kept)]
        self.total += max(total, len(problems))
        self.whole_file |= any(p.line is None or p.line == header_line for p in problems)

    def merge(self, other: _Problems) -> None:
        self.add(other.kept, other.total)
        self.whole_file |= other.whole_file


def _details(job: HorizonImportJob) -> FlightDetails:
    return FlightDetails(
        camera_id=job.camera_id,
        label=job.label,
        flown_on=job.flown_on,
        film_orientation=job.film_orientation,
        point_u_mm=job.point_u_mm,
        estimate_dip=job.estimate_dip,
        source_filename=job.filename,
        source_sha256=job.sha256,
        notes=job.notes,
        refraction_k_u=job.refraction_k_u,
    )


def run_job(database: Database, job_id: int, source: bytes | Path, actor: Principal) -> None:
    """Import ``source`` (the file, or its bytes) as job ``job_id``. Never raises: every
    outcome is in the job's row; nothing of a file that fails stays stored."""
    staged: Staging | None = None
    try:
        if not jobs.claim(database, job_id):
            return
        job, cameras = _load(database, job_id)
        total = count_lines(source) if isinstance(source, Path) else source.count(b"\n") - 1
        problems = _Problems()
        sqlite = database.dialect == "sqlite"
        pause_s = SQLITE_PAUSE_S if sqlite else 0.0
        rows = CHUNK_ROWS if sqlite else CHUNK_ROWS_POSTGRESQL
        with (
            _Ticker(database, job_id, max(total, 0)) as ticker,
            _opened(source) as stream,
            closing(read_ahead(_prepared(chunks(stream, rows), cameras, job))) as prepared,
        ):
            for ready in prepared:
                problems.merge(ready.problems)
                if problems.total or ready.parsed is None or ready.result is None:
                    continue
                parsed, used, result = ready.parsed, ready.used, ready.result
                if staged is None:
                    staged = _begin(database, job_id, actor, job, parsed, used, result)
                    ticker.phase = "writing"
                try:
                    with database.transaction() as db:
                        if not jobs.take_for_writing(db, job_id):
                            raise _JobLostError
                        if not sqlite:
                            _no_flush_wait(db)
                        stage_chunk(db, staged, parsed, used, result)
                except IntegrityError:
                    # The flight's unique frames: a frame an earlier chunk had (the
                    # parser sees one chunk only). Looked up only then, to say where.
                    _check_duplicates(database, staged, parsed, problems)
                    if not problems.total:
                        raise
                    continue
                ticker.rows_done = staged.exposures
                if pause_s:
                    time.sleep(pause_s)
            if problems.total:
                raise FlightFileError(problems.kept, problems.total)
            if ticker.lost:
                raise _JobLostError
        assert staged is not None
        with database.transaction() as db:
            if not jobs.take_for_writing(db, job_id):
                raise _JobLostError
            flight = publish(db, actor, staged)
            jobs.succeed(db, job_id, flight.id, staged.exposures)
    except _JobLostError:
        log.info("import job %s was interrupted meanwhile; its flight was not stored", job_id)
        if staged is not None:
            _discard(database, job_id)
    except FlightFileError as exc:
        _fail(database, job_id, exc.problems, exc.total, staged)
    except Exception:
        log.exception("import job %s failed", job_id)
        problem = Problem(
            None,
            None,
            None,
            "the import failed unexpectedly (the server log says why); "
            "nothing of the file was stored",
        )
        _fail(database, job_id, [problem], 1, staged)


def _no_flush_wait(db: Session) -> None:
    """PostgreSQL commits this chunk without waiting for its log to reach the disk. A
    crash may lose it, as it may lose an unfinished import: the flight is unpublished, and
    its staging is swept. The publish waits as every commit does, and the log is written
    in order, so a published flight has every chunk before it on disk."""
    db.execute(text("SET LOCAL synchronous_commit TO OFF"))


def _discard(database: Database, job_id: int) -> None:
    try:
        staging.discard_for_job(database, job_id)
    except SQLAlchemyError:
        # The sweep (app.horizon.service.staging) finds the staging later and removes it.
        log.exception("could not remove the staging of import job %s", job_id)


@dataclass
class _Prepared:
    """A chunk read, checked and reduced, or the problems that stopped it."""

    parsed: FlightFile | None
    used: list[HorizonCamera]
    result: horizon.HorizonBatchResult | None
    problems: _Problems


def _prepared(
    pieces: Iterator[Chunk], cameras: list[HorizonCamera], job: HorizonImportJob
) -> Iterator[_Prepared]:
    """Each chunk parsed and reduced; once one has a problem, the rest are only parsed
    (for every problem of the file), and a problem of the whole file ends it."""
    failed = False
    for chunk in pieces:
        problems = _Problems()
        parsed = _parse(chunk, cameras, problems)
        used = [c for c in cameras if parsed is not None and c.label in parsed.points_mm]
        result = None
        if parsed is not None and not failed:
            result = _reduce(parsed, used, job, problems)
        failed |= problems.total > 0
        yield _Prepared(parsed, used, result, problems)
        if problems.whole_file:
            return


def _parse(chunk: Chunk, cameras: list[HorizonCamera], problems: _Problems) -> FlightFile | None:
    """The chunk's exposures, their lines the file's; None (problems noted) if bad."""
    try:
        parsed = parse_flight(chunk.content, [c.label for c in cameras])
    except FlightFileError as exc:
        problems.add([chunk.locate(p) for p in exc.problems], exc.total, chunk.header_line)
        return None
    parsed.lines = [chunk.file_line(line) for line in parsed.lines]
    return parsed


def _reduce(
    parsed: FlightFile, used: list[HorizonCamera], job: HorizonImportJob, problems: _Problems
) -> horizon.HorizonBatchResult | None:
    try:
        result = horizon.reduce_batch(
            [reduction_camera(c) for c in used],
            parsed.batch(),
            job.film_orientation,
            point_u_mm=job.point_u_mm,
            estimate_dip=job.estimate_dip,
            refraction_u=job.refraction_k_u,
        )
        check_finite(result)
    except horizon.HorizonInputError as exc:
        found = [parsed.locate(field, message) for field, message in exc.errors]
        problems.add(found, len(found))
        return None
    except InvalidInput as exc:
        found = [parsed.locate(e.field, e.message) for e in exc.errors]
        problems.add(found, len(found))
        return None
    return result


def _begin(
    database: Database,
    job_id: int,
    actor: Principal,
    job: HorizonImportJob,
    parsed: FlightFile,
    used: list[HorizonCamera],
    result: horizon.HorizonBatchResult,
) -> Staging:
    """The unpublished flight, named in the job's row in the same transaction, so that
    whoever finds the job abandoned finds its staging too."""
    with database.transaction() as db:
        if not jobs.take_for_writing(db, job_id):
            raise _JobLostError
        staged = begin_staging(db, actor, _details(job), parsed, used, result)
        jobs.stage(db, job_id, staged.flight_id)
        return staged


def _check_duplicates(
    database: Database, staged: Staging, parsed: FlightFile, problems: _Problems
) -> None:
    """The frames of this chunk that an earlier chunk had, with both lines."""
    with database.transaction(write=False) as db:
        earlier = staging.staged_frames(db, staged.flight_id, parsed.frames)
    if not earlier:
        return
    column = parsed.header.index(FRAME) + 1
    found = [
        Problem(line, column, FRAME, f"frame {frame!r} already appears on line {earlier[frame]}")
        for frame, line in zip(parsed.frames, parsed.lines, strict=True)
        if frame in earlier
    ]
    problems.add(found, len(found))


def _fail(
    database: Database,
    job_id: int,
    problems: tuple[Problem, ...] | list[Problem],
    total: int,
    staged: Staging | None,
) -> None:
    """Remove what was staged, then say the job failed: a job that reads failed has
    left nothing. The lease is stretched for the removal, which nothing renews."""
    try:
        if staged is not None:
            jobs.renew(database, job_id, jobs.write_lease(staged.exposures))
            _discard(database, job_id)
        jobs.fail(database, job_id, problems, total)
    except SQLAlchemyError:
        # Its lease will run out, and the job will read as interrupted.
        log.exception("could not record the failure of import job %s", job_id)
