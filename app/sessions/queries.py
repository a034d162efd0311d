"""Read-only queries the browser pages need beyond the use cases in service.py: names of
people, a camera's calibration history, each session's latest result, the certificates
issued from a session."""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterable
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.auth.models import User
from app.certificates.models import Certificate, CertificateStatusChange
from app.sessions.models import CalibrationSession, Result


def user_names(db: Session, ids: Iterable[int]) -> dict[int, str]:
    wanted = set(ids)
    if not wanted:
        return {}
    rows = db.execute(select(User.id, User.name).where(User.id.in_(wanted)))
    return {row.id: row.name for row in rows}


def latest_results(db: Session, session_ids: Iterable[int]) -> dict[int, Result]:
    """The newest result of each session that has one."""
    wanted = set(session_ids)
    if not wanted:
        return {}
    newest = (
        select(Result.session_id, func.max(Result.sequence).label("sequence"))
        .where(Result.session_id.in_(wanted))
        .group_by(Result.session_id)
        .subquery()
    )
    rows = db.scalars(
        select(Result).join(
            newest,
            (Result.session_id == newest.c.session_id) & (Result.sequence == newest.c.sequence),
        )
    )
    return {r.session_id: r for r in rows}


@dataclass(frozen=True)
class HistoryRow:
    session: CalibrationSession
    result: Result | None


def camera_history(db: Session, camera_id: int) -> list[HistoryRow]:
    """Every session of the camera, oldest first, with its latest result if any."""
    sessions = list(
        db.scalars(
            select(CalibrationSession)
            .where(CalibrationSession.camera_id == camera_id)
            .order_by(CalibrationSession.performed_on, CalibrationSession.id)
        )
    )
    results = latest_results(db, (s.id for s in sessions))
    return [HistoryRow(s, results.get(s.id)) for s in sessions]


@dataclass(frozen=True)
class IssuedCertificate:
    """A certificate issued from a session, and who approved it for issue."""

    number: str
    revision: int
    issued_at: dt.datetime
    approver: str
    status: str


def certificates_of(db: Session, session_id: int) -> list[IssuedCertificate]:
    """The session's certificates, the first one first (amendments after it)."""
    rows = db.execute(
        select(
            Certificate.number,
            Certificate.revision,
            Certificate.issued_at,
            User.name,
            CertificateStatusChange.status,
        )
        .join(User, User.id == Certificate.issued_by_id)
        .outerjoin(
            CertificateStatusChange, CertificateStatusChange.certificate_id == Certificate.id
        )
        .where(Certificate.session_id == session_id)
        .order_by(Certificate.revision, Certificate.id)
    )
    return [
        IssuedCertificate(row.number, row.revision, row.issued_at, row.name, row.status or "valid")
        for row in rows
    ]
