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


CAMERA_FORM = {
    "make": "Wild",
    "model": "RC8",
    "serial": "RC8-FORM-1",
    "format_width_mm": "230",
    "format_height_mm": "230",
    "fiducial_distance_mm": "226",
}


def _cameras(lab: Lab) -> int:
    from app.cameras.models import CameraBody

    with lab.database.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).select_from(CameraBody)) or 0)


def test_a_form_post_replays_with_its_location(lab: Lab) -> None:
    headers = {**lab.auth(Role.TECHNICIAN), "Idempotency-Key": "form-1", "Accept": "text/html"}
    first = lab.client.post("/cameras", data=CAMERA_FORM, headers=headers, follow_redirects=False)
    assert first.status_code == 303, first.text
    assert first.headers["location"].startswith("/cameras/")
    again = lab.client.post("/cameras", data=CAMERA_FORM, headers=headers, follow_redirects=False)
    assert again.status_code == 303
    assert again.headers["location"] == first.headers["location"]
    assert again.headers["Idempotent-Replayed"] == "true"
    assert _cameras(lab) == 1
    other = {**CAMERA_FORM, "serial": "RC8-FORM-2"}
    refused = lab.client.post("/cameras", data=other, headers=headers, follow_redirects=False)
    assert refused.status_code == 422
    assert _cameras(lab) == 1


def test_a_multipart_post_is_keyed_by_its_fields_and_files(lab: Lab) -> None:
    headers = {**lab.auth(Role.TECHNICIAN), "Idempotency-Key": "multipart-1"}

    def post(attachment: bytes) -> object:
        return lab.client.post(
            "/cameras",
            data=CAMERA_FORM,
            files={"attachment": ("notes.txt", attachment, "text/plain")},
            headers={**headers, "Accept": "text/html"},
            follow_redirects=False,
        )

    first, again = post(b"the same file"), post(b"the same file")
    assert first.status_code == again.status_code == 303  # type: ignore[attr-defined]
    assert again.headers["location"] == first.headers["location"]  # type: ignore[attr-defined]
    assert again.headers["Idempotent-Replayed"] == "true"  # type: ignore[attr-defined]
    changed = post(b"another file")
    assert changed.status_code == 422  # type: ignore[attr-defined]
    assert _cameras(lab) == 1


def test_a_key_on_a_public_upload_is_not_read(lab: Lab) -> None:
    """The certificate check writes nothing, so the key has no use there: it is ignored
    (and not declared in the OpenAPI document), whoever sends it."""
    for headers in ({}, {"Authorization": "Bearer whatever"}, lab.auth(Role.TECHNICIAN)):
        response = lab.client.post(
            "/api/v1/verify/CAMCAL-2026-0001",
            files={"file": ("c.pdf", b"%PDF-1.7 not a certificate", "application/pdf")},
            headers={**headers, "Idempotency-Key": "verify-1"},
        )
        assert response.status_code == 200, response.text
        assert response.json()["found"] is False


def _records(lab: Lab) -> int:
    from app.idempotency.models import IdempotencyRecord

    with lab.database.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).select_from(IdempotencyRecord)) or 0)


def test_a_keyed_reduction_keeps_no_key_and_a_retry_is_computed_again(lab: Lab) -> None:
    """The stateless reductions store nothing, so the key is never claimed: not before the
    computation (a failed or interrupted one leaves no key to block or answer a retry),
    nor after it (a retry is computed again, never replayed)."""
    from app.calculations.fiducial_schemas import PAPER_REQUEST

    headers = {**lab.auth(Role.TECHNICIAN), "Idempotency-Key": "reduce-1"}
    broken = {**PAPER_REQUEST, "sets": []}
    for path, failing, good in (
        ("/api/v1/reductions/fiducial", broken, PAPER_REQUEST),
        ("/api/v1/reductions/horizon", {"exposures": []}, None),
    ):
        refused = lab.client.post(path, json=failing, headers=headers)
        assert refused.status_code == 422, refused.text
        assert "Idempotent-Replayed" not in refused.headers
        if good is None:
            continue
        first = lab.client.post(path, json=good, headers=headers)
        again = lab.client.post(path, json=good, headers=headers)
        assert first.status_code == again.status_code == 200, first.text
        assert "Idempotent-Replayed" not in again.headers
        assert again.json() == first.json()
    assert _records(lab) == 0


def test_a_key_whose_answer_was_lost_says_the_request_took_effect(lab: Lab) -> None:
    """A worker that stops between the commit and storing the answer leaves the claimed
    key without a response. Its writes committed with the claim, so a retry must neither
    run them again nor be told to wait for an answer that will never come."""
    import hashlib
    import json

    from app.idempotency.service import claim, keyed_request

    path = "/api/v1/customers"
    body = json.dumps({"name": "Aerofoto GmbH"}).encode()
    auth = lab.auth(Role.TECHNICIAN)
    with lab.database.transaction() as db:
        keyed = keyed_request(
            "customer-1", auth["Authorization"], "POST", path, hashlib.sha256(body).hexdigest()
        )
        claim(db, keyed, retention_s=3600)  # committed, and never completed
    retry = lab.client.post(
        path,
        content=body,
        headers={**auth, "Idempotency-Key": "customer-1", "Content-Type": "application/json"},
    )
    assert retry.status_code == 409, retry.text
    detail = retry.json()["detail"]
    assert "the request took effect" in detail and "rather than sending it again" in detail
    assert lab.get("/api/v1/customers").json()["items"] == []
