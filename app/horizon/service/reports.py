"""Flight reports: prepared from one result set, a draft until a second person approves.

Four eyes as for a certificate: whoever imported the flight, reduced the reported set or
prepared the report has checked their own work and cannot approve it. An approved report
never changes; a newer set gets a report of its own.
"""

from __future__ import annotations

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.audit.service import record_event, snapshot
from app.auth.principal import Principal
from app.db import utcnow
from app.errors import Conflict, NotFound, PermissionDenied
from app.horizon.models.flights import HorizonReduction
from app.horizon.models.reviews import HorizonFlightReport
from app.horizon.queries.flights import get_flight
from app.horizon.schemas.reviews import FlightReportCreate, FlightReportRead
from app.horizon.service.result_sets import get_result_set
from app.records import flush_or_conflict

DRAFT = "draft"
APPROVED = "approved"


def create_report(
    db: Session, actor: Principal, flight_id: int, data: FlightReportCreate
) -> HorizonFlightReport:
    flight = get_flight(db, flight_id)
    reduction = get_result_set(db, flight.id, data.set)
    if reduction is None:
        raise Conflict(f"{flight.reference} has no results to report.")
    latest = db.scalar(
        select(func.max(HorizonFlightReport.sequence)).where(
            HorizonFlightReport.flight_id == flight.id
        )
    )
    report = HorizonFlightReport(
        flight_id=flight.id,
        sequence=(latest or 0) + 1,
        reduction_id=reduction.id,
        tilt_tolerance_deg=data.tilt_tolerance_deg,
        status=DRAFT,
        notes=data.notes,
        created_by_id=actor.user_id,
    )
    db.add(report)
    flush_or_conflict(db, f"A report of {flight.reference} was prepared at the same moment.")
    record_event(db, actor, "create", "horizon_flight_report", report.id, after=snapshot(report))
    return report


def get_report(
    db: Session, flight_id: int, sequence: int, *, for_update: bool = False
) -> HorizonFlightReport:
    query = select(HorizonFlightReport).where(
        HorizonFlightReport.flight_id == flight_id, HorizonFlightReport.sequence == sequence
    )
    if for_update:
        query = query.with_for_update()
    found = db.scalar(query)
    if found is None:
        raise NotFound(f"Flight {flight_id} has no report {sequence}.")
    return found


def list_reports(db: Session, flight_id: int) -> list[HorizonFlightReport]:
    get_flight(db, flight_id)
    query = select(HorizonFlightReport).where(HorizonFlightReport.flight_id == flight_id)
    return list(db.scalars(query.order_by(HorizonFlightReport.sequence.desc())))


def reduction_of(db: Session, report: HorizonFlightReport) -> HorizonReduction:
    reduction = db.get(HorizonReduction, report.reduction_id)
    assert reduction is not None  # a foreign key
    return reduction


def require_independent(db: Session, actor: Principal, report: HorizonFlightReport) -> None:
    flight = get_flight(db, report.flight_id)
    if actor.user_id == flight.created_by_id:
        raise PermissionDenied(
            f"You imported {flight.reference}: a second person must approve its report."
        )
    if actor.user_id == report.created_by_id:
        raise PermissionDenied(f"You prepared {report.reference}: a second person must approve it.")
    if actor.user_id == reduction_of(db, report).created_by_id:
        raise PermissionDenied(
            f"You reduced the result set {report.reference} reports: a second person "
            "must approve it."
        )


def approve_report(
    db: Session,
    actor: Principal,
    flight_id: int,
    sequence: int,
    comment: str,
    *,
    signed_with_password: bool = False,
) -> HorizonFlightReport:
    """Approve a draft. The flight page asks for the reviewer's password first
    (``signed_with_password``); an API token is the machine path and its own proof of who
    acts. The audit event records which it was."""
    report = get_report(db, flight_id, sequence, for_update=True)
    if report.status != DRAFT:
        raise Conflict(f"{report.reference} is {report.status}: only a draft can be approved.")
    require_independent(db, actor, report)
    before = {"status": report.status}
    report.status = APPROVED
    report.approved_by_id = actor.user_id
    report.approved_at = utcnow()
    report.approval_comment = comment
    db.flush()
    record_event(
        db,
        actor,
        "approve",
        "horizon_flight_report",
        report.id,
        before=before,
        after={
            "status": APPROVED,
            "comment": comment,
            "reduction_id": report.reduction_id,
            "confirmed_by": "password" if signed_with_password else actor.via,
        },
    )
    return report


def read_report(db: Session, report: HorizonFlightReport) -> FlightReportRead:
    base = f"/api/v1/horizon-flights/{report.flight_id}/reports/{report.sequence}"
    return FlightReportRead(
        id=report.id,
        reference=report.reference,
        flight_id=report.flight_id,
        sequence=report.sequence,
        reduction_id=report.reduction_id,
        set=reduction_of(db, report).sequence,
        tilt_tolerance_deg=report.tilt_tolerance_deg,
        status=report.status,
        notes=report.notes,
        created_by_id=report.created_by_id,
        created_at=report.created_at,
        approved_by_id=report.approved_by_id,
        approved_at=report.approved_at,
        approval_comment=report.approval_comment,
        pdf=f"{base}/pdf",
        csv=f"{base}/csv",
    )
