"""Finding flights across camera bodies: by the camera (serial, make or model), the
customer's name and the date flown. One query, newest first, bounded."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

from sqlalchemy import or_, select
from sqlalchemy.orm import Session

from app.cameras.models import CameraBody
from app.customers.models import Customer
from app.horizon.models.flights import HorizonFlight
from app.horizon.models.reviews import HorizonFlightReport
from app.horizon.service.reports import DRAFT

LIMIT = 200


@dataclass(frozen=True)
class FlightQuery:
    camera: str = ""
    customer: str = ""
    flown_from: dt.date | None = None
    flown_to: dt.date | None = None
    # Only flights with a report awaiting a second person's approval.
    draft_report: bool = False


@dataclass(frozen=True)
class FoundFlight:
    flight: HorizonFlight
    camera: CameraBody
    customer: str | None
    # The newest report's status (draft, approved), None without a report.
    report_status: str | None = None


def _date(value: str | None, field: str, errors: dict[str, str]) -> dt.date | None:
    if not value:
        return None
    try:
        return dt.date.fromisoformat(value)
    except ValueError:
        errors[field] = "give a date as YYYY-MM-DD"
        return None


def parse(
    camera: str | None,
    customer: str | None,
    flown_from: str | None,
    flown_to: str | None,
    draft_report: bool = False,
) -> tuple[FlightQuery, dict[str, str]]:
    """The query, and the fields it could not read (by field name)."""
    errors: dict[str, str] = {}
    start = _date(flown_from, "flown_from", errors)
    end = _date(flown_to, "flown_to", errors)
    if start and end and end < start:
        errors["flown_to"] = "must not be before the first date"
    query = FlightQuery((camera or "").strip(), (customer or "").strip(), start, end, draft_report)
    return query, errors


def _like(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")
    return f"%{escaped}%"


def search(db: Session, query: FlightQuery) -> list[FoundFlight]:
    """Published flights only: one an import is still staging does not exist yet."""
    statement = (
        select(HorizonFlight, CameraBody, Customer.name)
        .join(CameraBody, CameraBody.id == HorizonFlight.camera_id)
        .outerjoin(Customer, Customer.id == CameraBody.customer_id)
        .where(HorizonFlight.published)
    )
    if query.camera:
        pattern = _like(query.camera)
        statement = statement.where(
            or_(
                CameraBody.serial.ilike(pattern, escape="\\"),
                CameraBody.make.ilike(pattern, escape="\\"),
                CameraBody.model.ilike(pattern, escape="\\"),
            )
        )
    if query.customer:
        statement = statement.where(Customer.name.ilike(_like(query.customer), escape="\\"))
    if query.flown_from:
        statement = statement.where(HorizonFlight.flown_on >= query.flown_from)
    if query.flown_to:
        statement = statement.where(HorizonFlight.flown_on <= query.flown_to)
    if query.draft_report:
        statement = statement.where(
            select(HorizonFlightReport.id)
            .where(
                HorizonFlightReport.flight_id == HorizonFlight.id,
                HorizonFlightReport.status == DRAFT,
            )
            .exists()
        )
    statement = statement.order_by(HorizonFlight.flown_on.desc(), HorizonFlight.id.desc())
    rows = db.execute(statement.limit(LIMIT)).all()
    status = _newest_report_status(db, [f.id for f, _, _ in rows])
    return [FoundFlight(f, c, name, status.get(f.id)) for f, c, name in rows]


def _newest_report_status(db: Session, flight_ids: list[int]) -> dict[int, str]:
    if not flight_ids:
        return {}
    out: dict[int, str] = {}
    for flight_id, status in db.execute(
        select(HorizonFlightReport.flight_id, HorizonFlightReport.status)
        .where(HorizonFlightReport.flight_id.in_(flight_ids))
        .order_by(HorizonFlightReport.flight_id, HorizonFlightReport.sequence)
    ):
        out[int(flight_id)] = str(status)
    return out
