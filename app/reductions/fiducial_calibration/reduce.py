"""reduce_fiducial_calibration: the one call that reduces a fiducial calibration."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from app.reductions.angles import first_quadrant_dms, rad_to_arcsec, rad_to_deg
from app.reductions.conformity import DecisionRule
from app.reductions.fiducial import UncertaintyComponent
from app.reductions.fiducial_calibration import warnings
from app.reductions.fiducial_calibration.checks import CheckedCalibration, check_inputs
from app.reductions.fiducial_calibration.combine import (
    Combined,
    Parts,
    combine,
    expanded_components,
    own_standard_uncertainty,
    parts,
    radial_parts,
)
from app.reductions.fiducial_calibration.criteria import judge, overall
from app.reductions.fiducial_calibration.per_set import Measured, PairPerSet, measure
from app.reductions.fiducial_calibration.types import (
    ALGORITHM_VERSION,
    COVERAGE_FACTOR,
    DISTANCE_NAMES,
    OUTLIER_FACTOR,
    CentreDifference,
    CentreOffset,
    ComparatorCalibration,
    CoordinateSet,
    CoordinateSetResult,
    DistanceResult,
    FiducialCalibrationResult,
    FiducialLimits,
    LengthComponent,
    MarkResult,
    Pair,
    PairResult,
)
from app.reductions.number_text import plain

UM_PER_MM = 1000.0
OUTLIER_FLOOR_RAD = 1.0e-9
"""Differences below this (0.0002″) are rounding between identical sets, never an outlier."""


def _expanded(p: Parts) -> float:
    return COVERAGE_FACTOR * float(p.total)


def _random_lines(
    p: Parts, unit: float, note: str, sets: int
) -> list[tuple[str, str, float, str, bool]]:
    scatter_wins = bool(p.scatter_wins)
    lines = [
        (
            "comparator coordinates",
            "B",
            float(p.coordinates) * unit,
            note + ("; not combined: the scatter of the sets is larger" if scatter_wins else ""),
            not scatter_wins,
        )
    ]
    if p.scatter is not None:
        lines.append(
            (
                "scatter of the coordinate sets",
                "A",
                float(p.scatter) * unit,
                f"standard deviation of the mean of {sets} sets"
                + ("" if scatter_wins else "; not combined: smaller than the coordinate line"),
                scatter_wins,
            )
        )
    return lines


def _coordinate_note(checked: CheckedCalibration) -> str:
    return f"u = {plain(checked.coordinate_u_mm)} mm per coordinate ({checked.coordinate_u_note})"


def _comparator_note(checked: CheckedCalibration, what: str) -> str:
    if not checked.comparator_stated:
        return "comparator calibration not stated"
    return f"{what}; averaged over the positions of the sets"


def _theta_budget(checked: CheckedCalibration, p: Parts) -> tuple[UncertaintyComponent, ...]:
    sets = len(checked.labels)
    lines = _random_lines(p, rad_to_arcsec(1.0), _coordinate_note(checked), sets)
    squareness = UncertaintyComponent(
        "squareness of the comparator",
        "B",
        rad_to_arcsec(float(p.squareness)),
        _comparator_note(checked, f"u(δ) = {rad_to_arcsec(checked.squareness_u_rad):g}″"),
        True,
        stated=checked.comparator_stated,
    )
    return (*(UncertaintyComponent(*line) for line in lines), squareness)


def _pair_result(checked: CheckedCalibration, pair: Pair, figures: PairPerSet) -> PairResult:
    u_m, u_d = checked.scale_error_u_ppm, checked.squareness_u_rad
    theta_c = combine(figures.theta)
    theta_parts = parts(theta_c, [1.0], u_m, u_d)
    theta = float(theta_c.mean[0])
    distances_c = combine(figures.distances)
    centre_c = combine(figures.centre)
    distance_u = expanded_components(distances_c, u_m, u_d, COVERAGE_FACTOR)
    centre_u = expanded_components(centre_c, u_m, u_d, COVERAGE_FACTOR)
    distances = tuple(
        DistanceResult(name, float(distances_c.mean[i]), float(distance_u[i]))
        for i, name in enumerate(DISTANCE_NAMES[pair])
    )
    return PairResult(
        pair=pair,
        theta_rad=theta,
        theta_arcsec=rad_to_arcsec(theta),
        first_quadrant_dms=first_quadrant_dms(theta),
        standard_uncertainty_rad=float(theta_parts.total),
        expanded_uncertainty_arcsec=rad_to_arcsec(_expanded(theta_parts)),
        budget=_theta_budget(checked, theta_parts),
        distances=(distances[0], distances[1]),
        centre_mm=(float(centre_c.mean[0]), float(centre_c.mean[1])),
        centre_expanded_u_mm=(float(centre_u[0]), float(centre_u[1])),
    )


def _centre_offset(checked: CheckedCalibration, pair: Pair, centre: Combined) -> CentreOffset:
    offset_mm = centre.mean - np.array(checked.principal_point_mm)
    u_p = checked.principal_point_u_mm
    radial_mm, along_x, along_y, radial = radial_parts(
        centre, offset_mm, checked.scale_error_u_ppm, checked.squareness_u_rad, u_p
    )
    sets = len(checked.labels)
    lines = _random_lines(radial, UM_PER_MM, _coordinate_note(checked), sets)
    lines += [
        (
            "scale of the comparator",
            "B",
            float(radial.scale) * UM_PER_MM,
            _comparator_note(checked, f"u(m) = {checked.scale_error_u_ppm:g} ppm"),
            True,
        ),
        (
            "squareness of the comparator",
            "B",
            float(radial.squareness) * UM_PER_MM,
            _comparator_note(checked, f"u(δ) = {rad_to_arcsec(checked.squareness_u_rad):g}″"),
            True,
        ),
        (
            "principal point",
            "B",
            u_p * UM_PER_MM,
            f"u = {plain(u_p)} mm per coordinate of the calibrated principal point",
            True,
        ),
    ]
    return CentreOffset(
        pair=pair,
        offset_um=(float(offset_mm[0]) * UM_PER_MM, float(offset_mm[1]) * UM_PER_MM),
        radial_um=float(radial_mm) * UM_PER_MM,
        expanded_u_um=(_expanded(along_x) * UM_PER_MM, _expanded(along_y) * UM_PER_MM),
        radial_expanded_u_um=_expanded(radial) * UM_PER_MM,
        budget=tuple(LengthComponent(*line) for line in lines),
    )


def _centre_difference(checked: CheckedCalibration, measured: Measured) -> CentreDifference:
    difference = combine(measured.pairs[Pair.MIDSIDE].centre - measured.pairs[Pair.CORNER].centre)
    length_mm, _, _, radial = radial_parts(
        difference, difference.mean, checked.scale_error_u_ppm, checked.squareness_u_rad
    )
    return CentreDifference(
        difference_um=(
            float(difference.mean[0]) * UM_PER_MM,
            float(difference.mean[1]) * UM_PER_MM,
        ),
        length_um=float(length_mm) * UM_PER_MM,
        expanded_u_um=_expanded(radial) * UM_PER_MM,
    )


def _marks(checked: CheckedCalibration, measured: Measured) -> tuple[MarkResult, ...]:
    c = combine(measured.marks)
    mean = c.mean.reshape(-1, 2)
    expanded = expanded_components(
        c, checked.scale_error_u_ppm, checked.squareness_u_rad, COVERAGE_FACTOR
    ).reshape(-1, 2)
    return tuple(
        MarkResult(
            name=name,
            x_mm=float(mean[j, 0]),
            y_mm=float(mean[j, 1]),
            expanded_u_x_mm=float(expanded[j, 0]),
            expanded_u_y_mm=float(expanded[j, 1]),
        )
        for j, name in enumerate(checked.mark_names)
    )


def _set_results(
    checked: CheckedCalibration, measured: Measured, pairs: dict[Pair, PairResult]
) -> tuple[CoordinateSetResult, ...]:
    n = len(checked.labels)
    theta: dict[Pair, np.ndarray] = {}
    own_u: dict[Pair, np.ndarray] = {}
    flagged = np.zeros(n, dtype=bool)
    for pair, figures in measured.pairs.items():
        theta[pair] = figures.theta.values[:, 0]
        own_u[pair] = COVERAGE_FACTOR * own_standard_uncertainty(
            figures.theta, checked.scale_error_u_ppm, checked.squareness_u_rad
        )
        deviation = np.abs(theta[pair] - pairs[pair].theta_rad)
        flagged |= deviation > np.maximum(OUTLIER_FACTOR * own_u[pair], OUTLIER_FLOOR_RAD)

    def arcsec(pair: Pair, values: dict[Pair, np.ndarray], k: int) -> float | None:
        return rad_to_arcsec(float(values[pair][k])) if pair in values else None

    def centre(pair: Pair, k: int) -> tuple[float, float] | None:
        if pair not in measured.pairs:
            return None
        x, y = measured.pairs[pair].centre.values[k]
        return (float(x), float(y))

    results = []
    for k in range(n):
        distances = {
            name: float(figures.distances.values[k, i])
            for pair, figures in measured.pairs.items()
            for i, name in enumerate(DISTANCE_NAMES[pair])
        }
        results.append(
            CoordinateSetResult(
                index=k,
                label=checked.labels[k],
                position_deg=checked.positions_deg[k],
                turn_deg=float(rad_to_deg(measured.turn_rad[k])) % 360.0,
                midside_theta_arcsec=arcsec(Pair.MIDSIDE, theta, k),
                midside_expanded_u_arcsec=arcsec(Pair.MIDSIDE, own_u, k),
                corner_theta_arcsec=arcsec(Pair.CORNER, theta, k),
                corner_expanded_u_arcsec=arcsec(Pair.CORNER, own_u, k),
                distances_mm=distances,
                fiducial_centre_mm=centre(Pair.MIDSIDE, k),
                corner_centre_mm=centre(Pair.CORNER, k),
                flagged=bool(flagged[k]),
            )
        )
    return tuple(results)


def reduce_fiducial_calibration(
    sets: Sequence[CoordinateSet],
    *,
    principal_point_mm: tuple[float, float] = (0.0, 0.0),
    principal_point_u_mm: float = 0.0,
    comparator: ComparatorCalibration | None = None,
    coordinate_u_mm: float | None = None,
    limits: FiducialLimits | None = None,
    decision_rule: DecisionRule = DecisionRule.SIMPLE,
) -> FiducialCalibrationResult:
    """Reduce a fiducial calibration from comparator coordinates (fiducial-calibration.md).

    ``sets``: one :class:`CoordinateSet` per plate position or repeated pointing, each of
    the midside marks, the corners or all eight (mm). ``principal_point_mm``: the
    calibrated principal point p in the plate's own frame (default the origin, as in USGS
    reports), ``principal_point_u_mm`` its standard uncertainty per coordinate;
    ``comparator``: its scale and squareness, corrected and budgeted;
    ``coordinate_u_mm``: standard uncertainty of each read coordinate (default 1 µm);
    ``limits`` and ``decision_rule``: the specification's criteria.

    Each set, corrected for the comparator (``P = A·R/(1 + m)``, :mod:`.comparator`), is
    reduced alone; for each pair (midside ``u = N − S``, ``v = W − E``; corners
    ``u = NW − SE``, ``v = SW − NE``):

        ϑ = 90° − atan2(u × v, u · v)                [rad]
        distances |u|, |v|                           [mm]
        X: P0 + t·(P2 − P0) = P1 + r·(P3 − P1)       [mm]

    The centres and marks are turned back into the plate's own frame (:mod:`.per_set`),
    then everything is averaged over the sets. Uncertainty (GUM, first order, by the
    Jacobian of each figure; :mod:`.combine`): the coordinates (Type B) or the scatter of
    the sets (Type A), the larger; the comparator's scale and squareness with the
    sensitivities averaged over the sets; the principal point in quadrature for the
    offset ``X − p``. U = 2·u_c. A set whose ϑ lies more than 3 times its own U from the
    mean is flagged. Each stated limit gets a verdict under ``decision_rule``
    (:mod:`.criteria`). Raises :class:`FiducialCalibrationInputError` naming the field.
    """
    checked = check_inputs(
        sets,
        principal_point_mm,
        principal_point_u_mm,
        comparator,
        coordinate_u_mm,
        limits,
        decision_rule,
    )
    measured = measure(checked)
    pairs = {p: _pair_result(checked, p, measured.pairs[p]) for p in checked.pairs}
    main = Pair.MIDSIDE if Pair.MIDSIDE in pairs else Pair.CORNER
    offset = _centre_offset(checked, main, combine(measured.pairs[main].centre))
    difference = _centre_difference(checked, measured) if len(pairs) == 2 else None
    set_results = _set_results(checked, measured, pairs)
    criteria, not_judged = judge(
        checked.limits, checked.rule, pairs.get(Pair.MIDSIDE), pairs.get(Pair.CORNER), offset
    )
    midside_theta = (
        combine(measured.pairs[Pair.MIDSIDE].theta) if Pair.MIDSIDE in measured.pairs else None
    )
    found = (
        warnings.outlier_warnings(set_results, pairs)
        + warnings.centre_difference_warning(difference)
        + warnings.origin_warning(checked, measured)
        + warnings.squareness_warning(checked, midside_theta)
        + list(not_judged)
    )
    stated = pairs[main]
    return FiducialCalibrationResult(
        midside=pairs.get(Pair.MIDSIDE),
        corner=pairs.get(Pair.CORNER),
        theta_rad=stated.theta_rad,
        theta_arcsec=stated.theta_arcsec,
        first_quadrant_dms=stated.first_quadrant_dms,
        expanded_uncertainty_arcsec=stated.expanded_uncertainty_arcsec,
        centre_offset=offset,
        centre_difference=difference,
        principal_point_mm=checked.principal_point_mm,
        marks=_marks(checked, measured),
        sets=set_results,
        criteria=criteria,
        verdict=overall(criteria),
        decision_rule=checked.rule,
        coverage_factor=COVERAGE_FACTOR,
        warnings=tuple(found),
        algorithm_version=ALGORITHM_VERSION,
    )
