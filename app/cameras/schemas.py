from __future__ import annotations

import datetime as dt
from enum import StrEnum
from typing import Annotated, Self

from pydantic import Field, model_validator

from app.calculations.limits import FiducialDistanceMm, PrincipalPointMm
from app.cameras.fiducial_numbering import MarkName
from app.reductions.limits import MAX_PRINCIPAL_POINT_U_MM, MIN_FOCAL_LENGTH_MM
from app.schemas import InputSchema, IntervalMonths, PageMeta, ReadSchema, RecordId


class FiducialLayout(StrEnum):
    SIDE = "side"
    CORNER = "corner"
    SIDE_AND_CORNER = "side_and_corner"


LAYOUT_TEXT = {
    FiducialLayout.SIDE: "midside marks",
    FiducialLayout.CORNER: "corner marks",
    FiducialLayout.SIDE_AND_CORNER: "midside and corner marks",
}
"""How a layout reads in a sentence or a drop-down."""

# As the reductions take it (s_u_mm): below 10 mm, or it is a slip of unit.
FiducialDistanceUMm = Annotated[float, Field(ge=0, lt=10)]
_DISTANCE_U_HELP = (
    "Standard uncertainty of the distance between opposite marks (and of each diagonal), "
    "mm; blank when not stated, and the budget then says so."
)


_Length = Field(gt=0, lt=2000)

MakerNumber = Annotated[int, Field(ge=1, le=8)]
Numbering = dict[MakerNumber, MarkName]
_NUMBERING_HELP = (
    "The maker's mark numbers (1–8) and the names they stand for: N, W, S, E (midside, "
    "+x, +y, −x, −y) and NW, SW, SE, NE (corners); every mark of the layout once."
)

PRINCIPAL_POINT_FIELDS = (
    "principal_point_x_mm",
    "principal_point_y_mm",
    "principal_point_u_mm",
    "principal_point_source",
)
"""Stated together or not at all: a point without its uncertainty or its source cannot be
put on a certificate."""
_PP_HELP = (
    "The calibrated principal point in the camera's fiducial frame (the frame its "
    "comparator coordinates are entered in), from a calibration report; with "
    "principal_point_u_mm and principal_point_source, or none of them."
)
_INTERVAL_HELP = (
    "Months between calibrations as the customer's contract sets them (1–120); without "
    "it the certificate's agreed interval, else the specification's default, applies."
)


class PrincipalPointFields(InputSchema):
    principal_point_x_mm: PrincipalPointMm | None = Field(default=None, description=_PP_HELP)
    principal_point_y_mm: PrincipalPointMm | None = Field(default=None, description=_PP_HELP)
    principal_point_u_mm: float | None = Field(
        default=None,
        ge=0,
        lt=MAX_PRINCIPAL_POINT_U_MM,
        description="Standard uncertainty (k = 1) of each coordinate of the principal point.",
    )
    principal_point_source: str | None = Field(
        default=None,
        min_length=1,
        max_length=200,
        description="Where the principal point comes from, as the certificate states it "
        "(e.g. the calibration report's issuer, number and date).",
    )


class CameraBodyFields(PrincipalPointFields):
    make: str = Field(min_length=1, max_length=100)
    model: str = Field(min_length=1, max_length=100)
    serial: str = Field(min_length=1, max_length=100)
    customer_id: RecordId | None = None
    lens_make: str | None = Field(default=None, max_length=100)
    lens_model: str | None = Field(default=None, max_length=100)
    lens_serial: str | None = Field(default=None, max_length=100)
    calibrated_focal_length_mm: float | None = Field(default=None, ge=MIN_FOCAL_LENGTH_MM, lt=2000)
    format_width_mm: float = _Length
    format_height_mm: float = _Length
    fiducial_layout: FiducialLayout = FiducialLayout.SIDE
    fiducial_distance_mm: FiducialDistanceMm = Field(
        description="Nominal distance between opposite fiducial marks."
    )
    fiducial_distance_u_mm: FiducialDistanceUMm | None = Field(
        default=None, description=_DISTANCE_U_HELP
    )
    s_ac_mm: FiducialDistanceMm | None = Field(default=None, description="N–S diagonal.")
    s_bd_mm: FiducialDistanceMm | None = Field(default=None, description="W–E diagonal.")
    fiducial_numbering: Numbering | None = Field(default=None, description=_NUMBERING_HELP)
    received_on: dt.date | None = None
    calibration_interval_months: IntervalMonths | None = Field(
        default=None, description=_INTERVAL_HELP
    )
    notes: str = Field(default="", max_length=5000)


class CameraBodyCreate(CameraBodyFields):
    @model_validator(mode="after")
    def _both_diagonals(self) -> Self:
        if (self.s_ac_mm is None) != (self.s_bd_mm is None):
            raise ValueError("give both diagonals s_ac_mm and s_bd_mm, or neither")
        return self


class CameraBodyUpdate(PrincipalPointFields):
    make: str | None = Field(default=None, min_length=1, max_length=100)
    model: str | None = Field(default=None, min_length=1, max_length=100)
    serial: str | None = Field(default=None, min_length=1, max_length=100)
    customer_id: RecordId | None = None
    lens_make: str | None = Field(default=None, max_length=100)
    lens_model: str | None = Field(default=None, max_length=100)
    lens_serial: str | None = Field(default=None, max_length=100)
    calibrated_focal_length_mm: float | None = Field(default=None, ge=MIN_FOCAL_LENGTH_MM, lt=2000)
    format_width_mm: float | None = Field(default=None, gt=0, lt=2000)
    format_height_mm: float | None = Field(default=None, gt=0, lt=2000)
    fiducial_layout: FiducialLayout | None = None
    fiducial_distance_mm: FiducialDistanceMm | None = None
    fiducial_distance_u_mm: FiducialDistanceUMm | None = Field(
        default=None, description=_DISTANCE_U_HELP
    )
    s_ac_mm: FiducialDistanceMm | None = None
    s_bd_mm: FiducialDistanceMm | None = None
    fiducial_numbering: Numbering | None = Field(default=None, description=_NUMBERING_HELP)
    received_on: dt.date | None = None
    calibration_interval_months: IntervalMonths | None = Field(
        default=None, description=_INTERVAL_HELP
    )
    notes: str | None = Field(default=None, max_length=5000)


class CameraBodyRead(ReadSchema):
    id: int
    make: str
    model: str
    serial: str
    customer_id: int | None
    lens_make: str | None
    lens_model: str | None
    lens_serial: str | None
    calibrated_focal_length_mm: float | None
    format_width_mm: float
    format_height_mm: float
    fiducial_layout: FiducialLayout
    fiducial_distance_mm: float
    fiducial_distance_u_mm: float | None
    s_ac_mm: float | None
    s_bd_mm: float | None
    fiducial_numbering: Numbering | None
    principal_point_x_mm: float | None
    principal_point_y_mm: float | None
    principal_point_u_mm: float | None
    principal_point_source: str | None
    received_on: dt.date | None
    calibration_interval_months: int | None
    notes: str
    created_at: dt.datetime
    updated_at: dt.datetime


class CameraBodyPage(PageMeta):
    items: list[CameraBodyRead]
