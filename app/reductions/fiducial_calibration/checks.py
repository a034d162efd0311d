"""Input checks: the arguments become arrays, or a refusal that names the field at fault."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.reductions.angles import arcsec_to_rad, deg_to_rad, rad_to_deg
from app.reductions.conformity import DecisionRule
from app.reductions.fiducial import MAX_COMPARATOR_DEVIATION_DEG
from app.reductions.fiducial_calibration.geometry import distances_mm, pair_theta_rad, turn_rad
from app.reductions.fiducial_calibration.types import (
    DEFAULT_COORDINATE_U_MM,
    MARK_NAMES,
    MAX_SCALE_ERROR_PPM,
    MAX_SQUARENESS_ARCSEC,
    MAX_TURN_DEVIATION_DEG,
    PAIR_DIRECTION_RAD,
    PAIR_MARKS,
    POSITIONS_DEG,
    ComparatorCalibration,
    CoordinateSet,
    FiducialCalibrationInputError,
    FiducialLimits,
    Pair,
)


@dataclass(frozen=True)
class CheckedCalibration:
    """The checked input: ``read_xy_mm[set, mark, 2]`` with the marks in ``mark_names`` order.

    The marks are the pairs' marks in :data:`PAIR_MARKS` order, midside first; angles in
    radians. ``comparator_stated`` is False when the comparator's calibration was not given.
    """

    pairs: tuple[Pair, ...]
    mark_names: tuple[str, ...]
    read_xy_mm: NDArray[np.float64]
    positions_deg: tuple[int, ...]
    labels: tuple[str, ...]
    principal_point_mm: tuple[float, float]
    principal_point_u_mm: float
    coordinate_u_mm: float
    coordinate_u_note: str
    scale_error_ppm: float
    scale_error_u_ppm: float
    squareness_rad: float
    squareness_u_rad: float
    comparator_stated: bool
    limits: FiducialLimits
    rule: DecisionRule

    def pair_slice(self, pair: Pair) -> slice:
        start = 4 * self.pairs.index(pair)
        return slice(start, start + 4)


def _number(field: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise FiducialCalibrationInputError(field, f"{field} must be a number")
    number = float(value)
    if not math.isfinite(number):
        raise FiducialCalibrationInputError(
            field, f"{field} must be a finite number, not {number!r}"
        )
    return number


def _not_negative(field: str, value: object) -> float:
    number = _number(field, value)
    if number < 0:
        raise FiducialCalibrationInputError(field, f"{field} must not be negative")
    return number


def _within(field: str, value: object, limit: float, what: str) -> float:
    number = _number(field, value)
    if abs(number) >= limit:
        raise FiducialCalibrationInputError(
            field, f"{field} must be smaller than {limit:g} in size: {what}"
        )
    return number


def _point(field: str, value: object) -> tuple[float, float]:
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 2:
        raise FiducialCalibrationInputError(field, f"{field} must be a pair (x, y) in mm")
    return _number(field, value[0]), _number(field, value[1])


def _limit(field: str, value: float | None) -> float | None:
    if value is None:
        return None
    number = _number(field, value)
    if number <= 0:
        raise FiducialCalibrationInputError(field, f"{field} must be greater than zero")
    return number


def _pairs_of(field: str, names: set[str]) -> tuple[Pair, ...]:
    unknown = sorted(names - set(MARK_NAMES))
    if unknown:
        raise FiducialCalibrationInputError(
            f"{field}.{unknown[0]}",
            f"{unknown[0]!r} is not a mark: the marks are {', '.join(MARK_NAMES)}",
        )
    pairs: list[Pair] = []
    for pair, marks in PAIR_MARKS.items():
        given = [m for m in marks if m in names]
        if not given:
            continue
        missing = [m for m in marks if m not in names]
        if missing:
            raise FiducialCalibrationInputError(
                f"{field}.{missing[0]}",
                f"the {pair.value} pair needs all four of {', '.join(marks)}; "
                f"{' and '.join(missing)} {'is' if len(missing) == 1 else 'are'} missing",
            )
        pairs.append(pair)
    if not pairs:
        raise FiducialCalibrationInputError(
            field, f"{field} needs the four midside marks, the four corners, or all eight"
        )
    return tuple(pairs)


def _position(field: str, value: object) -> int:
    for position in POSITIONS_DEG:
        if not isinstance(value, bool) and isinstance(value, numbers.Real) and value == position:
            return position
    raise FiducialCalibrationInputError(
        field,
        f"{field} must be 0, 90, 180 or 270: the degrees the plate is turned "
        "counterclockwise on the comparator",
    )


def _check_geometry(xy: NDArray[np.float64], pairs: tuple[Pair, ...], positions: list[int]) -> None:
    """Each set's pairs square within 1° (marks named and ordered right) and lying as stated.

    Computed for all sets at once; the first set at fault is named.
    """
    lengths = {p: distances_mm(xy[:, 4 * k : 4 * k + 4]) for k, p in enumerate(pairs)}
    thetas = {p: pair_theta_rad(xy[:, 4 * k : 4 * k + 4]) for k, p in enumerate(pairs)}
    turns = [turn_rad(xy[:, 4 * k : 4 * k + 4], PAIR_DIRECTION_RAD[p]) for k, p in enumerate(pairs)]
    square = deg_to_rad(MAX_COMPARATOR_DEVIATION_DEG)
    for i, position in enumerate(positions):
        field = f"sets[{i}].coordinates_mm"
        for pair in pairs:
            if not bool((lengths[pair][i] > 0).all()):
                raise FiducialCalibrationInputError(
                    field, f"{field}: opposite marks must not coincide"
                )
            theta = float(thetas[pair][i])
            if abs(theta) > square:
                raise FiducialCalibrationInputError(
                    field,
                    f"{field}: the {pair.value} marks give a first quadrant of "
                    f"{90.0 - math.degrees(theta):.2f}°, not within "
                    f"{MAX_COMPARATOR_DEVIATION_DEG:g}° of a right angle: give each mark under "
                    "its own name, measured emulsion up (a plate measured emulsion down is "
                    "mirrored)",
                )
        first = float(turns[0][i])
        if len(turns) == 2:
            apart = rad_to_deg(math.remainder(float(turns[1][i]) - first, 2.0 * math.pi))
            if abs(apart) > MAX_TURN_DEVIATION_DEG:
                raise FiducialCalibrationInputError(
                    field,
                    f"{field}: the corner marks lie turned {apart:+.1f}° from the midside "
                    "marks: check the corners' names (NW lies between N and W, "
                    "counterclockwise from N)",
                )
        off = rad_to_deg(math.remainder(first - deg_to_rad(float(position)), 2.0 * math.pi))
        if abs(off) > MAX_TURN_DEVIATION_DEG:
            raise FiducialCalibrationInputError(
                f"sets[{i}].position_deg",
                f"the marks of sets[{i}] lie turned {rad_to_deg(first) % 360.0:.1f}° "
                f"counterclockwise on the comparator, not {position}°: check the position, "
                "or the marks' names",
            )


def check_inputs(
    sets: Sequence[CoordinateSet],
    principal_point_mm: object,
    principal_point_u_mm: object,
    comparator: ComparatorCalibration | None,
    coordinate_u_mm: object,
    limits: FiducialLimits | None,
    decision_rule: object,
) -> CheckedCalibration:
    """Check every argument of :func:`reduce_fiducial_calibration`; raise on the first fault."""
    if not isinstance(sets, Sequence) or not sets:
        raise FiducialCalibrationInputError("sets", "sets needs at least one coordinate set")
    pairs: tuple[Pair, ...] | None = None
    rows: list[list[tuple[float, float]]] = []
    positions: list[int] = []
    labels: list[str] = []
    for i, coordinate_set in enumerate(sets):
        if not isinstance(coordinate_set, CoordinateSet):
            raise FiducialCalibrationInputError(f"sets[{i}]", f"sets[{i}] is not a coordinate set")
        field = f"sets[{i}].coordinates_mm"
        if not isinstance(coordinate_set.coordinates_mm, Mapping):
            raise FiducialCalibrationInputError(field, f"{field} must map mark names to (x, y)")
        these = _pairs_of(field, set(coordinate_set.coordinates_mm))
        if pairs is None:
            pairs = these
        elif these != pairs:
            raise FiducialCalibrationInputError(
                field,
                f"{field} has the {' and '.join(p.value for p in these)} marks, sets[0] the "
                f"{' and '.join(p.value for p in pairs)}: every set measures the same marks",
            )
        names = [m for p in pairs for m in PAIR_MARKS[p]]
        rows.append([_point(f"{field}.{m}", coordinate_set.coordinates_mm[m]) for m in names])
        positions.append(_position(f"sets[{i}].position_deg", coordinate_set.position_deg))
        labels.append(coordinate_set.label or f"set {i + 1}")
    assert pairs is not None
    xy = np.array(rows, dtype=np.float64)
    _check_geometry(xy, pairs, positions)
    calibration = comparator or ComparatorCalibration()
    if coordinate_u_mm is None:
        coordinate_u, note = DEFAULT_COORDINATE_U_MM, "default"
    else:
        coordinate_u, note = _not_negative("coordinate_u_mm", coordinate_u_mm), "stated"
    given_limits = limits or FiducialLimits()
    if not isinstance(decision_rule, str) or decision_rule not in {r.value for r in DecisionRule}:
        raise FiducialCalibrationInputError(
            "decision_rule", "decision_rule must be 'simple' or 'guard_band'"
        )
    return CheckedCalibration(
        pairs=pairs,
        mark_names=tuple(m for p in pairs for m in PAIR_MARKS[p]),
        read_xy_mm=xy,
        positions_deg=tuple(positions),
        labels=tuple(labels),
        principal_point_mm=_point("principal_point_mm", principal_point_mm),
        principal_point_u_mm=_not_negative("principal_point_u_mm", principal_point_u_mm),
        coordinate_u_mm=coordinate_u,
        coordinate_u_note=note,
        scale_error_ppm=_within(
            "comparator.scale_error_ppm",
            calibration.scale_error_ppm,
            MAX_SCALE_ERROR_PPM,
            "a scale error of 1 % is not a calibration correction",
        ),
        scale_error_u_ppm=_not_negative(
            "comparator.scale_error_u_ppm", calibration.scale_error_u_ppm
        ),
        squareness_rad=arcsec_to_rad(
            _within(
                "comparator.squareness_arcsec",
                calibration.squareness_arcsec,
                MAX_SQUARENESS_ARCSEC,
                "a comparator out of square by 1° is not a calibration correction",
            )
        ),
        squareness_u_rad=arcsec_to_rad(
            _not_negative("comparator.squareness_u_arcsec", calibration.squareness_u_arcsec)
        ),
        comparator_stated=comparator is not None,
        limits=FiducialLimits(
            midside_theta_arcsec=_limit(
                "limits.midside_theta_arcsec", given_limits.midside_theta_arcsec
            ),
            corner_theta_arcsec=_limit(
                "limits.corner_theta_arcsec", given_limits.corner_theta_arcsec
            ),
            centre_radial_um=_limit("limits.centre_radial_um", given_limits.centre_radial_um),
        ),
        rule=DecisionRule(decision_rule),
    )
