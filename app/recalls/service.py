"""Cameras due for recalibration: when each is due, and which fall due within a window.

A camera is due its calibration interval after the calibration date of its last valid
certificate (``calibrated_on``: the day the readings were taken, as certified). The
calibration date, not the issue date: an amendment is issued again, later, for the same
calibration, and must not move the due date; and a revoked certificate certifies nothing,
so the one before it counts. A camera never certified has no due date and is not recalled.

The interval is, in this order: the camera's own (the customer's contract), the interval
agreed with the customer and printed on that certificate (ISO/IEC 17025 §7.8.4.3), the
default of the specification the certificate was judged by. Without any of them the
camera has no due date either. Months are calendar months, the 31st becoming the last
day of a shorter month, as the certificate prints its recalibration date.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass
from enum import StrEnum

from sqlalchemy import and_, func, select
from sqlalchemy.orm import Session

from app.cameras.models import CameraBody
from app.certificates.content.document import add_months
from app.certificates.models import Certificate, CertificateStatusChange
from app.customers.models import Customer
from app.errors import InvalidInput
from app.sessions.models import CalibrationSession
from app.specifications.models import Specification

DEFAULT_WITHIN_DAYS = 60
# Five years ahead is the longest look anyone plans recalls by; more is a typing slip.
MAX_WITHIN_DAYS = 1830


class IntervalSource(StrEnum):
    CAMERA = "camera"
    CERTIFICATE = "certificate"
    SPECIFICATION = "specification"


INTERVAL_SOURCE_TEXT = {
    IntervalSource.CAMERA: "the customer's contract (camera record)",
    IntervalSource.CERTIFICATE: "agreed on the certificate",
    IntervalSource.SPECIFICATION: "the specification's default",
}


@dataclass(frozen=True)
class Recall:
    """One camera's next calibration, with whom to call about it."""

    camera_id: int
    camera_serial: str
    camera_make: str
    camera_model: str
    customer_id: int | None
    customer_name: str | None
    contact_name: str
    contact_email: str | None
    contact_phone: str
    certificate_number: str
    calibrated_on: dt.date
    interval_months: int
    interval_source: IntervalSource
    due_on: dt.date
    days_left: int

    @property
    def overdue(self) -> bool:
        return self.days_left < 0


def check_within_days(within_days: int, field: str = "within_days") -> int:
    """``within_days`` if it is a window camcal will look through, else InvalidInput."""
    if not 0 <= within_days <= MAX_WITHIN_DAYS:
        raise InvalidInput.on(
            field,
            "range",
            f"give a number of days from 0 to {MAX_WITHIN_DAYS} (five years); got {within_days}",
        )
    return within_days


def interval_of(
    camera_months: int | None,
    certificate_months: int | None,
    specification_months: int | None,
) -> tuple[int, IntervalSource] | None:
    """The interval that applies and where it comes from, None without any."""
    for months, source in (
        (camera_months, IntervalSource.CAMERA),
        (certificate_months, IntervalSource.CERTIFICATE),
        (specification_months, IntervalSource.SPECIFICATION),
    ):
        if months:
            return months, source
    return None


def _recalls(db: Session, on: dt.date, camera_id: int | None = None) -> list[Recall]:
    valid = CertificateStatusChange.id.is_(None)
    # Each camera's latest calibration date among its valid certificates: one row per
    # camera (two certificates of one day are told apart below, by issue).
    latest = (
        select(Certificate.camera_id, func.max(Certificate.calibrated_on).label("calibrated_on"))
        .outerjoin(
            CertificateStatusChange, CertificateStatusChange.certificate_id == Certificate.id
        )
        .where(valid)
        .group_by(Certificate.camera_id)
        .subquery()
    )
    # Columns, not records: the dashboard draws this list on every visit.
    query = (
        select(
            CameraBody.id,
            CameraBody.serial,
            CameraBody.make,
            CameraBody.model,
            CameraBody.calibration_interval_months,
            Customer.id,
            Customer.name,
            Customer.contact_name,
            Customer.contact_email,
            Customer.contact_phone,
            Certificate.number,
            Certificate.calibrated_on,
            CalibrationSession.recalibration_requested,
            CalibrationSession.recalibration_interval_months,
            Specification.default_interval_months,
        )
        .join(Certificate, Certificate.camera_id == CameraBody.id)
        .join(
            latest,
            and_(
                latest.c.camera_id == Certificate.camera_id,
                latest.c.calibrated_on == Certificate.calibrated_on,
            ),
        )
        .join(CalibrationSession, CalibrationSession.id == Certificate.session_id)
        .join(Specification, Specification.id == CalibrationSession.specification_id)
        .outerjoin(Customer, Customer.id == CameraBody.customer_id)
        .outerjoin(
            CertificateStatusChange, CertificateStatusChange.certificate_id == Certificate.id
        )
        .where(valid)
        .order_by(CameraBody.id, Certificate.calibrated_on.desc(), Certificate.issued_at.desc())
    )
    if camera_id is not None:
        query = query.where(CameraBody.id == camera_id)
    recalls: list[Recall] = []
    seen: set[int] = set()
    for row in db.execute(query):
        (
            cam_id,
            serial,
            make,
            model,
            camera_months,
            customer_id,
            customer_name,
            contact_name,
            contact_email,
            contact_phone,
            number,
            calibrated_on,
            requested,
            agreed_months,
            spec_months,
        ) = row
        if cam_id in seen:
            continue  # an older certificate of a camera already placed
        seen.add(cam_id)
        interval = interval_of(camera_months, agreed_months if requested else None, spec_months)
        if interval is None:
            continue
        months, source = interval
        due_on = add_months(calibrated_on, months)
        recalls.append(
            Recall(
                camera_id=cam_id,
                camera_serial=serial,
                camera_make=make,
                camera_model=model,
                customer_id=customer_id,
                customer_name=customer_name,
                contact_name=contact_name or "",
                contact_email=contact_email,
                contact_phone=contact_phone or "",
                certificate_number=number,
                calibrated_on=calibrated_on,
                interval_months=months,
                interval_source=source,
                due_on=due_on,
                days_left=(due_on - on).days,
            )
        )
    return recalls


def all_recalls(db: Session, on: dt.date) -> list[Recall]:
    """Every camera that has a due date, overdue first, then the soonest due."""
    return sorted(_recalls(db, on), key=lambda r: (r.due_on, r.camera_serial))


def due_by(recalls: list[Recall], on: dt.date, within_days: int) -> list[Recall]:
    """Those of ``recalls`` due on or before ``on + within_days`` (overdue included)."""
    check_within_days(within_days)
    horizon = on + dt.timedelta(days=within_days)
    return [r for r in recalls if r.due_on <= horizon]


def due_within(db: Session, on: dt.date, within_days: int) -> list[Recall]:
    """Cameras due on or before ``on + within_days``, overdue first, then soonest due."""
    check_within_days(within_days)
    return due_by(all_recalls(db, on), on, within_days)


def recall_of(db: Session, camera_id: int, on: dt.date) -> Recall | None:
    """One camera's next calibration, None if it has no certificate or no interval."""
    found = _recalls(db, on, camera_id)
    return found[0] if found else None
