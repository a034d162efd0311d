"""Review of submitted sessions: a second person approves (and a certificate is issued) or
returns the session to the technician with a comment. Services flush; the request commits,
so an approval whose certificate cannot be produced leaves the session submitted."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.certificates.content.assembly import LabIdentity
from app.certificates.content.document import SIGNATURE_MEANING
from app.certificates.independence import require_independent
from app.certificates.models import Certificate, SessionReview
from app.certificates.queries.corrections import open_correction_of
from app.certificates.schemas import ReviewDecision
from app.certificates.service import amendments, issuing
from app.db import utcnow
from app.errors import Conflict
from app.sessions.models import CalibrationSession, Result
from app.sessions.queries.records import get_session, results_of
from app.sessions.schemas import SessionStatus
from app.signing.keyfiles import KeyRing


def _require_submitted(session: CalibrationSession, what: str) -> None:
    if session.status != SessionStatus.SUBMITTED.value:
        raise Conflict(f"{session.reference} is {session.status}: only a submitted session {what}.")


def _review(
    db: Session,
    actor: Principal,
    session: CalibrationSession,
    result: Result,
    decision: ReviewDecision,
    comment: str,
    *,
    signature: dict[str, str] | None = None,
) -> SessionReview:
    before = {"status": session.status}
    review = SessionReview(
        session_id=session.id,
        result_id=result.id,
        decision=decision.value,
        comment=comment,
        reviewer_id=actor.user_id,
    )
    db.add(review)
    session.status = (
        SessionStatus.APPROVED.value
        if decision is ReviewDecision.APPROVED
        else SessionStatus.RETURNED.value
    )
    db.flush()
    record_event(
        db,
        actor,
        "approve" if decision is ReviewDecision.APPROVED else "return",
        "calibration_session",
        session.id,
        before=before,
        after={
            "status": session.status,
            "review_id": review.id,
            "result_id": result.id,
            "comment": comment,
            **(signature or {}),
        },
    )
    return review


def _require_reviewed_result(session: CalibrationSession, current: Result, result_id: int) -> None:
    """The approval names the result its reviewer saw; any other is refused. Checked with
    the session row locked, so a revision cannot land between this check and the issue."""
    if current.id == result_id:
        return
    theta = current.detail.get("theta_arcsec")
    shown = f"ϑ = {theta:+.1f}″, {current.verdict}" if isinstance(theta, float) else current.verdict
    raise Conflict(
        f"{session.reference}'s current result is result {current.id} ({shown}, stored "
        f"for “{current.reason}”), not result {result_id}, which you reviewed: nothing was "
        "approved. Review the current result.",
        extensions={"current_result_id": current.id, "reviewed_result_id": result_id},
    )


def approve_session(
    db: Session,
    actor: Principal,
    session_id: int,
    result_id: int,
    comment: str,
    lab: LabIdentity,
    ring: KeyRing,
    *,
    signed_with_password: bool = False,
) -> Certificate:
    """Approve the session's result ``result_id`` (the one the reviewer saw) and issue its
    certificate, in one transaction under the session's row lock.

    The review page asks for the reviewer's password first (``signed_with_password``);
    an API token is the machine path and is its own proof of who acts, so the API does
    not. The audit event records which it was, with the signature's meaning."""
    session = get_session(db, session_id, for_update=True)
    results = results_of(db, session.id)
    if results:
        _require_reviewed_result(session, results[-1], result_id)
    _require_submitted(session, "can be approved")
    result = require_independent(db, actor, session)
    signature: dict[str, str] = {
        "reviewer": actor.name,
        "role": actor.role.value,
        "meaning": SIGNATURE_MEANING,
        "approved_at": utcnow().isoformat(),
        "confirmed_by": "password" if signed_with_password else actor.via,
    }
    under_way = open_correction_of(db, session.id)
    if under_way is not None and _same_inputs(db, under_way[1].result_id, result):
        # An amendment that corrects nothing would still be signed and supersede a valid
        # certificate: the correction is returned to be made, or withdrawn by the lab.
        raise Conflict(
            f"{session.reference} is submitted as a correction of {under_way[1].number}, but "
            "its result is the certified one: no reading was revised. Return it to the "
            "technician to make the correction."
        )
    _review(db, actor, session, result, ReviewDecision.APPROVED, comment, signature=signature)
    if under_way is not None:
        # A certified session's correction: the approval amends the certificate it
        # corrects, with the reason the technician gave when opening it.
        correction, certificate = under_way
        return amendments.amend_certificate(
            db, actor, certificate.number, correction.reason, lab, ring, reviewed_correction=True
        )
    return issuing.issue_certificate(db, actor, session, result, lab, ring)


def _same_inputs(db: Session, certified_result_id: int, result: Result) -> bool:
    """Whether ``result`` was reduced from exactly the inputs of the certified result (a
    resubmission makes a new result even when no reading changed)."""
    certified = db.get(Result, certified_result_id)
    return certified is not None and certified.inputs_sha256 == result.inputs_sha256


def return_session(db: Session, actor: Principal, session_id: int, comment: str) -> SessionReview:
    session = get_session(db, session_id, for_update=True)
    _require_submitted(session, "can be returned")
    result = require_independent(db, actor, session)
    return _review(db, actor, session, result, ReviewDecision.RETURNED, comment)
