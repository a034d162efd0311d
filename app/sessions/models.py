from __future__ import annotations

import datetime as dt
from typing import Any

from sqlalchemy import Boolean, Float, ForeignKey, Index, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column, relationship

from app.db import Base, utcnow


class CalibrationSession(Base):
    __tablename__ = "calibration_session"
    __table_args__ = (
        Index("ix_calibration_session_status_created", "status", "created_at"),
        Index("ix_calibration_session_camera_created", "camera_id", "created_at"),
        # The session list's first page, newest first, without sorting the whole table.
        Index("ix_calibration_session_created_id", "created_at", "id"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    camera_id: Mapped[int] = mapped_column(ForeignKey("camera_body.id"))
    method: Mapped[str] = mapped_column(String(30))
    instrument_id: Mapped[int] = mapped_column(ForeignKey("instrument.id"))
    master_id: Mapped[int | None] = mapped_column(ForeignKey("instrument.id"))
    # The calibrations of the instrument and the master in force on performed_on, fixed
    # when the session is made (or its date or instrument changes while a draft): the
    # reduction and the certificate use them, whatever recalibration comes later.
    instrument_calibration_id: Mapped[int] = mapped_column(ForeignKey("instrument_calibration.id"))
    master_calibration_id: Mapped[int | None] = mapped_column(
        ForeignKey("instrument_calibration.id")
    )
    specification_id: Mapped[int] = mapped_column(ForeignKey("specification.id"))
    negative_plate_id: Mapped[str | None] = mapped_column(String(100))
    positive_plate_id: Mapped[str | None] = mapped_column(String(100))
    temperature_c: Mapped[float | None] = mapped_column(Float)
    humidity_pct: Mapped[float | None] = mapped_column(Float)
    performed_on: Mapped[dt.date] = mapped_column(index=True)
    received_on: Mapped[dt.date | None]
    recalibration_requested: Mapped[bool] = mapped_column(Boolean, default=False)
    recalibration_interval_months: Mapped[int | None]
    notes: Mapped[str] = mapped_column(Text, default="")
    status: Mapped[str] = mapped_column(String(20), default="draft")
    performed_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[dt.datetime] = mapped_column(default=utcnow, onupdate=utcnow)
    submitted_at: Mapped[dt.datetime | None]

    reading_sets: Mapped[list[ReadingSet]] = relationship(
        back_populates="session", order_by="(ReadingSet.set_number, ReadingSet.revision)"
    )

    @property
    def reference(self) -> str:
        return session_reference(self.id)


def session_reference(session_id: int) -> str:
    """How a session is named on screens, in messages and on certificates."""
    return f"CS-{session_id:06d}"


class ReadingSet(Base):
    """One setting of the plates (or one comparator measurement), as entered.

    Append-only: a correction is a new row with the next revision of the same set number,
    naming the row it replaces and why.
    """

    __tablename__ = "reading_set"
    __table_args__ = (UniqueConstraint("session_id", "set_number", "revision"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    session_id: Mapped[int] = mapped_column(ForeignKey("calibration_session.id"))
    set_number: Mapped[int]
    revision: Mapped[int] = mapped_column(default=1)
    replaces_id: Mapped[int | None] = mapped_column(ForeignKey("reading_set.id"))
    reason: Mapped[str | None] = mapped_column(Text)
    orientation: Mapped[str | None] = mapped_column(String(1))
    unit: Mapped[str] = mapped_column(String(4))
    # Comparator sets: how far the plate was turned on the comparator (0, 90, 180, 270).
    position_deg: Mapped[int | None]
    # When the camera was adjusted during the calibration: "as_found" (before) or
    # "as_left" (after); None for a session of one condition, which is as left.
    condition: Mapped[str | None] = mapped_column(String(10))
    created_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)

    session: Mapped[CalibrationSession] = relationship(back_populates="reading_sets")
    readings: Mapped[list[Reading]] = relationship(
        order_by="Reading.position", cascade="all", lazy="selectin"
    )


class Reading(Base):
    """One mark's reading: a value, a near/far pair, or comparator coordinates."""

    __tablename__ = "reading"
    __table_args__ = (UniqueConstraint("reading_set_id", "mark"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    reading_set_id: Mapped[int] = mapped_column(ForeignKey("reading_set.id"), index=True)
    mark: Mapped[str] = mapped_column(String(2))
    position: Mapped[int]
    value: Mapped[float | None] = mapped_column(Float)
    near: Mapped[float | None] = mapped_column(Float)
    far: Mapped[float | None] = mapped_column(Float)
    x_mm: Mapped[float | None] = mapped_column(Float)
    y_mm: Mapped[float | None] = mapped_column(Float)


class Result(Base):
    """A stored reduction of a session's current readings. A later correction adds a new
    result; the earlier ones stay, each with the algorithm version and its input hash."""

    __tablename__ = "result"
    __table_args__ = (UniqueConstraint("session_id", "sequence"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    session_id: Mapped[int] = mapped_column(ForeignKey("calibration_session.id"), index=True)
    sequence: Mapped[int]
    algorithm_version: Mapped[str] = mapped_column(String(40))
    inputs_sha256: Mapped[str] = mapped_column(String(64))
    inputs: Mapped[dict[str, Any]]
    theta_rad: Mapped[float] = mapped_column(Float)
    expanded_uncertainty_rad: Mapped[float] = mapped_column(Float)
    coverage_factor: Mapped[float] = mapped_column(Float)
    verdict: Mapped[str] = mapped_column(String(20))
    detail: Mapped[dict[str, Any]]
    reason: Mapped[str] = mapped_column(Text)
    created_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
