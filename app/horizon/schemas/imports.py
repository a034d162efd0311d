"""A flight import as the API takes it and reports its job."""

from __future__ import annotations

import datetime as dt
from typing import Annotated, Literal

from pydantic import BaseModel, Field

from app.horizon.schemas.cameras import Notes
from app.reductions.horizon import FilmOrientation
from app.reductions.limits import MIN_POINT_U_MM
from app.schemas import InputSchema


class ImportErrorOut(BaseModel):
    line: int | None = Field(description="Line of the file, from 1; null for the file as a whole.")
    column: int | None = Field(description="Column, from 1; null for the row as a whole.")
    column_name: str | None
    message: str


class ImportJobRead(BaseModel):
    id: int
    camera_id: int
    status: Literal["queued", "running", "succeeded", "failed", "interrupted"]
    phase: str
    progress: float = Field(ge=0.0, le=1.0)
    filename: str
    size_bytes: int
    sha256: str
    label: str
    flown_on: dt.date
    film_orientation: str
    rows_total: int | None
    rows_done: int
    error_count: int
    errors: list[ImportErrorOut]
    flight_id: int | None
    worker: str | None = Field(description="host:pid of the process running the import.")
    created_at: dt.datetime
    started_at: dt.datetime | None
    heartbeat_at: dt.datetime | None
    lease_expires_at: dt.datetime
    finished_at: dt.datetime | None


class ImportCreate(InputSchema):
    """What accompanies a flight file (multipart form fields beside ``file``)."""

    flown_on: dt.date
    label: Annotated[str, Field(max_length=100)] = ""
    film_orientation: FilmOrientation = Field(
        default=FilmOrientation.NEGATIVE,
        description="How the film coordinates were read: negative (the paper's frame, "
        "x left) or right_reading (a print or scan, x right).",
    )
    point_u_mm: float = Field(default=0.002, ge=MIN_POINT_U_MM, lt=1.0)
    estimate_dip: bool = False
    refraction_k_u: float | None = Field(
        default=None,
        ge=0.0,
        lt=1.0,
        description="Standard uncertainty of the refraction coefficient k, for the "
        "budget; left out: not stated. A reduction again may state it later.",
    )
    notes: Notes = ""
