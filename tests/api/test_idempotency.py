"""Idempotency-Key on POST: a retry replays, another body with the same key is refused."""

from __future__ import annotations

from sqlalchemy import func, select

from app.auth.roles import Role
from app.sessions.models import ReadingSet
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING, Lab


def _sets(lab: Lab) -> int:
    with lab.database.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).select_from(ReadingSet)) or 0)


def test_a_retry_replays_the_first_response(lab: Lab) -> None:
    sid = lab.session()["id"]
    path = f"/api/v1/sessions/{sid}/reading-sets"
    headers = {**lab.auth(Role.TECHNICIAN), "Idempotency-Key": "set-1-attempt"}
    first = lab.client.post(path, json=PAPER_CONTROL, headers=headers)
    again = lab.client.post(path, json=PAPER_CONTROL, headers=headers)
    assert first.status_code == again.status_code == 201
    assert again.json() == first.json()
    assert again.headers["Idempotent-Replayed"] == "true"
    assert _sets(lab) == 1, "the retry wrote nothing"

    other = lab.client.post(path, json=PAPER_MEASURING, headers=headers)
    assert other.status_code == 422
    assert other.json()["errors"][0]["field"] == "Idempotency-Key"
    assert _sets(lab) == 1


def test_keys_belong_to_their_credential(lab: Lab) -> None:
    sid = lab.session()["id"]
    path = f"/api/v1/sessions/{sid}/reading-sets"
    for role in (Role.TECHNICIAN, Role.REVIEWER):
        response = lab.client.post(
            path, json=PAPER_CONTROL, headers={**lab.auth(role), "Idempotency-Key": "same"}
        )
        assert response.status_code == 201
        assert "Idempotent-Replayed" not in response.headers
    assert _sets(lab) == 2


def test_a_failed_request_leaves_its_key_unused(lab: Lab) -> None:
    sid = lab.session()["id"]
    path = f"/api/v1/sessions/{sid}/submit"
    headers = {**lab.auth(Role.TECHNICIAN), "Idempotency-Key": "submit-1"}
    refused = lab.client.post(path, json={}, headers=headers)
    assert refused.status_code == 422, "nothing to submit yet"
    lab.post(f"/api/v1/sessions/{sid}/reading-sets", PAPER_MEASURING)
    accepted = lab.client.post(path, json={}, headers=headers)
    assert accepted.status_code == 200, accepted.text
    replay = lab.client.post(path, json={}, headers=headers)
    assert replay.json() == accepted.json()
