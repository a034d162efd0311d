"""The jobs that reduce a stored flight again: one row each, read by every worker
process (progress, lease, outcome), beside the result set it stages
(app.horizon.models.HorizonReduction, ``published``)."""

from __future__ import annotations

import datetime as dt
from typing import Any

from sqlalchemy import JSON, Boolean, Float, ForeignKey, Index, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, utcnow


class HorizonReductionJob(Base):
    """The progress of one re-reduction of a stored flight, readable by every worker.

    Leased like an import (HorizonImportJob): a job whose lease has run out is reported
    interrupted, and its staged set is removed by the sweep (app.horizon.service.staging).
    """

    __tablename__ = "horizon_reduction_job"
    __table_args__ = (Index("ix_horizon_reduction_job_status_lease", "status", "lease_expires_at"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    flight_id: Mapped[int] = mapped_column(ForeignKey("horizon_flight.id"), index=True)
    requested_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    reason: Mapped[str] = mapped_column(Text)
    # The settings asked for (None: the newest set's).
    point_u_mm: Mapped[float | None] = mapped_column(Float)
    estimate_dip: Mapped[bool | None] = mapped_column(Boolean)
    refraction_k_u: Mapped[float | None] = mapped_column(Float)
    # queued → running → succeeded | failed; interrupted when its lease ran out.
    status: Mapped[str] = mapped_column(String(20), default="queued")
    phase: Mapped[str] = mapped_column(String(20), default="queued")
    rows_total: Mapped[int | None]
    rows_done: Mapped[int] = mapped_column(default=0)
    errors: Mapped[list[dict[str, Any]] | None] = mapped_column(JSON)
    error_count: Mapped[int] = mapped_column(default=0)
    # The published set, once it is.
    reduction_id: Mapped[int | None] = mapped_column(ForeignKey("horizon_reduction.id"))
    # The unpublished set it is writing, until published or discarded (no foreign key:
    # a failed job's staged set is deleted while the job row stays).
    staged_reduction_id: Mapped[int | None]
    worker: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    started_at: Mapped[dt.datetime | None]
    heartbeat_at: Mapped[dt.datetime | None]
    lease_expires_at: Mapped[dt.datetime]
    finished_at: Mapped[dt.datetime | None]
