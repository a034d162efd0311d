"""Every role's top bar fits one line at 1280 px, on the dashboard and on the 404 page,
which keeps it; the recall list and a method document open from the bar's Lab menu.
Measured in Chromium: every item of the bar shares one row, and the bar is no taller than
one row of it and its padding. Numbered screenshots of each role's pages."""

from __future__ import annotations

from typing import Any

import pytest

from tests.browser.conftest import Server, Shots, new_page, open_lab_menu, sign_in

pytestmark = pytest.mark.browser

# The bar's rows as the page lays them out: its own items (brand, nav, sign-out form)
# and the items inside the nav and the form, each as [top, bottom].
MEASURE = """() => {
  const bar = document.querySelector(".topbar");
  const boxes = (selector) => [...bar.querySelectorAll(selector)]
    .map((e) => e.getBoundingClientRect())
    .filter((r) => r.width > 0)
    .map((r) => [r.top, r.bottom]);
  const style = getComputedStyle(bar);
  return {
    bar: bar.getBoundingClientRect().height,
    padding: parseFloat(style.paddingTop) + parseFloat(style.paddingBottom)
      + parseFloat(style.borderBottomWidth),
    items: boxes(":scope > *, :scope > nav > a, :scope > nav > details > summary, .signout > *"),
  };
}"""


def _assert_one_line(page: Any, where: str) -> None:
    measured = page.evaluate(MEASURE)
    items = measured["items"]
    assert len(items) >= 6, (where, measured)
    tallest = max(bottom - top for top, bottom in items)
    # One row: every item overlaps every other vertically, and the bar holds one row.
    highest_top = max(top for top, _ in items)
    lowest_bottom = min(bottom for _, bottom in items)
    assert highest_top < lowest_bottom, f"{where}: the bar wraps onto a second line: {measured}"
    assert measured["bar"] <= tallest + measured["padding"] + 1, (where, measured)


@pytest.mark.parametrize("role", ["technician", "reviewer", "admin", "viewer"])
def test_every_roles_bar_fits_one_line_and_the_404_page_keeps_it(
    browser: Any, server: Server, shot: Shots, role: str
) -> None:
    page = new_page(browser, width=1280)
    sign_in(page, server, role)
    _assert_one_line(page, f"{role}: dashboard")
    shot(page, "dashboard")

    missing = page.goto(server.url + "/no-such-page")
    assert missing is not None and missing.status == 404
    assert page.locator('nav[aria-label="Main"]').is_visible()
    assert page.get_by_role("button", name="Sign out").is_visible()
    _assert_one_line(page, f"{role}: 404 page")
    shot(page, "not-found-keeps-the-bar")

    open_lab_menu(page, "Recalls")
    page.wait_for_url(server.url + "/recalls")
    assert page.get_by_role("heading", name="Due for recalibration").is_visible()
    _assert_one_line(page, f"{role}: recalls")
    shot(page, "recalls")

    open_lab_menu(page, "Method documents")
    page.get_by_role("link", name="Method: the angle between the fiducial axes").click()
    page.get_by_role("link", name="The quantity and its sign").first.click()
    assert page.url.endswith("/methods/fiducial#the-quantity-and-its-sign")
    assert page.locator("#the-quantity-and-its-sign").is_visible()
    _assert_one_line(page, f"{role}: method document")
    shot(page, "method-document")
    page.context.close()
