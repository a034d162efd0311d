"""A real two-worker server killed with SIGKILL in the middle of a flight import, ten
times (issue #7): each time the flight is afterwards whole or absent, the database passes
its integrity check, and the import cannot stay "running". On SQLite and PostgreSQL."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections import Counter
from typing import Any

import httpx
import numpy as np
import pytest
from sqlalchemy import func, select, text

from app.db import Database
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonExposure,
    HorizonFlight,
    HorizonPoint,
    HorizonResult,
)
from app.horizon.models.imports import HorizonImportJob
from app.horizon.service import jobs
from tests.horizon.conftest import FORWARD_AFT, flight_csv
from tests.reductions.horizon_simulation import simulate_flight
from tests.reliability.conftest import LiveServer

KILLS = 10
EXPOSURES = 12_000
POINTS_PER_CAMERA = 3


def _register(server: LiveServer) -> None:
    for sim in FORWARD_AFT:
        response = httpx.post(
            f"{server.url}/api/v1/cameras/{server.camera_id}/horizon-cameras",
            headers=server.headers(),
            json={
                "label": sim.label,
                "focal_length_mm": sim.focal_length_mm,
                "mount_deg": {
                    "azimuth": sim.azimuth_deg,
                    "elevation": sim.elevation_deg,
                    "roll": sim.roll_deg,
                },
            },
            timeout=10,
        )
        assert response.status_code == 201, response.text


def _upload(server: LiveServer, content: bytes, attempt: int) -> str:
    response = httpx.post(
        f"{server.url}/api/v1/cameras/{server.camera_id}/horizon-flights",
        headers=server.headers(),
        files={"file": (f"kill-{attempt}.csv", content, "text/csv")},
        data={"flown_on": "2026-05-01", "label": f"attempt {attempt}"},
        # The same flight file each attempt, on purpose.
        params={"allow_duplicate": "true"},
        # Only a guard against a hang: after a kill, uvicorn starts a new worker, which on
        # a busy two-core machine takes many seconds to import the app before it reads.
        timeout=120,
    )
    assert response.status_code == 202, response.text
    return str(response.headers["location"])


def _check(database: Database, backend: str) -> dict[int, str]:
    """Every flight whole; the database sound; each job finished or bound to read as
    interrupted once its lease runs out. Returns each job's eventual status."""
    with database.transaction(write=False) as db:
        if backend == "sqlite":
            assert db.execute(text("PRAGMA integrity_check")).scalar() == "ok"
            assert db.execute(text("PRAGMA foreign_key_check")).all() == []
        points = EXPOSURES * POINTS_PER_CAMERA * len(FORWARD_AFT)
        # A flight still staged (unpublished) is no reader's: it is swept (see the end).
        for flight in db.scalars(select(HorizonFlight).where(HorizonFlight.published)):
            assert flight.exposure_count == EXPOSURES
            exposures = select(func.count()).where(HorizonExposure.flight_id == flight.id)
            assert db.scalar(exposures) == EXPOSURES
            assert (
                db.scalar(
                    select(func.count())
                    .select_from(HorizonPoint)
                    .join(HorizonExposure, HorizonExposure.id == HorizonPoint.exposure_id)
                    .where(HorizonExposure.flight_id == flight.id)
                )
                == points
            )
            results = (
                select(func.count())
                .select_from(HorizonResult)
                .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
                .where(HorizonExposure.flight_id == flight.id)
            )
            assert db.scalar(results) == EXPOSURES
            camera_results = (
                select(func.count())
                .select_from(HorizonCameraResult)
                .join(HorizonResult, HorizonResult.id == HorizonCameraResult.result_id)
                .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
                .where(HorizonExposure.flight_id == flight.id)
            )
            assert db.scalar(camera_results) == EXPOSURES * len(FORWARD_AFT)
        # Nothing belongs to no flight: every exposure's flight exists and is counted.
        total = db.scalar(
            select(func.count())
            .select_from(HorizonExposure)
            .join(HorizonFlight, HorizonFlight.id == HorizonExposure.flight_id)
            .where(HorizonFlight.published)
        )
        flights = (
            db.scalar(
                select(func.count()).select_from(HorizonFlight).where(HorizonFlight.published)
            )
            or 0
        )
        assert total == flights * EXPOSURES
        outcome: dict[int, str] = {}
        for job in db.scalars(select(HorizonImportJob)):
            later = job.lease_expires_at + jobs.LEASE
            status = jobs.effective_status(job, later)
            assert status in ("succeeded", "interrupted"), (job.id, job.status, job.phase)
            if status == "succeeded":
                assert job.flight_id is not None
                assert db.get(HorizonFlight, job.flight_id) is not None
            else:
                assert job.flight_id is None
            outcome[job.id] = status
        succeeded = [j for j, s in outcome.items() if s == "succeeded"]
        assert len(succeeded) == flights
    return outcome


def _staged(database: Database) -> int:
    with database.transaction(write=False) as db:
        unpublished = select(func.count()).select_from(HorizonFlight)
        return db.scalar(unpublished.where(HorizonFlight.published.is_(False))) or 0


def _job(server: LiveServer, location: str) -> dict[str, Any]:
    response = httpx.get(f"{server.url}{location}", headers=server.headers(), timeout=5)
    job: dict[str, Any] = response.json()
    return job


def _state(database: Database, job_id: int) -> tuple[str, str, str | None]:
    with database.transaction(write=False) as db:
        row = db.execute(
            select(HorizonImportJob.status, HorizonImportJob.phase, HorizonImportJob.worker).where(
                HorizonImportJob.id == job_id
            )
        ).one()
    return row[0], row[1], row[2]


def _kill_mid_import(
    server: LiveServer, database: Database, job_id: int, target: str, whole: bool
) -> str:
    """SIGKILL once the import reaches ``target`` (a phase), a random moment into it:
    the worker process running it or, with ``whole``, the whole server. Returns where
    the kill landed. The phase is read from the database: an HTTP poll is too slow to
    catch a short write."""
    rng = np.random.default_rng()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        status, phase, worker = _state(database, job_id)
        if status not in ("queued", "running") or phase == target:
            break
        time.sleep(0.005)
    time.sleep(rng.uniform(0.0, 0.1))
    if whole:
        server.kill(signal.SIGKILL)
    else:
        assert worker, (status, phase)
        os.kill(int(worker.rsplit(":", 1)[1]), signal.SIGKILL)
    return f"{status}/{phase}"


@pytest.mark.slow
def test_sigkill_during_imports_leaves_flights_whole_or_absent(live_server: LiveServer) -> None:
    """Ten kills: eight of the worker process running the import (uvicorn's supervisor
    starts another), two of the whole server, which is then started again. Each lands
    while the file is read or while the flight is being written."""
    server = live_server
    backend = "sqlite" if server.database_url.startswith("sqlite") else "postgres"
    rng = np.random.default_rng(7)
    flight = simulate_flight(
        rng,
        EXPOSURES,
        FORWARD_AFT,
        points=(POINTS_PER_CAMERA, POINTS_PER_CAMERA),
        min_span_mm=30.0,
    )
    content = flight_csv(flight, FORWARD_AFT).encode()
    _register(server)
    database = Database(server.database_url)
    landed: Counter[str] = Counter()
    try:
        for attempt in range(1, KILLS + 1):
            if server.process is None:
                server.start()
            location = _upload(server, content, attempt)
            target = "writing" if attempt % 2 else "reading"
            whole = attempt in (5, KILLS)
            job_id = int(location.rsplit("/", 1)[1])
            landed[_kill_mid_import(server, database, job_id, target, whole)] += 1
            _check(database, backend)
        server.start()
        # The server works on after all that: an import goes through, and other people's
        # writes are answered meanwhile. Each answer notes the import's state just after
        # it: an import that kept the write lock from start to end would leave every
        # answer to after it had finished.
        answered: list[str] = []
        refused: list[str] = []
        done = threading.Event()
        location = _upload(server, content, KILLS + 1)
        last_job_id = int(location.rsplit("/", 1)[1])

        def someone_else_writes() -> None:
            with httpx.Client(base_url=server.url, headers=server.headers(), timeout=30) as c:
                while not done.is_set():
                    response = c.post("/api/v1/customers", json={"name": f"c{len(answered)}"})
                    if response.status_code != 201:
                        refused.append(response.text)
                        return
                    answered.append(_state(database, last_job_id)[0])

        other = threading.Thread(target=someone_else_writes)
        other.start()
        while _job(server, location)["status"] in ("queued", "running"):
            time.sleep(0.05)
        done.set()
        other.join()
        outcome = _check(database, backend)
        # What the killed imports staged is removed once their leases run out.
        deadline = time.monotonic() + 120
        while _staged(database) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert _staged(database) == 0
    finally:
        database.dispose()
    statuses = Counter(outcome.values())
    print(
        f"\n{backend}: kills landed in {dict(landed)}; outcome {dict(statuses)}; "
        f"{len(answered)} writes by others during the last import"
    )
    assert outcome[max(outcome)] == "succeeded"
    # The kills did land mid-import (a kill may rarely come just after an import ends).
    assert statuses["interrupted"] >= KILLS - 2, landed
    assert landed["running/writing"] >= 3 and landed["running/reading"] >= 3, landed
    # Others' writes were all answered, and not only once the import was over: on SQLite
    # a writer waits for the flight's one write transaction, not for the whole import.
    assert not refused, refused
    assert any(state in ("queued", "running") for state in answered), answered
