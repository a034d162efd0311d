"""The plausible ranges of app.reductions.limits as the API's field types: a value outside
its range is refused with the field's name and the rule (CONVENTIONS.md, "Limits")."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from app.reductions.limits import (
    MAX_COMPARATOR_MM,
    MAX_DIVISION_MM,
    MAX_FIDUCIAL_DISTANCE_MM,
    MAX_READING_ABS,
    MIN_DIVISION_MM,
    MIN_FIDUCIAL_DISTANCE_MM,
)

FiducialDistanceMm = Annotated[
    float, Field(ge=MIN_FIDUCIAL_DISTANCE_MM, le=MAX_FIDUCIAL_DISTANCE_MM)
]
DivisionMm = Annotated[float, Field(ge=MIN_DIVISION_MM, le=MAX_DIVISION_MM)]
ReadingNumber = Annotated[float, Field(ge=-MAX_READING_ABS, le=MAX_READING_ABS)]
ComparatorMm = Annotated[float, Field(ge=-MAX_COMPARATOR_MM, le=MAX_COMPARATOR_MM)]
# A camera's calibrated principal point, in the frame its comparator coordinates are entered
# in (the fiducial frame of its calibration report): any point of that stage.
PrincipalPointMm = ComparatorMm
