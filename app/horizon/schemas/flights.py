"""Flights and their result sets as the API takes and gives them.

Exposures and their results reuse the stateless reduction's shapes
(app.calculations.horizon_schemas), so a client learns one form of each.
"""

from __future__ import annotations

import datetime as dt
from typing import Any, Literal

from pydantic import BaseModel, Field

from app.calculations.horizon_schemas import ExposureResultOut
from app.horizon.schemas.cameras import Reason
from app.schemas import InputSchema, PageMeta, ReadSchema


class ReductionCameraOut(ReadSchema):
    horizon_camera_id: int
    label: str
    focal_length_mm: float
    azimuth_deg: float
    elevation_deg: float
    roll_deg: float
    mount_calibration_id: int | None
    camera_revision: int | None = Field(
        description="The horizon camera's revision these values are; null before revisions."
    )
    azimuth_u_arcsec: float | None = None
    elevation_u_arcsec: float | None = None
    roll_u_arcsec: float | None = None
    focal_length_u_mm: float | None = None


class ReductionRead(ReadSchema):
    """One result set of a flight and what it was reduced with."""

    id: int
    sequence: int = Field(description="The set's number in its flight (?set=N), from 1.")
    algorithm_version: str
    inputs_sha256: str
    point_u_mm: float
    estimate_dip: bool
    thresholds: dict[str, Any]
    refraction_k_u: float | None = None
    coverage_factor: float | None = Field(
        default=None, description="k of the expanded uncertainties; null before budgets."
    )
    not_stated: list[str] | None = Field(
        default=None, description="The inputs whose uncertainty was not stated."
    )
    reason: str | None = Field(description="Why it was reduced again; null for the import's.")
    created_by_id: int
    created_at: dt.datetime
    cameras: list[ReductionCameraOut]


class ReductionJobError(BaseModel):
    field: str | None = Field(description="What the problem is in; null for the job as a whole.")
    message: str


class ReductionJobRead(BaseModel):
    """A stored flight being reduced again: its new result set is written unpublished,
    chunk by chunk, and published whole (``reduction_id``, ``set``) or not at all."""

    id: int
    flight_id: int
    status: Literal["queued", "running", "succeeded", "failed", "interrupted"]
    phase: str
    progress: float = Field(ge=0.0, le=1.0)
    reason: str
    rows_total: int | None = Field(description="The flight's exposures.")
    rows_done: int = Field(description="Exposures reduced and staged so far.")
    error_count: int
    errors: list[ReductionJobError]
    reduction_id: int | None = Field(description="The new result set, once published.")
    set: int | None = Field(description="Its number in the flight (?set=N), once published.")
    requested_by_id: int
    worker: str | None = Field(description="host:pid of the process running the job.")
    created_at: dt.datetime
    started_at: dt.datetime | None
    heartbeat_at: dt.datetime | None
    lease_expires_at: dt.datetime
    finished_at: dt.datetime | None


class ReductionList(BaseModel):
    items: list[ReductionRead]


class ReductionCreate(InputSchema):
    """Reduce a flight again from its stored exposures, with the horizon cameras (their
    current revisions and mounts) in force now. The settings left out are the newest
    set's."""

    reason: Reason = Field(description="Why the flight is reduced again (kept with the set).")
    point_u_mm: float | None = Field(default=None, gt=0.0, lt=1.0)
    estimate_dip: bool | None = None
    refraction_k_u: float | None = Field(
        default=None,
        ge=0.0,
        lt=1.0,
        description="Standard uncertainty of the refraction coefficient k, for the "
        "budget; left out: the newest set's (none: not stated).",
    )


class FlightRead(BaseModel):
    id: int
    reference: str
    camera_id: int
    label: str
    flown_on: dt.date
    film_orientation: str
    altitude_unit: Literal["ft", "m"]
    exposure_count: int
    source_filename: str
    source_sha256: str
    notes: str
    extra_columns: list[str] = Field(
        default_factory=list,
        description="The file's other columns, kept as each exposure's ``extra``.",
    )
    time_column: str | None = Field(
        default=None, description="The extra column that holds each exposure's time."
    )
    created_by_id: int
    created_at: dt.datetime
    reduction: ReductionRead | None


class FlightPage(PageMeta):
    items: list[FlightRead]


class FlightExposureOut(BaseModel):
    """One exposure as imported, and its result."""

    sequence: int
    id: str
    source_line: int
    altitude_ft: float | None
    altitude_m: float | None
    heading_deg: float | None
    asp_kappa_deg: float | None = Field(description="The ASP κ given in the file, if any.")
    altitude_u_ft: float | None = None
    altitude_u_m: float | None = None
    extra: dict[str, str] = Field(
        default_factory=dict,
        description="The file's other columns for this exposure (time, strip, photo …).",
    )
    points_mm: dict[str, list[list[float]]]
    result: ExposureResultOut | None


class FlightResultsPage(PageMeta):
    flight_id: int
    reduction_id: int | None
    set: int | None = Field(description="The result set shown (its sequence).")
    newest_set: int | None
    changed_since: list[str] = Field(
        description="What is in force now that this set was not reduced with (a newer "
        "mount calibration, a corrected camera): reduce the flight again to use it."
    )
    algorithm_version: str | None
    items: list[FlightExposureOut]
