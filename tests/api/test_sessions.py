"""A fiducial session through the REST API, on SQLite and PostgreSQL."""

from __future__ import annotations

import datetime as dt

from sqlalchemy import func, select

from app.auth.roles import Role
from app.sessions.models import Reading, ReadingSet, Result
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING, Lab


def _count(lab: Lab, model: type) -> int:
    with lab.database.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).select_from(model)) or 0)


def test_paper_session_submits_and_stores_a_reproducible_result(lab: Lab) -> None:
    session = lab.session()
    sid = session["id"]
    assert session["status"] == "draft"
    assert session["reference"] == f"CS-{sid:06d}"
    for body in (PAPER_CONTROL, PAPER_MEASURING):
        response = lab.post(f"/api/v1/sessions/{sid}/reading-sets", body)
        assert response.status_code == 201, response.text

    submitted = lab.post(f"/api/v1/sessions/{sid}/submit", {})
    assert submitted.status_code == 200, submitted.text
    result = submitted.json()
    assert round(result["detail"]["theta_arcsec"], 1) == 6.2
    assert round(result["detail"]["controls"][0]["theta_arcsec"], 1) == -1.0
    assert result["verdict"] == "pass"
    assert result["algorithm_version"].startswith("fiducial-")
    assert len(result["inputs_sha256"]) == 64
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "submitted"

    stored = lab.get(f"/api/v1/sessions/{sid}/result").json()
    assert stored == result
    again = lab.post("/api/v1/reductions/fiducial", stored["inputs"])
    assert again.status_code == 200
    assert again.json() == stored["detail"], "same inputs must give the identical result"


def test_submitted_session_cannot_be_edited_in_place(lab: Lab) -> None:
    sid = lab.session()["id"]
    lab.post(f"/api/v1/sessions/{sid}/reading-sets", PAPER_MEASURING)
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200

    patched = lab.patch(f"/api/v1/sessions/{sid}", {"temperature_c": 25.0})
    assert patched.status_code == 409
    assert "revision" in patched.json()["detail"]
    added = lab.post(f"/api/v1/sessions/{sid}/reading-sets", PAPER_CONTROL)
    assert added.status_code == 409
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 409


def test_correction_is_a_new_revision_and_a_new_result(lab: Lab) -> None:
    sid = lab.session()["id"]
    wrong = {**PAPER_MEASURING, "readings": {**PAPER_MEASURING["readings"], "S": -6.05}}
    lab.post(f"/api/v1/sessions/{sid}/reading-sets", PAPER_CONTROL)
    lab.post(f"/api/v1/sessions/{sid}/reading-sets", wrong)
    first = lab.post(f"/api/v1/sessions/{sid}/submit", {}).json()
    assert any(w["code"] == "negative_reading" for w in first["detail"]["warnings"])

    no_reason = lab.post(f"/api/v1/sessions/{sid}/reading-sets/2/revisions", PAPER_MEASURING)
    assert no_reason.status_code == 422
    assert no_reason.json()["errors"][0]["field"] == "reason"

    fixed = lab.post(
        f"/api/v1/sessions/{sid}/reading-sets/2/revisions",
        {**PAPER_MEASURING, "reason": "S was read on the wrong side"},
    )
    assert fixed.status_code == 201, fixed.text
    assert fixed.json()["revision"] == 2

    history = lab.get(f"/api/v1/sessions/{sid}/reading-sets").json()
    assert [(s["set_number"], s["revision"], s["current"]) for s in history] == [
        (1, 1, True),
        (2, 1, False),
        (2, 2, True),
    ]
    old = history[1]
    assert old["readings"]["S"] == -6.05, "the replaced revision stays readable"
    assert history[2]["replaces_id"] == old["id"]
    assert history[2]["reason"] == "S was read on the wrong side"

    results = lab.get(f"/api/v1/sessions/{sid}/results").json()
    assert [r["sequence"] for r in results] == [1, 2]
    assert results[0]["detail"] == first["detail"], "the first result stays as it was"
    assert round(results[1]["detail"]["theta_arcsec"], 1) == 6.2
    assert "wrong side" in results[1]["reason"]
    assert lab.get(f"/api/v1/sessions/{sid}/result").json()["sequence"] == 2


def test_overdue_instrument_is_refused_at_submit_naming_it_and_its_date(lab: Lab) -> None:
    instrument = lab.microscope()
    sid = lab.session(instrument=instrument)["id"]
    lab.post(f"/api/v1/sessions/{sid}/reading-sets", PAPER_MEASURING)
    yesterday = dt.date.today() - dt.timedelta(days=1)
    response = lab.client.patch(
        f"/api/v1/instruments/{instrument['id']}",
        json={
            "calibrated_on": (yesterday - dt.timedelta(days=365)).isoformat(),
            "due_on": yesterday.isoformat(),
        },
        headers=lab.auth(Role.ADMIN),
    )
    assert response.status_code == 200, response.text

    refused = lab.post(f"/api/v1/sessions/{sid}/submit", {})
    assert refused.status_code == 422
    problem = refused.json()
    assert refused.headers["content-type"].startswith("application/problem+json")
    assert problem["errors"][0]["field"] == "instrument_id"
    assert "Measuring microscope M1" in problem["detail"]
    assert yesterday.isoformat() in problem["detail"]
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "draft"
    assert _count(lab, Result) == 0, "a refused submit stores nothing"


def test_session_with_overdue_instrument_cannot_be_created(lab: Lab) -> None:
    old = dt.date.today() - dt.timedelta(days=400)
    instrument = lab.microscope(
        serial="M-OLD",
        calibrated_on=old.isoformat(),
        due_on=(old + dt.timedelta(days=365)).isoformat(),
    )
    camera = lab.camera()
    response = lab.post(
        "/api/v1/sessions",
        {
            "camera_id": camera["id"],
            "method": "superposition",
            "instrument_id": instrument["id"],
            "specification_id": lab.specification_id(),
        },
    )
    assert response.status_code == 422
    assert response.json()["errors"][0]["rule"] == "calibration_due"


def test_bad_reading_sets_are_refused_whole(lab: Lab) -> None:
    sid = lab.session()["id"]
    path = f"/api/v1/sessions/{sid}/reading-sets"
    missing = {**PAPER_MEASURING, "readings": {"N": 1.0, "W": 1.0, "S": 1.0}}
    response = lab.post(path, missing)
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"] == "readings.E"
    bad_orientation = {**PAPER_MEASURING, "orientation": "NE"}
    response = lab.post(path, bad_orientation)
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"] == "orientation"
    nan = (
        b'{"orientation": "W", "unit": "div", "readings": {"N": NaN, "W": 1.0, "S": 1.0, "E": 1.0}}'
    )
    response = lab.client.post(
        path, content=nan, headers={**lab.auth(Role.TECHNICIAN), "content-type": "application/json"}
    )
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"].startswith("readings.N")
    assert _count(lab, ReadingSet) == 0
    assert _count(lab, Reading) == 0


def test_lists_paginate_and_filter(lab: Lab) -> None:
    first = lab.camera(serial="CAM-A")
    second = lab.camera(serial="CAM-B")
    instrument = lab.microscope()
    for camera in (first, second, second):
        lab.session(camera=camera, instrument=instrument)
    page = lab.get("/api/v1/sessions", params={"limit": 2}).json()
    assert len(page["items"]) == 2 and page["next_offset"] == 2
    rest = lab.get("/api/v1/sessions", params={"limit": 2, "offset": 2}).json()
    assert len(rest["items"]) == 1 and rest["next_offset"] is None
    by_serial = lab.get("/api/v1/sessions", params={"camera_serial": "CAM-B"}).json()
    assert [s["camera_serial"] for s in by_serial["items"]] == ["CAM-B", "CAM-B"]
    drafts = lab.get("/api/v1/sessions", params={"status": "submitted"}).json()
    assert drafts["items"] == []
    today = dt.date.today().isoformat()
    dated = lab.get(
        "/api/v1/sessions", params={"performed_from": today, "performed_to": today}
    ).json()
    assert len(dated["items"]) == 3


def test_a_deep_page_is_the_same_slice_of_the_list_with_every_filter(lab: Lab) -> None:
    # A page past the first skips its offset in the index (app.sessions.queries.listing):
    # it must hold exactly the rows the whole list holds there, filtered as asked.
    cameras = [lab.camera(serial="DEEP-A"), lab.camera(serial="DEEP-B")]
    instrument = lab.microscope()
    for i in range(7):
        lab.session(camera=cameras[i % 3 == 0], instrument=instrument)
    for params in (
        {},
        {"camera_serial": "DEEP-B"},
        {"camera_id": cameras[0]["id"]},
        {"status": "draft"},
    ):
        whole = lab.get("/api/v1/sessions", params={**params, "limit": 200}).json()["items"]
        assert whole, params
        for offset in range(1, len(whole) + 1):
            page = lab.get("/api/v1/sessions", params={**params, "limit": 2, "offset": offset})
            assert page.json()["items"] == whole[offset : offset + 2], (params, offset)
