"""Finding and reviewing flights as a browser without JavaScript does: the Flights entry
of the top bar and its search, the exposures filtered by warning and the jump to a frame,
the plot's zoom, a report prepared and approved by a second person, and the image route."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from app.auth.roles import Role
from tests.api.conftest import PASSWORD, Lab
from tests.horizon.conftest import FORWARD_AFT, import_flight, register
from tests.pages.conftest import Browser, sign_in

FILE = (
    "frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm\n"
    "W1,,-25,1.039217,25,0.091212\n"
    "W2,10000,-2,0.95,2,0.88\n"
    + "".join(f"C{i},10000,-25,1.039217,25,0.091212\n" for i in range(3, 260))
)


def _flight(
    lab: Lab, *, customer: str | None = None, serial: str = "RC8-1001", flown_on: str = "2026-05-01"
) -> int:
    overrides = {"serial": serial}
    if customer:
        made = lab.post("/api/v1/customers", {"name": customer})
        assert made.status_code == 201, made.text
        overrides["customer_id"] = made.json()["id"]
    camera = lab.camera(**overrides)
    register(lab, camera["id"], FORWARD_AFT[:1])
    job = import_flight(lab, camera["id"], FILE, flown_on=flown_on, label=f"strip {serial}")
    assert job["status"] == "succeeded", job
    return int(job["flight_id"])


def test_flights_are_in_the_top_bar_and_found_by_camera_customer_and_date(
    page_lab: Lab, viewer: Browser
) -> None:
    first = _flight(page_lab, customer="Aerofoto GmbH", serial="RC8-1001", flown_on="2026-04-03")
    second = _flight(page_lab, serial="RC30-5", flown_on="2026-06-10")
    home = viewer.get("/").text
    assert '<a href="/horizon/flights">Flights</a>' in home
    page = viewer.get("/horizon/flights")
    assert page.status_code == 200 and 'aria-current="page"' in page.text
    assert f"/horizon/flights/{first}" in page.text and f"/horizon/flights/{second}" in page.text

    def found(query: str) -> set[int]:
        text = viewer.get(f"/horizon/flights?{query}").text
        return {int(m) for m in re.findall(r'href="/horizon/flights/(\d+)"', text)}

    assert found("camera=rc30") == {second}
    assert found("customer=aerofoto") == {first}
    assert found("flown_from=2026-05-01") == {second}
    assert found("flown_from=2026-04-01&flown_to=2026-04-30") == {first}
    assert found("camera=%25") == set()  # a wildcard is a character
    assert found("draft_report=true") == set()
    refused = viewer.get("/horizon/flights?flown_from=2026-13-01")
    assert refused.status_code == 422 and "give a date as YYYY-MM-DD" in refused.text
    backwards = viewer.get("/horizon/flights?flown_from=2026-05-01&flown_to=2026-04-01")
    assert "must not be before the first date" in backwards.text


def test_exposures_filter_by_warning_and_jump_to_a_frame(page_lab: Lab, viewer: Browser) -> None:
    flight_id = _flight(page_lab)
    path = f"/horizon/flights/{flight_id}"
    page = viewer.get(path).text
    assert '<option value="altitude_missing">' in page
    filtered = viewer.get(f"{path}?warning=altitude_missing").text
    assert "Exposures with the warning “altitude missing”: 1–1 of 1." in filtered
    assert 'id="frame-W1"' in filtered and 'id="frame-C3"' not in filtered
    jumped = viewer.get(f"{path}?frame=C150").text
    assert "Exposures 101–200 of 259" in jumped
    assert '<tr id="frame-C150" class="target">' in jumped
    missing = viewer.get(f"{path}?frame=NOPE").text
    assert "this flight has no frame &#39;NOPE&#39;" in missing or "no frame" in missing


def test_the_plot_zooms_and_is_an_image(page_lab: Lab, viewer: Browser) -> None:
    flight_id = _flight(page_lab)
    page = viewer.get(f"/horizon/flights/{flight_id}?first=10&last=40&cameras=true").text
    svg = re.search(r'<svg[^>]*class="drawing flight-plot".*?</svg>', page, flags=re.S)
    assert svg
    root = ET.fromstring(svg[0])
    desc = root.find("{http://www.w3.org/2000/svg}desc")
    assert desc is not None and "(31 of 259 exposures)" in (desc.text or "")
    assert (
        'value="10"' in page
        and 'id="f-cameras" name="cameras" type="checkbox" value="true" checked' in page
    )
    image = viewer.get(f"/horizon/flights/{flight_id}/plot.svg?tolerance_deg=1.5&first=2&last=3")
    assert image.status_code == 200 and image.headers["content-type"].startswith("image/svg+xml")
    assert "tolerance of 1.50°" in image.text
    assert viewer.get(f"/horizon/flights/{flight_id}/plot.svg?tolerance_deg=0").status_code == 422


def test_a_report_prepared_on_the_page_is_approved_by_a_second_person(
    page_lab: Lab, technician: Browser, admin: Browser, viewer: Browser
) -> None:
    flight_id = _flight(page_lab)  # imported by the technician
    path = f"/horizon/flights/{flight_id}"
    assert viewer.post(f"{path}/reports", {}).status_code == 403
    made = technician.post(f"{path}/reports", {"set": "1", "tilt_tolerance_deg": "2"})
    assert made.status_code == 303, made.text
    page = technician.get(made.headers["location"]).text
    assert "draft" in page and "Approve" not in page  # a technician cannot approve
    reviewer = sign_in(page_lab, Role.REVIEWER)
    approve = f"{path}/reports/1/approve"
    assert technician.post(approve, {}).status_code == 403
    # The reviewer prepares a second report: they may not approve it themselves.
    reviewer.post(f"{path}/reports", {"set": "1"})
    own = reviewer.post(f"{path}/reports/2/approve", {"password": PASSWORD})
    assert own.status_code == 403 and "You prepared" in own.text
    done = reviewer.post(approve, {"comment": "checked", "password": PASSWORD})
    assert done.status_code == 303, done.text
    page = admin.get(done.headers["location"]).text
    assert "approved</span> by Reviewer Person" in page
    assert f"/api/v1/horizon-flights/{flight_id}/reports/1/pdf" in page
    assert reviewer.post(approve, {"password": PASSWORD}).status_code == 409
    # Report 2 still awaits approval: the flight is found among those with a draft.
    awaiting = viewer.get("/horizon/flights?draft_report=true").text
    assert f'href="/horizon/flights/{flight_id}#reports" class="badge status-draft"' in awaiting
    pdf = viewer.get(f"/api/v1/horizon-flights/{flight_id}/reports/1/pdf")
    assert pdf.status_code == 200 and pdf.content.startswith(b"%PDF")
    without_csrf = reviewer.client.post(
        f"{path}/reports/2/approve", data={}, follow_redirects=False
    )
    assert without_csrf.status_code == 403
