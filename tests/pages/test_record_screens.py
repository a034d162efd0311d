"""Smaller truths of the record pages: the camera's u(s) goes into the budget and a
component nobody stated says so, small numbers print in fixed point, the fiducial layouts
read as words, the camera page names its customer, a camera waiting for review cannot be
edited, and the result of a certified session names its certificate and approver."""

from __future__ import annotations

from typing import Any

from app.reductions.number_text import GROUP_SPACE
from tests.api.conftest import Lab
from tests.certificates.conftest import approve, customer, submitted_session
from tests.pages.conftest import Browser
from tests.pages.test_preview_truth import _all, _html, _one, _text


def _budget(lab: Lab, session_id: int) -> dict[str, dict[str, Any]]:
    result = lab.get(f"/api/v1/sessions/{session_id}/result").json()
    return {line["name"]: line for line in result["detail"]["budget"]}


def _budget_rows(tech: Browser, session_id: int) -> dict[str, str]:
    page = _html(tech.get(f"/sessions/{session_id}/result").text)
    rows = page.xpath("//section[@aria-labelledby='h-budget']//tbody/tr")
    return {
        " ".join(r[0].text_content().split()): " ".join(r[2].text_content().split()) for r in rows
    }


def test_the_cameras_u_of_s_enters_the_budget(page_lab: Lab, technician: Browser) -> None:
    unstated = submitted_session(page_lab)
    lines = _budget(page_lab, unstated["id"])
    assert lines["distance between opposite marks"]["stated"] is False
    assert "not stated" in lines["distance between opposite marks"]["note"]
    assert _budget_rows(technician, unstated["id"])["distance between opposite marks"] == (
        "not stated"
    )
    # The camera form takes u(s); the next session's budget uses it.
    form = _html(technician.get("/cameras/new").text)
    assert _one(form, "#f-fiducial_distance_u_mm").get("name") == "fiducial_distance_u_mm"
    created = technician.post(
        "/cameras",
        {
            "make": "Wild",
            "model": "RC10",
            "serial": "RC10-77",
            "format_width_mm": "230",
            "format_height_mm": "230",
            "fiducial_layout": "side",
            "fiducial_distance_mm": "226",
            "fiducial_distance_u_mm": "0.002",
        },
    )
    assert created.status_code == 303, created.text
    found = page_lab.get("/api/v1/cameras", params={"serial": "RC10-77"}).json()["items"]
    camera = found[0]
    assert camera["fiducial_distance_u_mm"] == 0.002
    stated = submitted_session(page_lab, camera=camera)
    line = _budget(page_lab, stated["id"])["distance between opposite marks"]
    assert line["stated"] is True and line["standard_uncertainty_arcsec"] > 0
    assert "u = 0.002 mm for s" in line["note"]
    assert _budget_rows(technician, stated["id"])["distance between opposite marks"].endswith("″")
    # Out of range: refused at the field.
    refused = page_lab.patch(f"/api/v1/cameras/{camera['id']}", {"fiducial_distance_u_mm": 12})
    assert refused.status_code == 422
    assert refused.json()["errors"][0]["field"] == "fiducial_distance_u_mm"


def test_small_numbers_print_in_fixed_point(page_lab: Lab, admin: Browser) -> None:
    microscope = page_lab.microscope(division_u_mm=0.00005)
    page = admin.get(f"/instruments/{microscope['id']}").text
    assert "5e-05" not in page and f"0.000{GROUP_SPACE}05" in page


def test_the_fiducial_layouts_read_as_words(page_lab: Lab, technician: Browser) -> None:
    form = _html(technician.get("/cameras/new").text)
    options = [o.text_content() for o in form.xpath("//select[@id='f-fiducial_layout']/option")]
    assert options == ["Midside marks", "Corner marks", "Midside and corner marks"]


def test_the_camera_page_names_its_customer(page_lab: Lab, viewer: Browser) -> None:
    owner = customer(page_lab, "Survey Flights Ltd.")
    camera = page_lab.camera(serial="RC8-9001", customer_id=owner["id"])
    page = _html(viewer.get(f"/cameras/{camera['id']}").text)
    shown = _one(page, "#camera-customer")
    assert shown.text_content().strip() == "Survey Flights Ltd."
    assert shown.xpath(".//a/@href") == [f"/customers/{owner['id']}"]
    own = page_lab.camera(serial="RC8-9002")
    assert "laboratory's own" in _text(
        _html(viewer.get(f"/cameras/{own['id']}").text), "#camera-customer"
    )


def test_a_camera_waiting_for_review_cannot_be_edited(page_lab: Lab, technician: Browser) -> None:
    session = submitted_session(page_lab)
    camera_id = session["camera_id"]
    before = page_lab.get(f"/api/v1/cameras/{camera_id}").json()
    refused = page_lab.patch(f"/api/v1/cameras/{camera_id}", {"model": "RC10"})
    assert refused.status_code == 409
    assert refused.headers["content-type"].startswith("application/problem+json")
    assert f"{session['reference']} waits for review" in refused.json()["detail"]
    form = technician.get(f"/cameras/{camera_id}/edit")
    assert form.status_code == 409
    page = _html(form.text)
    assert "waits for review" in _text(page, "#error-summary")
    assert not page.xpath(f"//form[@action='/cameras/{camera_id}']")
    posted = technician.post(f"/cameras/{camera_id}", {**_form_of(before), "model": "RC10"})
    assert posted.status_code == 409 and "waits for review" in posted.text
    detail = _html(technician.get(f"/cameras/{camera_id}").text)
    assert "waits for review" in _text(detail, "#edit-refused")
    assert page_lab.get(f"/api/v1/cameras/{camera_id}").json()["model"] == before["model"]
    # Once reviewed, the camera is the lab's to correct again.
    approve(page_lab, session["id"])
    assert (
        page_lab.patch(f"/api/v1/cameras/{camera_id}", {"notes": "lens serviced"}).status_code
        == 200
    )


def _form_of(camera: dict[str, Any]) -> dict[str, str]:
    names = ("make", "model", "serial", "format_width_mm", "format_height_mm", "fiducial_layout")
    return {**{n: str(camera[n]) for n in names}, "fiducial_distance_mm": "226"}


def test_a_certified_result_names_its_certificate_and_approver(
    page_lab: Lab, viewer: Browser
) -> None:
    session = submitted_session(page_lab)
    result = _html(viewer.get(f"/sessions/{session['id']}/result").text)
    assert not _all(result, "#certified")
    certificate = approve(page_lab, session["id"])
    result = _html(viewer.get(f"/sessions/{session['id']}/result").text)
    block = _one(result, "#certified")
    assert block.xpath(".//a/@href") == [f"/certificates/{certificate['number']}"]
    assert _text(block, ".approver") == "Reviewer Person"
