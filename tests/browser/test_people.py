"""The admin's people and token pages in Chromium: an invitation handed on as a link, the
person setting their password through it and signing in, a token made and revoked on the
account page, and the admin revoking it on the person's page. Screenshots of each step."""

from __future__ import annotations

import re
from typing import Any

from tests.browser.conftest import Server, Shots, new_page, sign_in

NEW_PASSWORD = "pale lantern over quiet harbour"


def test_an_admin_invites_a_person_who_sets_a_password_and_makes_a_token(
    browser: Any, server: Server, shot: Shots
) -> None:
    email = f"{server.unique('invited')}@lab.test"
    admin = new_page(browser)
    sign_in(admin, server, "admin")
    admin.get_by_role("link", name="People", exact=True).click()
    brand = admin.locator(".topbar .brand").bounding_box()
    sign_out = admin.get_by_role("button", name="Sign out").bounding_box()
    assert brand and sign_out and abs(sign_out["y"] - brand["y"]) < brand["height"], (
        "the admin's bar, the longest, fits one line at 1280 px"
    )
    shot(admin, "people")
    admin.get_by_role("link", name="Invite a person").click()
    admin.get_by_label("Name").fill("Ivo Invited")
    admin.get_by_label("E-mail").fill(email)
    admin.get_by_label("Role").select_option("technician")
    admin.get_by_role("button", name="Make the account and its link").click()
    link = admin.get_by_label("The one-time link").input_value()
    assert "/password-link/" in link
    shot(admin, "invitation-link")

    person = new_page(browser)
    person.goto(link)
    assert "Hello Ivo Invited" in person.content()
    person.get_by_label("New password").fill("aaaaaaaaaaaa")
    person.get_by_label("The same password again").fill("aaaaaaaaaaaa")
    person.get_by_role("button", name="Set password").click()
    assert "too easy to guess" in person.locator("#err-new_password").inner_text()
    shot(person, "weak-password-refused")
    person.get_by_label("New password").fill(NEW_PASSWORD)
    person.get_by_label("The same password again").fill(NEW_PASSWORD)
    person.get_by_role("button", name="Set password").click()
    person.wait_for_url(re.compile(r"/login\?password_set=true"))
    shot(person, "password-set")
    person.get_by_label("E-mail").fill(email)
    person.get_by_label("Password").fill(NEW_PASSWORD)
    person.get_by_role("button", name="Sign in").click()
    person.wait_for_url(server.url + "/")

    person.goto(server.url + "/account")
    person.get_by_label("Name of a new token (what uses it)").fill("Plate scanner")
    person.get_by_role("button", name="Make a token").click()
    token = person.get_by_label("The new token").input_value()
    assert token.startswith("ccl_")
    shot(person, "token-made")

    admin.get_by_role("link", name="People", exact=True).click()
    admin.get_by_role("link", name="Ivo Invited").click()
    assert "Plate scanner" in admin.content()
    shot(admin, "person-with-token")
    admin.get_by_role("button", name="Revoke").click()
    admin.wait_for_load_state()
    assert "revoked" in admin.locator("table").inner_text()
    shot(admin, "token-revoked")
    admin.context.close()
    person.context.close()
