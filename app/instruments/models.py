from __future__ import annotations

import datetime as dt

from sqlalchemy import Boolean, Float, String, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, utcnow


class Instrument(Base):
    """A measuring instrument of the lab, with the calibration that makes it traceable."""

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
