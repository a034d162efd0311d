"""The angle ϑ between the fiducial axes of a mapping camera (the 90° condition).

The four fiducial marks are named N, W, S, E counterclockwise, N near +x. The fiducial axes
are NS and WE; their first quadrant N–O–W is ``90° − ϑ``. ϑ > 0: the first quadrant is
smaller than 90°. Tolerance ``|ϑ| ≤ 1′`` (MIL-C-1365A 1952; USGS 1955), formerly 30″
(Gardner 1938). Angles are computed and returned in radians, with seconds of arc beside.

Three methods:

- ``superposition`` (W. Barth, "The Determination of the Angle between the Fiducial Axes",
  Photogrammetric Engineering): the calibration negative and a contact positive are laid
  emulsion to emulsion, the positive turned through slightly more than a right angle, and
  four micrometer readings q1..q4 taken counterclockwise at negative N, W, S, E.
  ``ϑ = (−q1 + q2 − q3 + q4) / (2 s)`` (eq. 17), with a correction for unequal diagonals.
- ``right_angle_master`` (Washer & Case, NBS): the positive is replaced by a master cross;
  ``ϑ = (−q1 + q2 − q3 + q4) / s + ϑ_m`` (eq. 18 plus the master's certified deviation).
- ``comparator``: rigorous, from comparator coordinates of the four images.

The vectorised cores (:func:`superposition_theta_rad`, :func:`master_theta_rad`,
:func:`comparator_theta_rad`) broadcast over leading axes. :func:`reduce_fiducial` checks a
whole session, reduces it, propagates the uncertainty (GUM, JCGM 100:2008, first order),
states conformity and raises plain-language warnings. docs/methods/fiducial.md is the method
document for technicians and auditors.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.reductions.angles import (
    arcmin_to_rad,
    arcsec_to_rad,
    deg_to_rad,
    first_quadrant_dms,
    rad_to_arcmin,
    rad_to_arcsec,
)
from app.reductions.conformity import DecisionRule, Verdict, decide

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
    code: str
    message: str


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
    larger of the two enters u_c (see :func:`reduce_fiducial`).
    """

    name: str
    kind: str
    standard_uncertainty_arcsec: float
    note: str
    included: bool = True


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


def _floats(x: ArrayLike) -> NDArray[np.float64]:
    return np.asarray(x, dtype=np.float64)


def signed_sum(q: ArrayLike) -> NDArray[np.float64]:
    """``−q1 + q2 − q3 + q4`` over the last axis (length 4), in the readings' unit."""
    result: NDArray[np.float64] = _floats(q) @ SIGNS
    return result


def superposition_theta_rad(
    q_mm: ArrayLike,
    s_ac_mm: ArrayLike,
    s_bd_mm: ArrayLike,
    *,
    control: ArrayLike = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """ϑ and the rotation offset ε (radians) of superposition sets (Barth's method).

    ``q_mm[..., 4]`` are the readings q1..q4 in mm at negative N, W, S, E, positive
    counterclockwise; ``s_ac_mm`` (N–S) and ``s_bd_mm`` (W–E) the diagonals in mm (pass
    ``s`` for both when only the distance between opposite marks is known). With
    ``Σ = s_ac + s_bd`` and ``Δ = s_ac − s_bd``::

        ε = (q1 + q2 + q3 + q4) / Σ
        ϑ = [(−q1 + q2 − q3 + q4) − σ · Δ · ε] / Σ

    σ = +1 for a measuring set (positive W or E over negative N) and −1 for a control set
    (positive N or S over negative N, ``control=True``). With ``Δ = 0`` this is Barth's
    eq. 17, ``ϑ = (−q1 + q2 − q3 + q4) / (2 s)``; a control set then gives zero.

    Why σ: with the positive turned by a quarter, its W–E diagonal lies along the
    negative's N–S one and the offset ε adds ``+Δ·ε`` to the numerator; unturned (or
    turned by a half) the diagonals lie on their own kind and ε adds ``−Δ·ε``. The signs
    were checked by forward simulation of the plates (tests/reductions), which also gives
    the residual: below ``|ϑ|·ε²/2`` (0.01″ for ϑ = 2′, ε = 1°).
    """
    q = _floats(q_mm)
    total = _floats(s_ac_mm) + _floats(s_bd_mm)
    difference = _floats(s_ac_mm) - _floats(s_bd_mm)
    sigma = np.where(np.asarray(control, dtype=bool), -1.0, 1.0)
    epsilon = q.sum(axis=-1) / total
    theta = (signed_sum(q) - sigma * difference * epsilon) / total
    return theta, epsilon


def _superposition_sensitivities(
    q_mm: NDArray[np.float64],
    s_ac_mm: float,
    s_bd_mm: float,
    control: NDArray[np.bool_],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """∂ϑ/∂q_i (shape [..., 4]), ∂ϑ/∂s_ac and ∂ϑ/∂s_bd of :func:`superposition_theta_rad`.

    With N = S − σΔQ/Σ: ∂ϑ/∂q_i = (c_i − σΔ/Σ)/Σ; ∂ϑ/∂s_ac = −σQ/Σ² + σΔQ/Σ³ − ϑ/Σ;
    ∂ϑ/∂s_bd = +σQ/Σ² + σΔQ/Σ³ − ϑ/Σ.
    """
    total = s_ac_mm + s_bd_mm
    difference = s_ac_mm - s_bd_mm
    sigma = np.where(control, -1.0, 1.0)
    theta, _ = superposition_theta_rad(q_mm, s_ac_mm, s_bd_mm, control=control)
    q_sum = q_mm.sum(axis=-1)
    d_q = (SIGNS - (sigma * difference / total)[..., None]) / total
    common = sigma * difference * q_sum / total**3 - theta / total
    d_sac = -sigma * q_sum / total**2 + common
    d_sbd = sigma * q_sum / total**2 + common
    return d_q, d_sac, d_sbd


def master_theta_rad(
    q_mm: ArrayLike,
    s_mm: ArrayLike,
    master_deviation_rad: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """ϑ (radians) against a right-angle master (Washer & Case; Barth eq. 18).

    ``ϑ = (−q1 + q2 − q3 + q4) / s + ϑ_m``, readings in mm taken as in the superposition
    method, ``s`` in mm, ``ϑ_m`` the certified deviation of the master's quadrant lying
    over negative N–O–W (its angle ``90° − ϑ_m``). The readings measure ``ϑ − ϑ_m``; the
    sign of ϑ_m was checked by forward simulation. Unequal diagonals are not corrected:
    how they enter depends on the master (radial lines: by ``−Δ·ε/s``; point marks on a
    circle: not at all), which the readings do not reveal.
    """
    return signed_sum(q_mm) / _floats(s_mm) + _floats(master_deviation_rad)


def comparator_theta_rad(
    xy_mm: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """ϑ (radians) and the diagonals s_ac, s_bd (mm) from comparator coordinates, exactly.

    ``xy_mm[..., 4, 2]`` holds (x, y) in mm of N, W, S, E in a right-handed frame. With
    ``u = N − S`` and ``v = W − E``: ``φ1 = atan2(u × v, u · v)``, ``ϑ = π/2 − φ1``,
    ``s_ac = |u|``, ``s_bd = |v|``. No small-angle approximation.
    """
    xy = _floats(xy_mm)
    u = xy[..., 0, :] - xy[..., 2, :]
    v = xy[..., 1, :] - xy[..., 3, :]
    cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    dot = u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1]
    theta: NDArray[np.float64] = np.pi / 2.0 - np.arctan2(cross, dot)
    return theta, np.hypot(u[..., 0], u[..., 1]), np.hypot(v[..., 0], v[..., 1])


def comparator_theta_u_rad(xy_mm: ArrayLike, coordinate_u_mm: ArrayLike) -> NDArray[np.float64]:
    """Standard uncertainty of :func:`comparator_theta_rad` from the coordinates (radians).

    Each of the eight coordinates independent with standard uncertainty ``u_xy`` (mm).
    The direction of ``u`` has gradient ``(−u_y, u_x)/|u|²`` with respect to N and the
    opposite with respect to S, each of norm ``1/|u|``; likewise for ``v``. Hence
    (GUM eq. 10) ``u(ϑ) = u_xy · √(2/s_ac² + 2/s_bd²)``, ``2·u_xy/s`` for equal diagonals.
    """
    _, s_ac, s_bd = comparator_theta_rad(xy_mm)
    result: NDArray[np.float64] = _floats(coordinate_u_mm) * np.sqrt(2.0 / s_ac**2 + 2.0 / s_bd**2)
    return result


@dataclass(frozen=True)
class _Distances:
    s_ac_mm: float | None
    s_bd_mm: float | None
    s_mm: float
    source: str

    @property
    def has_diagonals(self) -> bool:
        return self.s_ac_mm is not None and self.s_bd_mm is not None

    @property
    def difference_mm(self) -> float | None:
        if self.s_ac_mm is None or self.s_bd_mm is None:
            return None
        return self.s_ac_mm - self.s_bd_mm


@dataclass(frozen=True)
class _Sets:
    """The checked reading sets as arrays, one row per set (mm)."""

    q_mm: NDArray[np.float64]
    reading_u_mm: NDArray[np.float64]
    per_reading_u_mm: NDArray[np.float64]
    in_div: NDArray[np.bool_]
    control: NDArray[np.bool_]
    diameters_mm: tuple[tuple[float | None, float | None, float | None, float | None], ...]
    reading_u_note: str


def _finite(field: str, value: object) -> float:
    # Plain floats and ints first: the abstract-class check costs more than the rest of
    # the validation, and every reading passes through here.
    if type(value) is float or type(value) is int:
        number = float(value)
    elif isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise FiducialInputError(field, f"{field} must be a number")
    else:
        number = float(value)
    if not math.isfinite(number):
        raise FiducialInputError(field, f"{field} must be a finite number, not {number!r}")
    return number


def _positive(field: str, value: object) -> float:
    number = _finite(field, value)
    if number <= 0:
        raise FiducialInputError(field, f"{field} must be greater than zero")
    return number


def _not_negative(field: str, value: object) -> float:
    number = _finite(field, value)
    if number < 0:
        raise FiducialInputError(field, f"{field} must not be negative")
    return number


_E = TypeVar("_E", bound=StrEnum)


def _enum(kind: type[_E], field: str, value: object) -> _E:
    if isinstance(value, str) and value in kind._value2member_map_:
        return kind(value)
    choices = ", ".join(repr(m.value) for m in kind)
    raise FiducialInputError(field, f"{field} must be one of {choices}")


def _label(reading_set: ReadingSet, index: int) -> str:
    return reading_set.label or f"set {index + 1}"


def _check_coordinates(inp: FiducialInput) -> NDArray[np.float64] | None:
    if inp.coordinates_mm is None:
        return None
    if len(inp.coordinates_mm) != 4:
        raise FiducialInputError(
            "coordinates_mm",
            "coordinates_mm needs exactly four points, of N, W, S and E in that order",
        )
    points = []
    for i, point in enumerate(inp.coordinates_mm):
        field = f"coordinates_mm[{i}]"
        if len(point) != 2:
            raise FiducialInputError(field, f"{field} ({MARKS[i]}) must be a pair (x, y) in mm")
        points.append((_finite(field, point[0]), _finite(field, point[1])))
    xy = np.array(points, dtype=np.float64)
    theta, s_ac, s_bd = comparator_theta_rad(xy)
    if float(s_ac) == 0.0 or float(s_bd) == 0.0:
        raise FiducialInputError(
            "coordinates_mm", "coordinates_mm: opposite marks must not coincide"
        )
    if abs(float(theta)) > deg_to_rad(MAX_COMPARATOR_DEVIATION_DEG):
        raise FiducialInputError(
            "coordinates_mm",
            f"coordinates_mm give a first quadrant of {90.0 - math.degrees(float(theta)):.2f}°, "
            f"not within {MAX_COMPARATOR_DEVIATION_DEG:g}° of a right angle: give the marks "
            "in the order N, W, S, E counterclockwise in a right-handed frame (a plate "
            "measured emulsion down is mirrored and turns the order clockwise)",
        )
    return xy


def _check_distances(
    inp: FiducialInput, method: Method, xy: NDArray[np.float64] | None
) -> _Distances | None:
    s_mm = None if inp.s_mm is None else _positive("s_mm", inp.s_mm)
    s_ac = None if inp.s_ac_mm is None else _positive("s_ac_mm", inp.s_ac_mm)
    s_bd = None if inp.s_bd_mm is None else _positive("s_bd_mm", inp.s_bd_mm)
    if (s_ac is None) != (s_bd is None):
        missing = "s_bd_mm" if s_bd is None else "s_ac_mm"
        raise FiducialInputError(
            missing, "give both diagonals s_ac_mm and s_bd_mm, or neither (then s_mm)"
        )
    if s_ac is not None and s_bd is not None:
        return _Distances(s_ac, s_bd, (s_ac + s_bd) / 2.0, "diagonals")
    if xy is not None:
        _, xy_ac, xy_bd = comparator_theta_rad(xy)
        ac, bd = float(xy_ac), float(xy_bd)
        return _Distances(ac, bd, (ac + bd) / 2.0, "coordinates")
    if s_mm is not None:
        return _Distances(None, None, s_mm, "s")
    if method is Method.COMPARATOR:
        return None
    raise FiducialInputError(
        "s_mm",
        "s_mm (the distance between opposite marks) is required, or both diagonals "
        "s_ac_mm and s_bd_mm",
    )


def _check_sets(inp: FiducialInput, method: Method, division_mm: float | None) -> _Sets | None:
    if method is Method.COMPARATOR:
        if inp.sets:
            raise FiducialInputError(
                "sets",
                "the comparator method reduces coordinates_mm; reading sets belong to the "
                "superposition or right-angle-master methods",
            )
        return None
    if not inp.sets:
        raise FiducialInputError(
            "sets", f"the {method.value} method needs at least one reading set"
        )
    reading_u_div = (
        None if inp.reading_u_div is None else _not_negative("reading_u_div", inp.reading_u_div)
    )
    reading_u_mm = (
        None if inp.reading_u_mm is None else _not_negative("reading_u_mm", inp.reading_u_mm)
    )
    rows: list[list[float]] = []
    u_rows: list[list[float]] = []
    per_reading: list[float] = []
    in_div: list[bool] = []
    control: list[bool] = []
    diameters: list[tuple[float | None, float | None, float | None, float | None]] = []
    notes: set[str] = set()
    for i, reading_set in enumerate(inp.sets):
        orientation = _enum(Orientation, f"sets[{i}].orientation", reading_set.orientation)
        unit = _enum(ReadingUnit, f"sets[{i}].unit", reading_set.unit)
        if len(reading_set.readings) != 4:
            raise FiducialInputError(
                f"sets[{i}].readings",
                f"sets[{i}].readings needs four readings, at negative N, W, S and E",
            )
        if unit is ReadingUnit.DIV:
            if division_mm is None:
                raise FiducialInputError(
                    "division_mm",
                    "readings in divisions need division_mm, the micrometer's division "
                    "constant in mm per division",
                )
            scale = division_mm
            stated = reading_u_div is not None
            if reading_u_div is None:
                u_one = DEFAULT_READING_STEP_DIV / math.sqrt(12.0) * scale
                notes.add(
                    f"default: {DEFAULT_READING_STEP_DIV:g}-division reading step, u = step/√12"
                )
            else:
                u_one = reading_u_div * scale
                notes.add("stated reading_u_div")
        else:
            scale = 1.0
            stated = reading_u_mm is not None
            if reading_u_mm is None:
                u_one = DEFAULT_READING_STEP_MM / math.sqrt(12.0)
                notes.add(f"default: {DEFAULT_READING_STEP_MM:g} mm reading step, u = step/√12")
            else:
                u_one = reading_u_mm
                notes.add("stated reading_u_mm")
        row: list[float] = []
        u_row: list[float] = []
        diameter_row: list[float | None] = []
        for j, reading in enumerate(reading_set.readings):
            field = f"sets[{i}].readings[{j}]"
            if not isinstance(reading, Reading):
                raise FiducialInputError(field, f"{field} ({MARKS[j]}) is missing")
            has_value = reading.value is not None
            has_near, has_far = reading.near is not None, reading.far is not None
            if has_value == (has_near or has_far) or has_near != has_far:
                raise FiducialInputError(
                    field,
                    f"{field} ({MARKS[j]}) must be either one value or both near and far",
                )
            if has_value:
                row.append(_finite(field, reading.value) * scale)
                u_row.append(u_one)
                diameter_row.append(None)
            else:
                near = _finite(f"{field}.near", reading.near) * scale
                far = _finite(f"{field}.far", reading.far) * scale
                row.append((near + far) / 2.0)
                # A stated reading uncertainty is a random error, independent for the two
                # edges. The default is the rounding to the step, which for the two edges
                # of one dot is not independent (equal when the diameter is a whole
                # number of steps), so the mean keeps it whole.
                u_row.append(u_one / math.sqrt(2.0) if stated else u_one)
                diameter_row.append(abs(far - near))
        rows.append(row)
        u_rows.append(u_row)
        per_reading.append(u_one)
        in_div.append(unit is ReadingUnit.DIV)
        is_control = method is Method.SUPERPOSITION and orientation in CONTROL_ORIENTATIONS
        control.append(is_control)
        diameters.append((diameter_row[0], diameter_row[1], diameter_row[2], diameter_row[3]))
    if method is Method.SUPERPOSITION and all(control):
        raise FiducialInputError(
            "sets",
            "no measuring set: superposition needs at least one set with positive W or E "
            "over negative N (sets with N or S over N are control sets, which measure zero)",
        )
    return _Sets(
        q_mm=np.array(rows, dtype=np.float64),
        reading_u_mm=np.array(u_rows, dtype=np.float64),
        per_reading_u_mm=np.array(per_reading, dtype=np.float64),
        in_div=np.array(in_div, dtype=bool),
        control=np.array(control, dtype=bool),
        diameters_mm=tuple(diameters),
        reading_u_note="; ".join(sorted(notes)),
    )


@dataclass(frozen=True)
class _Checked:
    method: Method
    rule: DecisionRule
    tolerance_arcsec: float
    division_mm: float | None
    division_u_mm: float
    s_u_mm: float
    master_rad: float
    master_u_rad: float
    alignment_u_rad: float
    squareness_u_rad: float
    coordinate_u_mm: float
    coordinate_u_note: str
    xy_mm: NDArray[np.float64] | None
    distances: _Distances | None
    sets: _Sets | None


def _check(inp: FiducialInput) -> _Checked:
    method = _enum(Method, "method", inp.method)
    rule = _enum(DecisionRule, "decision_rule", inp.decision_rule)
    tolerance = _positive("tolerance_arcsec", inp.tolerance_arcsec)
    division_mm = None if inp.division_mm is None else _positive("division_mm", inp.division_mm)
    master = _finite("master_deviation_arcsec", inp.master_deviation_arcsec)
    master_u = _not_negative("master_u_arcsec", inp.master_u_arcsec)
    if method is not Method.RIGHT_ANGLE_MASTER and (master != 0.0 or master_u != 0.0):
        raise FiducialInputError(
            "master_deviation_arcsec",
            "master_deviation_arcsec and master_u_arcsec belong to the right_angle_master "
            "method only",
        )
    squareness_u = _not_negative(
        "comparator_squareness_u_arcsec", inp.comparator_squareness_u_arcsec
    )
    if method is not Method.COMPARATOR and squareness_u != 0.0:
        raise FiducialInputError(
            "comparator_squareness_u_arcsec",
            "comparator_squareness_u_arcsec belongs to the comparator method only",
        )
    if method is Method.COMPARATOR and inp.coordinates_mm is None:
        raise FiducialInputError(
            "coordinates_mm",
            "the comparator method needs coordinates_mm: (x, y) in mm of N, W, S and E",
        )
    xy = _check_coordinates(inp)
    if inp.reading_u_mm is None:
        coordinate_u, coordinate_note = DEFAULT_COORDINATE_U_MM, "default"
    else:
        coordinate_u = _not_negative("reading_u_mm", inp.reading_u_mm)
        coordinate_note = "stated reading_u_mm"
    return _Checked(
        method=method,
        rule=rule,
        tolerance_arcsec=tolerance,
        division_mm=division_mm,
        division_u_mm=_not_negative("division_u_mm", inp.division_u_mm),
        s_u_mm=_not_negative("s_u_mm", inp.s_u_mm),
        master_rad=arcsec_to_rad(master),
        master_u_rad=arcsec_to_rad(master_u),
        alignment_u_rad=arcmin_to_rad(_not_negative("alignment_u_arcmin", inp.alignment_u_arcmin)),
        squareness_u_rad=arcsec_to_rad(squareness_u),
        coordinate_u_mm=coordinate_u,
        coordinate_u_note=coordinate_note,
        xy_mm=xy,
        distances=_check_distances(inp, method, xy),
        sets=_check_sets(inp, method, division_mm),
    )


def _component(
    name: str, kind: str, u_rad: float, note: str, included: bool = True
) -> UncertaintyComponent:
    return UncertaintyComponent(name, kind, rad_to_arcsec(float(u_rad)), note, included)


@dataclass(frozen=True)
class _SetValues:
    theta: NDArray[np.float64]
    epsilon: NDArray[np.float64] | None
    u_reading: NDArray[np.float64]
    d_k: NDArray[np.float64]
    d_sac: NDArray[np.float64] | None
    d_sbd: NDArray[np.float64] | None
    d_s: NDArray[np.float64] | None


def _reduce_sets(checked: _Checked, sets: _Sets, distances: _Distances) -> _SetValues:
    """Each set's ϑ and its sensitivities, for either reading method."""
    q = sets.q_mm
    k = checked.division_mm
    if checked.method is Method.SUPERPOSITION:
        s_ac = distances.s_ac_mm if distances.s_ac_mm is not None else distances.s_mm
        s_bd = distances.s_bd_mm if distances.s_bd_mm is not None else distances.s_mm
        theta, epsilon = superposition_theta_rad(q, s_ac, s_bd, control=sets.control)
        d_q, d_sac, d_sbd = _superposition_sensitivities(q, s_ac, s_bd, sets.control)
        d_s = None if distances.has_diagonals else d_sac + d_sbd
        if distances.has_diagonals:
            d_sac_out: NDArray[np.float64] | None = d_sac
            d_sbd_out: NDArray[np.float64] | None = d_sbd
        else:
            d_sac_out = d_sbd_out = None
    else:
        s = distances.s_mm
        theta = master_theta_rad(q, s, checked.master_rad)
        epsilon = None
        d_q = np.broadcast_to(SIGNS / s, q.shape)
        # s from the diagonals is their mean, so each diagonal has half its sensitivity.
        d_s_all = -(theta - checked.master_rad) / s
        d_s = None if distances.has_diagonals else d_s_all
        d_sac_out = d_s_all / 2.0 if distances.has_diagonals else None
        d_sbd_out = d_sac_out
    u_reading = np.sqrt(((d_q * sets.reading_u_mm) ** 2).sum(axis=-1))
    # ϑ is linear in the readings, hence in k; the master's deviation is not scaled by k.
    theta_from_readings = theta - (checked.master_rad if epsilon is None else 0.0)
    d_k = np.where(sets.in_div, theta_from_readings / k if k else 0.0, 0.0)
    return _SetValues(theta, epsilon, u_reading, d_k, d_sac_out, d_sbd_out, d_s)


def _distance_u(
    checked: _Checked,
    d_sac: float | None,
    d_sbd: float | None,
    d_s: float | None,
) -> float:
    u = checked.s_u_mm
    if d_sac is not None and d_sbd is not None:
        return math.hypot(d_sac * u, d_sbd * u)
    return abs(d_s or 0.0) * u


def _alignment_u(checked: _Checked, distances: _Distances) -> float:
    """|Δ|·u(η)/s: readings along directions turned by η from the fiducial axes pick up the
    radial gap (s_ac − s_bd)/2 between the images (found by simulation)."""
    difference = distances.difference_mm
    if difference is None:
        return 0.0
    return abs(difference) * checked.alignment_u_rad / distances.s_mm


def _set_results(
    checked: _Checked, sets: _Sets, distances: _Distances, values: _SetValues, inp: FiducialInput
) -> list[SetResult]:
    k_u = checked.division_u_mm
    align = _alignment_u(checked, distances)
    results: list[SetResult] = []
    for i, reading_set in enumerate(inp.sets):
        d_sac = None if values.d_sac is None else float(values.d_sac[i])
        d_sbd = None if values.d_sbd is None else float(values.d_sbd[i])
        d_s = None if values.d_s is None else float(values.d_s[i])
        u_c = math.sqrt(
            float(values.u_reading[i]) ** 2
            + (float(values.d_k[i]) * k_u) ** 2
            + _distance_u(checked, d_sac, d_sbd, d_s) ** 2
            + (checked.master_u_rad if checked.method is Method.RIGHT_ANGLE_MASTER else 0.0) ** 2
            + (0.0 if sets.control[i] else align) ** 2
        )
        expanded = COVERAGE_FACTOR * u_c
        theta = float(values.theta[i])
        results.append(
            SetResult(
                index=i,
                label=_label(reading_set, i),
                orientation=Orientation(reading_set.orientation),
                is_control=bool(sets.control[i]),
                theta_rad=theta,
                theta_arcsec=rad_to_arcsec(theta),
                signed_sum_mm=float(signed_sum(sets.q_mm[i])),
                rotation_offset_rad=None if values.epsilon is None else float(values.epsilon[i]),
                expanded_uncertainty_arcsec=rad_to_arcsec(expanded),
                dot_diameters_mm=sets.diameters_mm[i],
            )
        )
    return results


def _budget(
    checked: _Checked, sets: _Sets, distances: _Distances, values: _SetValues
) -> tuple[float, list[UncertaintyComponent]]:
    """u_c of the mean of the measuring sets and its budget (GUM eq. 10, first order).

    The reading uncertainty of the 4·n readings (Type B, independent) and the scatter of
    the n sets (Type A, s/√n for n ≥ 2) are two evaluations of one random effect, the
    setting of the micrometer on the images; only the larger enters u_c, so that it is
    counted once and a session whose few sets agree by chance keeps its stated floor.
    k, s and the master are common to all sets: their sensitivities are averaged.
    """
    measuring = ~sets.control
    n = int(measuring.sum())
    theta = values.theta[measuring]
    u_read = math.sqrt(float((values.u_reading[measuring] ** 2).sum())) / n
    u_a = float(np.std(theta, ddof=1)) / math.sqrt(n) if n >= 2 else 0.0
    reading_wins = u_read >= u_a
    budget = [
        _component(
            "reading of the micrometer",
            "B",
            u_read,
            f"{4 * n} readings, {sets.reading_u_note}"
            + ("" if reading_wins else "; not combined: the scatter of the sets is larger"),
            reading_wins,
        )
    ]
    if n >= 2:
        budget.append(
            _component(
                "scatter of the measuring sets",
                "A",
                u_a,
                f"standard deviation of the mean of {n} sets"
                + ("; not combined: smaller than the reading component" if reading_wins else ""),
                not reading_wins,
            )
        )
    u_random = max(u_read, u_a)
    squares = u_random**2
    if bool(sets.in_div.any()):
        u_k = abs(float(values.d_k[measuring].mean())) * checked.division_u_mm
        squares += u_k**2
        budget.append(
            _component(
                "division constant k",
                "B",
                u_k,
                f"u(k) = {checked.division_u_mm:g} mm per division; ϑ scales with k",
            )
        )
    d_sac = None if values.d_sac is None else float(values.d_sac[measuring].mean())
    d_sbd = None if values.d_sbd is None else float(values.d_sbd[measuring].mean())
    d_s = None if values.d_s is None else float(values.d_s[measuring].mean())
    u_s = _distance_u(checked, d_sac, d_sbd, d_s)
    squares += u_s**2
    what = "each diagonal" if distances.has_diagonals else "s"
    budget.append(
        _component(
            "distance between opposite marks",
            "B",
            u_s,
            f"u = {checked.s_u_mm:g} mm for {what} (from {distances.source})",
        )
    )
    if checked.method is Method.RIGHT_ANGLE_MASTER:
        squares += checked.master_u_rad**2
        budget.append(
            _component(
                "right-angle master",
                "B",
                checked.master_u_rad,
                "certified uncertainty of the master's deviation, common to all sets",
            )
        )
    if distances.has_diagonals:
        u_align = _alignment_u(checked, distances)
        squares += u_align**2
        budget.append(
            _component(
                "alignment of the micrometer with the fiducial axes",
                "B",
                u_align,
                f"|s_ac − s_bd| · u(η) / s, u(η) = {rad_to_arcmin(checked.alignment_u_rad):g}′",
            )
        )
    return math.sqrt(squares), budget


def _warnings_for_sets(
    checked: _Checked,
    sets: _Sets,
    distances: _Distances,
    results: Sequence[SetResult],
) -> list[FiducialWarning]:
    warnings: list[FiducialWarning] = []
    turned = "positive plate" if checked.method is Method.SUPERPOSITION else "master"
    for i, result in enumerate(results):
        name = result.label[:1].upper() + result.label[1:]
        negative = [MARKS[j] for j in range(4) if sets.q_mm[i, j] < 0]
        if negative:
            if len(negative) == 1:
                what = f"the reading at {negative[0]} is negative: there the image was"
            else:
                marks = ", ".join(negative[:-1]) + " and " + negative[-1]
                what = f"the readings at {marks} are negative: there the images were"
            warnings.append(
                FiducialWarning(
                    "negative_reading",
                    f"{name}: {what} found on the clockwise side of the negative mark. The "
                    f"reduction uses the sign, but this usually means the {turned} was not "
                    "turned far enough counterclockwise (or was shifted past the mark); "
                    "check the setting, and that the sign was entered as intended.",
                )
            )
        epsilon = result.rotation_offset_rad
        if epsilon is not None and abs(rad_to_arcmin(epsilon)) > LARGE_ROTATION_OFFSET_ARCMIN:
            if distances.has_diagonals:
                consequence = "the correction for the diagonals then carries more weight"
            else:
                bias = rad_to_arcsec(
                    abs(epsilon) * DIAGONAL_DIFFERENCE_WARN_MM / (2.0 * distances.s_mm)
                )
                consequence = (
                    "without the diagonals s_ac and s_bd it cannot be corrected, and a "
                    f"{DIAGONAL_DIFFERENCE_WARN_MM:g} mm difference between them would bias "
                    f"ϑ by {bias:.1f}″ at this offset"
                )
            warnings.append(
                FiducialWarning(
                    "large_rotation_offset",
                    f"{name}: the positive plate is turned {rad_to_arcmin(epsilon):+.1f}′ "
                    "beyond the exact quarter or half turn (the rotation offset ε), more than "
                    f"{LARGE_ROTATION_OFFSET_ARCMIN:g}′; {consequence}. Set the plates closer "
                    "to registration and read again.",
                )
            )
        warnings.extend(_dot_warning(sets, i, name))
        if result.is_control and abs(result.theta_arcsec) > result.expanded_uncertainty_arcsec:
            warnings.append(
                FiducialWarning(
                    "control_set_nonzero",
                    f"{name} is a control set and should give zero, but gives "
                    f"{result.theta_arcsec:+.1f}″, more than its own expanded uncertainty "
                    f"({result.expanded_uncertainty_arcsec:.1f}″). Check the readings, the "
                    "stated reading uncertainty and the microscope before trusting the result.",
                )
            )
    return warnings


def _dot_warning(sets: _Sets, i: int, name: str) -> list[FiducialWarning]:
    """Dots of one plate share one size, so far − near must agree across the four marks.

    Threshold on the range of a set's diameters: the larger of 0.005 mm (a single edge
    misread by that much moves the reading by 0.0025 mm, ϑ by about 1″ at s = 226 mm)
    and 5·√2·u, five standard deviations of a difference of two readings.
    """
    present = [(MARKS[j], d) for j, d in enumerate(sets.diameters_mm[i]) if d is not None]
    if len(present) < 2:
        return []
    values = np.array([d for _, d in present])
    limit = max(
        DOT_DIAMETER_MISMATCH_MM,
        DOT_DIAMETER_MISMATCH_READING_SIGMAS * math.sqrt(2.0) * float(sets.per_reading_u_mm[i]),
    )
    spread = float(values.max() - values.min())
    if spread <= limit:
        return []
    odd = present[int(np.argmax(np.abs(values - np.median(values))))][0]
    listed = ", ".join(f"{d:.3f} mm at {mark}" for mark, d in present)
    return [
        FiducialWarning(
            "dot_diameter_mismatch",
            f"{name}: the dot measures {listed} across (far − near); they differ by "
            f"{spread:.3f} mm, more than {limit:.3f} mm. The dots are all one size, so a "
            f"near or far reading is probably misread, most likely at {odd}: read it again.",
        )
    ]


def _session_warnings(
    checked: _Checked,
    sets: _Sets,
    distances: _Distances,
    values: _SetValues,
) -> list[FiducialWarning]:
    warnings: list[FiducialWarning] = []
    measuring = ~sets.control
    if checked.method is Method.SUPERPOSITION and not bool(sets.control.any()):
        warnings.append(
            FiducialWarning(
                "no_control_set",
                "This session has no control set. Add one (positive N or S over negative N, "
                "turned slightly counterclockwise, read the same way): it should give zero "
                "and is the check on the readings that goes on the certificate.",
            )
        )
    difference = distances.difference_mm
    if checked.method is Method.RIGHT_ANGLE_MASTER and difference is not None:
        q_sum = sets.q_mm[measuring].sum(axis=-1)
        effect = rad_to_arcsec(float(np.abs(difference * q_sum / (2.0 * distances.s_mm**2)).max()))
        if abs(difference) > DIAGONAL_DIFFERENCE_WARN_MM or effect > DIAGONAL_EFFECT_WARN_ARCSEC:
            warnings.append(
                FiducialWarning(
                    "unequal_diagonals_uncorrected",
                    f"The diagonals differ by {abs(difference):.3f} mm (N–S "
                    f"{distances.s_ac_mm:.3f}, W–E {distances.s_bd_mm:.3f} mm). Against a "
                    "right-angle master this cannot be corrected: with a master of radial "
                    "lines it shifts ϑ by up to "
                    f"{effect:.1f}″ at the offset of these readings. Turn the master closer "
                    "to registration with the marks, or use the superposition or comparator "
                    "method.",
                )
            )
    n = int(measuring.sum())
    if n >= 2:
        per_set_u = math.sqrt(float((values.u_reading[measuring] ** 2).mean()))
        spread = float(np.std(values.theta[measuring], ddof=1))
        if spread > SET_SCATTER_WARN_RATIO * per_set_u:
            warnings.append(
                FiducialWarning(
                    "set_scatter_large",
                    f"The measuring sets scatter by {rad_to_arcsec(spread):.1f}″ (standard "
                    f"deviation), more than {SET_SCATTER_WARN_RATIO:g} times the "
                    f"{rad_to_arcsec(per_set_u):.1f}″ the reading uncertainty explains. "
                    "The scatter is used in the uncertainty, but look for a misread set or "
                    "plates that moved.",
                )
            )
    return warnings


def _verdict(checked: _Checked, theta: float, expanded: float) -> Verdict:
    return decide(
        rad_to_arcsec(theta), rad_to_arcsec(expanded), checked.tolerance_arcsec, checked.rule
    )


def reduce_fiducial(inp: FiducialInput) -> FiducialResult:
    """Check, reduce and judge one session of fiducial-axis readings.

    Superposition: sets with positive W or E over negative N measure ϑ; sets with N or S
    over N are controls (expected zero) and are reported apart. ϑ is the mean of the
    measuring sets (:func:`superposition_theta_rad`); the diagonal correction is applied
    whenever both diagonals are known (given, or from ``coordinates_mm``), else eq. 17
    with ``s``. ε is the mean of the measuring sets' offsets.

    Right-angle master: every set measures ϑ (:func:`master_theta_rad`, ``s`` or the mean
    of the diagonals), the master's certified deviation added.

    Comparator: :func:`comparator_theta_rad`, exact.

    Uncertainty (GUM, first order, ``U = 2·u_c``): readings (Type B, ``reading_u_div``·k
    or ``reading_u_mm`` per reading; default the rounding to a 0.05-division or 0.002 mm
    step, ``u = step/√12``; a near/far mean has ``u/√2`` with a stated uncertainty, the
    full ``u`` with the default, whose two rounding errors are not independent); scatter
    of the measuring sets (Type A, ``s/√n``), of which only the larger of the two enters
    u_c; division constant (``ϑ/k · u(k)``); distances (``s_u_mm`` for s or for each
    diagonal); master; micrometer alignment (``|Δ|·u(η)/s``); comparator coordinates
    (default 1 µm) and squareness. Raises :class:`FiducialInputError`.
    """
    checked = _check(inp)
    if checked.method is Method.COMPARATOR:
        return _reduce_comparator(checked)
    sets = checked.sets
    distances = checked.distances
    assert sets is not None and distances is not None
    values = _reduce_sets(checked, sets, distances)
    results = _set_results(checked, sets, distances, values, inp)
    u_c, budget = _budget(checked, sets, distances, values)
    measuring = ~sets.control
    theta = float(values.theta[measuring].mean())
    epsilon = None if values.epsilon is None else float(values.epsilon[measuring].mean())
    warnings = _warnings_for_sets(checked, sets, distances, results)
    warnings += _session_warnings(checked, sets, distances, values)
    expanded_rad = COVERAGE_FACTOR * u_c
    return FiducialResult(
        method=checked.method,
        theta_rad=theta,
        theta_arcsec=rad_to_arcsec(theta),
        first_quadrant_dms=first_quadrant_dms(theta),
        standard_uncertainty_rad=u_c,
        expanded_uncertainty_rad=expanded_rad,
        expanded_uncertainty_arcsec=rad_to_arcsec(expanded_rad),
        coverage_factor=COVERAGE_FACTOR,
        budget=tuple(budget),
        tolerance_arcsec=checked.tolerance_arcsec,
        decision_rule=checked.rule,
        verdict=_verdict(checked, theta, expanded_rad),
        sets=tuple(r for r in results if not r.is_control),
        controls=tuple(r for r in results if r.is_control),
        rotation_offset_rad=epsilon,
        rotation_offset_arcmin=None if epsilon is None else rad_to_arcmin(epsilon),
        s_ac_mm=distances.s_ac_mm,
        s_bd_mm=distances.s_bd_mm,
        diagonal_correction_applied=checked.method is Method.SUPERPOSITION
        and distances.has_diagonals,
        warnings=tuple(warnings),
        algorithm_version=ALGORITHM_VERSION,
    )


def _reduce_comparator(checked: _Checked) -> FiducialResult:
    xy = checked.xy_mm
    assert xy is not None
    theta_a, s_ac_a, s_bd_a = comparator_theta_rad(xy)
    theta, s_ac, s_bd = float(theta_a), float(s_ac_a), float(s_bd_a)
    u_xy = float(comparator_theta_u_rad(xy, checked.coordinate_u_mm))
    u_c = math.hypot(u_xy, checked.squareness_u_rad)
    budget = (
        _component(
            "comparator coordinates",
            "B",
            u_xy,
            f"u = {checked.coordinate_u_mm:g} mm per coordinate ({checked.coordinate_u_note}); "
            "u(ϑ) = u·√(2/s_ac² + 2/s_bd²)",
        ),
        _component(
            "squareness of the comparator axes",
            "B",
            checked.squareness_u_rad,
            "enters ϑ one to one; removed by measuring the plate also turned by 90°",
        ),
    )
    expanded = COVERAGE_FACTOR * u_c
    return FiducialResult(
        method=checked.method,
        theta_rad=theta,
        theta_arcsec=rad_to_arcsec(theta),
        first_quadrant_dms=first_quadrant_dms(theta),
        standard_uncertainty_rad=u_c,
        expanded_uncertainty_rad=expanded,
        expanded_uncertainty_arcsec=rad_to_arcsec(expanded),
        coverage_factor=COVERAGE_FACTOR,
        budget=budget,
        tolerance_arcsec=checked.tolerance_arcsec,
        decision_rule=checked.rule,
        verdict=_verdict(checked, theta, expanded),
        sets=(),
        controls=(),
        rotation_offset_rad=None,
        rotation_offset_arcmin=None,
        s_ac_mm=s_ac,
        s_bd_mm=s_bd,
        diagonal_correction_applied=False,
        warnings=(),
        algorithm_version=ALGORITHM_VERSION,
    )
