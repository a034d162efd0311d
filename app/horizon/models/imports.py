"""The import jobs that bring flights in: one row each, its lease and progress."""

from __future__ import annotations

import datetime as dt
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    Float,
    ForeignKey,
    Index,
    String,
    Text,
)
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, utcnow


class HorizonImportJob(Base):
    """The progress of one flight import, readable by every worker process.

    A worker holds a lease on a running job and renews it while it works; a job whose
    lease has run out is reported interrupted, whatever its ``status`` says: the process
    that ran it is gone (killed, restarted) and will never finish it.
    """

    __tablename__ = "horizon_import_job"
    __table_args__ = (Index("ix_horizon_import_job_status_lease", "status", "lease_expires_at"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    camera_id: Mapped[int] = mapped_column(ForeignKey("camera_body.id"), index=True)
    requested_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    filename: Mapped[str] = mapped_column(String(255))
    size_bytes: Mapped[int]
    sha256: Mapped[str] = mapped_column(String(64))
    label: Mapped[str] = mapped_column(String(100))
    flown_on: Mapped[dt.date]
    film_orientation: Mapped[str] = mapped_column(String(20))
    point_u_mm: Mapped[float] = mapped_column(Float)
    estimate_dip: Mapped[bool] = mapped_column(Boolean)
    refraction_k_u: Mapped[float | None] = mapped_column(Float)
    notes: Mapped[str] = mapped_column(Text, default="")
    # queued → running → succeeded | failed; interrupted when its lease ran out.
    status: Mapped[str] = mapped_column(String(20), default="queued")
    phase: Mapped[str] = mapped_column(String(20), default="queued")
    rows_total: Mapped[int | None]
    rows_done: Mapped[int] = mapped_column(default=0)
    errors: Mapped[list[dict[str, Any]] | None] = mapped_column(JSON)
    error_count: Mapped[int] = mapped_column(default=0)
    flight_id: Mapped[int | None] = mapped_column(ForeignKey("horizon_flight.id"))
    # The unpublished flight it is writing, until it is published or discarded. No foreign
    # key: a failed import's staged flight is deleted while the job row stays.
    staged_flight_id: Mapped[int | None]
    # host:pid of the process that holds the lease, for whoever wonders where it runs.
    worker: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    started_at: Mapped[dt.datetime | None]
    heartbeat_at: Mapped[dt.datetime | None]
    lease_expires_at: Mapped[dt.datetime]
    finished_at: Mapped[dt.datetime | None]
