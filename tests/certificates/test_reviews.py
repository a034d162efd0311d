"""Review through the REST API, on SQLite and PostgreSQL: a second person approves or
returns; self-approval is refused; every decision is audited."""

from __future__ import annotations

from sqlalchemy import func, select

from app.audit.models import AuditEvent
from app.auth.roles import Role
from app.certificates.models import Certificate
from tests.api.conftest import PAPER_MEASURING, Lab
from tests.certificates.conftest import approval, approve, submitted_session


def _events(lab: Lab, action: str) -> list[AuditEvent]:
    with lab.database.transaction(write=False) as db:
        return list(db.scalars(select(AuditEvent).where(AuditEvent.action == action)))


def _certificates(lab: Lab) -> int:
    with lab.database.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).select_from(Certificate)) or 0)


def test_self_approval_is_refused(lab: Lab) -> None:
    session = submitted_session(lab, role=Role.REVIEWER)
    refused = lab.post(
        f"/api/v1/sessions/{session['id']}/approve",
        approval(lab, session["id"]),
        role=Role.REVIEWER,
    )
    assert refused.status_code == 403
    assert "second person" in refused.json()["detail"]
    assert lab.get(f"/api/v1/sessions/{session['id']}").json()["status"] == "submitted"
    assert _certificates(lab) == 0

    certificate = approve(lab, session["id"], role=Role.ADMIN)
    assert certificate["performed_by_id"] == lab.user_ids[Role.REVIEWER]
    assert certificate["issued_by_id"] == lab.user_ids[Role.ADMIN]


def test_whoever_entered_a_reading_may_not_review(lab: Lab) -> None:
    session = submitted_session(lab)
    sid = session["id"]
    corrected = lab.post(
        f"/api/v1/sessions/{sid}/reading-sets/2/revisions",
        {**PAPER_MEASURING, "reason": "re-read at W"},
        role=Role.REVIEWER,
    )
    assert corrected.status_code == 201, corrected.text
    # The correction sent the session back to its technician, who submits it again.
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "changed"
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200
    for path, body in (("/approve", approval(lab, sid)), ("/return", {"comment": "check W"})):
        refused = lab.post(f"/api/v1/sessions/{sid}{path}", body, role=Role.REVIEWER)
        assert refused.status_code == 403, refused.text
    approve(lab, sid, role=Role.ADMIN)


def test_a_technician_or_viewer_cannot_review(lab: Lab) -> None:
    sid = submitted_session(lab)["id"]
    for role in (Role.VIEWER, Role.TECHNICIAN):
        assert (
            lab.post(f"/api/v1/sessions/{sid}/approve", approval(lab, sid), role=role).status_code
            == 403
        )


def test_return_then_resubmit_then_approve(lab: Lab) -> None:
    sid = submitted_session(lab)["id"]
    no_comment = lab.post(f"/api/v1/sessions/{sid}/return", {"comment": ""}, role=Role.REVIEWER)
    assert no_comment.status_code == 422
    returned = lab.post(
        f"/api/v1/sessions/{sid}/return",
        {"comment": "The humidity was not recorded at the start."},
        role=Role.REVIEWER,
    )
    assert returned.status_code == 200, returned.text
    assert returned.json()["decision"] == "returned"
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "returned"

    # Returned is editable again by the technician, and resubmits through the usual submit.
    assert lab.patch(f"/api/v1/sessions/{sid}", {"humidity_pct": 47.0}).status_code == 200
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200
    assert (
        lab.post(
            f"/api/v1/sessions/{sid}/approve", approval(lab, sid), role=Role.VIEWER
        ).status_code
        == 403
    )
    certificate = approve(lab, sid)

    reviews = lab.get(f"/api/v1/sessions/{sid}/reviews").json()
    assert [r["decision"] for r in reviews] == ["returned", "approved"]
    assert reviews[0]["comment"] == "The humidity was not recorded at the start."
    assert reviews[1]["result_id"] == certificate["result_id"]
    assert reviews[0]["result_id"] != reviews[1]["result_id"], "resubmission stored a result"
    assert lab.get(f"/api/v1/sessions/{sid}").json()["status"] == "approved"

    returns, approvals, issues = (
        _events(lab, "return"),
        _events(lab, "approve"),
        _events(lab, "issue"),
    )
    assert [(e.before, e.after["status"]) for e in returns] == [
        ({"status": "submitted"}, "returned")
    ]
    assert [(e.before, e.after["status"]) for e in approvals] == [
        ({"status": "submitted"}, "approved")
    ]
    assert [e.entity_id for e in issues] == [certificate["number"]]
    assert issues[0].after is not None
    assert issues[0].after["pdf_sha256"] == certificate["pdf_sha256"]
    assert all(e.actor_user_id == lab.user_ids[Role.REVIEWER] for e in returns + approvals)


def test_only_a_submitted_session_is_reviewed(lab: Lab) -> None:
    draft = lab.session(camera=lab.camera(serial="RC8-2002"))
    for path, body in (("approve", {"result_id": 1}), ("return", {"comment": "not yet"})):
        response = lab.post(f"/api/v1/sessions/{draft['id']}/{path}", body, role=Role.REVIEWER)
        assert response.status_code == 409, response.text
    sid = submitted_session(lab)["id"]
    approve(lab, sid)
    again = lab.post(f"/api/v1/sessions/{sid}/approve", approval(lab, sid), role=Role.REVIEWER)
    assert again.status_code == 409
    assert _certificates(lab) == 1


def test_a_camera_of_the_labs_own_is_certified_with_the_lab_as_customer(lab: Lab) -> None:
    sid = submitted_session(lab, camera=lab.camera(serial="LAB-OWN"))["id"]
    issued = approve(lab, sid)
    dcc = lab.get(f"/api/v1/certificates/{issued['number']}/xml").text
    customer = dcc.split("<dcc:customer>", 1)[1].split("</dcc:customer>", 1)[0]
    lab_name = lab.client.app.state.settings.lab_name
    assert lab_name in customer, "never a dead end: the lab is its own camera's customer"
    assert _certificates(lab) == 1
