"""Imports staged in short transactions: invisible until published, whole or absent when
a chunk fails, swept when their worker stops, and progress counted in exposures."""

from __future__ import annotations

import datetime as dt
from typing import Any

import numpy as np
import pytest
from sqlalchemy import func, select, text, update

from app.auth.principal import Principal
from app.auth.roles import Role
from app.db import utcnow
from app.horizon.flight_csv import parse_flight
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonExposure,
    HorizonFlight,
    HorizonPoint,
    HorizonReduction,
    HorizonResult,
)
from app.horizon.models.imports import HorizonImportJob
from app.horizon.queries import search
from app.horizon.schemas.imports import ImportCreate
from app.horizon.service import importer, jobs, staging, store
from app.horizon.service.cameras import list_horizon_cameras, reduction_camera
from app.reductions import horizon
from tests.api.conftest import Lab
from tests.horizon.conftest import FORWARD_AFT, flight_csv, import_flight, register
from tests.pages.conftest import Browser
from tests.reductions.horizon_simulation import simulate_flight

TABLES = (
    HorizonFlight,
    HorizonExposure,
    HorizonPoint,
    HorizonReduction,
    HorizonResult,
    HorizonCameraResult,
)


def _content(n: int, seed: int = 5) -> str:
    flight = simulate_flight(np.random.default_rng(seed), n, FORWARD_AFT, points=(2, 3))
    return flight_csv(flight, FORWARD_AFT)


def _rows(lab: Lab) -> dict[str, int]:
    with lab.database.transaction(write=False) as db:
        return {
            t.__tablename__: db.scalar(select(func.count()).select_from(t)) or 0 for t in TABLES
        }


def _actor(lab: Lab) -> Principal:
    return Principal(
        lab.user_ids[Role.TECHNICIAN], "technician@lab.test", "T", Role.TECHNICIAN, "cli"
    )


def _job(lab: Lab, camera_id: int, content: bytes) -> int:
    with lab.database.transaction() as db:
        job = jobs.create_job(
            db,
            _actor(lab),
            camera_id,
            ImportCreate(flown_on=dt.date(2026, 5, 1)),
            filename="staged.csv",
            size_bytes=len(content),
            sha256="1" * 64,
        )
        return job.id


def _stage_half(lab: Lab, camera_id: int, content: bytes, job_id: int) -> store.Staging:
    """What a worker has done half-way: the flight staged with one chunk of exposures."""
    with lab.database.transaction(write=False) as db:
        cameras = list_horizon_cameras(db, camera_id)
    parsed = parse_flight(content, [c.label for c in cameras])
    result = horizon.reduce_batch([reduction_camera(c) for c in cameras], parsed.batch())
    details = store.FlightDetails(
        camera_id=camera_id,
        label="half",
        flown_on=dt.date(2026, 5, 1),
        film_orientation="negative",
        point_u_mm=0.002,
        estimate_dip=False,
        source_filename="staged.csv",
        source_sha256="1" * 64,
    )
    assert jobs.claim(lab.database, job_id)
    with lab.database.transaction() as db:
        staged = store.begin_staging(db, _actor(lab), details, parsed, cameras, result)
        jobs.stage(db, job_id, staged.flight_id)
    with lab.database.transaction() as db:
        store.stage_chunk(db, staged, parsed, cameras, result)
    return staged


def test_a_staged_flight_is_invisible_until_published(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _content(8).encode()
    job_id = _job(lab, camera["id"], content)
    staged = _stage_half(lab, camera["id"], content, job_id)
    assert _rows(lab)["horizon_exposure"] == 8
    assert lab.get(f"/api/v1/horizon-flights/{staged.flight_id}").status_code == 404
    listed = lab.get(f"/api/v1/cameras/{camera['id']}/horizon-flights").json()
    assert listed["items"] == []
    assert lab.get(f"/api/v1/horizon-imports/{job_id}").json()["flight_id"] is None
    with lab.database.transaction(write=False) as db:
        assert search.search(db, search.FlightQuery()) == [], "nor does the flights search"
    with lab.database.transaction() as db:
        assert jobs.take_for_writing(db, job_id)
        flight = store.publish(db, _actor(lab), staged)
        jobs.succeed(db, job_id, flight.id, staged.exposures)
    shown = lab.get(f"/api/v1/horizon-flights/{staged.flight_id}")
    assert shown.status_code == 200 and shown.json()["exposure_count"] == 8
    # Published, the flight is append-only again: the database refuses to delete it.
    with pytest.raises(Exception, match="append-only"), lab.database.transaction() as db:
        db.execute(text("DELETE FROM horizon_point"))


def test_a_file_bad_in_its_last_chunk_leaves_nothing(
    lab: Lab, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(importer, "CHUNK_ROWS", 4)
    monkeypatch.setattr(importer, "CHUNK_ROWS_POSTGRESQL", 4)
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    lines = _content(11).splitlines()
    # Line 1 is a comment, 2 the header: the 10th exposure is on line 12, in chunk 3.
    lines[11] = lines[11].replace("F00010,", "F00010,high,")
    job = import_flight(lab, camera["id"], "\n".join(lines) + "\n")
    assert job["status"] == "failed", job
    assert [e["line"] for e in job["errors"]] == [12], job["errors"]
    assert all(count == 0 for count in _rows(lab).values()), _rows(lab)
    with lab.database.transaction(write=False) as db:
        assert db.get(HorizonImportJob, job["id"]).staged_flight_id is None  # type: ignore[union-attr]


def test_a_frame_repeated_in_a_later_chunk_is_refused_with_both_lines(
    lab: Lab, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(importer, "CHUNK_ROWS", 3)
    monkeypatch.setattr(importer, "CHUNK_ROWS_POSTGRESQL", 3)
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    lines = _content(7).splitlines()
    lines[8] = lines[8].replace("F00007,", "F00002,")
    job = import_flight(lab, camera["id"], "\n".join(lines) + "\n")
    assert job["status"] == "failed", job
    assert job["errors"][0]["line"] == 9
    assert "already appears on line 4" in job["errors"][0]["message"]
    assert all(count == 0 for count in _rows(lab).values())


def test_a_lapsed_import_is_marked_and_its_staging_removed(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _content(6).encode()
    job_id = _job(lab, camera["id"], content)
    _stage_half(lab, camera["id"], content, job_id)
    assert staging.sweep(lab.database) == 0
    assert _rows(lab)["horizon_point"] > 0
    # The worker stopped: nobody renews the lease, and it runs out.
    with lab.database.transaction() as db:
        db.execute(
            update(HorizonImportJob)
            .where(HorizonImportJob.id == job_id)
            .values(lease_expires_at=utcnow() - dt.timedelta(seconds=1))
        )
    assert staging.sweep(lab.database) == 1
    job = lab.get(f"/api/v1/horizon-imports/{job_id}").json()
    assert job["status"] == "interrupted" and job["flight_id"] is None
    assert all(count == 0 for count in _rows(lab).values()), _rows(lab)
    assert staging.sweep(lab.database) == 0


def test_progress_counts_exposures_while_they_are_stored(lab: Lab) -> None:
    def at(**values: Any) -> float:
        job = HorizonImportJob(**values)
        return jobs.progress_of(job, "running")

    assert at(phase="reading", rows_done=0, rows_total=1000) == jobs.PHASE_START["reading"]
    first, half, last = (at(phase="writing", rows_done=k, rows_total=1000) for k in (0, 500, 1000))
    assert jobs.PHASE_START["writing"] == first < half < last == jobs.PUBLISHING < 1.0
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    # Comment and blank lines are not exposures: the count is of exposures stored.
    content = _content(5).replace("\nF00003", "\n# a note\n\nF00003")
    job = import_flight(lab, camera["id"], content)
    assert job["status"] == "succeeded" and job["rows_done"] == job["rows_total"] == 5


def test_the_finished_import_says_imported(page_lab: Lab, technician: Browser) -> None:
    camera = page_lab.camera()
    register(page_lab, camera["id"], FORWARD_AFT)
    response = technician.client.post(
        f"/cameras/{camera['id']}/horizon/import",
        data={
            "flown_on": "2026-05-01",
            "film_orientation": "negative",
            "csrf_token": technician.csrf,
        },
        files={"file": ("sortie.csv", _content(4).encode(), "text/csv")},
        headers={"Accept": "text/html"},
        follow_redirects=False,
    )
    location = response.headers["location"]
    for _ in range(400):
        fragment = technician.client.get(location, headers={"HX-Request": "true"}).text
        if "hx-trigger" not in fragment:
            break
    assert '<h1 id="import-heading" hx-swap-oob="true">Imported' in fragment
    page = technician.get(location).text
    assert '<h1 id="import-heading">Imported' in page and page.count('id="import-heading"') == 1
