from __future__ import annotations

import datetime as dt

from sqlalchemy import (
    Boolean,
    Float,
    ForeignKey,
    Index,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, utcnow


class Instrument(Base):
    """A measuring instrument of the lab. Its calibration columns mirror its current
    calibration (the newest ``InstrumentCalibration``), so that lists sort and filter by
    due date without a join; sessions and certificates read the calibration record."""

    __tablename__ = "instrument"
    __table_args__ = (UniqueConstraint("kind", "serial"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    kind: Mapped[str] = mapped_column(String(30))
    name: Mapped[str] = mapped_column(String(200))
    manufacturer: Mapped[str | None] = mapped_column(String(100))
    serial: Mapped[str] = mapped_column(String(100))
    certificate_number: Mapped[str] = mapped_column(String(100))
    calibrated_on: Mapped[dt.date]
    due_on: Mapped[dt.date] = mapped_column(index=True)
    # Microscope: division constant and its standard uncertainty, and the standard
    # uncertainty of one reading.
    division_mm: Mapped[float | None] = mapped_column(Float)
    division_u_mm: Mapped[float | None] = mapped_column(Float)
    reading_u_div: Mapped[float | None] = mapped_column(Float)
    # Microscope: "erect", or "inverted" when its eyepiece shows the plate turned through
    # 180° (Barth's own figure of the field of view is drawn so); the wizard's field
    # sketches follow it. Instruments registered before it was asked are erect.
    image_orientation: Mapped[str] = mapped_column(
        String(10), default="erect", server_default="erect"
    )
    # Comparator: standard uncertainty of one coordinate; its own calibration (scale error
    # m: it reads L·(1 + m·10⁻⁶); squareness δ: its axes stand at 90° + δ), each with its
    # standard uncertainty. Corrected in the fiducial calibration, and budgeted.
    coordinate_u_mm: Mapped[float | None] = mapped_column(Float)
    scale_error_ppm: Mapped[float | None] = mapped_column(Float)
    scale_error_u_ppm: Mapped[float | None] = mapped_column(Float)
    squareness_arcsec: Mapped[float | None] = mapped_column(Float)
    squareness_u_arcsec: Mapped[float | None] = mapped_column(Float)
    # Right-angle master: certified deviation of its cross from 90°, same sign as ϑ.
    deviation_arcsec: Mapped[float | None] = mapped_column(Float)
    deviation_u_arcsec: Mapped[float | None] = mapped_column(Float)
    active: Mapped[bool] = mapped_column(Boolean, default=True)
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[dt.datetime] = mapped_column(default=utcnow, onupdate=utcnow)


class InstrumentCalibration(Base):
    """One calibration of an instrument, as its certificate states it (ISO/IEC 17025
    §6.4.13). Append-only, enforced by triggers (migration 0013): a correction is a new
    record naming the one it replaces. A session names the record in force on the day
    it was performed, so a later recalibration never changes what it used."""

    __tablename__ = "instrument_calibration"
    __table_args__ = (
        Index("ix_instrument_calibration_instrument_on", "instrument_id", "calibrated_on"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    instrument_id: Mapped[int] = mapped_column(ForeignKey("instrument.id"))
    replaces_id: Mapped[int | None] = mapped_column(ForeignKey("instrument_calibration.id"))
    certificate_number: Mapped[str] = mapped_column(String(100))
    issuer: Mapped[str | None] = mapped_column(String(200))
    calibrated_on: Mapped[dt.date]
    due_on: Mapped[dt.date]
    division_mm: Mapped[float | None] = mapped_column(Float)
    division_u_mm: Mapped[float | None] = mapped_column(Float)
    reading_u_div: Mapped[float | None] = mapped_column(Float)
    coordinate_u_mm: Mapped[float | None] = mapped_column(Float)
    scale_error_ppm: Mapped[float | None] = mapped_column(Float)
    scale_error_u_ppm: Mapped[float | None] = mapped_column(Float)
    squareness_arcsec: Mapped[float | None] = mapped_column(Float)
    squareness_u_arcsec: Mapped[float | None] = mapped_column(Float)
    deviation_arcsec: Mapped[float | None] = mapped_column(Float)
    deviation_u_arcsec: Mapped[float | None] = mapped_column(Float)
    reason: Mapped[str] = mapped_column(Text, default="")
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)


class InstrumentCalibrationFile(Base):
    """The calibration certificate as the lab received it, at most one per calibration.
    Append-only like the calibration it belongs to."""

    __tablename__ = "instrument_calibration_file"

    id: Mapped[int] = mapped_column(primary_key=True)
    calibration_id: Mapped[int] = mapped_column(
        ForeignKey("instrument_calibration.id"), unique=True
    )
    file_name: Mapped[str] = mapped_column(String(200))
    media_type: Mapped[str] = mapped_column(String(100))
    size_bytes: Mapped[int]
    sha256: Mapped[str] = mapped_column(String(64))
    data: Mapped[bytes] = mapped_column(LargeBinary)
    uploaded_by_id: Mapped[int | None] = mapped_column(ForeignKey("user_account.id"))
    uploaded_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
