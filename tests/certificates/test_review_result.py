"""An approval names the result its reviewer saw, on SQLite and PostgreSQL: a revision
that lands before the approval (or while it waits for the session's row lock) makes it
409 with nothing issued, and sends the session back to its technician ("changed after
submission"), which the review queue shows."""

from __future__ import annotations

import threading
import time
from typing import Any

from sqlalchemy import func, select, text

from app.audit.models import AuditEvent
from app.auth.principal import Principal
from app.auth.roles import Role
from app.certificates.models import Certificate, SessionReview
from app.sessions.schemas import ReadingSetRevise
from app.sessions.service.reading_sets import revise_reading_set
from tests.api.conftest import PAPER_MEASURING, Lab
from tests.certificates.conftest import approval, approve, submitted_session

# The measuring set read on the wrong side: ϑ far outside the tolerance.
WRONG_SIDE = {**PAPER_MEASURING, "readings": {"N": 14.40, "W": 10.35, "S": 6.05, "E": 12.40}}


def _counts(lab: Lab) -> tuple[int, int]:
    with lab.database.transaction(write=False) as db:
        certificates = db.scalar(select(func.count()).select_from(Certificate))
        reviews = db.scalar(select(func.count()).select_from(SessionReview))
    return int(certificates or 0), int(reviews or 0)


def _revise(lab: Lab, sid: int) -> Any:
    response = lab.post(
        f"/api/v1/sessions/{sid}/reading-sets/2/revisions",
        {**WRONG_SIDE, "reason": "E re-read"},
    )
    assert response.status_code == 201, response.text
    return response


def test_the_approval_must_name_a_result(lab: Lab) -> None:
    sid = submitted_session(lab)["id"]
    missing = lab.post(f"/api/v1/sessions/{sid}/approve", {}, role=Role.REVIEWER)
    assert missing.status_code == 422, missing.text
    assert [e["field"] for e in missing.json()["errors"]] == ["result_id"]
    assert _counts(lab) == (0, 0)


def test_a_stale_result_is_refused_and_nothing_is_issued(lab: Lab) -> None:
    sid = submitted_session(lab)["id"]
    seen = approval(lab, sid)  # what the reviewer opened
    _revise(lab, sid)
    current = lab.get(f"/api/v1/sessions/{sid}/result").json()
    assert current["id"] != seen["result_id"]

    refused = lab.post(f"/api/v1/sessions/{sid}/approve", seen, role=Role.REVIEWER)

    assert refused.status_code == 409, refused.text
    assert refused.headers["content-type"].startswith("application/problem+json")
    problem = refused.json()
    assert problem["current_result_id"] == current["id"]
    assert problem["reviewed_result_id"] == seen["result_id"]
    assert f"result {current['id']}" in problem["detail"]
    assert "E re-read" in problem["detail"]
    assert _counts(lab) == (0, 0)
    with lab.database.transaction(write=False) as db:
        approvals = db.scalars(select(AuditEvent).where(AuditEvent.action == "approve")).all()
    assert approvals == []


def test_a_revision_sends_a_submitted_session_back_to_its_technician(lab: Lab) -> None:
    sid = submitted_session(lab)["id"]
    _revise(lab, sid)
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "changed"
    # Not approvable even with the new result's id: the technician must submit again.
    fresh = lab.post(f"/api/v1/sessions/{sid}/approve", approval(lab, sid), role=Role.REVIEWER)
    assert fresh.status_code == 409 and "changed" in fresh.json()["detail"]

    queue = lab.client.get("/reviews", headers={"accept": "text/html", **lab.auth(Role.REVIEWER)})
    assert queue.status_code == 200
    changed = queue.text.split('id="changed-h"', 1)[1].split("</section>", 1)[0]
    assert f"CS-{sid:06d}" in changed and "changed after submission" in changed
    assert "correction of set 2: E re-read" in changed

    with lab.database.transaction(write=False) as db:
        events = db.scalars(
            select(AuditEvent).where(AuditEvent.action == "changed_after_submission")
        ).all()
    assert [(e.before, e.after and e.after["status"]) for e in events] == [
        ({"status": "submitted"}, "changed")
    ]

    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200
    certificate = approve(lab, sid)
    assert certificate["result_id"] == lab.get(f"/api/v1/sessions/{sid}/result").json()["id"]


def _technician(lab: Lab) -> Principal:
    return Principal(
        lab.user_ids[Role.TECHNICIAN],
        "technician@lab.test",
        "Technician Person",
        Role.TECHNICIAN,
        "cli",
    )


def _wait_for_lock_waiter(lab: Lab) -> None:
    """Until the approval waits for the session's row lock (PostgreSQL shows it)."""
    deadline = time.monotonic() + 60  # only stops a hang; nothing here measures speed
    with lab.database.write_engine.connect() as connection:
        while time.monotonic() < deadline:
            waiting = connection.execute(
                text(
                    "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database() "
                    "AND wait_event_type = 'Lock'"
                )
            ).scalar_one()
            connection.rollback()
            if waiting:
                return
            time.sleep(0.05)
    raise AssertionError("the approval never waited for the session's lock")


def test_a_revision_landing_while_the_approval_waits_is_seen_by_it(lab: Lab) -> None:
    """The race of the issue: the reviewer's approval arrives while a correction holds the
    session's lock; once the correction commits, the approval checks against it."""
    sid = submitted_session(lab)["id"]
    seen = approval(lab, sid)
    answers: list[Any] = []
    approving = threading.Thread(
        target=lambda: answers.append(
            lab.post(f"/api/v1/sessions/{sid}/approve", seen, role=Role.REVIEWER)
        )
    )
    revision = ReadingSetRevise.model_validate({**WRONG_SIDE, "reason": "E re-read"})
    with lab.database.transaction() as db:
        revise_reading_set(db, _technician(lab), sid, 2, revision)
        approving.start()
        if lab.backend == "postgres":
            _wait_for_lock_waiter(lab)
        # On SQLite the correction holds the write lock (BEGIN IMMEDIATE): the approval's
        # transaction cannot begin before this one commits, whenever it was sent.
    approving.join(timeout=120)
    assert not approving.is_alive()
    [refused] = answers
    assert refused.status_code == 409, refused.text
    assert refused.json()["current_result_id"] != seen["result_id"]
    assert _counts(lab) == (0, 0)
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "changed"


def test_a_correction_after_the_approval_is_refused(lab: Lab) -> None:
    sid = submitted_session(lab)["id"]
    approve(lab, sid)
    late = lab.post(
        f"/api/v1/sessions/{sid}/reading-sets/2/revisions", {**WRONG_SIDE, "reason": "late"}
    )
    assert late.status_code == 409, late.text
    assert _counts(lab) == (1, 1)
