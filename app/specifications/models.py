from __future__ import annotations

import datetime as dt

from sqlalchemy import Boolean, Float, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, utcnow


class Specification(Base):
    """A tolerance on ϑ and the decision rule by which conformity is stated; for a fiducial
    calibration, optionally a limit on the corner pair's ϑ and on the fiducial centre's
    radial offset from the principal point."""

    __tablename__ = "specification"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(200), unique=True)
    tolerance_arcsec: Mapped[float] = mapped_column(Float)
    corner_tolerance_arcsec: Mapped[float | None] = mapped_column(Float)
    centre_tolerance_um: Mapped[float | None] = mapped_column(Float)
    decision_rule: Mapped[str] = mapped_column(String(20))
    description: Mapped[str] = mapped_column(Text, default="")
    # Months to the next calibration of a camera certified against this specification,
    # when neither the camera's contract nor the certificate states an interval.
    default_interval_months: Mapped[int | None]
    active: Mapped[bool] = mapped_column(Boolean, default=True)
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[dt.datetime] = mapped_column(default=utcnow, onupdate=utcnow)
