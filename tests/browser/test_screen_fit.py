"""What must fit on screen, measured in Chromium at 1280 px: the instrument's calibration
history with its file cell, and a long name in the top bar."""

from __future__ import annotations

import datetime as dt
from typing import Any

import httpx
import pytest

from tests.api.conftest import PASSWORD
from tests.browser.conftest import Server, Shots, new_page, sign_in

pytestmark = pytest.mark.browser

PDF = b"%PDF-1.4\n1 0 obj<<>>endobj\ntrailer<<>>\n%%EOF\n"


def _comparator_with_history(server: Server) -> dict[str, Any]:
    """A comparator (the kind with the most constants: the widest history) with two
    calibrations: the older with its certificate file under a long name, the newer without."""
    today = dt.date.today()
    serial = server.unique("CMP")
    instrument = server.api(
        "POST",
        "/api/v1/instruments",
        {
            "kind": "comparator",
            "name": f"Comparator {serial}",
            "serial": serial,
            "certificate_number": f"CAL-{serial}-A",
            "calibrated_on": (today - dt.timedelta(days=400)).isoformat(),
            "due_on": (today - dt.timedelta(days=35)).isoformat(),
            "coordinate_u_mm": 0.0015,
            "scale_error_ppm": 4.5,
            "scale_error_u_ppm": 1.0,
            "squareness_arcsec": 2.0,
            "squareness_u_arcsec": 0.5,
        },
    )
    base = f"/api/v1/instruments/{instrument['id']}/calibrations"
    first = server.api("GET", base)["items"][0]
    response = httpx.put(
        f"{server.url}{base}/{first['id']}/file",
        params={"file_name": "calibration-certificate-comparator-2025-annual-recalibration.pdf"},
        content=PDF,
        headers={"Authorization": f"Bearer {server.token}", "Content-Type": "application/pdf"},
        timeout=30,
    )
    assert response.is_success, response.text
    server.api(
        "POST",
        base,
        {
            "certificate_number": f"CAL-{serial}-B",
            "calibrated_on": (today - dt.timedelta(days=10)).isoformat(),
            "due_on": (today + dt.timedelta(days=355)).isoformat(),
            "coordinate_u_mm": 0.0014,
            "scale_error_ppm": 4.2,
            "scale_error_u_ppm": 1.0,
            "squareness_arcsec": 1.8,
            "squareness_u_arcsec": 0.5,
            "reason": "annual recalibration",
        },
    )
    return dict(instrument)


def test_the_calibration_history_and_its_file_cell_fit_the_card(
    browser: Any, server: Server, shot: Shots
) -> None:
    instrument = _comparator_with_history(server)
    page = new_page(browser)
    sign_in(page, server, "admin")
    page.goto(f"{server.url}/instruments/{instrument['id']}")
    shot(page, "history")
    fit = page.evaluate(
        """() => {
        const card = document.querySelector('#history');
        const table = card.querySelector('table');
        const cells = [...table.querySelectorAll('td.file-cell')];
        return {
          card: card.getBoundingClientRect().right,
          table: table.getBoundingClientRect().right,
          scroll: document.documentElement.scrollWidth,
          width: window.innerWidth,
          cells: cells.map(c => ({
            inner: [...c.querySelectorAll('a, input, button')]
              .map(e => e.getBoundingClientRect().right),
            right: c.getBoundingClientRect().right,
            overflows: c.scrollWidth > c.clientWidth + 1,
          })),
        };
    }"""
    )
    assert len(fit["cells"]) == 2, "one file cell a calibration"
    assert fit["table"] <= fit["card"] + 0.5, fit
    assert fit["scroll"] <= fit["width"], "the page scrolls sideways"
    for cell in fit["cells"]:
        assert not cell["overflows"], fit
        assert all(right <= cell["right"] + 0.5 for right in cell["inner"]), fit


def test_a_long_name_is_shown_whole_in_the_top_bar(
    browser: Any, server: Server, shot: Shots
) -> None:
    name = "Maria-Magdalena Fernández de Córdoba y Villavicencio-Hohenberg"
    email = server.unique("longname") + "@lab.test"
    server.api(
        "POST",
        "/api/v1/users",
        {"email": email, "name": name, "role": "reviewer", "password": PASSWORD},
    )
    for width in (1280, 800):
        page = new_page(browser, width=width)
        page.goto(server.url + "/login")
        page.get_by_label("E-mail").fill(email)
        page.get_by_label("Password").fill(PASSWORD)
        page.get_by_role("button", name="Sign in").click()
        page.wait_for_url(server.url + "/")
        shot(page, f"top-bar-{width}")
        who = page.locator(".topbar .who")
        assert name in who.inner_text() and "reviewer" in who.inner_text()
        fit = who.evaluate(
            """e => ({
            clipped: e.scrollWidth > e.clientWidth + 1,
            right: e.getBoundingClientRect().right,
            bar: e.closest('.topbar').getBoundingClientRect().right,
            scroll: document.documentElement.scrollWidth,
        })"""
        )
        assert not fit["clipped"], f"the name is cut at {width} px: {fit}"
        assert fit["right"] <= fit["bar"] + 0.5 and fit["scroll"] <= width, fit
        page.context.close()
