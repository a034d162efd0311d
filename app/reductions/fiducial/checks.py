"""Input checks: a :class:`FiducialInput` becomes arrays in mm, or a FiducialInputError.

Each refusal names the field at fault, with paths as :class:`FiducialInputError` describes.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from enum import StrEnum
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from app.reductions.angles import arcmin_to_rad, arcsec_to_rad, deg_to_rad
from app.reductions.conformity import DecisionRule
from app.reductions.fiducial.formulas import comparator_theta_rad
from app.reductions.fiducial.types import (
    CONTROL_ORIENTATIONS,
    DEFAULT_COORDINATE_U_MM,
    DEFAULT_READING_STEP_DIV,
    DEFAULT_READING_STEP_MM,
    MARKS,
    MAX_COMPARATOR_DEVIATION_DEG,
    FiducialInput,
    FiducialInputError,
    Method,
    Orientation,
    Reading,
    ReadingSet,
    ReadingUnit,
)


@dataclass(frozen=True)
class Distances:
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
class CheckedSets:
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


def set_label(reading_set: ReadingSet, index: int) -> str:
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
) -> Distances | None:
    s_mm = None if inp.s_mm is None else _positive("s_mm", inp.s_mm)
    s_ac = None if inp.s_ac_mm is None else _positive("s_ac_mm", inp.s_ac_mm)
    s_bd = None if inp.s_bd_mm is None else _positive("s_bd_mm", inp.s_bd_mm)
    if (s_ac is None) != (s_bd is None):
        missing = "s_bd_mm" if s_bd is None else "s_ac_mm"
        raise FiducialInputError(
            missing, "give both diagonals s_ac_mm and s_bd_mm, or neither (then s_mm)"
        )
    if s_ac is not None and s_bd is not None:
        return Distances(s_ac, s_bd, (s_ac + s_bd) / 2.0, "diagonals")
    if xy is not None:
        _, xy_ac, xy_bd = comparator_theta_rad(xy)
        ac, bd = float(xy_ac), float(xy_bd)
        return Distances(ac, bd, (ac + bd) / 2.0, "coordinates")
    if s_mm is not None:
        return Distances(None, None, s_mm, "s")
    if method is Method.COMPARATOR:
        return None
    raise FiducialInputError(
        "s_mm",
        "s_mm (the distance between opposite marks) is required, or both diagonals "
        "s_ac_mm and s_bd_mm",
    )


def _check_sets(
    inp: FiducialInput, method: Method, division_mm: float | None
) -> CheckedSets | None:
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
    return CheckedSets(
        q_mm=np.array(rows, dtype=np.float64),
        reading_u_mm=np.array(u_rows, dtype=np.float64),
        per_reading_u_mm=np.array(per_reading, dtype=np.float64),
        in_div=np.array(in_div, dtype=bool),
        control=np.array(control, dtype=bool),
        diameters_mm=tuple(diameters),
        reading_u_note="; ".join(sorted(notes)),
    )


@dataclass(frozen=True)
class CheckedInput:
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
    distances: Distances | None
    sets: CheckedSets | None


def check_input(inp: FiducialInput) -> CheckedInput:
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
    return CheckedInput(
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
