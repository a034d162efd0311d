"""Issued content is immutable in the database itself: triggers refuse an UPDATE or DELETE
of a certificate, its status rows and reviews, whoever sends the SQL. On both databases."""

from __future__ import annotations

import pytest
from sqlalchemy import select, text
from sqlalchemy.exc import DBAPIError

from app.auth.roles import Role
from app.certificates.models import Certificate
from tests.api.conftest import Lab
from tests.certificates.conftest import approve, submitted_session

STATEMENTS = [
    "UPDATE certificate SET pdf = :junk",
    "UPDATE certificate SET pdf_sha256 = 'x'",
    "UPDATE certificate SET camera_serial = 'forged'",
    "DELETE FROM certificate",
    "UPDATE certificate_status_change SET reason = 'rewritten'",
    "DELETE FROM certificate_status_change",
    "UPDATE session_review SET comment = 'rewritten'",
    "DELETE FROM session_review",
]


@pytest.fixture
def issued(lab: Lab) -> str:
    number = approve(lab, submitted_session(lab)["id"])["number"]
    amended = lab.post(
        f"/api/v1/certificates/{number}/amend", {"reason": "typo"}, role=Role.REVIEWER
    )
    assert amended.status_code == 201
    return number


@pytest.mark.parametrize("statement", STATEMENTS)
def test_sql_cannot_change_what_was_issued(lab: Lab, issued: str, statement: str) -> None:
    before = lab.get(f"/api/v1/certificates/{issued}/pdf").content
    with pytest.raises(DBAPIError, match="immutable"), lab.database.transaction() as db:
        db.execute(text(statement), {"junk": b"forged"} if ":junk" in statement else {})
    assert lab.get(f"/api/v1/certificates/{issued}/pdf").content == before
    assert lab.get(f"/api/v1/certificates/{issued}").json()["status"] == "superseded"


def test_the_orm_cannot_change_it_either(lab: Lab, issued: str) -> None:
    with pytest.raises(DBAPIError, match="immutable"), lab.database.transaction() as db:
        certificate = db.scalar(select(Certificate).where(Certificate.number == issued))
        assert certificate is not None
        certificate.amendment_reason = "quietly rewritten"
