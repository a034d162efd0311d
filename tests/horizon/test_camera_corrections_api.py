"""Horizon cameras corrected with history (on SQLite and PostgreSQL): a correction is a
new revision with its reason, audited before and after; a retired camera leaves its label
free and is offered for no import; the database refuses to change a revision."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from sqlalchemy import select, text
from sqlalchemy.exc import DBAPIError

from app.audit.models import AuditEvent
from app.auth.roles import Role
from tests.api.conftest import Lab
from tests.horizon.conftest import (
    FORWARD_AFT,
    flight_csv,
    import_flight,
    reduced_set,
    register,
    stand,
    upload,
)
from tests.reductions.horizon_simulation import simulate_flight


def _base(camera_id: int, horizon_camera: dict[str, Any]) -> str:
    return f"/api/v1/cameras/{camera_id}/horizon-cameras/{horizon_camera['id']}"


def test_a_correction_is_a_revision_with_its_reason(lab: Lab) -> None:
    camera = lab.camera()
    forward = register(lab, camera["id"], FORWARD_AFT[:1])[0]
    base = _base(camera["id"], forward)
    assert forward["revision"] == 1 and forward["retired"] is False
    response = lab.patch(base, {"focal_length_mm": 101.5, "reason": "focal length mistyped"})
    assert response.status_code == 200, response.text
    now = response.json()
    assert now["focal_length_mm"] == 101.5 and now["revision"] == 2
    assert now["mount_deg"] == forward["mount_deg"]
    revisions = lab.get(f"{base}/revisions").json()["items"]
    assert [r["revision"] for r in revisions] == [2, 1]
    assert [r["focal_length_mm"] for r in revisions] == [101.5, 100.0]
    assert revisions[0]["reason"] == "focal length mistyped"
    assert revisions[1]["reason"] == "registered"
    assert revisions[0]["created_by_id"] is not None
    with lab.database.transaction(write=False) as db:
        event = db.scalars(
            select(AuditEvent)
            .where(AuditEvent.entity_type == "horizon_camera", AuditEvent.action == "update")
            .order_by(AuditEvent.id.desc())
        ).first()
    assert event is not None
    assert event.before == {"focal_length_mm": 100.0, "revision": 1}
    assert event.after is not None
    assert event.after["focal_length_mm"] == 101.5
    assert event.after["reason"] == "focal length mistyped"
    # A correction that changes nothing makes no revision.
    same = lab.patch(base, {"focal_length_mm": 101.5, "reason": "again"}).json()
    assert same["revision"] == 2
    # An entered mount replaces a calibrated one (and names no calibration).
    mount = {"azimuth": 90.0, "elevation": 0.1, "roll": 0.0}
    moved = lab.patch(base, {"mount_deg": mount, "reason": "nominal mount"}).json()
    assert moved["mount_deg"] == mount and moved["revision"] == 3
    assert moved["mount_calibration_id"] is None


def test_corrections_are_checked_and_need_a_reason(lab: Lab) -> None:
    camera = lab.camera()
    forward = register(lab, camera["id"], FORWARD_AFT)[0]
    base = _base(camera["id"], forward)
    missing = lab.patch(base, {"focal_length_mm": 99.0})
    assert missing.status_code == 422
    assert [e["field"] for e in missing.json()["errors"]] == ["reason"]
    blank = lab.patch(base, {"focal_length_mm": 99.0, "reason": "   "})
    assert blank.status_code == 422
    bad = lab.patch(base, {"focal_length_mm": -1.0, "label": "a b", "reason": "x"})
    assert bad.status_code == 422
    assert {e["field"] for e in bad.json()["errors"]} == {"focal_length_mm", "label"}
    null = lab.patch(base, {"focal_length_mm": None, "reason": "x"})
    assert null.status_code == 422
    assert null.json()["errors"][0]["field"] == "focal_length_mm"
    clash = lab.patch(base, {"label": "aft", "reason": "rename"})
    assert clash.status_code == 409
    assert lab.get(base).json()["label"] == "forward"
    assert len(lab.get(f"{base}/revisions").json()["items"]) == 1


def test_a_retired_camera_frees_its_label_and_is_not_imported(lab: Lab) -> None:
    camera = lab.camera()
    forward, aft = register(lab, camera["id"], FORWARD_AFT)
    base = _base(camera["id"], forward)
    assert lab.post(f"{base}/retire", {}).status_code == 422
    response = lab.post(f"{base}/retire", {"reason": "entered twice"})
    assert response.status_code == 200, response.text
    retired = response.json()
    assert retired["retired"] is True and retired["retired_at"] is not None
    assert retired["revision"] == 2
    assert lab.get(f"{base}/revisions").json()["items"][0]["retired"] is True
    # Retired for good: no correction, no second retirement, no calibration.
    assert lab.patch(base, {"notes": "x", "reason": "late"}).status_code == 409
    assert lab.post(f"{base}/retire", {"reason": "again"}).status_code == 409
    exposures = stand(FORWARD_AFT[0], 4, np.random.default_rng(1))
    calibration = {"calibrated_on": "2026-06-01", "method": "stand", "exposures": exposures}
    assert lab.post(f"{base}/mount-calibrations", calibration, role=Role.ADMIN).status_code == 409
    # The label is free for a new camera; both are listed, the old one as retired.
    new = register(lab, camera["id"], FORWARD_AFT[:1])[0]
    assert new["id"] != forward["id"]
    listed = lab.get(f"/api/v1/cameras/{camera['id']}/horizon-cameras").json()["items"]
    assert [(c["label"], c["retired"]) for c in listed] == [
        ("aft", False),
        ("forward", True),
        ("forward", False),
    ]
    # A second camera in service may not take the label.
    again = lab.post(
        f"/api/v1/cameras/{camera['id']}/horizon-cameras",
        {"label": "forward", "focal_length_mm": 100.0, "mount_deg": forward["mount_deg"]},
    )
    assert again.status_code == 409
    # An import uses the camera in service under the label, not the retired one.
    flight = simulate_flight(np.random.default_rng(3), 5, FORWARD_AFT, points=(2, 3))
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    assert job["status"] == "succeeded", job
    used = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}").json()["reduction"]["cameras"]
    assert {c["label"]: c["horizon_camera_id"] for c in used} == {
        "forward": new["id"],
        "aft": aft["id"],
    }
    assert all(c["camera_revision"] == 1 for c in used)


def test_a_body_with_only_retired_cameras_takes_no_import(lab: Lab) -> None:
    camera = lab.camera()
    forward = register(lab, camera["id"], FORWARD_AFT[:1])[0]
    lab.post(f"{_base(camera['id'], forward)}/retire", {"reason": "wrong body"})
    flight = simulate_flight(np.random.default_rng(4), 3, FORWARD_AFT[:1], points=(2, 2))
    response = upload(lab, camera["id"], flight_csv(flight, FORWARD_AFT[:1]))
    assert response.status_code == 422, response.text


def test_revisions_are_append_only_in_the_database(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT[:1])
    with pytest.raises(DBAPIError), lab.database.transaction() as db:
        db.execute(text("UPDATE horizon_camera_revision SET focal_length_mm = 1.0"))
    with pytest.raises(DBAPIError), lab.database.transaction() as db:
        db.execute(text("DELETE FROM horizon_camera_revision"))


@pytest.mark.parametrize("role", [Role.VIEWER])
def test_corrections_are_for_technicians(lab: Lab, role: Role) -> None:
    camera = lab.camera()
    forward = register(lab, camera["id"], FORWARD_AFT[:1])[0]
    base = _base(camera["id"], forward)
    body = {"notes": "x", "reason": "y"}
    assert lab.client.patch(base, json=body).status_code == 401
    assert lab.patch(base, body, role=role).status_code == 403
    assert lab.post(f"{base}/retire", {"reason": "y"}, role=role).status_code == 403
    assert lab.get(f"{base}/revisions", role=role).status_code == 200
    assert lab.client.get(f"{base}/revisions").status_code == 401


def test_a_flight_keeps_the_revision_it_was_reduced_with(lab: Lab) -> None:
    camera = lab.camera()
    forward, _aft = register(lab, camera["id"], FORWARD_AFT)
    flight = simulate_flight(np.random.default_rng(6), 8, FORWARD_AFT, points=(2, 3))
    job = import_flight(lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    flight_path = f"/api/v1/horizon-flights/{job['flight_id']}"
    before = lab.get(f"{flight_path}/results").json()
    base = _base(camera["id"], forward)
    lab.patch(base, {"focal_length_mm": 101.5, "reason": "focal length mistyped"})
    used = lab.get(flight_path).json()["reduction"]["cameras"]
    forward_used = next(c for c in used if c["label"] == "forward")
    assert (forward_used["focal_length_mm"], forward_used["camera_revision"]) == (100.0, 1)
    after = lab.get(f"{flight_path}/results").json()
    assert after["items"] == before["items"]
    assert after["changed_since"] == ["forward: corrected since (now revision 2, this set used 1)"]
    made = reduced_set(lab, job["flight_id"], {"reason": "focal length corrected"})
    forward_now = next(c for c in made["cameras"] if c["label"] == "forward")
    assert (forward_now["focal_length_mm"], forward_now["camera_revision"]) == (101.5, 2)
    # Retiring it afterwards changes nothing a reduction uses: the new set stays current.
    retired = lab.patch(base, {"retired": True, "reason": "replaced"})
    assert retired.status_code == 200 and retired.json()["retired"] is True
    assert lab.get(f"{flight_path}/results").json()["changed_since"] == []
    with lab.database.transaction(write=False) as db:
        actions = list(
            db.scalars(
                select(AuditEvent.action)
                .where(
                    AuditEvent.entity_type == "horizon_camera",
                    AuditEvent.entity_id == str(forward["id"]),
                )
                .order_by(AuditEvent.id)
            )
        )
    assert actions == ["create", "update", "retire"]
