"""The horizon pages as a browser without JavaScript drives them (posts with the CSRF
token, 303 redirects), and the htmx fragments the progress bar and paging use."""

from __future__ import annotations

import re
import time
import xml.etree.ElementTree as ET

import httpx
import numpy as np
import pytest

from tests.api.conftest import PASSWORD, Lab
from tests.horizon.conftest import FORWARD_AFT, accept_calibration, flight_csv, register, stand
from tests.pages.conftest import Browser
from tests.reductions.horizon_simulation import SimCamera, simulate_flight

CAMERA = {
    "label": "forward",
    "serial": "HC-9",
    "focal_length_mm": "100",
    "mount_azimuth_deg": "90.3",
    "mount_elevation_deg": "0.5",
    "mount_roll_deg": "-0.4",
}


def _upload(browser: Browser, camera_id: int, content: str, **fields: str) -> httpx.Response:
    return browser.client.post(
        f"/cameras/{camera_id}/horizon/import",
        data={
            "flown_on": "2026-05-01",
            "film_orientation": "negative",
            **fields,
            "csrf_token": browser.csrf,
        },
        files={"file": ("sortie.csv", content.encode(), "text/csv")},
        headers={"Accept": "text/html"},
        follow_redirects=False,
    )


def _finished(browser: Browser, location: str) -> str:
    for _ in range(200):
        fragment = browser.client.get(location, headers={"HX-Request": "true"}).text
        if "hx-trigger" not in fragment:
            return fragment
        time.sleep(0.05)
    raise AssertionError("the import did not finish")


def test_register_a_horizon_camera(page_lab: Lab, technician: Browser) -> None:
    camera = page_lab.camera()
    page = technician.get(f"/cameras/{camera['id']}/horizon")
    assert page.status_code == 200 and "Register a horizon camera" in page.text
    refused = technician.post(
        f"/cameras/{camera['id']}/horizon/cameras", CAMERA | {"mount_roll_deg": "east"}
    )
    assert refused.status_code == 422
    assert re.search(r'id="err-mount_roll_deg">Enter a number', refused.text)
    done = technician.post(f"/cameras/{camera['id']}/horizon/cameras", CAMERA)
    assert done.status_code == 303
    assert done.headers["location"] == f"/cameras/{camera['id']}/horizon?saved=1"
    page = technician.get(done.headers["location"])
    assert "HC-9" in page.text and "entered, not calibrated here" in page.text
    again = technician.post(f"/cameras/{camera['id']}/horizon/cameras", CAMERA)
    assert again.status_code == 422 and "already has a horizon camera" in again.text


def test_forms_need_the_csrf_token_and_the_role(
    page_lab: Lab, technician: Browser, viewer: Browser
) -> None:
    camera = page_lab.camera()
    forged = technician.client.post(
        f"/cameras/{camera['id']}/horizon/cameras",
        data=CAMERA,
        headers={"Accept": "text/html"},
        follow_redirects=False,
    )
    assert forged.status_code == 403
    assert "Register a horizon camera" not in viewer.get(f"/cameras/{camera['id']}/horizon").text
    assert viewer.post(f"/cameras/{camera['id']}/horizon/cameras", CAMERA).status_code == 403
    assert viewer.get(f"/cameras/{camera['id']}/horizon/import").status_code == 403


def test_import_with_progress_then_the_flight_page(page_lab: Lab, technician: Browser) -> None:
    camera = page_lab.camera()
    register(page_lab, camera["id"], FORWARD_AFT)
    form = technician.get(f"/cameras/{camera['id']}/horizon/import")
    assert 'enctype="multipart/form-data"' in form.text and "aft.x1_mm" in form.text
    flight = simulate_flight(
        np.random.default_rng(3), 150, FORWARD_AFT, points=(2, 3), min_span_mm=30.0
    )
    response = _upload(technician, camera["id"], flight_csv(flight, FORWARD_AFT))
    assert response.status_code == 303
    location = response.headers["location"]
    page = technician.get(location)
    assert page.status_code == 200 and 'id="import-progress"' in page.text
    fragment = _finished(technician, location)
    assert "<html" not in fragment and "Imported 150 exposures" in fragment
    flight_link = re.search(r'href="(/horizon/flights/\d+)"', fragment)
    assert flight_link
    page = technician.get(flight_link[1])
    assert page.status_code == 200
    svgs = re.findall(r"<svg.*?</svg>", page.text, flags=re.S)
    assert len(svgs) == 2
    for svg in svgs:
        ET.fromstring(svg)
    assert (
        ": attitude</title>" in svgs[0] and "tolerance-band" in svgs[0] and "<polyline" in svgs[0]
    )
    assert "No warnings" in page.text
    assert "Exposures 1–100 of 150" in page.text and "?offset=100" in page.text
    more = technician.client.get(f"{flight_link[1]}?offset=100", headers={"HX-Request": "true"})
    assert "Exposures 101–150 of 150" in more.text and "<svg" not in more.text
    listing = technician.get(f"/cameras/{camera['id']}/horizon")
    assert flight_link[1] in listing.text


def test_a_refused_file_is_listed_by_line_and_column(page_lab: Lab, technician: Browser) -> None:
    camera = page_lab.camera()
    register(page_lab, camera["id"], FORWARD_AFT)
    content = "frame,altitude_ft,forward.x1_mm,forward.y1_mm\nA,10000,-25,one\n"
    response = _upload(technician, camera["id"], content)
    fragment = _finished(technician, response.headers["location"])
    assert "nothing of it was stored" in fragment
    assert re.search(
        r'<td class="num">2</td><td class="num">4 <span class="mono">forward.y1_mm', fragment
    )
    missing = technician.client.post(
        f"/cameras/{camera['id']}/horizon/import",
        data={"flown_on": "", "csrf_token": technician.csrf},
        headers={"Accept": "text/html"},
        follow_redirects=False,
    )
    assert missing.status_code == 422
    assert 'id="err-flown_on">This is required' in missing.text
    assert 'id="err-file"' in missing.text


def test_warnings_appear_on_the_flight_page(page_lab: Lab, technician: Browser) -> None:
    camera = page_lab.camera()
    register(page_lab, camera["id"], FORWARD_AFT[:1])
    content = (
        "frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm\n"
        "W1,,-25,1.039217,25,0.091212\n"
        "W2,10000,-2,0.95,2,0.88\n"
        "W3,10000,-25,1.039217,25,0.091212\n"
    )
    response = _upload(technician, camera["id"], content)
    fragment = _finished(technician, response.headers["location"])
    link = re.search(r'href="(/horizon/flights/\d+)"', fragment)
    assert link
    page = technician.get(link[1]).text
    for text in ("altitude missing", "points too close", "Give the flying height"):
        assert text in page


def _stand_csv(exposures: list[dict[str, object]]) -> str:
    lines = [
        "# levelled stand, 2026-04-02",
        "frame,altitude_ft,roll_deg,pitch_deg,x1_mm,y1_mm,x2_mm,y2_mm,x3_mm,y3_mm",
    ]
    for e in exposures:
        points = [c for p in e["points_mm"] for c in p]  # type: ignore[attr-defined]
        cells = [e["id"], e["altitude_ft"], e["roll_deg"], e["pitch_deg"], *points]
        lines.append(",".join(repr(c) if isinstance(c, float) else str(c) for c in cells))
    return "\n".join(lines) + "\n"


def _calibrate(
    browser: Browser, camera_id: int, horizon_camera_id: int, content: str
) -> httpx.Response:
    return browser.client.post(
        f"/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}/calibrations",
        data={"calibrated_on": "2026-04-02", "method": "stand", "csrf_token": browser.csrf},
        files={"file": ("stand.csv", content.encode(), "text/csv")},
        headers={"Accept": "text/html"},
        follow_redirects=False,
    )


def test_calibrate_a_mount_from_a_stand_file(
    page_lab: Lab, admin: Browser, technician: Browser
) -> None:
    truth = SimCamera("forward", 100.0, 91.234, 1.1, -0.8)
    camera = page_lab.camera()
    made = register(page_lab, camera["id"], [SimCamera("forward", 100.0, 90.0, 0.0, 0.0)])[0]
    content = _stand_csv(stand(truth, 8, np.random.default_rng(2)))
    assert _calibrate(technician, camera["id"], made["id"], content).status_code == 403
    done = _calibrate(admin, camera["id"], made["id"], content)
    assert done.status_code == 303, done.text
    api = f"/api/v1/cameras/{camera['id']}/horizon-cameras/{made['id']}"
    assert page_lab.get(api).json()["mount_calibration_id"] is None
    calibration_id = page_lab.get(f"{api}/mount-calibrations").json()["items"][0]["id"]
    page = admin.get(f"/cameras/{camera['id']}/horizon").text
    assert "awaiting acceptance" in page and f"Accept calibration {calibration_id}" in page
    accept = (
        f"/cameras/{camera['id']}/horizon/cameras/{made['id']}/calibrations/{calibration_id}/accept"
    )
    assert technician.post(accept, {}).status_code == 403
    own = admin.post(accept, {"password": PASSWORD})
    assert own.status_code == 403 and "a second person must accept it" in own.text
    accept_calibration(page_lab, api, calibration_id)
    mount = page_lab.get(api).json()
    assert mount["mount_deg"]["azimuth"] == pytest.approx(truth.azimuth_deg, abs=1e-9)
    assert mount["mount_calibration_id"] is not None
    page = admin.get(f"/cameras/{camera['id']}/horizon").text
    assert "91.2340°" in page and "levelled test stand" in page and "current" in page


def test_a_refused_stand_file_is_placed_by_line_and_column(page_lab: Lab, admin: Browser) -> None:
    camera = page_lab.camera()
    made = register(page_lab, camera["id"], FORWARD_AFT[:1])[0]
    good = stand(FORWARD_AFT[0], 3, np.random.default_rng(3))
    content = _stand_csv(good).replace(f"{good[1]['roll_deg']!r}", "steep", 1)
    refused = _calibrate(admin, camera["id"], made["id"], content)
    assert refused.status_code == 422
    assert re.search(r"line 4, column 3 \(<span class=\"mono\">roll_deg", refused.text)
    parallel = _stand_csv([dict(good[0], id=f"S{i}") for i in range(3)])
    refused = _calibrate(admin, camera["id"], made["id"], parallel)
    assert refused.status_code == 422 and "parallel" in refused.text
    calibrations = page_lab.get(
        f"/api/v1/cameras/{camera['id']}/horizon-cameras/{made['id']}/mount-calibrations"
    ).json()["items"]
    assert calibrations == []
