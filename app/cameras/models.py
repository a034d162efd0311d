from __future__ import annotations

import datetime as dt

from sqlalchemy import JSON, Float, ForeignKey, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, utcnow


class CameraBody(Base):
    __tablename__ = "camera_body"

    id: Mapped[int] = mapped_column(primary_key=True)
    customer_id: Mapped[int | None] = mapped_column(ForeignKey("customer.id"), index=True)
    make: Mapped[str] = mapped_column(String(100))
    model: Mapped[str] = mapped_column(String(100))
    serial: Mapped[str] = mapped_column(String(100), unique=True)
    lens_make: Mapped[str | None] = mapped_column(String(100))
    lens_model: Mapped[str | None] = mapped_column(String(100))
    lens_serial: Mapped[str | None] = mapped_column(String(100))
    calibrated_focal_length_mm: Mapped[float | None] = mapped_column(Float)
    format_width_mm: Mapped[float] = mapped_column(Float)
    format_height_mm: Mapped[float] = mapped_column(Float)
    fiducial_layout: Mapped[str] = mapped_column(String(20))
    # Nominal distance between opposite marks, and the two diagonals once measured.
    fiducial_distance_mm: Mapped[float] = mapped_column(Float)
    # Its standard uncertainty, as the maker's or the lab's measurement states it.
    fiducial_distance_u_mm: Mapped[float | None] = mapped_column(Float)
    s_ac_mm: Mapped[float | None] = mapped_column(Float)
    s_bd_mm: Mapped[float | None] = mapped_column(Float)
    # The maker's mark numbers ("1"–"8") → camcal's names (app/cameras/fiducial_numbering).
    fiducial_numbering: Mapped[dict[str, str] | None] = mapped_column(JSON)
    # The calibrated principal point in the fiducial frame (mm), its standard uncertainty
    # per coordinate and where it comes from (a calibration report): all four, or none.
    principal_point_x_mm: Mapped[float | None] = mapped_column(Float)
    principal_point_y_mm: Mapped[float | None] = mapped_column(Float)
    principal_point_u_mm: Mapped[float | None] = mapped_column(Float)
    principal_point_source: Mapped[str | None] = mapped_column(String(200))
    received_on: Mapped[dt.date | None]
    # Months between calibrations as the customer's contract sets them; without one the
    # specification's default applies (app/recalls/).
    calibration_interval_months: Mapped[int | None]
    notes: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[dt.datetime] = mapped_column(default=utcnow, onupdate=utcnow)
