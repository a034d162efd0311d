"""The recall list from real certificates: which interval applies, due dates at month ends,
overdue first, the customer's contact, the bound on the window; the same list as a page,
as CSV and as the dashboard's card."""

from __future__ import annotations

import calendar
import csv
import datetime as dt
import io
from dataclasses import dataclass
from typing import Any

import pytest

from app.auth.roles import Role
from app.recalls.service import MAX_WITHIN_DAYS
from tests.api.conftest import Lab
from tests.certificates.conftest import approve, submitted_session


def _today() -> dt.date:
    return dt.datetime.now(dt.UTC).date()


def _months_later(day: dt.date, months: int) -> dt.date:
    # Worked out here independently of camcal's own add_months.
    year, month = divmod(day.month - 1 + months, 12)
    year, month = day.year + year, month + 1
    return dt.date(year, month, min(day.day, calendar.monthrange(year, month)[1]))


def _last_31st(on: dt.date) -> dt.date:
    day = on
    while day.day != 31:
        day -= dt.timedelta(days=1)
    return day


def _page(lab: Lab, path: str, **params: str) -> Any:
    """A page as a browser asks for it, with the viewer's token."""
    headers = {**lab.auth(Role.VIEWER), "accept": "text/html"}
    return lab.client.get(path, params=params, headers=headers)


def _customer(lab: Lab, name: str) -> dict[str, Any]:
    response = lab.post(
        "/api/v1/customers",
        {
            "name": name,
            "contact_name": f"{name} Contact",
            "contact_email": f"office@{name.lower().replace(' ', '-')}.test",
            "contact_phone": "+1 703 555 0100",
        },
    )
    assert response.status_code == 201, response.text
    return dict(response.json())


def _certified(lab: Lab, camera: dict[str, Any], performed_on: dt.date, **fields: Any) -> str:
    session = submitted_session(lab, camera=camera, performed_on=performed_on.isoformat(), **fields)
    return str(approve(lab, session["id"])["number"])


@dataclass
class Cameras:
    overdue: dict[str, Any]
    month_end: dict[str, Any]
    agreed: dict[str, Any]
    by_specification: dict[str, Any]
    month_end_due: dt.date
    numbers: dict[str, str]


def _cameras(lab: Lab) -> Cameras:
    """Four certified cameras, each with its interval from a different place."""
    today = _today()
    customer = _customer(lab, "Aero Survey")
    overdue = lab.camera(
        serial="RC8-OVER", customer_id=customer["id"], calibration_interval_months=1
    )
    # The last 31st (at most 61 days back, inside the microscope's calibration), and an
    # interval that ends in a month too short for it, still ahead.
    thirty_first = _last_31st(today)
    months = next(
        n
        for n in range(3, 13)
        if _months_later(thirty_first, n).day < 31 and _months_later(thirty_first, n) > today
    )
    month_end = lab.camera(
        serial="=RC8-END", customer_id=customer["id"], calibration_interval_months=months
    )
    agreed = lab.camera(serial="RC8-AGREED", customer_id=_customer(lab, "Photo Map")["id"])
    by_spec = lab.camera(serial="RC8-SPEC", customer_id=customer["id"])
    numbers = {
        "overdue": _certified(lab, overdue, today - dt.timedelta(days=95)),
        "month_end": _certified(lab, month_end, thirty_first),
        "agreed": _certified(
            lab,
            agreed,
            today,
            recalibration_requested=True,
            recalibration_interval_months=18,
        ),
        "by_specification": _certified(lab, by_spec, today),
    }
    return Cameras(
        overdue, month_end, agreed, by_spec, _months_later(thirty_first, months), numbers
    )


def _set_specification_default(lab: Lab, months: int | None) -> None:
    response = lab.patch(
        f"/api/v1/specifications/{lab.specification_id()}",
        {"default_interval_months": months},
        role=Role.ADMIN,
    )
    assert response.status_code == 200, response.text
    assert response.json()["default_interval_months"] == months


def test_the_recall_list_orders_overdue_first_with_the_interval_and_contact_that_apply(
    lab: Lab,
) -> None:
    cams = _cameras(lab)
    today = _today()
    # The specification has no default yet: the camera certified against it alone has
    # no due date, and is not recalled at all.
    listed = lab.get("/api/v1/recalls", params={"within_days": MAX_WITHIN_DAYS}).json()
    assert "RC8-SPEC" not in [r["camera_serial"] for r in listed["items"]]

    _set_specification_default(lab, 24)
    listed = lab.get("/api/v1/recalls", params={"within_days": MAX_WITHIN_DAYS}).json()
    assert listed["on"] == today.isoformat() and listed["within_days"] == MAX_WITHIN_DAYS
    items = {r["camera_serial"]: r for r in listed["items"]}
    assert [r["camera_serial"] for r in listed["items"]] == [
        "RC8-OVER",
        "=RC8-END",
        "RC8-AGREED",
        "RC8-SPEC",
    ]
    overdue = items["RC8-OVER"]
    assert overdue["due_on"] == _months_later(today - dt.timedelta(days=95), 1).isoformat()
    assert overdue["overdue"] is True and overdue["days_left"] < 0
    assert overdue["interval_source"] == "camera" and overdue["interval_months"] == 1
    assert overdue["certificate_number"] == cams.numbers["overdue"]
    assert (overdue["customer_name"], overdue["contact_name"], overdue["contact_phone"]) == (
        "Aero Survey",
        "Aero Survey Contact",
        "+1 703 555 0100",
    )
    assert overdue["contact_email"] == "office@aero-survey.test"

    month_end = items["=RC8-END"]
    assert month_end["due_on"] == cams.month_end_due.isoformat()
    assert month_end["days_left"] == (cams.month_end_due - today).days
    assert not month_end["overdue"]

    agreed = items["RC8-AGREED"]
    assert (agreed["interval_months"], agreed["interval_source"]) == (18, "certificate")
    assert agreed["due_on"] == _months_later(today, 18).isoformat()

    by_spec = items["RC8-SPEC"]
    assert (by_spec["interval_months"], by_spec["interval_source"]) == (24, "specification")
    assert by_spec["due_on"] == _months_later(today, 24).isoformat()

    # The window: today only leaves the overdue camera; the default (60 days) likewise
    # unless the month-end camera falls inside it.
    soon = lab.get("/api/v1/recalls", params={"within_days": 0}).json()["items"]
    assert [r["camera_serial"] for r in soon] == ["RC8-OVER"]
    default = lab.get("/api/v1/recalls").json()
    assert default["within_days"] == 60
    expected = ["RC8-OVER"] + (["=RC8-END"] if month_end["days_left"] <= 60 else [])
    assert [r["camera_serial"] for r in default["items"]] == expected

    # The camera's own interval, given later, takes precedence over the certificate's.
    changed = lab.patch(f"/api/v1/cameras/{cams.agreed['id']}", {"calibration_interval_months": 6})
    assert changed.status_code == 200 and changed.json()["calibration_interval_months"] == 6
    again = {
        r["camera_serial"]: r
        for r in lab.get("/api/v1/recalls", params={"within_days": MAX_WITHIN_DAYS}).json()["items"]
    }
    assert again["RC8-AGREED"]["due_on"] == _months_later(today, 6).isoformat()
    assert again["RC8-AGREED"]["interval_source"] == "camera"


@pytest.mark.parametrize("within_days", [-1, MAX_WITHIN_DAYS + 1, "soon"])
def test_a_window_out_of_bounds_is_a_problem_naming_the_field(
    sqlite_lab: Lab, within_days: object
) -> None:
    response = sqlite_lab.get("/api/v1/recalls", params={"within_days": within_days})
    assert response.status_code == 422
    assert response.headers["content-type"].startswith("application/problem+json")
    assert [e["field"] for e in response.json()["errors"]] == ["within_days"]


@pytest.mark.parametrize("months", [0, 121, 2.5])
def test_a_cameras_interval_is_bounded(sqlite_lab: Lab, months: object) -> None:
    response = sqlite_lab.post(
        "/api/v1/cameras",
        {
            "make": "Wild",
            "model": "RC8",
            "serial": "RC8-BOUND",
            "format_width_mm": 230.0,
            "format_height_mm": 230.0,
            "fiducial_distance_mm": 226.0,
            "calibration_interval_months": months,
        },
    )
    assert response.status_code == 422
    assert [e["field"] for e in response.json()["errors"]] == ["calibration_interval_months"]


def test_the_page_the_csv_and_the_dashboard_show_the_same_list(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    cams = _cameras(lab)
    _set_specification_default(lab, 24)

    page = _page(lab, "/recalls", within_days="1830")
    assert page.status_code == 200
    html = page.text
    order = [html.index(f'href="/cameras/{c["id"]}"') for c in (cams.overdue, cams.month_end)]
    assert order == sorted(order)
    assert "Calibration overdue" in html and "office@aero-survey.test" in html
    assert 'href="/recalls/export.csv?within_days=1830"' in html

    exported = lab.get("/recalls/export.csv", params={"within_days": "1830"})
    assert exported.status_code == 200
    assert exported.headers["content-type"].startswith("text/csv")
    assert "attachment" in exported.headers["content-disposition"]
    rows = list(csv.DictReader(io.StringIO(exported.text)))
    # Spreadsheet-safe: the serial that starts like a formula is text.
    assert [r["camera_serial"] for r in rows] == ["RC8-OVER", "'=RC8-END", "RC8-AGREED", "RC8-SPEC"]
    assert rows[0]["status"] == "overdue"
    # A phone number in international form starts with "+": text too, not a formula.
    assert rows[0]["contact_phone"] == "'+1 703 555 0100"
    assert rows[1]["due_on"] == cams.month_end_due.isoformat()
    assert rows[0]["camera_url"].endswith(f"/cameras/{cams.overdue['id']}")

    dashboard = _page(lab, "/").text
    card = dashboard[dashboard.index('id="recalls-card"') :]
    card = card[: card.index("</section>")]
    assert "RC8-OVER" in card and "RC8-SPEC" not in card  # 24 months away
    assert 'href="/recalls"' in card

    camera_page = _page(lab, f"/cameras/{cams.overdue['id']}").text
    assert "Next calibration due" in camera_page and cams.numbers["overdue"] in camera_page


@pytest.mark.parametrize("within_days", ["-3", "1831", "soon", "99999999999"])
def test_the_page_refuses_a_window_out_of_bounds_beside_the_field(
    sqlite_lab: Lab, within_days: str
) -> None:
    page = _page(sqlite_lab, "/recalls", within_days=within_days)
    assert page.status_code == 422
    assert 'id="err-within_days">give a whole number of days from 0 to 1830' in page.text or (
        'id="err-within_days">give a number of days from 0 to 1830' in page.text
    )
    assert 'aria-invalid="true"' in page.text
    exported = sqlite_lab.get("/recalls/export.csv", params={"within_days": within_days})
    assert exported.status_code == 422


def test_empty_states_say_what_is_true(sqlite_lab: Lab) -> None:
    page = _page(sqlite_lab, "/recalls").text
    assert "No camera has a due date yet" in page
    dashboard = _page(sqlite_lab, "/").text
    assert "No camera has a due date yet" in dashboard


def test_an_amendment_keeps_the_due_date_and_a_revocation_withdraws_it(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    today = _today()
    camera = lab.camera(
        serial="RC8-AMEND",
        customer_id=_customer(lab, "Amend Co")["id"],
        calibration_interval_months=12,
    )
    calibrated_on = today - dt.timedelta(days=30)
    number = _certified(lab, camera, calibrated_on)
    due = _months_later(calibrated_on, 12).isoformat()

    def listed() -> dict[str, Any]:
        items = lab.get("/api/v1/recalls", params={"within_days": MAX_WITHIN_DAYS}).json()
        return {r["camera_serial"]: r for r in items["items"]}

    amended = lab.post(
        f"/api/v1/certificates/{number}/amend", {"reason": "Customer's address"}, Role.REVIEWER
    )
    assert amended.status_code == 201, amended.text
    amendment = amended.json()["number"]
    entry = listed()["RC8-AMEND"]
    # Issued again later, for the same calibration: the due date does not move.
    assert (entry["certificate_number"], entry["due_on"]) == (amendment, due)

    revoked = lab.post(
        f"/api/v1/certificates/{amendment}/revoke", {"reason": "Issued in error"}, Role.REVIEWER
    )
    assert revoked.status_code == 200, revoked.text
    assert "RC8-AMEND" not in listed()
