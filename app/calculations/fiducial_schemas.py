"""The fiducial reduction's request and response, as spec'd for other lab systems."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

from app.calculations.limits import (
    ComparatorMm,
    DivisionMm,
    FiducialDistanceMm,
    ReadingNumber,
)
from app.reductions.conformity import DecisionRule, Verdict
from app.reductions.fiducial import Method, Orientation, ReadingUnit
from app.schemas import InputSchema

# The micrometer's field of view: a reading beyond it cannot be an offset between two
# superimposed images, and usually means readings in divisions were sent as mm.
MAX_READING_MM = 5.0


class NearFar(InputSchema):
    """Readings to the near and to the far edge of a dot-shaped positive image."""

    near: ReadingNumber
    far: ReadingNumber


ReadingValue = ReadingNumber | NearFar


class Readings(InputSchema):
    """The reading at each negative mark, taken along the counterclockwise direction."""

    N: ReadingValue
    W: ReadingValue
    S: ReadingValue
    E: ReadingValue


class ReadingSetIn(InputSchema):
    orientation: Orientation = Field(
        description="Which positive mark lies over negative N: N or S for a control set, "
        "W or E for a measuring set."
    )
    unit: ReadingUnit = ReadingUnit.DIV
    readings: Readings


class Coordinates(InputSchema):
    """Comparator coordinates (x, y) in mm of the four images of the negative."""

    N: tuple[ComparatorMm, ComparatorMm]
    W: tuple[ComparatorMm, ComparatorMm]
    S: tuple[ComparatorMm, ComparatorMm]
    E: tuple[ComparatorMm, ComparatorMm]


PAPER_CONTROL_SET: dict[str, Any] = {
    "orientation": "N",
    "unit": "div",
    "readings": {"N": 15.15, "W": 14.35, "S": 7.10, "E": 7.85},
}
PAPER_MEASURING_SET: dict[str, Any] = {
    "orientation": "W",
    "unit": "div",
    "readings": {"N": 14.40, "W": 10.35, "S": 6.05, "E": 10.40},
}
PAPER_REQUEST: dict[str, Any] = {
    "method": "superposition",
    "s_mm": 226.0,
    "division_mm": 0.0454,
    "reading_u_div": 0.05,
    "tolerance_arcsec": 60.0,
    "decision_rule": "simple",
    "sets": [PAPER_CONTROL_SET, PAPER_MEASURING_SET],
}


class FiducialReductionRequest(InputSchema):
    model_config = InputSchema.model_config | {"json_schema_extra": {"examples": [PAPER_REQUEST]}}

    method: Method = Method.SUPERPOSITION
    s_mm: FiducialDistanceMm | None = None
    s_ac_mm: FiducialDistanceMm | None = None
    s_bd_mm: FiducialDistanceMm | None = None
    s_u_mm: float = Field(default=0.0, ge=0, lt=10)
    division_mm: DivisionMm | None = None
    division_u_mm: float = Field(default=0.0, ge=0, lt=1)
    reading_u_div: float | None = Field(default=None, ge=0, lt=100)
    reading_u_mm: float | None = Field(default=None, ge=0, lt=10)
    master_deviation_arcsec: float = Field(default=0.0, gt=-3600, lt=3600)
    master_u_arcsec: float = Field(default=0.0, ge=0, lt=3600)
    tolerance_arcsec: float = Field(default=60.0, gt=0, le=3600)
    decision_rule: DecisionRule = DecisionRule.SIMPLE
    sets: list[ReadingSetIn] = Field(default_factory=list, max_length=500)
    coordinates_mm: Coordinates | None = None


class WarningOut(BaseModel):
    code: str
    message: str


class SetOut(BaseModel):
    index: int
    label: str
    orientation: Orientation
    is_control: bool
    theta_rad: float
    theta_arcsec: float
    signed_sum_mm: float
    rotation_offset_arcmin: float | None
    expanded_uncertainty_arcsec: float
    dot_diameters_mm: list[float | None]


class BudgetLineOut(BaseModel):
    name: str
    kind: str
    standard_uncertainty_arcsec: float
    note: str


class FiducialReductionResponse(BaseModel):
    method: Method
    theta_rad: float
    theta_arcsec: float = Field(
        description="Signed; positive when the first quadrant N–O–W is smaller than 90°."
    )
    first_quadrant_dms: str
    standard_uncertainty_arcsec: float
    expanded_uncertainty_arcsec: float
    coverage_factor: float
    verdict: Verdict
    tolerance_arcsec: float
    decision_rule: DecisionRule
    controls: list[SetOut]
    sets: list[SetOut]
    rotation_offset_arcmin: float | None
    s_ac_mm: float | None
    s_bd_mm: float | None
    diagonal_correction_applied: bool
    budget: list[BudgetLineOut]
    warnings: list[WarningOut]
    algorithm_version: str
