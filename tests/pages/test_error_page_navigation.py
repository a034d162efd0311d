"""The error pages keep a signed-in person's bar (a 404 is not a dead end), and show a
stranger none; empty lists say what is true."""

from __future__ import annotations

from tests.api.conftest import Lab
from tests.pages.conftest import Browser

BAR = '<nav aria-label="Main">'


def test_a_404_and_a_refusal_keep_the_bar_of_the_person_signed_in(
    page_lab: Lab, technician: Browser
) -> None:
    for path, status in (
        ("/no-such-page", 404),
        ("/cameras/99999", 404),
        ("/methods/no-such-document", 404),
        ("/people", 403),
    ):
        page = technician.get(path)
        assert page.status_code == status, path
        assert BAR in page.text, path
        assert "Technician Person · technician" in page.text and "Sign out" in page.text
        assert 'href="/sessions"' in page.text


def test_a_stranger_gets_the_404_without_the_bar(page_lab: Lab) -> None:
    page = page_lab.client.get("/no-such-page", headers={"Accept": "text/html"})
    assert page.status_code == 404
    assert BAR not in page.text and "There is no page at /no-such-page." in page.text
    # A cookie that names no session is a stranger's too.
    page_lab.client.cookies.set("camcal_session", "forged.value")
    forged = page_lab.client.get("/no-such-page", headers={"Accept": "text/html"})
    assert forged.status_code == 404 and BAR not in forged.text
    page_lab.client.cookies.clear()


def test_empty_lists_say_what_is_true(page_lab: Lab, technician: Browser, viewer: Browser) -> None:
    sessions = technician.get("/sessions").text
    assert "No calibration sessions yet" in sessions and 'href="/sessions/new">start' in sessions
    assert "No session matches these filters" in technician.get("/sessions?camera=XYZ").text
    assert "No calibration sessions yet." in viewer.get("/sessions").text
    dashboard = viewer.get("/").text
    assert "You have no sessions in draft or returned." in dashboard
    assert "No instruments yet." in dashboard
