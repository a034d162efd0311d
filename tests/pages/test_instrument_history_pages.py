"""The instrument's page: its calibration history, the admin's form to enter a
calibration with its certificate file, the status in colour and in words, an overdue
instrument refused on the new-session form with the reason, and the wizard's field
sketches following a microscope's inverted image."""

from __future__ import annotations

import datetime as dt
import re

from app.auth.roles import Role
from tests.api.conftest import PAPER_CONTROL, Lab
from tests.pages.conftest import Browser, sign_in

TODAY = dt.date.today()
PDF = b"%PDF-1.4\n%%EOF\n"


def _day(days: int) -> str:
    return (TODAY + dt.timedelta(days=days)).isoformat()


RECALIBRATION = {
    "certificate_number": "CAL-M1-2027",
    "issuer": "National Metrology Lab",
    "calibrated_on": _day(-1),
    "due_on": _day(364),
    "division_mm": "0.0455",
    "division_u_mm": "0.00004",
    "reading_u_div": "0.05",
    "reason": "annual recalibration",
}


def test_the_admin_enters_a_recalibration_with_its_certificate_file(
    page_lab: Lab, admin: Browser, technician: Browser
) -> None:
    microscope = page_lab.microscope()
    page = f"/instruments/{microscope['id']}"
    shown = technician.get(page).text
    assert "Calibration history" in shown and "CAL-M1-2026" in shown
    assert "Enter a calibration" not in shown, "the form is the admin's"
    path = f"{page}/calibrations"
    assert technician.post(path, RECALIBRATION).status_code == 403

    files = {"file": ("cal-2027.pdf", PDF, "application/pdf")}
    done = admin.post(path, RECALIBRATION, files=files)
    assert done.status_code == 303, done.text
    after = admin.get(page).text
    history = after.split('id="history"', 1)[1].split("</section>", 1)[0]
    assert history.index("CAL-M1-2027") < history.index("CAL-M1-2026"), "newest first"
    assert "National Metrology Lab" in history and "cal-2027.pdf" in history
    assert "annual recalibration" in history
    link = re.search(rf'href="({page}/calibrations/\d+/file)"', history)
    assert link is not None
    assert technician.get(link[1]).content == PDF
    page_lab.client.cookies.clear()
    assert page_lab.client.get(link[1], follow_redirects=False).status_code in (303, 401)

    # The earlier calibration gets its file afterwards, once.
    earlier = re.search(rf'action="({page}/calibrations/\d+/file)"', history)
    assert earlier is not None
    attached = admin.post(earlier[1], {}, files={"file": ("old.pdf", PDF, "application/pdf")})
    assert attached.status_code == 303
    assert "old.pdf" in admin.get(page).text


def test_a_refused_calibration_says_why_next_to_the_field(page_lab: Lab, admin: Browser) -> None:
    microscope = page_lab.microscope()
    path = f"/instruments/{microscope['id']}/calibrations"
    bad = admin.post(path, {**RECALIBRATION, "due_on": _day(-5), "division_mm": ""})
    assert bad.status_code == 422
    assert re.search(r'id="err-due_on">[^<]*before', bad.text)
    assert re.search(r'id="err-division_mm">[^<]+', bad.text)
    not_pdf = admin.post(path, RECALIBRATION, files={"file": ("x.exe", b"MZ", "text/plain")})
    assert not_pdf.status_code == 422
    assert re.search(r'id="err-file">[^<]*PDF', not_pdf.text)
    history = admin.get(f"/instruments/{microscope['id']}").text.split('id="history"', 1)[1]
    assert "CAL-M1-2027" not in history.split("</section>", 1)[0], "nothing half-written"


def test_due_and_overdue_instruments_are_shown_in_colour_and_words(
    page_lab: Lab, technician: Browser
) -> None:
    overdue = page_lab.microscope(
        serial="M-OLD", name="Old microscope", calibrated_on=_day(-400), due_on=_day(-2)
    )
    page_lab.microscope(serial="M-SOON", name="Soon microscope", due_on=_day(5))
    listing = technician.get("/instruments").text
    assert re.search(r'<tr class="row-overdue[^"]*">\s*<td><a[^>]*>Old microscope', listing)
    assert re.search(r'<tr class="row-due-soon[^"]*">\s*<td><a[^>]*>Soon microscope', listing)
    assert "Calibration overdue" in listing or "overdue" in listing.lower()
    detail = technician.get(f"/instruments/{overdue['id']}").text
    assert 'class="badge status-overdue"' in detail
    assert "cannot be chosen for a new session" in detail
    # The new-session form offers it disabled and says why.
    camera = page_lab.camera()
    form = technician.get(
        "/sessions/new", params={"method": "superposition", "camera_id": camera["id"]}
    ).text
    choices = form.split('id="f-instrument_id"', 1)[1].split("</select>", 1)[0]
    option = re.search(rf'<option value="{overdue["id"]}"[^>]*>', choices)
    assert option is not None and "disabled" in option[0]
    assert "was due on" in form and _day(-2) in form


def test_the_field_sketches_follow_an_inverted_image(page_lab: Lab, admin: Browser) -> None:
    microscope = page_lab.microscope(serial="M-INV")
    assert admin.get(f"/instruments/{microscope['id']}").text.count("Erect") >= 1
    edit = admin.get(f"/instruments/{microscope['id']}/edit").text
    assert 'name="image_orientation"' in edit
    form = {
        "name": microscope["name"],
        "certificate_number": microscope["certificate_number"],
        "calibrated_on": microscope["calibrated_on"],
        "due_on": microscope["due_on"],
        "division_mm": "0.0454",
        "division_u_mm": "0.00005",
        "reading_u_div": "0.05",
        "image_orientation": "inverted",
        "active": "on",
    }
    assert admin.post(f"/instruments/{microscope['id']}", form).status_code == 303
    shown = admin.get(f"/instruments/{microscope['id']}").text
    assert "Inverted (turned through 180°)" in shown
    assert (
        len(page_lab.get(f"/api/v1/instruments/{microscope['id']}/calibrations").json()["items"])
        == 1
    ), "the orientation is no calibration"
    session = page_lab.session(instrument=microscope)
    page_lab.post(f"/api/v1/sessions/{session['id']}/reading-sets", PAPER_CONTROL)
    tech = sign_in(page_lab, Role.TECHNICIAN)
    wizard = tech.get(f"/sessions/{session['id']}/sets/new").text
    assert "guide-inverted" in wizard and "shows an inverted image" in wizard
    plain = page_lab.session(
        camera=page_lab.camera(serial="RC8-2"), instrument=page_lab.microscope(serial="M-ERECT")
    )
    assert "guide-inverted" not in tech.get(f"/sessions/{plain['id']}/sets/new").text
