"""The import job's lease: a job whose worker is gone reads as interrupted, is marked so
by the next writer, and its worker, should it come back, stores nothing."""

from __future__ import annotations

import datetime as dt

from sqlalchemy import func, select, update

from app.auth.principal import Principal
from app.auth.roles import Role
from app.db import utcnow
from app.horizon.models.flights import HorizonFlight
from app.horizon.models.imports import HorizonImportJob
from app.horizon.schemas.imports import ImportCreate
from app.horizon.service import jobs
from app.horizon.service.importer import run_job
from tests.api.conftest import Lab
from tests.horizon.conftest import FORWARD_AFT, register

CONTENT = (
    b"frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm\n"
    b"A1,10000,-25,1.039217,25,0.091212\n"
)


def _queued(lab: Lab) -> tuple[int, Principal]:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    actor = Principal(
        lab.user_ids[Role.TECHNICIAN], "technician@lab.test", "T", Role.TECHNICIAN, "cli"
    )
    with lab.database.transaction() as db:
        job = jobs.create_job(
            db,
            actor,
            camera["id"],
            ImportCreate(flown_on=dt.date(2026, 5, 1)),
            filename="a.csv",
            size_bytes=len(CONTENT),
            sha256="0" * 64,
        )
        return job.id, actor


def _age(lab: Lab, job_id: int, seconds: float) -> None:
    """What the passing of time does to a lease nobody renews."""
    with lab.database.transaction() as db:
        db.execute(
            update(HorizonImportJob)
            .where(HorizonImportJob.id == job_id)
            .values(lease_expires_at=utcnow() - dt.timedelta(seconds=seconds))
        )


def test_a_lapsed_lease_reads_as_interrupted_then_is_marked(lab: Lab) -> None:
    job_id, _ = _queued(lab)
    assert lab.get(f"/api/v1/horizon-imports/{job_id}").json()["status"] == "queued"
    _age(lab, job_id, 1)
    job = lab.get(f"/api/v1/horizon-imports/{job_id}").json()
    assert job["status"] == "interrupted"
    assert "nothing of the file was stored" in job["errors"][0]["message"]
    with lab.database.transaction() as db:
        assert jobs.mark_interrupted(db, utcnow()) == 1
        assert jobs.mark_interrupted(db, utcnow()) == 0
    with lab.database.transaction(write=False) as db:
        assert db.get(HorizonImportJob, job_id).status == "interrupted"  # type: ignore[union-attr]


def test_a_late_worker_stores_nothing(lab: Lab) -> None:
    job_id, actor = _queued(lab)
    _age(lab, job_id, 1)
    run_job(lab.database, job_id, CONTENT, actor)
    with lab.database.transaction(write=False) as db:
        assert db.scalar(select(func.count()).select_from(HorizonFlight)) == 0
        assert db.get(HorizonImportJob, job_id).flight_id is None  # type: ignore[union-attr]


def test_a_job_taken_away_cannot_be_written(lab: Lab) -> None:
    job_id, _ = _queued(lab)
    assert jobs.claim(lab.database, job_id)
    assert jobs.renew(lab.database, job_id, rows_done=1)
    _age(lab, job_id, 1)
    with lab.database.transaction() as db:
        jobs.mark_interrupted(db, utcnow())
    assert not jobs.renew(lab.database, job_id)
    with lab.database.transaction() as db:
        assert not jobs.take_for_writing(db, job_id)


def test_the_write_lease_grows_with_the_flight() -> None:
    assert jobs.write_lease(0) == dt.timedelta(seconds=30)
    assert jobs.write_lease(100_000) == dt.timedelta(seconds=130)
