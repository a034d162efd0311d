"""reduce_fiducial: check, reduce, budget and judge one session."""

from __future__ import annotations

import math

from app.reductions.angles import first_quadrant_dms, rad_to_arcmin, rad_to_arcsec
from app.reductions.conformity import Verdict, decide
from app.reductions.fiducial.budget import budget_line, reduce_sets, session_budget, set_results
from app.reductions.fiducial.checks import CheckedInput, check_input
from app.reductions.fiducial.formulas import comparator_theta_rad, comparator_theta_u_rad
from app.reductions.fiducial.types import (
    ALGORITHM_VERSION,
    COVERAGE_FACTOR,
    FiducialInput,
    FiducialResult,
    Method,
)
from app.reductions.fiducial.warnings import session_warnings, set_warnings
from app.reductions.number_text import plain


def _verdict(checked: CheckedInput, theta: float, expanded: float) -> Verdict:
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
    checked = check_input(inp)
    if checked.method is Method.COMPARATOR:
        return _reduce_comparator(checked)
    sets = checked.sets
    distances = checked.distances
    assert sets is not None and distances is not None
    values = reduce_sets(checked, sets, distances)
    results = set_results(checked, sets, distances, values, inp)
    u_c, budget = session_budget(checked, sets, distances, values)
    measuring = ~sets.control
    theta = float(values.theta[measuring].mean())
    epsilon = None if values.epsilon is None else float(values.epsilon[measuring].mean())
    warnings = set_warnings(checked, sets, distances, results)
    warnings += session_warnings(checked, sets, distances, values)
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


def _reduce_comparator(checked: CheckedInput) -> FiducialResult:
    xy = checked.xy_mm
    assert xy is not None
    theta_a, s_ac_a, s_bd_a = comparator_theta_rad(xy)
    theta, s_ac, s_bd = float(theta_a), float(s_ac_a), float(s_bd_a)
    u_xy = float(comparator_theta_u_rad(xy, checked.coordinate_u_mm))
    u_c = math.hypot(u_xy, checked.squareness_u_rad)
    budget = (
        budget_line(
            "comparator coordinates",
            "B",
            u_xy,
            f"u = {plain(checked.coordinate_u_mm)} mm per coordinate "
            f"({checked.coordinate_u_note}); u(ϑ) = u·√(2/s_ac² + 2/s_bd²)",
        ),
        budget_line(
            "squareness of the comparator axes",
            "B",
            checked.squareness_u_rad,
            "enters ϑ one to one; removed by measuring the plate also turned by 90°",
            stated=checked.squareness_u_rad > 0,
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
