"""The same flight file is not imported twice for one camera by mistake: the second
upload is refused with 409 naming the earlier flight, unless the user says it is
intended — through the API and the page, on SQLite and PostgreSQL; two uploads of the
same file at the same moment make one job, not two."""

from __future__ import annotations

import datetime as dt
import hashlib
import threading
import time
from typing import Any

import numpy as np
from sqlalchemy import func, select, text
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.auth.roles import Role
from app.horizon.models.flights import HorizonFlight
from app.horizon.models.imports import HorizonImportJob
from app.horizon.schemas.imports import ImportCreate
from app.horizon.service import jobs
from tests.api.conftest import Lab
from tests.horizon.conftest import FORWARD_AFT, flight_csv, import_flight, register, upload
from tests.reductions.horizon_simulation import simulate_flight


def _file() -> str:
    return flight_csv(simulate_flight(np.random.default_rng(12), 5, FORWARD_AFT), FORWARD_AFT)


def _count(lab: Lab, model: type) -> int:
    with lab.database.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).select_from(model)) or 0)


def test_a_file_imported_before_is_refused_naming_the_flight(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _file()
    first = import_flight(lab, camera["id"], content, label="sortie 1")
    assert first["status"] == "succeeded", first
    reference = f"HF-{first['flight_id']:06d}"
    jobs_before = _count(lab, HorizonImportJob)

    again = upload(lab, camera["id"], content, label="sortie 1 again")
    assert again.status_code == 409, again.text
    problem = again.json()
    assert reference in problem["detail"] and "allow_duplicate" in problem["detail"]
    assert [e["field"] for e in problem["errors"]] == ["file"]
    assert _count(lab, HorizonImportJob) == jobs_before

    # A changed file is another file.
    assert upload(lab, camera["id"], content + "\n# re-exported\n").status_code == 202

    # On purpose: allowed, and stored as a flight of its own.
    intended = lab.client.post(
        f"/api/v1/cameras/{camera['id']}/horizon-flights?allow_duplicate=true",
        headers=lab.auth(Role.TECHNICIAN),
        files={"file": ("flight.csv", content.encode(), "text/csv")},
        data={"flown_on": "2026-05-01"},
    )
    assert intended.status_code == 202, intended.text


def test_another_camera_may_import_the_same_file(lab: Lab) -> None:
    content = _file()
    for serial in ("RC8-1", "RC8-2"):
        camera = lab.camera(serial=serial)
        register(lab, camera["id"], FORWARD_AFT)
        assert import_flight(lab, camera["id"], content)["status"] == "succeeded"
    assert _count(lab, HorizonFlight) == 2


def test_the_import_page_refuses_a_duplicate_unless_ticked(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _file()
    assert import_flight(lab, camera["id"], content)["status"] == "succeeded"

    def post(**extra: str) -> Any:
        return lab.client.post(
            f"/cameras/{camera['id']}/horizon/import",
            headers={**lab.auth(Role.TECHNICIAN), "Accept": "text/html"},
            files={"file": ("flight.csv", content.encode(), "text/csv")},
            data={"flown_on": "2026-05-01", "film_orientation": "negative", **extra},
            follow_redirects=False,
        )

    refused = post()
    assert refused.status_code == 409, refused.text[:500]
    assert "imported for this camera already" in refused.text
    assert 'name="allow_duplicate"' in refused.text
    accepted = post(allow_duplicate="on")
    assert accepted.status_code == 303, accepted.text[:500]


def _blocked_or_done(lab: Lab, other: threading.Thread) -> None:
    """Until ``other`` waits for a lock (PostgreSQL says so) or has finished. On SQLite a
    writer that waits is queued by BEGIN IMMEDIATE, which nothing outside can see: it is
    given a moment to have gone ahead, which it could only do if nothing queued it."""
    if lab.backend != "postgres":
        other.join(1.0)
        return
    deadline = time.monotonic() + 60  # stops a hang, asserts nothing about speed
    while other.is_alive() and time.monotonic() < deadline:
        with lab.database.transaction(write=False) as db:
            waiting = db.scalar(
                text(
                    "SELECT count(*) FROM pg_stat_activity WHERE wait_event_type = 'Lock' "
                    "AND datname = current_database()"
                )
            )
        if waiting:
            return
        time.sleep(0.02)


def test_two_identical_uploads_at_the_same_moment_make_one_job(lab: Lab) -> None:
    """The second upload checks for the first while the first has not committed yet: it
    waits for it, sees its job and is refused, rather than both landing."""
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _file().encode()
    sha256 = hashlib.sha256(content).hexdigest()
    actor = Principal(
        lab.user_ids[Role.TECHNICIAN], "technician@lab.test", "T", Role.TECHNICIAN, "token"
    )
    data = ImportCreate(flown_on=dt.date(2026, 5, 1))
    jobs_before = _count(lab, HorizonImportJob)

    def create(db: Session) -> None:
        jobs.create_job(
            db, actor, camera["id"], data, filename="f.csv", size_bytes=len(content), sha256=sha256
        )

    outcome: list[BaseException | None] = []

    def second() -> None:
        try:
            with lab.database.transaction() as db:
                create(db)
            outcome.append(None)
        except BaseException as exc:  # the thread's answer, examined below
            outcome.append(exc)

    with lab.database.transaction() as db:
        create(db)  # the first, not yet committed
        other = threading.Thread(target=second)
        other.start()
        _blocked_or_done(lab, other)
    other.join(60)
    assert not other.is_alive()
    [refused] = outcome
    assert isinstance(refused, jobs.DuplicateFlight), refused
    assert _count(lab, HorizonImportJob) == jobs_before + 1
