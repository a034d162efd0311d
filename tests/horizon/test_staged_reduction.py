"""A stored flight reduced again by a job, on SQLite and PostgreSQL: the new set is staged
unpublished chunk by chunk (invisible until published), whole or absent when a chunk
fails, swept when its worker stops, numbered at publishing (two at once take two
numbers), audited, and the old set stays; an import meanwhile is unaffected."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest
from sqlalchemy import func, select, text, update

from app.audit.models import AuditEvent
from app.auth.principal import Principal
from app.auth.roles import Role
from app.db import utcnow
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonReduction,
    HorizonReductionCamera,
    HorizonResult,
)
from app.horizon.models.reduction_jobs import HorizonReductionJob
from app.horizon.schemas.flights import ReductionCreate
from app.horizon.service import reducer, reduction_jobs, staging
from app.horizon.service.store import stage_results
from tests.api.conftest import Lab
from tests.horizon.conftest import (
    FORWARD_AFT,
    flight_csv,
    import_flight,
    reduce_again,
    register,
    upload,
    wait_for,
)
from tests.reductions.horizon_simulation import simulate_flight

SET_TABLES = (HorizonReduction, HorizonReductionCamera, HorizonResult, HorizonCameraResult)


def _flight(lab: Lab, n: int, seed: int = 7) -> tuple[dict[str, Any], int]:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    flight = simulate_flight(np.random.default_rng(seed), n, FORWARD_AFT, points=(2, 3))
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    assert job["status"] == "succeeded", job
    return camera, int(job["flight_id"])


def _rows(lab: Lab) -> dict[str, int]:
    with lab.database.transaction(write=False) as db:
        return {
            t.__tablename__: db.scalar(select(func.count()).select_from(t)) or 0 for t in SET_TABLES
        }


def _results(lab: Lab, flight_id: int, query: str = "") -> dict[str, Any]:
    page: dict[str, Any] = lab.get(
        f"/api/v1/horizon-flights/{flight_id}/results?limit=5000{query}"
    ).json()
    return page


def _actor(lab: Lab) -> Principal:
    return Principal(
        lab.user_ids[Role.TECHNICIAN], "technician@lab.test", "T", Role.TECHNICIAN, "cli"
    )


def _job(lab: Lab, flight_id: int, reason: str = "staged") -> int:
    with lab.database.transaction() as db:
        job = reduction_jobs.create_job(db, _actor(lab), flight_id, ReductionCreate(reason=reason))
        return job.id


def _stage_half(lab: Lab, job_id: int, chunk: int) -> int:
    """What a worker has done half-way: the set staged with its first chunk of results."""
    assert reduction_jobs.claim(lab.database, job_id)
    plan = reducer._plan(lab.database, job_id)
    with lab.database.transaction(write=False) as db:
        ids, batch = reducer.read_chunk(db, plan, 1, chunk)
    piece = reducer.reduce_chunk(plan, ids, batch)
    staged = reducer._begin(lab.database, job_id, _actor(lab), plan, piece)
    with lab.database.transaction() as db:
        stage_results(db, staged.reduction_id, staged.used, piece.exposure_ids, piece.result)
    return staged.reduction_id


def test_a_staged_set_is_invisible_until_published(lab: Lab) -> None:
    _camera, flight_id = _flight(lab, 8)
    before = _results(lab, flight_id)
    job_id = _job(lab, flight_id)
    reduction_id = _stage_half(lab, job_id, 4)
    assert _rows(lab)["horizon_result"] == 8 + 4
    # Every reader sees set 1 only: the list, the newest set, the flight, set 2 itself.
    listed = lab.get(f"/api/v1/horizon-flights/{flight_id}/reductions").json()["items"]
    assert [s["sequence"] for s in listed] == [1]
    assert _results(lab, flight_id) == before
    assert lab.get(f"/api/v1/horizon-flights/{flight_id}").json()["reduction"]["sequence"] == 1
    assert lab.get(f"/api/v1/horizon-flights/{flight_id}/results?set=2").status_code == 404
    running = lab.get(f"/api/v1/horizon-reductions/{job_id}").json()
    assert running["status"] == "running" and running["reduction_id"] is None
    plan = reducer._plan(lab.database, job_id)
    with lab.database.transaction() as db:
        published = reducer.publish(db, _actor(lab), plan, reduction_id)
        assert published.sequence == 2
    listed = lab.get(f"/api/v1/horizon-flights/{flight_id}/reductions").json()["items"]
    assert [s["sequence"] for s in listed] == [2, 1]
    # Published, the set is append-only again: the database refuses to delete it.
    with pytest.raises(Exception, match="append-only"), lab.database.transaction() as db:
        db.execute(text("DELETE FROM horizon_result WHERE reduction_id = :r"), {"r": reduction_id})


def test_reduced_again_in_chunks_the_set_is_the_whole_flights_and_the_old_one_stays(
    lab: Lab, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(reducer, "CHUNK_EXPOSURES", 3)
    monkeypatch.setattr(reducer, "MAX_CHUNK_EXPOSURES", 3)
    _camera, flight_id = _flight(lab, 11)
    first = _results(lab, flight_id)
    job = reduce_again(lab, flight_id, {"reason": "in chunks", "point_u_mm": 0.001})
    assert job["status"] == "succeeded", job
    assert (job["set"], job["rows_done"], job["rows_total"], job["progress"]) == (2, 11, 11, 1.0)
    second = _results(lab, flight_id)
    assert second["set"] == 2 and second["reduction_id"] == job["reduction_id"]
    assert [e["id"] for e in second["items"]] == [e["id"] for e in first["items"]]
    for a, b in zip(first["items"], second["items"], strict=True):
        assert b["result"]["roll_deg"] == pytest.approx(a["result"]["roll_deg"], abs=1e-9)
        assert b["result"]["roll_u_arcsec"] == pytest.approx(a["result"]["roll_u_arcsec"] / 2)
    assert _results(lab, flight_id, "&set=1") == {**first, "newest_set": 2}
    # Who reduced it and why: the job's creation and the set's publishing are audited.
    with lab.database.transaction(write=False) as db:
        events = list(
            db.execute(
                select(AuditEvent.action, AuditEvent.actor_user_id, AuditEvent.after)
                .where(AuditEvent.action.in_(("reduce", "create")))
                .where(AuditEvent.entity_type.in_(("horizon_flight", "horizon_reduction_job")))
                .order_by(AuditEvent.id)
            )
        )
    reduce = [e for e in events if e.action == "reduce"]
    assert len(reduce) == 1
    assert reduce[0].actor_user_id == lab.user_ids[Role.TECHNICIAN]
    assert reduce[0].after["reason"] == "in chunks" and reduce[0].after["set"] == 2
    assert any(e.action == "create" and e.after.get("reason") == "in chunks" for e in events)


def test_a_chunk_that_fails_leaves_nothing(lab: Lab, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(reducer, "CHUNK_EXPOSURES", 3)
    monkeypatch.setattr(reducer, "MAX_CHUNK_EXPOSURES", 3)
    _camera, flight_id = _flight(lab, 10)
    rows = _rows(lab)
    calls = 0
    reduce_chunk = reducer.reduce_chunk

    def third_fails(plan: reducer.Plan, ids: list[int], batch: Any) -> reducer.Piece:
        nonlocal calls
        calls += 1
        if calls == 3:
            raise reducer._ReductionError([{"field": None, "message": "chunk three is bad"}])
        return reduce_chunk(plan, ids, batch)

    monkeypatch.setattr(reducer, "reduce_chunk", third_fails)
    job = reduce_again(lab, flight_id, {"reason": "fails"})
    assert job["status"] == "failed", job
    assert job["errors"] == [{"field": None, "message": "chunk three is bad"}]
    assert job["reduction_id"] is None and calls == 3
    assert _rows(lab) == rows
    with lab.database.transaction(write=False) as db:
        assert db.get(HorizonReductionJob, job["id"]).staged_reduction_id is None  # type: ignore[union-attr]
    assert [
        s["sequence"]
        for s in lab.get(f"/api/v1/horizon-flights/{flight_id}/reductions").json()["items"]
    ] == [1]


def test_a_lapsed_reduction_is_marked_and_its_staging_removed(lab: Lab) -> None:
    _camera, flight_id = _flight(lab, 6)
    rows = _rows(lab)
    job_id = _job(lab, flight_id)
    _stage_half(lab, job_id, 3)
    assert staging.sweep(lab.database) == 0
    assert _rows(lab)["horizon_result"] == rows["horizon_result"] + 3
    # The worker stopped: nobody renews the lease, and it runs out.
    with lab.database.transaction() as db:
        db.execute(
            update(HorizonReductionJob)
            .where(HorizonReductionJob.id == job_id)
            .values(lease_expires_at=utcnow() - reduction_jobs.LEASE)
        )
    assert lab.get(f"/api/v1/horizon-reductions/{job_id}").json()["status"] == "interrupted"
    assert staging.sweep(lab.database) == 1
    job = lab.get(f"/api/v1/horizon-reductions/{job_id}").json()
    assert job["status"] == "interrupted" and job["reduction_id"] is None
    assert "reduce the flight again" in job["errors"][0]["message"]
    assert _rows(lab) == rows
    assert staging.sweep(lab.database) == 0
    # The worker, had it come back, finds its job taken and publishes nothing.
    with lab.database.transaction() as db:
        assert not reduction_jobs.take_for_writing(db, job_id)


def test_two_at_once_take_two_numbers_and_an_import_meanwhile_is_whole(
    lab: Lab, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(reducer, "CHUNK_EXPOSURES", 4)
    monkeypatch.setattr(reducer, "MAX_CHUNK_EXPOSURES", 4)
    camera, flight_id = _flight(lab, 30)
    other = simulate_flight(np.random.default_rng(8), 40, FORWARD_AFT, points=(2, 3))
    started: list[Any] = []

    def post(reason: str) -> None:
        started.append(
            lab.post(f"/api/v1/horizon-flights/{flight_id}/reductions", {"reason": reason})
        )

    threads = [threading.Thread(target=post, args=(f"at once {k}",)) for k in range(2)]
    for thread in threads:
        thread.start()
    imported = upload(lab, camera["id"], flight_csv(other, FORWARD_AFT), label="meanwhile")
    for thread in threads:
        thread.join()
    assert [r.status_code for r in started] == [202, 202]
    jobs = [wait_for(lab, r.headers["location"]) for r in started]
    assert [j["status"] for j in jobs] == ["succeeded", "succeeded"]
    assert sorted(j["set"] for j in jobs) == [2, 3]
    listed = lab.get(f"/api/v1/horizon-flights/{flight_id}/reductions").json()["items"]
    assert [s["sequence"] for s in listed] == [3, 2, 1]
    assert sorted(s["reason"] or "" for s in listed) == ["", "at once 0", "at once 1"]
    for s in (2, 3):
        assert len(_results(lab, flight_id, f"&set={s}")["items"]) == 30
    assert imported.status_code == 202, imported.text
    job = wait_for(lab, imported.headers["location"])
    assert job["status"] == "succeeded", job
    assert len(_results(lab, job["flight_id"])["items"]) == 40


def test_refused_at_once_and_a_stranger_gets_nothing(lab: Lab) -> None:
    _camera, flight_id = _flight(lab, 4)
    job = reduce_again(lab, flight_id, {"reason": "seen"})
    path = f"/api/v1/horizon-reductions/{job['id']}"
    assert lab.client.get(path).status_code == 401
    assert lab.get(path, role=Role.VIEWER).status_code == 200
    assert lab.get("/api/v1/horizon-reductions/999999").status_code == 404


def test_chunks_are_sized_for_a_short_write_whatever_the_load() -> None:
    sizer = reducer._Sizer("sqlite", 1000)
    target = reducer.TARGET_WRITE_S["sqlite"]
    # Writes four times too slow (a loaded machine): the chunks shrink, down to the floor.
    sizer.wrote(1000, 4 * target)
    assert sizer.exposures == (1000 + 250) // 2
    for _ in range(20):
        sizer.wrote(sizer.exposures, 100 * target)
    assert sizer.exposures == reducer.MIN_CHUNK_EXPOSURES
    # Fast writes (a quiet machine): they grow, up to the ceiling.
    for _ in range(40):
        sizer.wrote(sizer.exposures, target / 10)
    assert sizer.exposures == reducer.MAX_CHUNK_EXPOSURES
    # The flight's last, short chunk changes nothing.
    sizer.wrote(10, 1.0)
    assert sizer.exposures == reducer.MAX_CHUNK_EXPOSURES
    assert reducer._Sizer("postgresql", 1000).target_s > target
