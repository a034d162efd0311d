"""Eight writers, 125 submissions each, against a two-worker server: nothing lost, nothing
duplicated, no server error. On SQLite and PostgreSQL."""

from __future__ import annotations

import threading
import uuid
from collections import Counter

import httpx
from sqlalchemy import func, select

from app.db import Database
from app.sessions.models import CalibrationSession, Result
from tests.api.conftest import PAPER_MEASURING
from tests.reliability.conftest import LiveServer

WRITERS = 8
# Eight writers keep both server workers and the database's write lock contended from the
# first request to the last; a thousand submissions on each database (three thousand
# writes) repeat every interleaving of create, add a set and submit many times over.
SUBMISSIONS = 125


def _post(client: httpx.Client, path: str, body: object, statuses: Counter[int]) -> httpx.Response:
    key = str(uuid.uuid4())
    for _ in range(5):
        try:
            response = client.post(path, json=body, headers={"Idempotency-Key": key})
        except httpx.TransportError:
            statuses[-1] += 1
            continue
        statuses[response.status_code] += 1
        if response.status_code != 409:
            return response
    raise AssertionError(f"{path} did not succeed after retries")


def test_concurrent_submissions(live_server: LiveServer) -> None:
    statuses: Counter[int] = Counter()
    submitted: list[int] = []
    lock = threading.Lock()
    session_body = {
        "camera_id": live_server.camera_id,
        "method": "superposition",
        "instrument_id": live_server.instrument_id,
        "specification_id": live_server.specification_id,
    }

    def writer() -> None:
        local: Counter[int] = Counter()
        mine: list[int] = []
        with httpx.Client(
            base_url=live_server.url, headers=live_server.headers(), timeout=60
        ) as client:
            for _ in range(SUBMISSIONS):
                session = _post(client, "/api/v1/sessions", session_body, local).json()
                _post(
                    client, f"/api/v1/sessions/{session['id']}/reading-sets", PAPER_MEASURING, local
                )
                result = _post(client, f"/api/v1/sessions/{session['id']}/submit", {}, local)
                assert result.status_code == 200, result.text
                mine.append(session["id"])
        with lock:
            statuses.update(local)
            submitted.extend(mine)

    threads = [threading.Thread(target=writer) for _ in range(WRITERS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()

    assert not [s for s in statuses if s >= 500 or s == -1], statuses
    assert len(submitted) == len(set(submitted)) == WRITERS * SUBMISSIONS
    database = Database(live_server.database_url)
    with database.transaction(write=False) as db:
        sessions = db.scalar(select(func.count()).select_from(CalibrationSession))
        results = db.scalar(select(func.count()).select_from(Result))
        per_session = db.execute(
            select(Result.session_id, func.count()).group_by(Result.session_id)
        ).all()
        states = set(db.scalars(select(CalibrationSession.status).distinct()))
    database.dispose()
    assert sessions == results == WRITERS * SUBMISSIONS
    assert {count for _, count in per_session} == {1}, "one result per submitted session"
    assert states == {"submitted"}
