"""The records of a flight's review: reports for the customer and the acceptance of mount
calibrations, each the second person's word on another's work.

Kept apart from app.horizon.models, the measurements and results, because these records
are about who vouched for them.
"""

from __future__ import annotations

import datetime as dt

from sqlalchemy import Float, ForeignKey, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, utcnow


class HorizonMountAcceptance(Base):
    """A second person's acceptance of a mount calibration, which made it the camera's
    mount (append-only, migration 0013). ``accepted_by_id`` is None only for the
    calibrations made before acceptance existed, which were made current at once."""

    __tablename__ = "horizon_mount_acceptance"
    __table_args__ = (UniqueConstraint("calibration_id"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    calibration_id: Mapped[int] = mapped_column(ForeignKey("horizon_mount_calibration.id"))
    accepted_by_id: Mapped[int | None] = mapped_column(ForeignKey("user_account.id"))
    comment: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)


class HorizonFlightReport(Base):
    """A report of one result set of a flight, for the customer: a draft until a reviewer
    who took no part in the flight approves it; then it never changes (a new report is
    made for a newer set)."""

    __tablename__ = "horizon_flight_report"
    __table_args__ = (UniqueConstraint("flight_id", "sequence"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    flight_id: Mapped[int] = mapped_column(ForeignKey("horizon_flight.id"))
    sequence: Mapped[int]
    reduction_id: Mapped[int] = mapped_column(ForeignKey("horizon_reduction.id"))
    tilt_tolerance_deg: Mapped[float] = mapped_column(Float)
    # draft → approved
    status: Mapped[str] = mapped_column(String(20), default="draft", index=True)
    notes: Mapped[str] = mapped_column(Text, default="")
    created_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    approved_by_id: Mapped[int | None] = mapped_column(ForeignKey("user_account.id"))
    approved_at: Mapped[dt.datetime | None]
    approval_comment: Mapped[str | None] = mapped_column(Text)

    @property
    def reference(self) -> str:
        return f"HR-{self.flight_id:06d}-{self.sequence}"
