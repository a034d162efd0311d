"""Horizon cameras and mount calibrations through the API, on SQLite and PostgreSQL:
roles, audit trail, and a simulated mount recovered from a simulated test stand."""

from __future__ import annotations

import numpy as np
import pytest
from sqlalchemy import select, text

from app.audit.models import AuditEvent
from app.auth.roles import Role
from tests.api.conftest import Lab
from tests.horizon.conftest import ARCSEC, FORWARD_AFT, accept_calibration, register, stand
from tests.reductions.horizon_simulation import SimCamera, c_to_level


def test_register_list_read(lab: Lab) -> None:
    camera = lab.camera()
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras"
    made = register(lab, camera["id"], FORWARD_AFT)
    assert made[0]["mount_deg"] == {"azimuth": 90.3, "elevation": 0.5, "roll": -0.4}
    assert made[0]["mount_calibration_id"] is None
    listed = lab.get(base).json()["items"]
    assert [c["label"] for c in listed] == ["aft", "forward"]
    one = lab.get(f"{base}/{made[1]['id']}").json()
    assert one["focal_length_mm"] == 88.0
    other = lab.camera(serial="RC8-2002")
    assert (
        lab.get(f"/api/v1/cameras/{other['id']}/horizon-cameras/{made[1]['id']}").status_code == 404
    )
    assert lab.get("/api/v1/cameras/999999/horizon-cameras").status_code == 404
    with lab.database.transaction(write=False) as db:
        events = db.scalars(
            select(AuditEvent).where(AuditEvent.entity_type == "horizon_camera")
        ).all()
    assert len(events) == 2 and events[0].after is not None
    assert events[0].actor_label == "technician@lab.test"


def test_labels_are_unique_per_body_and_plain(lab: Lab) -> None:
    camera = lab.camera()
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras"
    register(lab, camera["id"], FORWARD_AFT[:1])
    duplicate = {
        "label": "forward",
        "focal_length_mm": 100.0,
        "mount_deg": {"azimuth": 90, "elevation": 0, "roll": 0},
    }
    assert lab.post(base, duplicate).status_code == 409
    spaced = lab.post(base, duplicate | {"label": "fwd left"})
    assert spaced.status_code == 422 and spaced.json()["errors"][0]["field"] == "label"
    assert lab.post(base, duplicate | {"label": "left"}, role=Role.VIEWER).status_code == 403


def test_mount_calibration_recovers_a_simulated_mount(lab: Lab) -> None:
    rng = np.random.default_rng(77)
    truth = SimCamera("forward", 100.0, 91.234, 1.1, -0.8)
    camera = lab.camera()
    # Registered with a rough nominal mount: the calibration must not depend on it.
    nominal = SimCamera("forward", 100.0, 90.0, 0.0, 0.0)
    horizon_camera = register(lab, camera["id"], [nominal])[0]
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{horizon_camera['id']}"
    exposures = stand(truth, 12, rng)
    # Half of them give the vertical as a vector (any length) instead of roll and pitch.
    for e in exposures[::2]:
        up = c_to_level(np.zeros(1), [e.pop("pitch_deg")], [e.pop("roll_deg")])[0, 2, :]
        e["vertical"] = (2.5 * up).tolist()
    body = {"calibrated_on": "2026-04-02", "method": "stand", "exposures": exposures}
    assert lab.post(f"{base}/mount-calibrations", body).status_code == 403
    response = lab.post(f"{base}/mount-calibrations", body, role=Role.ADMIN)
    assert response.status_code == 201, response.text
    assert response.json()["current"] is False
    calibration = accept_calibration(lab, base, response.json()["id"])
    mount = calibration["mount_deg"]
    errors = np.array(
        [
            (mount["azimuth"] - truth.azimuth_deg + 180) % 360 - 180,
            mount["elevation"] - truth.elevation_deg,
            mount["roll"] - truth.roll_deg,
        ]
    )
    assert np.max(np.abs(errors)) * ARCSEC < 1e-6
    assert calibration["residual_rms_arcsec"] < 1e-6
    assert calibration["current"] is True
    assert len(calibration["exposures"]) == 12
    assert len(calibration["exposures"][0]["points_mm"]) == 3
    now = lab.get(base).json()
    assert now["mount_calibration_id"] == calibration["id"]
    assert now["mount_determined_on"] == "2026-04-02"
    assert now["mount_deg"] == mount
    listed = lab.get(f"{base}/mount-calibrations").json()["items"]
    assert [c["id"] for c in listed] == [calibration["id"]]
    with lab.database.transaction(write=False) as db:
        kinds = db.execute(
            text("SELECT entity_type, action FROM audit_event WHERE entity_type LIKE 'horizon%'")
        ).all()
    assert ("horizon_mount_calibration", "create") in kinds
    assert ("horizon_camera", "update") in kinds


def test_noisy_stand_within_stated_uncertainty(lab: Lab) -> None:
    rng = np.random.default_rng(5)
    truth = SimCamera("left", 120.0, 2.0, -1.5, 0.7)
    camera = lab.camera()
    horizon_camera = register(lab, camera["id"], [truth])[0]
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{horizon_camera['id']}"
    body = {
        "calibrated_on": "2026-04-03",
        "method": "triangulation",
        "exposures": stand(truth, 24, rng, noise_mm=0.002),
    }
    calibration = lab.post(f"{base}/mount-calibrations", body, role=Role.ADMIN).json()
    mount, u = calibration["mount_deg"], calibration["mount_u_arcsec"]
    for name, true in (
        ("azimuth", truth.azimuth_deg),
        ("elevation", truth.elevation_deg),
        ("roll", truth.roll_deg),
    ):
        off = abs((mount[name] - true + 180) % 360 - 180) * ARCSEC
        assert off < 5 * u[name], (name, off, u[name])


def test_mount_calibration_refusals_name_the_exposure(lab: Lab) -> None:
    camera = lab.camera()
    horizon_camera = register(lab, camera["id"], FORWARD_AFT[:1])[0]
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{horizon_camera['id']}"
    exposures = stand(FORWARD_AFT[0], 3, np.random.default_rng(1))
    same = [dict(exposures[0], id=f"S{i}") for i in range(3)]
    response = lab.post(
        f"{base}/mount-calibrations",
        {"calibrated_on": "2026-04-02", "method": "stand", "exposures": same},
        role=Role.ADMIN,
    )
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"] == "exposures"
    ambiguous = [dict(exposures[0], vertical=[0, 0, 1]), *exposures[1:]]
    response = lab.post(
        f"{base}/mount-calibrations",
        {"calibrated_on": "2026-04-02", "method": "stand", "exposures": ambiguous},
        role=Role.ADMIN,
    )
    assert response.status_code == 422
    assert response.json()["errors"][0]["field"] == "exposures[0]"
    # Nothing was stored, and the camera's mount is untouched.
    assert lab.get(f"{base}/mount-calibrations").json()["items"] == []
    assert lab.get(base).json()["mount_calibration_id"] is None


@pytest.mark.parametrize("role", [Role.VIEWER, Role.TECHNICIAN])
def test_reads_are_for_viewers_writes_for_technicians(lab: Lab, role: Role) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT[:1])
    assert lab.get(f"/api/v1/cameras/{camera['id']}/horizon-cameras", role=role).status_code == 200
    assert lab.client.get(f"/api/v1/cameras/{camera['id']}/horizon-cameras").status_code == 401
