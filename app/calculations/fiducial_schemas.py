"""The fiducial reduction's request and response, as spec'd for other lab systems."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from app.calculations.limits import (
    ComparatorMm,
    DivisionMm,
    FiducialDistanceMm,
    ReadingNumber,
)
from app.reductions.conformity import DecisionRule, Verdict
from app.reductions.fiducial import Method, Orientation, ReadingUnit
from app.reductions.limits import MAX_PRINCIPAL_POINT_U_MM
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


# One mark's comparator coordinates (x, y), within the bounds of app.calculations.limits.
Point = tuple[ComparatorMm, ComparatorMm]


class MarkCoordinates(InputSchema):
    """Comparator coordinates (x, y) in mm of the marks: the four midside marks (N, W, S,
    E), the four corners (NW, SW, SE, NE) or all eight (fiducial-calibration.md)."""

    N: Point | None = None
    W: Point | None = None
    S: Point | None = None
    E: Point | None = None
    NW: Point | None = None
    SW: Point | None = None
    SE: Point | None = None
    NE: Point | None = None

    def given(self) -> dict[str, tuple[float, float]]:
        """The marks measured, by name."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


class Coordinates(MarkCoordinates):
    """Comparator coordinates (x, y) in mm of the four images of the negative."""

    N: Point
    W: Point
    S: Point
    E: Point


class CoordinateSetIn(InputSchema):
    """One plate position (or one repeated pointing) of a comparator calibration."""

    coordinates_mm: MarkCoordinates
    position_deg: Literal[0, 90, 180, 270] = Field(
        default=0, description="How far the plate is turned counterclockwise on the comparator."
    )
    label: str = Field(default="", max_length=80)


class ComparatorCalibrationIn(InputSchema):
    """The comparator's own calibration: corrected, and its uncertainties budgeted."""

    scale_error_ppm: float = Field(default=0.0, gt=-10_000, lt=10_000)
    scale_error_u_ppm: float = Field(default=0.0, ge=0, lt=10_000)
    squareness_arcsec: float = Field(default=0.0, gt=-3600, lt=3600)
    squareness_u_arcsec: float = Field(default=0.0, ge=0, lt=3600)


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
    coordinates_mm: MarkCoordinates | None = None
    coordinate_sets: list[CoordinateSetIn] | None = Field(
        default=None,
        min_length=1,
        max_length=64,
        description="Method comparator: one set per plate position or repeated pointing, "
        "instead of coordinates_mm.",
    )
    principal_point_mm: Point | None = Field(
        default=None, description="The calibrated principal point; default the frame's origin."
    )
    principal_point_u_mm: float | None = Field(
        default=None,
        ge=0,
        lt=MAX_PRINCIPAL_POINT_U_MM,
        description="Standard uncertainty of each coordinate of the principal point.",
    )
    principal_point_source: str | None = Field(
        default=None,
        min_length=1,
        max_length=200,
        description="Where the principal point comes from (a calibration report), as the "
        "certificate states it; only with principal_point_mm.",
    )
    coordinate_u_mm: float | None = Field(
        default=None, ge=0, lt=1, description="Standard uncertainty of each coordinate."
    )
    comparator: ComparatorCalibrationIn | None = None
    corner_tolerance_arcsec: float | None = Field(
        default=None,
        gt=0,
        le=3600,
        description="Limit of the corner pair's ϑ; default tolerance_arcsec.",
    )
    centre_tolerance_um: float | None = Field(
        default=None, gt=0, lt=10_000, description="The radial centre criterion, if any."
    )


COMPARATOR_FIELDS = (
    "coordinate_sets",
    "principal_point_mm",
    "principal_point_u_mm",
    "principal_point_source",
    "coordinate_u_mm",
    "comparator",
    "corner_tolerance_arcsec",
    "centre_tolerance_um",
)
"""The fiducial calibration's request fields: absent from a request, absent from its digest."""


class WarningOut(BaseModel):
    code: str
    message: str
    set_index: int | None = Field(
        default=None, description="The set it is about (its index in sets), if one."
    )
    mark: str | None = Field(default=None, description="The mark it points at, if one.")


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
    stated: bool = Field(
        default=True,
        description="False when the input uncertainty behind the line was not given, so it "
        "counts as zero: shown as 'not stated', not as a measured 0.",
    )


class MarkOut(BaseModel):
    name: str
    x_mm: float
    y_mm: float
    expanded_u_x_mm: float
    expanded_u_y_mm: float


class CriterionOut(BaseModel):
    name: str = Field(description="midside_theta, corner_theta or centre_offset_radial")
    value: float
    expanded_uncertainty: float
    tolerance: float
    unit: str
    verdict: Verdict


class CoordinateSetOut(BaseModel):
    index: int
    label: str
    position_deg: int
    turn_deg: float
    midside_theta_arcsec: float | None
    corner_theta_arcsec: float | None
    fiducial_centre_mm: tuple[float, float] | None
    corner_centre_mm: tuple[float, float] | None
    flagged: bool


class CentreDifferenceOut(BaseModel):
    difference_um: tuple[float, float]
    length_um: float
    expanded_u_um: float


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
    # The fiducial calibration (method comparator); absent from results stored before it.
    corner_theta_arcsec: float | None = None
    corner_expanded_uncertainty_arcsec: float | None = None
    distances_mm: dict[str, float] | None = None
    distances_expanded_u_mm: dict[str, float] | None = None
    fiducial_centre_mm: tuple[float, float] | None = None
    corner_centre_mm: tuple[float, float] | None = None
    principal_point_mm: tuple[float, float] | None = None
    principal_point_stated: bool | None = Field(
        default=None,
        description="Whether the request stated the principal point; if not, the centre's "
        "offset is from the frame's origin (0, 0).",
    )
    principal_point_u_mm: float | None = None
    principal_point_source: str | None = None
    centre_offset_um: tuple[float, float] | None = None
    centre_offset_radial_um: float | None = None
    centre_offset_expanded_u_um: float | None = Field(
        default=None, description="k = 2, of the radial offset."
    )
    centre_difference: CentreDifferenceOut | None = None
    marks: list[MarkOut] | None = None
    coordinate_sets: list[CoordinateSetOut] | None = None
    criteria: list[CriterionOut] | None = None
    calibration_algorithm_version: str | None = None
    # A session's result with an adjustment: this response is the as-left reduction, and
    # the as-found one stands here (app/sessions/conditions). Never set by the endpoint.
    as_found: FiducialReductionResponse | None = Field(
        default=None,
        description="Sessions of a camera adjusted during calibration: the reduction of "
        "the sets measured as found; this response is the as-left one.",
    )
