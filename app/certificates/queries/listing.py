"""Lists of certificates: by the camera serial they certify, the dates of issue, the
session or the customer, newest first."""

from __future__ import annotations

import datetime as dt

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.cameras.models import CameraBody
from app.certificates.models import Certificate
from app.sessions.models import CalibrationSession, Result


def list_certificates(
    db: Session,
    *,
    camera_serial: str | None,
    issued_from: dt.date | None,
    issued_to: dt.date | None,
    session_id: int | None = None,
    customer_id: int | None = None,
    limit: int,
    offset: int,
) -> list[tuple[Certificate, Result]]:
    query = select(Certificate, Result).join(Result, Result.id == Certificate.result_id)
    if customer_id is not None:
        # The customer owns the camera now; certificates name the customer of their day.
        query = query.join(
            CalibrationSession, CalibrationSession.id == Certificate.session_id
        ).where(
            CalibrationSession.camera_id.in_(
                select(CameraBody.id).where(CameraBody.customer_id == customer_id)
            )
        )
    if camera_serial:
        query = query.where(Certificate.camera_serial == camera_serial)
    if session_id is not None:
        query = query.where(Certificate.session_id == session_id)
    if issued_from is not None:
        query = query.where(Certificate.issued_at >= _day_start(issued_from))
    if issued_to is not None:
        query = query.where(Certificate.issued_at < _day_start(issued_to + dt.timedelta(days=1)))
    query = query.order_by(Certificate.issued_at.desc(), Certificate.id.desc())
    return [(c, r) for c, r in db.execute(query.limit(limit).offset(offset))]


def _day_start(day: dt.date) -> dt.datetime:
    return dt.datetime.combine(day, dt.time(), tzinfo=dt.UTC)
