"""Correcting and retiring a horizon camera, and reducing a flight again, as a browser
without JavaScript does it: form posts with the CSRF token, 303 redirects, HTML back."""

from __future__ import annotations

import numpy as np

from app.auth.principal import Principal
from app.auth.roles import Role
from app.horizon.schemas.flights import ReductionCreate
from app.horizon.service import reduction_jobs
from tests.api.conftest import Lab
from tests.horizon.conftest import (
    FORWARD_AFT,
    accept_calibration,
    flight_csv,
    import_flight,
    register,
    stand,
    wait_for,
)
from tests.pages.conftest import Browser
from tests.reductions.horizon_simulation import simulate_flight


def _form(camera: dict[str, object], **changes: str) -> dict[str, str]:
    mount = camera["mount_deg"]
    assert isinstance(mount, dict)
    values = {
        "label": str(camera["label"]),
        "serial": str(camera["serial"] or ""),
        "focal_length_mm": repr(camera["focal_length_mm"]),
        "mount_azimuth_deg": repr(mount["azimuth"]),
        "mount_elevation_deg": repr(mount["elevation"]),
        "mount_roll_deg": repr(mount["roll"]),
        "notes": "",
    }
    return values | changes


def test_correct_and_retire_a_horizon_camera(
    page_lab: Lab, technician: Browser, viewer: Browser
) -> None:
    camera = page_lab.camera()
    forward = register(page_lab, camera["id"], FORWARD_AFT[:1])[0]
    path = f"/cameras/{camera['id']}/horizon/cameras/{forward['id']}"
    listing = technician.get(f"/cameras/{camera['id']}/horizon")
    assert f'href="{path}"' in listing.text
    page = technician.get(path)
    assert page.status_code == 200 and "Correct this camera" in page.text
    assert 'value="100.0"' in page.text
    # Without a reason nothing is saved, and the form says so next to the field.
    refused = technician.post(path, _form(forward, focal_length_mm="101.5"))
    assert refused.status_code == 422
    assert 'id="err-reason">Say why the camera is corrected' in refused.text
    done = technician.post(path, _form(forward, focal_length_mm="101.5", reason="mistyped"))
    assert done.status_code == 303 and done.headers["location"] == f"{path}?saved=1"
    page = technician.get(done.headers["location"])
    assert "Saved as revision 2" in page.text and "mistyped" in page.text
    api = page_lab.get(f"/api/v1/cameras/{camera['id']}/horizon-cameras/{forward['id']}").json()
    assert api["focal_length_mm"] == 101.5 and api["mount_deg"] == forward["mount_deg"]
    # Viewers read the history but get no forms, and may not post them.
    seen = viewer.get(path)
    assert "mistyped" in seen.text and "Correct this camera" not in seen.text
    assert viewer.post(path, _form(forward, reason="x")).status_code == 403
    assert viewer.post(f"{path}/retire", {"reason": "x"}).status_code == 403
    assert technician.post(f"{path}/retire", {"reason": ""}).status_code == 422
    retired = technician.post(f"{path}/retire", {"reason": "replaced by HC-12"})
    assert retired.status_code == 303
    page = technician.get(path)
    assert "Retired on" in page.text and "Correct this camera" not in page.text
    assert "replaced by HC-12" in page.text


def test_reduce_a_flight_again_from_its_page(
    page_lab: Lab, technician: Browser, viewer: Browser
) -> None:
    rng = np.random.default_rng(5)
    flight = simulate_flight(rng, 40, FORWARD_AFT, points=(2, 3))
    camera = page_lab.camera()
    forward, _aft = register(page_lab, camera["id"], FORWARD_AFT)
    job = import_flight(page_lab, camera["id"], flight_csv(flight, FORWARD_AFT))
    path = f"/horizon/flights/{job['flight_id']}"
    page = technician.get(path)
    assert "Result set 1 of 1" in page.text and "Reduce again" in page.text
    assert "Since this set was reduced" not in page.text
    assert "Reduce again" not in viewer.get(path).text
    base = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{forward['id']}"
    body = {
        "calibrated_on": "2026-06-01",
        "method": "stand",
        "exposures": stand(FORWARD_AFT[0], 8, rng),
    }
    calibration = page_lab.post(f"{base}/mount-calibrations", body, role=Role.ADMIN).json()
    accept_calibration(page_lab, base, calibration["id"])
    page = technician.get(path)
    assert f"forward: mount calibration {calibration['id']} is newer" in page.text
    refused = technician.post(f"{path}/reductions", {"reason": ""})
    assert refused.status_code == 422 and "nothing was stored" in refused.text
    assert viewer.post(f"{path}/reductions", {"reason": "x"}).status_code == 403
    done = technician.post(f"{path}/reductions", {"reason": "forward calibrated"})
    assert done.status_code == 303 and done.headers["location"].startswith("/horizon/reductions/")
    job_page = done.headers["location"]
    job_id = int(job_page.rsplit("/", 1)[1])
    job = wait_for(page_lab, f"/api/v1/horizon-reductions/{job_id}")
    assert job["status"] == "succeeded", job
    progress = technician.get(job_page)
    assert "Reduced again: result set 2" in progress.text
    assert f'href="{path}?reduced=1"' in progress.text
    assert viewer.get(job_page).status_code == 200
    page = technician.get(f"{path}?reduced=1")
    assert "Result set 2 of 2" in page.text and "forward calibrated" in page.text
    assert "Since this set was reduced" not in page.text
    old = technician.get(f"{path}?set=1")
    assert "Result set 1 of 2" in old.text and "A newer result set exists" in old.text
    assert "Since this set was reduced" in old.text
    assert technician.get(f"{path}?set=9").status_code == 404


def test_the_focal_length_uncertainty_on_the_forms(page_lab: Lab, technician: Browser) -> None:
    camera = page_lab.camera()
    forward = register(page_lab, camera["id"], FORWARD_AFT[:1])[0]
    path = f"/cameras/{camera['id']}/horizon/cameras/{forward['id']}"
    api = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{forward['id']}"
    assert 'name="focal_length_u_mm"' in technician.get(path).text
    refused = technician.post(path, _form(forward, focal_length_u_mm="-1", reason="u(f)"))
    assert refused.status_code == 422 and 'id="err-focal_length_u_mm"' in refused.text
    done = technician.post(path, _form(forward, focal_length_u_mm="0.005", reason="u(f)"))
    assert done.status_code == 303
    now = page_lab.get(api).json()
    assert (now["focal_length_u_mm"], now["revision"]) == (0.005, 2)
    assert "u 0.005 mm" in technician.get(path).text
    # Registered with one from the start.
    listing = f"/cameras/{camera['id']}/horizon/cameras"
    second = _form(forward, label="aft", focal_length_u_mm="0.01")
    assert technician.post(listing, second).status_code == 303
    listed = page_lab.get(f"/api/v1/cameras/{camera['id']}/horizon-cameras").json()["items"]
    assert {c["label"]: c["focal_length_u_mm"] for c in listed} == {"aft": 0.01, "forward": 0.005}


def test_the_flight_page_says_it_is_being_reduced_again(page_lab: Lab, technician: Browser) -> None:
    camera = page_lab.camera()
    register(page_lab, camera["id"], FORWARD_AFT)
    flight = simulate_flight(np.random.default_rng(9), 6, FORWARD_AFT, points=(2, 3))
    flight_id = import_flight(page_lab, camera["id"], flight_csv(flight, FORWARD_AFT))["flight_id"]
    path = f"/horizon/flights/{flight_id}"
    assert "Being reduced again" not in technician.get(path).text
    actor = Principal(
        page_lab.user_ids[Role.TECHNICIAN], "technician@lab.test", "T", Role.TECHNICIAN, "cli"
    )
    # A job queued (its worker not started): the page says so and links to it.
    with page_lab.database.transaction() as db:
        job = reduction_jobs.create_job(db, actor, flight_id, ReductionCreate(reason="queued"))
    page = technician.get(path).text
    assert "Being reduced again (queued): 0 of 6 exposures" in page
    assert f'href="/horizon/reductions/{job.id}"' in page
    assert "Result set 1 of 1" in page
