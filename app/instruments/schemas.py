from __future__ import annotations

import datetime as dt
from collections.abc import Mapping
from enum import StrEnum
from typing import Self

from pydantic import BaseModel, Field, model_validator

from app.calculations.limits import DivisionMm
from app.schemas import InputSchema, PageMeta, ReadSchema


class InstrumentKind(StrEnum):
    MICROSCOPE = "microscope"
    COMPARATOR = "comparator"
    RIGHT_ANGLE_MASTER = "right_angle_master"


class ImageOrientation(StrEnum):
    """How a microscope's eyepiece shows the plate: as it lies, or turned through 180°."""

    ERECT = "erect"
    INVERTED = "inverted"


class CalibrationStatus(StrEnum):
    VALID = "valid"
    DUE_SOON = "due_soon"
    OVERDUE = "overdue"


# What each kind must state so that a reduction using it is traceable.
REQUIRED_BY_KIND: dict[InstrumentKind, tuple[str, ...]] = {
    InstrumentKind.MICROSCOPE: ("division_mm", "division_u_mm"),
    InstrumentKind.COMPARATOR: ("coordinate_u_mm",),
    InstrumentKind.RIGHT_ANGLE_MASTER: ("deviation_arcsec", "deviation_u_arcsec"),
}


COMPARATOR_CALIBRATION = {
    "scale_error_ppm": "scale_error_u_ppm",
    "squareness_arcsec": "squareness_u_arcsec",
}
"""A comparator's stated scale error and squareness, each with its standard uncertainty."""


def unpaired_uncertainties(values: Mapping[str, object]) -> list[str]:
    """The comparator's calibration values stated without their uncertainty: a correction
    whose uncertainty is unknown cannot enter the budget."""
    return [
        v
        for v, u in COMPARATOR_CALIBRATION.items()
        if values.get(v) is not None and values.get(u) is None
    ]


CONSTANTS_BY_KIND: dict[InstrumentKind, tuple[str, ...]] = {
    InstrumentKind.MICROSCOPE: ("division_mm", "division_u_mm", "reading_u_div"),
    InstrumentKind.COMPARATOR: (
        "coordinate_u_mm",
        "scale_error_ppm",
        "scale_error_u_ppm",
        "squareness_arcsec",
        "squareness_u_arcsec",
    ),
    InstrumentKind.RIGHT_ANGLE_MASTER: ("deviation_arcsec", "deviation_u_arcsec"),
}
"""What a calibration of each kind states, beyond its certificate and dates."""

CALIBRATION_CONSTANTS = tuple(c for names in CONSTANTS_BY_KIND.values() for c in names)
CALIBRATION_FIELDS = ("certificate_number", "calibrated_on", "due_on", *CALIBRATION_CONSTANTS)
"""The instrument's columns that mirror its current calibration."""


class CalibrationConstants(InputSchema):
    """What a calibration certificate states of an instrument (each kind its own, see
    CONSTANTS_BY_KIND), with the ranges that hold every real instrument: once, for the
    instrument as created and edited and for each calibration entered."""

    division_mm: DivisionMm | None = Field(
        default=None, description="Micrometer division constant, mm per division."
    )
    division_u_mm: float | None = Field(
        default=None, ge=0, lt=1, description="Standard uncertainty of the division constant."
    )
    reading_u_div: float | None = Field(
        default=None, ge=0, lt=100, description="Standard uncertainty of one reading."
    )
    coordinate_u_mm: float | None = Field(default=None, ge=0, lt=1)
    scale_error_ppm: float | None = Field(
        default=None, gt=-10_000, lt=10_000, description="Comparator: it reads L·(1 + m·10⁻⁶)."
    )
    scale_error_u_ppm: float | None = Field(default=None, ge=0, lt=10_000)
    squareness_arcsec: float | None = Field(
        default=None, gt=-3600, lt=3600, description="Comparator: its axes stand at 90° + δ."
    )
    squareness_u_arcsec: float | None = Field(default=None, ge=0, lt=3600)
    deviation_arcsec: float | None = Field(
        default=None, gt=-3600, lt=3600, description="Certified deviation of the master's cross."
    )
    deviation_u_arcsec: float | None = Field(default=None, ge=0, lt=3600)


class InstrumentFields(CalibrationConstants):
    name: str = Field(min_length=1, max_length=200)
    manufacturer: str | None = Field(default=None, max_length=100)
    serial: str = Field(min_length=1, max_length=100)
    certificate_number: str = Field(min_length=1, max_length=100)
    calibrated_on: dt.date
    due_on: dt.date


class InstrumentCreate(InstrumentFields):
    kind: InstrumentKind
    issuer: str | None = Field(
        default=None, max_length=200, description="Who issued the calibration certificate."
    )
    image_orientation: ImageOrientation = Field(
        default=ImageOrientation.ERECT,
        description="Microscope: how its eyepiece shows the plate (erect unless stated).",
    )

    @model_validator(mode="after")
    def _complete_for_kind(self) -> Self:
        missing = [f for f in REQUIRED_BY_KIND[self.kind] if getattr(self, f) is None]
        if missing:
            raise ValueError(f"a {self.kind.value} needs {', '.join(missing)}")
        if self.due_on < self.calibrated_on:
            raise ValueError("due_on must not be before calibrated_on")
        unpaired = unpaired_uncertainties(self.model_dump())
        if unpaired:
            raise ValueError(f"{unpaired[0]} needs its standard uncertainty too")
        return self


class InstrumentUpdate(CalibrationConstants):
    name: str | None = Field(default=None, min_length=1, max_length=200)
    manufacturer: str | None = Field(default=None, max_length=100)
    certificate_number: str | None = Field(default=None, min_length=1, max_length=100)
    calibrated_on: dt.date | None = None
    due_on: dt.date | None = None
    image_orientation: ImageOrientation | None = None
    active: bool | None = None


class InstrumentRead(ReadSchema):
    id: int
    kind: InstrumentKind
    name: str
    manufacturer: str | None
    serial: str
    certificate_number: str
    calibrated_on: dt.date
    due_on: dt.date
    division_mm: float | None
    division_u_mm: float | None
    reading_u_div: float | None
    coordinate_u_mm: float | None
    scale_error_ppm: float | None
    scale_error_u_ppm: float | None
    squareness_arcsec: float | None
    squareness_u_arcsec: float | None
    deviation_arcsec: float | None
    deviation_u_arcsec: float | None
    image_orientation: ImageOrientation
    active: bool
    calibration_status: CalibrationStatus
    created_at: dt.datetime
    updated_at: dt.datetime


class InstrumentPage(PageMeta):
    items: list[InstrumentRead]


class CalibrationCreate(CalibrationConstants):
    """A calibration of an instrument as its certificate states it: the dates, and the
    constants its kind needs (those of other kinds are refused)."""

    certificate_number: str = Field(min_length=1, max_length=100)
    issuer: str | None = Field(
        default=None, max_length=200, description="Who issued the calibration certificate."
    )
    calibrated_on: dt.date
    due_on: dt.date
    reason: str = Field(default="", max_length=2000)


class CalibrationFileRead(ReadSchema):
    file_name: str
    media_type: str
    size_bytes: int
    sha256: str
    uploaded_at: dt.datetime


class CalibrationRead(ReadSchema):
    id: int
    instrument_id: int
    replaces_id: int | None
    replaced: bool = Field(description="A later record corrects this one.")
    current: bool = Field(description="The instrument's calibration for new sessions.")
    certificate_number: str
    issuer: str | None
    calibrated_on: dt.date
    due_on: dt.date
    division_mm: float | None
    division_u_mm: float | None
    reading_u_div: float | None
    coordinate_u_mm: float | None
    scale_error_ppm: float | None
    scale_error_u_ppm: float | None
    squareness_arcsec: float | None
    squareness_u_arcsec: float | None
    deviation_arcsec: float | None
    deviation_u_arcsec: float | None
    reason: str
    created_by_id: int | None
    created_at: dt.datetime
    file: CalibrationFileRead | None


class CalibrationList(BaseModel):
    items: list[CalibrationRead]
