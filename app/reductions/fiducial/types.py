"""The fiducial reduction's constants, input and result types, and its input error.

Lengths in mm, angles in the unit their names carry; ϑ is stored in radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from app.reductions.conformity import DecisionRule, Verdict

ALGORITHM_VERSION = "fiducial-1.0.0"
MARKS = ("N", "W", "S", "E")

SIGNS = np.array([-1.0, 1.0, -1.0, 1.0])
"""The signs of q1..q4 in the numerator ``−q1 + q2 − q3 + q4`` of eqs. 17 and 18."""

COVERAGE_FACTOR = 2.0

DEFAULT_READING_STEP_DIV = 0.05
"""Reading step assumed when no reading uncertainty is given for readings in divisions.

Barth's readings are to 0.05 division; rounding to that step is a rectangular error of
half-width 0.025 division, so ``u = 0.05 / √12 = 0.0144`` division per reading."""

DEFAULT_READING_STEP_MM = 0.002
"""Reading step assumed for readings in mm without a stated uncertainty (``u = 0.002/√12``).

0.002 mm is Barth's 0.05 division (0.0023 mm at 0.0454 mm per division), rounded."""

DEFAULT_COORDINATE_U_MM = 0.001
"""Standard uncertainty assumed for one comparator coordinate when none is given (1 µm)."""

LARGE_ROTATION_OFFSET_ARCMIN = 30.0
DIAGONAL_DIFFERENCE_WARN_MM = 1.0
DIAGONAL_EFFECT_WARN_ARCSEC = 0.5
DOT_DIAMETER_MISMATCH_MM = 0.005
DOT_DIAMETER_MISMATCH_READING_SIGMAS = 5.0
SET_SCATTER_WARN_RATIO = 3.0
MAX_COMPARATOR_DEVIATION_DEG = 1.0


class Method(StrEnum):
    SUPERPOSITION = "superposition"
    RIGHT_ANGLE_MASTER = "right_angle_master"
    COMPARATOR = "comparator"


class Orientation(StrEnum):
    """Which mark of the positive plate (or master) lies over negative N."""

    N = "N"
    W = "W"
    S = "S"
    E = "E"


CONTROL_ORIENTATIONS = frozenset({Orientation.N, Orientation.S})


class ReadingUnit(StrEnum):
    DIV = "div"
    MM = "mm"


@dataclass(frozen=True)
class Reading:
    """One micrometer reading: a single ``value``, or the ``near`` and ``far`` edges of a dot.

    Give exactly one of the two forms; :func:`reduce_fiducial` refuses anything else.
    """

    value: float | None = None
    near: float | None = None
    far: float | None = None

    @property
    def mean(self) -> float:
        """The reading: ``value``, or ``(near + far) / 2`` (the centre of the dot)."""
        if self.value is not None and self.near is None and self.far is None:
            return float(self.value)
        if self.value is None and self.near is not None and self.far is not None:
            return (float(self.near) + float(self.far)) / 2.0
        raise ValueError("a reading has either a value or both near and far")

    @property
    def diameter(self) -> float | None:
        """``|far − near|``: the positive dot's diameter in the reading unit, or None."""
        if self.near is None or self.far is None:
            return None
        return abs(float(self.far) - float(self.near))


@dataclass(frozen=True)
class ReadingSet:
    """One setting of the plates: orientation, unit and four readings at negative N, W, S, E."""

    orientation: Orientation
    unit: ReadingUnit
    readings: tuple[Reading, Reading, Reading, Reading]
    label: str = ""


@dataclass(frozen=True)
class FiducialInput:
    """A session to reduce. Lengths in mm, angles in the unit their names carry.

    ``s_mm`` is the distance between opposite marks; ``s_ac_mm`` (N–S) and ``s_bd_mm``
    (W–E) are the diagonals. Where several are given, the explicit diagonals win over
    those computed from ``coordinates_mm``, and both over ``s_mm``. ``s_u_mm`` is the
    standard uncertainty of each distance used. ``master_deviation_arcsec`` is the
    certified deviation ϑ_m of the master's quadrant that lies over the negative's first
    quadrant N–O–W, in ϑ's convention (that quadrant of the master is ``90° − ϑ_m``).
    ``alignment_u_arcmin`` is the standard uncertainty of the alignment of the micrometer's
    reading directions with the fiducial axes; it matters only with unequal diagonals.
    ``comparator_squareness_u_arcsec`` is the standard uncertainty of the comparator's
    axes' squareness, which enters ϑ one to one.
    """

    method: Method
    sets: tuple[ReadingSet, ...] = ()
    coordinates_mm: tuple[tuple[float, float], ...] | None = None
    s_mm: float | None = None
    s_ac_mm: float | None = None
    s_bd_mm: float | None = None
    s_u_mm: float = 0.0
    division_mm: float | None = None
    division_u_mm: float = 0.0
    reading_u_div: float | None = None
    reading_u_mm: float | None = None
    master_deviation_arcsec: float = 0.0
    master_u_arcsec: float = 0.0
    tolerance_arcsec: float = 60.0
    decision_rule: DecisionRule = DecisionRule.SIMPLE
    alignment_u_arcmin: float = 0.0
    comparator_squareness_u_arcsec: float = 0.0


@dataclass(frozen=True)
class FiducialWarning:
    """A warning in plain words; ``set_index`` and ``mark`` name the set (its index in
    ``FiducialInput.sets``) and the mark it points at, when it points at one, so a form
    can show it beside the reading concerned."""

    code: str
    message: str
    set_index: int | None = None
    mark: str | None = None


@dataclass(frozen=True)
class SetResult:
    """One reading set reduced on its own.

    ``index`` is its position in ``FiducialInput.sets``; ``expanded_uncertainty_arcsec``
    holds the Type B components only (readings, k, distances, master), against which a
    control set is judged; ``dot_diameters_mm`` gives ``far − near`` per mark, or None.
    """

    index: int
    label: str
    orientation: Orientation
    is_control: bool
    theta_rad: float
    theta_arcsec: float
    signed_sum_mm: float
    rotation_offset_rad: float | None
    expanded_uncertainty_arcsec: float
    dot_diameters_mm: tuple[float | None, float | None, float | None, float | None]


@dataclass(frozen=True)
class UncertaintyComponent:
    """One line of the uncertainty budget: its contribution to u(ϑ) in seconds of arc.

    ``included`` is False for a line listed for the record but not combined: the reading
    component and the scatter of the sets evaluate the same random effect, and only the
    larger of the two enters u_c (see :func:`reduce_fiducial`). ``stated`` is False for a
    line whose input uncertainty nobody gave (zero, the default): it then contributes
    nothing, which a reader must not take for a measured zero.
    """

    name: str
    kind: str
    standard_uncertainty_arcsec: float
    note: str
    included: bool = True
    stated: bool = True


@dataclass(frozen=True)
class FiducialResult:
    """A reduced session: ϑ, its uncertainty and budget, the verdict, sets and warnings.

    ``sets`` are the measuring sets whose mean is ϑ; ``controls`` the superposition
    control sets (orientation N or S), reported apart; ``rotation_offset_*`` the mean ε of
    the measuring sets (superposition only); ``s_ac_mm``/``s_bd_mm`` the diagonals used,
    None when only ``s`` was known.
    """

    method: Method
    theta_rad: float
    theta_arcsec: float
    first_quadrant_dms: str
    standard_uncertainty_rad: float
    expanded_uncertainty_rad: float
    expanded_uncertainty_arcsec: float
    coverage_factor: float
    budget: tuple[UncertaintyComponent, ...]
    tolerance_arcsec: float
    decision_rule: DecisionRule
    verdict: Verdict
    sets: tuple[SetResult, ...]
    controls: tuple[SetResult, ...]
    rotation_offset_rad: float | None
    rotation_offset_arcmin: float | None
    s_ac_mm: float | None
    s_bd_mm: float | None
    diagonal_correction_applied: bool
    warnings: tuple[FiducialWarning, ...]
    algorithm_version: str


class FiducialInputError(ValueError):
    """Input the reduction refuses. ``field`` is the path of the field at fault.

    Paths follow :class:`FiducialInput`: ``"division_mm"``, ``"sets[1].readings[0]"``,
    ``"coordinates_mm[2]"``. ``str(error)`` is the message alone.
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field
        self.message = message
