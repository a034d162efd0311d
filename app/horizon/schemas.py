"""Horizon cameras, mount calibrations, flights and import jobs as the API gives them.

Exposures and their results reuse the stateless reduction's shapes
(app.calculations.horizon_schemas), so a client learns one form of each.
"""

from __future__ import annotations

import datetime as dt
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, model_validator

from app.calculations.horizon_schemas import (
    MAX_ALTITUDE_FT,
    MAX_ALTITUDE_M,
    MAX_POINTS_PER_CAMERA,
    CameraLabel,
    ExposureId,
    ExposureResultOut,
    FilmPoint,
    MountDeg,
)
from app.calculations.limits import MIN_FOCAL_LENGTH_MM, MIN_POINT_U_MM
from app.reductions.horizon import FilmOrientation
from app.schemas import InputSchema, PageMeta, ReadSchema

Serial = Annotated[str, Field(min_length=1, max_length=100)]
Notes = Annotated[str, Field(max_length=10_000)]


class MountUncertainty(InputSchema):
    """Standard uncertainties of the mount angles, in seconds of arc."""

    azimuth: float = Field(ge=0.0, lt=360_000.0)
    elevation: float = Field(ge=0.0, lt=360_000.0)
    roll: float = Field(ge=0.0, lt=360_000.0)


class MountOut(BaseModel):
    azimuth: float | None
    elevation: float | None
    roll: float | None


class HorizonCameraCreate(InputSchema):
    label: CameraLabel = Field(description="Names the camera in flight files: forward.x1_mm …")
    serial: Serial | None = None
    focal_length_mm: float = Field(ge=MIN_FOCAL_LENGTH_MM, lt=1000.0)
    focal_length_u_mm: float | None = Field(
        default=None,
        ge=0.0,
        lt=10.0,
        description="Standard uncertainty of the focal length, for the uncertainty budget; "
        "null: not stated.",
    )
    mount_deg: MountDeg = Field(
        description="The mount as known now (nominal, or from elsewhere) until a mount "
        "calibration replaces it."
    )
    mount_u_arcsec: MountUncertainty | None = None
    mount_determined_on: dt.date | None = None
    notes: Notes = ""


Reason = Annotated[str, Field(min_length=1, max_length=2000, pattern=r"\S")]


class HorizonCameraUpdate(InputSchema):
    """A correction of a horizon camera: the fields given change, with the reason why.

    A mount given here is an entered one: it replaces a calibrated mount, and the camera
    no longer names a calibration. ``retired: true`` retires the camera (for good).
    """

    reason: Reason = Field(description="Why the camera is corrected (kept in its history).")
    label: CameraLabel | None = None
    serial: Serial | None = None
    focal_length_mm: float | None = Field(default=None, gt=0.0, lt=1000.0)
    focal_length_u_mm: float | None = Field(
        default=None,
        ge=0.0,
        lt=10.0,
        description="Standard uncertainty of the focal length, for the uncertainty budget; "
        "null: not stated.",
    )
    mount_deg: MountDeg | None = None
    mount_u_arcsec: MountUncertainty | None = None
    mount_determined_on: dt.date | None = None
    notes: Notes | None = None
    retired: Literal[True] | None = Field(
        default=None, description="true retires the camera; a retirement is not undone."
    )


class HorizonCameraRetire(InputSchema):
    reason: Reason = Field(description="Why the camera is retired (kept in its history).")


class HorizonCameraRead(BaseModel):
    id: int
    camera_id: int
    label: str
    serial: str | None
    focal_length_mm: float
    focal_length_u_mm: float | None
    mount_deg: MountOut
    mount_u_arcsec: MountOut
    mount_determined_on: dt.date | None
    mount_calibration_id: int | None = Field(
        description="The mount calibration the mount came from; null when it was entered."
    )
    notes: str
    revision: int = Field(description="The camera's current revision (see …/revisions).")
    retired: bool = Field(description="A retired camera is offered for no new import.")
    retired_at: dt.datetime | None
    created_at: dt.datetime
    updated_at: dt.datetime


class HorizonCameraRevisionRead(ReadSchema):
    """One state of a horizon camera, as it stood from ``created_at`` on."""

    revision: int
    label: str
    serial: str | None
    focal_length_mm: float
    focal_length_u_mm: float | None
    mount_azimuth_deg: float
    mount_elevation_deg: float
    mount_roll_deg: float
    mount_azimuth_u_arcsec: float | None
    mount_elevation_u_arcsec: float | None
    mount_roll_u_arcsec: float | None
    mount_determined_on: dt.date | None
    mount_calibration_id: int | None
    notes: str
    retired: bool
    reason: str
    created_by_id: int | None
    created_at: dt.datetime


class HorizonCameraRevisionList(BaseModel):
    items: list[HorizonCameraRevisionRead]


class HorizonCameraList(BaseModel):
    items: list[HorizonCameraRead]


class MountExposureIn(InputSchema):
    """One exposure of known mapping-camera vertical: roll and pitch, or the vertical."""

    id: ExposureId
    altitude_ft: float | None = Field(default=None, ge=0.0, le=MAX_ALTITUDE_FT)
    altitude_m: float | None = Field(default=None, ge=0.0, le=MAX_ALTITUDE_M)
    roll_deg: float | None = Field(default=None, ge=-90.0, le=90.0)
    pitch_deg: float | None = Field(default=None, ge=-90.0, le=90.0)
    vertical: tuple[float, float, float] | None = Field(
        default=None, description="Up, [x, y, z] in the mapping camera (any length)."
    )
    points_mm: list[FilmPoint] = Field(min_length=2, max_length=MAX_POINTS_PER_CAMERA)

    @model_validator(mode="after")
    def _one_vertical(self) -> MountExposureIn:
        attitude = (self.roll_deg is not None, self.pitch_deg is not None)
        if attitude[0] != attitude[1]:
            raise ValueError("give both roll_deg and pitch_deg, or the vertical")
        if attitude[0] == (self.vertical is not None):
            raise ValueError("give the known vertical as roll_deg and pitch_deg, or as vertical")
        if (self.altitude_ft is None) == (self.altitude_m is None):
            raise ValueError("give the height as altitude_ft or altitude_m (one of them)")
        return self


class MountCalibrationCreate(InputSchema):
    calibrated_on: dt.date
    method: Literal["stand", "triangulation"] = Field(
        description="stand: a levelled test stand set to known tilts; triangulation: "
        "attitudes of the mapping camera from an aerial triangulation."
    )
    film_orientation: FilmOrientation = FilmOrientation.NEGATIVE
    exposures: list[MountExposureIn] = Field(min_length=2, max_length=5000)
    notes: Notes = ""


class MountExposureOut(BaseModel):
    id: str
    altitude_ft: float | None
    altitude_m: float | None
    roll_deg: float | None
    pitch_deg: float | None
    vertical: list[float]
    up: list[float] = Field(description="The up direction the horizon gave, in H.")
    residual_arcsec: float
    points_mm: list[list[float]]


class MountCalibrationRead(BaseModel):
    id: int
    horizon_camera_id: int
    calibrated_on: dt.date
    method: str
    film_orientation: str
    focal_length_mm: float
    mount_deg: MountOut
    mount_u_arcsec: MountOut
    residual_rms_arcsec: float
    spread_deg: float
    warnings: list[str]
    algorithm_version: str
    inputs_sha256: str
    notes: str
    created_by_id: int
    created_at: dt.datetime
    current: bool = Field(description="Whether the camera's mount is this calibration's.")
    accepted: bool = Field(
        default=False,
        description="Whether a second person accepted it; only then can it be current.",
    )
    accepted_by_id: int | None = None
    accepted_at: dt.datetime | None = None
    exposures: list[MountExposureOut]


class MountCalibrationList(BaseModel):
    items: list[MountCalibrationRead]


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
