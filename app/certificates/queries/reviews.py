"""The reads of review: the queue of sessions waiting for a decision (or back with their
technician), a session's reviews, and why a reviewer may not decide on a session now."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.auth.models import User
from app.auth.principal import Principal
from app.cameras.models import CameraBody
from app.certificates.independence import require_independent
from app.certificates.models import Certificate, SessionReview
from app.certificates.queries.corrections import open_correction_of
from app.errors import PermissionDenied
from app.sessions.models import CalibrationSession, Result
from app.sessions.queries.records import get_session
from app.sessions.schemas import SessionStatus


def why_not_reviewable(db: Session, actor: Principal, session: CalibrationSession) -> str | None:
    """Why ``actor`` cannot take a decision on ``session`` now, for the review page to say
    instead of offering the forms; None when they can."""
    if session.status != SessionStatus.SUBMITTED.value:
        return f"{session.reference} is not waiting for review: it is {session.status}."
    try:
        require_independent(db, actor, session)
    except PermissionDenied as exc:
        return exc.detail
    return None


def reviews_of(db: Session, session_id: int) -> list[SessionReview]:
    get_session(db, session_id)
    return list(
        db.scalars(
            select(SessionReview)
            .where(SessionReview.session_id == session_id)
            .order_by(SessionReview.id)
        )
    )


@dataclass(frozen=True)
class QueueEntry:
    session: CalibrationSession
    camera: CameraBody
    performer: User
    result: Result
    last_review: SessionReview | None
    # The certificate a correction under way will amend, and why (§7.8.8).
    corrects: str | None = None
    correction_reason: str | None = None


def review_queue(db: Session, *, status: SessionStatus, limit: int = 200) -> list[QueueEntry]:
    """Sessions in ``status`` (submitted: waiting for review; returned: back with the
    technician), oldest submission first, each with its current result."""
    latest = (
        select(Result.session_id, func.max(Result.sequence).label("sequence"))
        .group_by(Result.session_id)
        .subquery()
    )
    rows = db.execute(
        select(CalibrationSession, CameraBody, User, Result)
        .join(CameraBody, CameraBody.id == CalibrationSession.camera_id)
        .join(User, User.id == CalibrationSession.performed_by_id)
        .join(latest, latest.c.session_id == CalibrationSession.id)
        .join(
            Result,
            (Result.session_id == latest.c.session_id) & (Result.sequence == latest.c.sequence),
        )
        .where(CalibrationSession.status == status.value)
        .order_by(CalibrationSession.submitted_at, CalibrationSession.id)
        .limit(limit)
    ).all()
    ids = [session.id for session, *_ in rows]
    last = _last_reviews(db, ids)
    certified = _certified(db, ids)
    entries = []
    for session, camera, performer, result in rows:
        # Corrections of certified sessions are few: a look-up for each of those is cheap.
        under_way = open_correction_of(db, session.id) if session.id in certified else None
        entries.append(
            QueueEntry(
                session,
                camera,
                performer,
                result,
                last.get(session.id),
                corrects=under_way[1].number if under_way else None,
                correction_reason=under_way[0].reason if under_way else None,
            )
        )
    return entries


def _certified(db: Session, session_ids: list[int]) -> set[int]:
    """Which of these sessions have a certificate (so may have a correction under way)."""
    if not session_ids:
        return set()
    return set(
        db.scalars(select(Certificate.session_id).where(Certificate.session_id.in_(session_ids)))
    )


def _last_reviews(db: Session, session_ids: list[int]) -> dict[int, SessionReview]:
    if not session_ids:
        return {}
    reviews = db.scalars(
        select(SessionReview)
        .where(SessionReview.session_id.in_(session_ids))
        .order_by(SessionReview.id)
    )
    return {review.session_id: review for review in reviews}
