"""Correcting a certified session (ISO/IEC 17025 §7.8.8) through the API, on SQLite and
PostgreSQL: a technician opens the correction with a reason, revises a reading set,
submits; a second person approves the result they reviewed; the amended certificate
supersedes the old one, says what changed and why, verifies, and the old one's verify
page names it; revoking the amendment shows on the old one's verify page too."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sqlalchemy import select

from app.audit.models import AuditEvent
from app.auth.roles import Role
from app.certificates.models import SessionCorrection
from tests.api.conftest import PAPER_MEASURING, Lab
from tests.certificates.conftest import approval, approve, pdf_text, submitted_session

# The paper's measuring set with E read 2 div off: corrected back to the paper's value.
MISREAD = {**PAPER_MEASURING, "readings": {"N": 14.40, "W": 10.35, "S": 6.05, "E": 12.40}}


def _code(certificate: dict[str, Any]) -> str:
    return str(certificate["links"]["verify"].split("code=")[1])


def _certified_with_a_misread_set(lab: Lab) -> tuple[int, dict[str, Any]]:
    sid = submitted_session(lab)["id"]
    # The misreading went unnoticed into the certificate: revised, resubmitted, approved.
    lab.post(f"/api/v1/sessions/{sid}/reading-sets/2/revisions", {**MISREAD, "reason": "typed"})
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200
    return sid, approve(lab, sid)


def test_a_certified_session_is_corrected_to_an_amended_certificate(
    lab: Lab, tmp_path: Path
) -> None:
    sid, old = _certified_with_a_misread_set(lab)
    old_theta = lab.get(f"/api/v1/sessions/{sid}/result").json()["theta_rad"]

    # Certified: no revision without opening a correction, which needs a reason.
    refused = lab.post(
        f"/api/v1/sessions/{sid}/reading-sets/2/revisions", {**PAPER_MEASURING, "reason": "x y"}
    )
    assert refused.status_code == 409 and "open a correction" in refused.json()["detail"]
    no_reason = lab.post(f"/api/v1/sessions/{sid}/corrections", {"reason": ""})
    assert no_reason.status_code == 422
    assert (
        lab.post(
            f"/api/v1/sessions/{sid}/corrections", {"reason": "x"}, role=Role.VIEWER
        ).status_code
        == 403
    )

    reason = "E of set 2 was misread by 2 div: the plate was read again"
    opened = lab.post(f"/api/v1/sessions/{sid}/corrections", {"reason": reason})
    assert opened.status_code == 201, opened.text
    assert opened.json()["certificate"] == old["number"]
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "correcting"
    page = lab.client.get(
        f"/sessions/{sid}", headers={"accept": "text/html", **lab.auth(Role.TECHNICIAN)}
    ).text
    notice = page.split('id="correction-notice"', 1)[1].split("</div>", 1)[0]
    assert "opened by Technician Person" in notice and reason in notice
    again = lab.post(f"/api/v1/sessions/{sid}/corrections", {"reason": reason})
    assert again.status_code == 409, "one correction at a time"
    # The certificate stands while its correction is under way.
    assert lab.get(f"/api/v1/certificates/{old['number']}").json()["status"] == "valid"
    # A record-only amendment cannot slip the corrected readings past a review.
    sneaky = lab.post(
        f"/api/v1/certificates/{old['number']}/amend", {"reason": "records"}, role=Role.REVIEWER
    )
    assert sneaky.status_code == 409, sneaky.text

    revised = lab.post(
        f"/api/v1/sessions/{sid}/reading-sets/2/revisions",
        {**PAPER_MEASURING, "reason": "E read again on the plate: 10.40 div"},
    )
    assert revised.status_code == 201, revised.text
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "correcting"
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "submitted"
    queue = lab.client.get("/reviews", headers={"accept": "text/html", **lab.auth(Role.REVIEWER)})
    assert f"correction of {old['number']}" in queue.text and reason in queue.text

    # The technician who corrected it is not its reviewer; the stale result is refused.
    stale = lab.post(
        f"/api/v1/sessions/{sid}/approve", {"result_id": old["result_id"]}, role=Role.REVIEWER
    )
    assert stale.status_code == 409
    new = approve(lab, sid)

    assert new["revision"] == 1
    assert new["supersedes"] == old["number"]
    assert new["amendment_reason"] == reason
    assert new["theta_rad"] != old_theta
    assert new["result_id"] == lab.get(f"/api/v1/sessions/{sid}/result").json()["id"]
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "approved"
    superseded = lab.get(f"/api/v1/certificates/{old['number']}").json()
    assert superseded["status"] == "superseded" and superseded["superseded_by"] == new["number"]

    pdf = lab.get(f"/api/v1/certificates/{new['number']}/pdf").content
    text = " ".join(pdf_text(pdf, tmp_path).split())
    for expected in (
        f"supersedes certificate {old['number']}",
        f"Reason: {reason}",
        "Reading set 2 corrected (revision 3): E read again on the plate: 10.40 div",
        f"on {old['number']}; it is now ϑ = +6.2″",
    ):
        assert expected in text, expected
    assert "The result was ϑ = " in text

    # The amendment verifies, and the old one's verify page names it.
    checked = lab.client.get(
        f"/api/v1/verify/{new['number']}", params={"sha256": new["pdf_sha256"]}
    ).json()
    assert checked["status"] == "valid" and checked["matches"] is True
    assert checked["supersedes"] == old["number"]
    assert lab.client.post(
        f"/api/v1/verify/{new['number']}", files={"file": ("a.pdf", pdf, "application/pdf")}
    ).json()["signature"]["valid"]
    old_page = lab.client.get(f"/api/v1/verify/{old['number']}", params={"code": _code(old)})
    assert old_page.json()["superseded_by"] == new["number"]
    assert old_page.json()["superseded_by_status"] == "valid"

    with lab.database.transaction(write=False) as db:
        [correction] = db.scalars(select(SessionCorrection)).all()
        opened_events = db.scalars(
            select(AuditEvent).where(AuditEvent.action == "open_correction")
        ).all()
    assert correction.reason == reason
    assert [e.after and e.after["certificate"] for e in opened_events] == [old["number"]]

    # A second correction amends the amendment; revoking the newest shows on the oldest.
    revoked = lab.post(
        f"/api/v1/certificates/{new['number']}/revoke",
        {"reason": "camera found damaged in transit"},
        role=Role.REVIEWER,
    )
    assert revoked.status_code == 200, revoked.text
    old_page = lab.client.get(f"/api/v1/verify/{old['number']}", params={"code": _code(old)})
    assert old_page.json()["superseded_by_status"] == "revoked"
    assert old_page.json()["superseded_by_reason"] == "camera found damaged in transit"
    html = lab.client.get(f"/verify/{old['number']}", params={"code": _code(old)}).text
    assert 'id="successor-revoked"' in html and new["number"] in html
    # A revoked certificate is not corrected.
    assert lab.post(f"/api/v1/sessions/{sid}/corrections", {"reason": reason}).status_code == 409


def test_only_a_certified_session_is_reopened(lab: Lab) -> None:
    sid = submitted_session(lab)["id"]
    refused = lab.post(f"/api/v1/sessions/{sid}/corrections", {"reason": "too early"})
    assert refused.status_code == 409, refused.text
    assert approval(lab, sid)["result_id"]


def test_a_correction_that_revised_nothing_is_not_approved(lab: Lab) -> None:
    """An amendment that corrects nothing would still be signed and supersede a valid
    certificate: its approval is refused until a reading is revised."""
    sid, old = _certified_with_a_misread_set(lab)
    opened = lab.post(f"/api/v1/sessions/{sid}/corrections", {"reason": "plate read again"})
    assert opened.status_code == 201, opened.text
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200
    refused = lab.post(f"/api/v1/sessions/{sid}/approve", approval(lab, sid), role=Role.REVIEWER)
    assert refused.status_code == 409, refused.text
    assert "no reading was revised" in refused.json()["detail"]
    assert lab.get(f"/api/v1/certificates/{old['number']}").json()["status"] == "valid"
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "submitted"
