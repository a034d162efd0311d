"""Names, constants, inputs and results of the fiducial calibration.

Coordinates and lengths in mm, centre offsets in µm, angles in the unit their names carry.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

from app.reductions.conformity import DecisionRule, Verdict
from app.reductions.fiducial import FiducialInputError, FiducialWarning, UncertaintyComponent

ALGORITHM_VERSION = "fiducial-calibration-1.0.0"
COVERAGE_FACTOR = 2.0

DEFAULT_COORDINATE_U_MM = 0.001
"""Standard uncertainty of one comparator coordinate when none is given (1 µm), as Method C."""

POSITIONS_DEG = (0, 90, 180, 270)
"""The plate positions: how far the plate is turned counterclockwise on the comparator."""

MAX_TURN_DEVIATION_DEG = 10.0
"""How far a set's marks may lie from its stated position before the set is refused."""

OUTLIER_FACTOR = 3.0
"""A set whose ϑ differs from the mean by more than this many times its own U is flagged."""

ORIGIN_MOVED_MM = 0.005
"""Warn when the marks of two sets, turned back, are centred this far apart (or 5·u_xy)."""

MAX_SCALE_ERROR_PPM = 10_000.0
MAX_SQUARENESS_ARCSEC = 3600.0


class Pair(StrEnum):
    """A pair of lines joining opposite marks."""

    MIDSIDE = "midside"
    CORNER = "corner"


PAIR_MARKS: Mapping[Pair, tuple[str, str, str, str]] = {
    Pair.MIDSIDE: ("N", "W", "S", "E"),
    Pair.CORNER: ("NW", "SW", "SE", "NE"),
}
"""Each pair's marks counterclockwise: the first line joins marks 0 and 2, the second 1 and 3."""

PAIR_DIRECTION_RAD: Mapping[Pair, float] = {Pair.MIDSIDE: 0.0, Pair.CORNER: math.pi / 4.0}
"""Direction of a pair's first line (N − S, NW − SE) in the plate's own frame, nominally."""

MARK_NAMES = PAIR_MARKS[Pair.MIDSIDE] + PAIR_MARKS[Pair.CORNER]

DISTANCE_NAMES: Mapping[Pair, tuple[str, str]] = {
    Pair.MIDSIDE: ("N-S", "W-E"),
    Pair.CORNER: ("NW-SE", "SW-NE"),
}


@dataclass(frozen=True)
class CoordinateSet:
    """Comparator coordinates of one plate position, or of one repeated pointing.

    ``coordinates_mm`` maps mark names (N, W, S, E; NW, SW, SE, NE) to ``(x, y)`` in mm,
    emulsion up, right-handed: the four midside marks, the four corners, or all eight.
    ``position_deg`` is how far the plate was turned counterclockwise on the comparator
    (0, 90, 180 or 270). The coordinates of every set are referred to the same point of
    the plate (normally the principal point, on which the comparator is zeroed in each
    position), in the comparator's axes of that position.
    """

    coordinates_mm: Mapping[str, tuple[float, float]]
    position_deg: int = 0
    label: str = ""


@dataclass(frozen=True)
class ComparatorCalibration:
    """The comparator's own calibration, with standard uncertainties.

    ``scale_error_ppm`` m: the comparator reads a true length L as ``L·(1 + m·10⁻⁶)``.
    ``squareness_arcsec`` δ: the angle between its +x and +y measuring directions is
    ``90° + δ``, so that a square cross measured with N along +x reads ϑ = +δ. Both are
    corrected; their uncertainties enter the budget. A difference between the scales of
    the two axes is not modelled (it enters the corner ϑ as squareness enters the midside
    ϑ, and cancels between positions turned by 90° likewise).
    """

    scale_error_ppm: float = 0.0
    scale_error_u_ppm: float = 0.0
    squareness_arcsec: float = 0.0
    squareness_u_arcsec: float = 0.0


@dataclass(frozen=True)
class FiducialLimits:
    """A specification's criteria, each optional: None means the specification has none.

    ``midside_theta_arcsec`` and ``corner_theta_arcsec`` limit ``|ϑ|`` of each pair;
    ``centre_radial_um`` limits the radial offset of the fiducial centre from the
    principal point (USGS: 25 µm).
    """

    midside_theta_arcsec: float | None = None
    corner_theta_arcsec: float | None = None
    centre_radial_um: float | None = None


@dataclass(frozen=True)
class LengthComponent:
    """One line of a length's uncertainty budget, in µm (``included`` as for ϑ's lines)."""

    name: str
    kind: str
    standard_uncertainty_um: float
    note: str
    included: bool = True


@dataclass(frozen=True)
class DistanceResult:
    """The distance between two opposite marks (``name`` such as ``"N-S"``), with U (k = 2)."""

    name: str
    distance_mm: float
    expanded_uncertainty_mm: float


@dataclass(frozen=True)
class PairResult:
    """One pair of lines: ϑ with its budget, both distances, and where the lines meet.

    ``centre_mm`` is the intersection in the plate's own frame (the frame of position 0°),
    averaged over the sets; ``centre_expanded_u_mm`` its U per component, without the
    principal point's uncertainty.
    """

    pair: Pair
    theta_rad: float
    theta_arcsec: float
    first_quadrant_dms: str
    standard_uncertainty_rad: float
    expanded_uncertainty_arcsec: float
    budget: tuple[UncertaintyComponent, ...]
    distances: tuple[DistanceResult, DistanceResult]
    centre_mm: tuple[float, float]
    centre_expanded_u_mm: tuple[float, float]


@dataclass(frozen=True)
class CentreOffset:
    """The offset ``X − p`` of one pair's centre from the principal point, in µm.

    ``expanded_u_um`` per component and ``radial_expanded_u_um`` for the radial offset
    (k = 2), the principal point's uncertainty included; ``budget`` is the radial one.
    """

    pair: Pair
    offset_um: tuple[float, float]
    radial_um: float
    expanded_u_um: tuple[float, float]
    radial_expanded_u_um: float
    budget: tuple[LengthComponent, ...]


@dataclass(frozen=True)
class CentreDifference:
    """The midside centre minus the corner centre (µm), its length and that length's U."""

    difference_um: tuple[float, float]
    length_um: float
    expanded_u_um: float

    @property
    def significant(self) -> bool:
        """Larger than its uncertainty: the marks were not set symmetrically."""
        return self.length_um > self.expanded_u_um


@dataclass(frozen=True)
class MarkResult:
    """One mark's coordinates in the plate's own frame (mm), averaged, with U (k = 2)."""

    name: str
    x_mm: float
    y_mm: float
    expanded_u_x_mm: float
    expanded_u_y_mm: float


@dataclass(frozen=True)
class CoordinateSetResult:
    """One coordinate set reduced alone.

    ``turn_deg``: how far the plate lay turned on the comparator, from its marks.
    ``*_expanded_u_arcsec`` hold this set's own Type B components (its coordinates and
    the comparator's calibration), against which it is judged an outlier (``flagged``).
    The centres are turned back into the plate's own frame.
    """

    index: int
    label: str
    position_deg: int
    turn_deg: float
    midside_theta_arcsec: float | None
    midside_expanded_u_arcsec: float | None
    corner_theta_arcsec: float | None
    corner_expanded_u_arcsec: float | None
    distances_mm: Mapping[str, float]
    fiducial_centre_mm: tuple[float, float] | None
    corner_centre_mm: tuple[float, float] | None
    flagged: bool


@dataclass(frozen=True)
class CriterionResult:
    """One criterion of the specification and its verdict.

    ``name``: ``midside_theta`` or ``corner_theta`` (value ϑ, signed, in seconds of arc)
    or ``centre_offset_radial`` (µm); ``unit`` says which.
    """

    name: str
    value: float
    expanded_uncertainty: float
    tolerance: float
    unit: str
    verdict: Verdict


@dataclass(frozen=True)
class FiducialCalibrationResult:
    """Everything the certificate and the comparator endpoint state.

    ``theta_*`` and ``first_quadrant_dms`` are the midside pair's, or the corner pair's
    when the camera has corners only; ``centre_offset`` is that pair's centre against the
    principal point, the one the radial criterion judges. ``verdict`` is None when the
    specification states no criterion.
    """

    midside: PairResult | None
    corner: PairResult | None
    theta_rad: float
    theta_arcsec: float
    first_quadrant_dms: str
    expanded_uncertainty_arcsec: float
    centre_offset: CentreOffset
    centre_difference: CentreDifference | None
    principal_point_mm: tuple[float, float]
    marks: tuple[MarkResult, ...]
    sets: tuple[CoordinateSetResult, ...]
    criteria: tuple[CriterionResult, ...]
    verdict: Verdict | None
    decision_rule: DecisionRule
    coverage_factor: float
    warnings: tuple[FiducialWarning, ...]
    algorithm_version: str

    @property
    def corner_theta_arcsec(self) -> float | None:
        return None if self.corner is None else self.corner.theta_arcsec

    @property
    def distances(self) -> tuple[DistanceResult, ...]:
        return tuple(d for p in (self.midside, self.corner) if p is not None for d in p.distances)

    @property
    def distances_mm(self) -> dict[str, float]:
        return {d.name: d.distance_mm for d in self.distances}

    @property
    def fiducial_centre_mm(self) -> tuple[float, float] | None:
        return None if self.midside is None else self.midside.centre_mm

    @property
    def corner_centre_mm(self) -> tuple[float, float] | None:
        return None if self.corner is None else self.corner.centre_mm

    @property
    def centre_offset_um(self) -> tuple[float, float]:
        return self.centre_offset.offset_um

    @property
    def centre_offset_radial_um(self) -> float:
        return self.centre_offset.radial_um

    @property
    def centre_offset_expanded_u_um(self) -> float:
        return self.centre_offset.radial_expanded_u_um


class FiducialCalibrationInputError(FiducialInputError):
    """Input the calibration refuses; ``field`` is the path of the field at fault.

    Paths follow :func:`reduce_fiducial_calibration`'s arguments:
    ``"sets[1].coordinates_mm.NW"``, ``"sets[0].position_deg"``, ``"comparator.scale_error_ppm"``,
    ``"limits.centre_radial_um"``, ``"principal_point_mm"``.
    """
