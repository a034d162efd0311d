"""The browser's side: the review queue, the certificate page with its downloads, amend and
revoke forms, and the public verification page. Forms post and redirect (no JavaScript),
from a signed-in browser with its CSRF token."""

from __future__ import annotations

import re

from fastapi.testclient import TestClient

from app.auth.roles import Role
from tests.api.conftest import PASSWORD, Lab
from tests.certificates.conftest import approval, approve, submitted_session

CSRF_FIELD = re.compile(r'name="csrf_token" value="([^"]+)"')
HTML = {"accept": "text/html"}


def _signed_in(lab: Lab, role: Role) -> TestClient:
    client = TestClient(lab.client.app)
    page = client.get("/login")
    token = CSRF_FIELD.search(page.text)
    assert token is not None
    response = client.post(
        "/login",
        data={"email": f"{role.value}@lab.test", "password": PASSWORD, "csrf_token": token[1]},
        follow_redirects=False,
    )
    assert response.status_code == 303
    return client


def _csrf(page: str) -> str:
    match = CSRF_FIELD.search(page)
    assert match is not None
    return match[1]


def signed_approval(lab: Lab, session_id: int, csrf_token: str) -> dict[str, str]:
    """The review page's approval form as its reviewer sends it: the result they saw,
    the confirmation ticked and their password."""
    return {
        "csrf_token": csrf_token,
        "result_id": str(approval(lab, session_id)["result_id"]),
        "confirmed": "on",
        "password": PASSWORD,
    }


def test_review_in_the_browser_issues_and_shows_the_certificate(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    own = submitted_session(lab, role=Role.REVIEWER)
    theirs = submitted_session(lab, role=Role.TECHNICIAN)
    browser = _signed_in(lab, Role.REVIEWER)

    queue = browser.get("/reviews", headers=HTML)
    assert queue.status_code == 200
    assert f"CS-{theirs['id']:06d}" in queue.text
    assert "You performed this session" in queue.text
    assert f'action="/reviews/{own["id"]}/approve"' not in queue.text

    refused = browser.post(
        f"/reviews/{own['id']}/approve",
        data=signed_approval(lab, own["id"], _csrf(queue.text)),
        headers=HTML,
    )
    assert refused.status_code == 403
    assert "a second person must review it" in refused.text

    no_token = browser.post(f"/reviews/{theirs['id']}/approve", data={}, headers=HTML)
    assert no_token.status_code == 403

    issued = browser.post(
        f"/reviews/{theirs['id']}/approve",
        data=signed_approval(lab, theirs["id"], _csrf(queue.text)),
        headers=HTML,
        follow_redirects=False,
    )
    assert issued.status_code == 303
    location = issued.headers["location"]
    number = location.split("/")[-1].split("?")[0]

    page = browser.get(location, headers=HTML)
    assert page.status_code == 200
    for expected in (
        f"Certificate {number} was issued.",
        f'href="/api/v1/certificates/{number}/pdf"',
        f'href="/api/v1/certificates/{number}/csv"',
        f'href="/api/v1/certificates/{number}/xml"',
        "ϑ = +6.2″",
        "Verdict: Pass",
        "Issue amended certificate",
    ):
        assert expected in page.text, expected
    download = browser.get(f"/api/v1/certificates/{number}/pdf")
    assert download.status_code == 200 and download.content.startswith(b"%PDF-")


def test_return_needs_a_comment_and_reaches_the_returned_list(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    sid = submitted_session(lab)["id"]
    browser = _signed_in(lab, Role.REVIEWER)
    token = _csrf(browser.get("/reviews", headers=HTML).text)

    empty = browser.post(
        f"/reviews/{sid}/return", data={"csrf_token": token, "comment": " "}, headers=HTML
    )
    assert empty.status_code == 422
    assert "needs a comment" in empty.text
    done = browser.post(
        f"/reviews/{sid}/return",
        data={"csrf_token": token, "comment": "Set 2 at W looks misread."},
        headers=HTML,
    )
    assert done.status_code == 200
    assert f"CS-{sid:06d} was returned" in done.text
    assert "Set 2 at W looks misread." in done.text
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "returned"


def test_amend_and_revoke_from_the_certificate_page(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    number = approve(lab, submitted_session(lab)["id"])["number"]
    browser = _signed_in(lab, Role.REVIEWER)
    token = _csrf(browser.get(f"/certificates/{number}", headers=HTML).text)

    unsigned = browser.post(
        f"/certificates/{number}/amend",
        data={"csrf_token": token, "reason": "Lens serial corrected."},
        headers=HTML,
    )
    assert unsigned.status_code == 422
    assert "Enter your password to sign the amended certificate." in unsigned.text
    wrong = browser.post(
        f"/certificates/{number}/amend",
        data={"csrf_token": token, "reason": "Lens serial corrected.", "password": "not it"},
        headers=HTML,
    )
    assert wrong.status_code == 422 and "This is not your password" in wrong.text
    # The signed-in browser cannot go round the password through the API either.
    via_api = browser.post(
        f"/api/v1/certificates/{number}/amend",
        json={"reason": "Lens serial corrected."},
        headers={"X-CSRF-Token": token},
    )
    assert via_api.status_code == 403, via_api.text
    assert lab.get(f"/api/v1/certificates/{number}").json()["status"] == "valid"

    amended = browser.post(
        f"/certificates/{number}/amend",
        data={"csrf_token": token, "reason": "Lens serial corrected.", "password": PASSWORD},
        headers=HTML,
    )
    assert amended.status_code == 200
    assert f"{number}-R1" in amended.text
    assert f"supersedes certificate {number}" in amended.text
    old = browser.get(f"/certificates/{number}", headers=HTML)
    assert "Superseded" in old.text and f'href="/certificates/{number}-R1"' in old.text
    assert "Issue amended certificate" not in old.text

    unsigned = browser.post(
        f"/certificates/{number}-R1/revoke",
        data={"csrf_token": token, "reason": "Wrong item."},
        headers=HTML,
    )
    assert unsigned.status_code == 422
    assert "Enter your password to revoke the certificate." in unsigned.text
    assert lab.get(f"/api/v1/certificates/{number}-R1").json()["status"] == "valid"
    via_api = browser.post(
        f"/api/v1/certificates/{number}-R1/revoke",
        json={"reason": "Wrong item."},
        headers={"X-CSRF-Token": token},
    )
    assert via_api.status_code == 403, via_api.text
    revoked = browser.post(
        f"/certificates/{number}-R1/revoke",
        data={"csrf_token": token, "reason": "Wrong item.", "password": PASSWORD},
        headers=HTML,
    )
    assert revoked.status_code == 200
    assert "Revoked on" in revoked.text and "Wrong item." in revoked.text

    viewer = browser.get(f"/certificates/{number}-R1", headers={**HTML, **lab.auth(Role.VIEWER)})
    assert viewer.status_code == 200


def test_the_certificate_list_filters_and_serves_htmx_fragments(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    number = approve(lab, submitted_session(lab)["id"])["number"]
    full = lab.client.get("/certificates", headers={**HTML, **lab.auth(Role.VIEWER)})
    assert full.status_code == 200 and number in full.text and "<html" in full.text
    fragment = lab.client.get(
        "/certificates",
        params={"camera_serial": "no-such-serial"},
        headers={**HTML, **lab.auth(Role.VIEWER), "HX-Request": "true"},
    )
    assert fragment.status_code == 200
    assert "<html" not in fragment.text and "No certificate matches." in fragment.text
    assert fragment.headers["vary"] == "HX-Request"


def test_public_verification_page(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    number = approve(lab, submitted_session(lab)["id"])["number"]
    pdf = lab.get(f"/api/v1/certificates/{number}/pdf").content
    anonymous = TestClient(lab.client.app)

    page = anonymous.get(f"/verify/{number}", headers=HTML)
    assert page.status_code == 200
    assert "valid" in page.text and "serial RC8-1001" not in page.text, "the number alone"
    assert "Sign out" not in page.text
    code = lab.get(f"/api/v1/certificates/{number}").json()["links"]["verify"].split("=", 1)[1]
    holder = anonymous.get(f"/verify/{number}", params={"code": code}, headers=HTML)
    assert "Aerial mapping camera Wild RC8, serial RC8-1001" in holder.text

    good = anonymous.post(f"/verify/{number}", files={"file": ("c.pdf", pdf)}, headers=HTML)
    assert "Your file is the issued PDF" in good.text
    tampered = bytearray(pdf)
    tampered[len(tampered) // 2] ^= 0x01  # one bit of one byte
    bad = anonymous.post(
        f"/verify/{number}", files={"file": ("c.pdf", bytes(tampered))}, headers=HTML
    )
    assert "Your file does not match." in bad.text

    lookup = anonymous.get("/verify", params={"number": number.lower()}, follow_redirects=False)
    assert lookup.status_code == 303 and lookup.headers["location"] == f"/verify/{number}"
    nonsense = anonymous.get("/verify", params={"number": "hello"}, headers=HTML)
    assert "is not a certificate number" in nonsense.text
    missing = anonymous.get("/verify/CAMCAL-1999-0001", headers=HTML)
    assert missing.status_code == 404 and "There is no certificate" in missing.text
