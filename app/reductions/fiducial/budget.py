"""Each set's ϑ with its sensitivities, the sets' own results, and the session's budget.

Uncertainty per GUM (JCGM 100:2008), first order; components in radians, listed in
seconds of arc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.reductions.angles import rad_to_arcmin, rad_to_arcsec
from app.reductions.fiducial.checks import CheckedInput, CheckedSets, Distances, set_label
from app.reductions.fiducial.formulas import (
    master_theta_rad,
    signed_sum,
    superposition_sensitivities,
    superposition_theta_rad,
)
from app.reductions.fiducial.types import (
    COVERAGE_FACTOR,
    SIGNS,
    FiducialInput,
    Method,
    Orientation,
    SetResult,
    UncertaintyComponent,
)
from app.reductions.number_text import plain


def budget_line(
    name: str, kind: str, u_rad: float, note: str, included: bool = True, stated: bool = True
) -> UncertaintyComponent:
    return UncertaintyComponent(name, kind, rad_to_arcsec(float(u_rad)), note, included, stated)


@dataclass(frozen=True)
class SetValues:
    theta: NDArray[np.float64]
    epsilon: NDArray[np.float64] | None
    u_reading: NDArray[np.float64]
    d_k: NDArray[np.float64]
    d_sac: NDArray[np.float64] | None
    d_sbd: NDArray[np.float64] | None
    d_s: NDArray[np.float64] | None


def reduce_sets(checked: CheckedInput, sets: CheckedSets, distances: Distances) -> SetValues:
    """Each set's ϑ and its sensitivities, for either reading method."""
    q = sets.q_mm
    k = checked.division_mm
    if checked.method is Method.SUPERPOSITION:
        s_ac = distances.s_ac_mm if distances.s_ac_mm is not None else distances.s_mm
        s_bd = distances.s_bd_mm if distances.s_bd_mm is not None else distances.s_mm
        theta, epsilon = superposition_theta_rad(q, s_ac, s_bd, control=sets.control)
        d_q, d_sac, d_sbd = superposition_sensitivities(q, s_ac, s_bd, sets.control)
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
    return SetValues(theta, epsilon, u_reading, d_k, d_sac_out, d_sbd_out, d_s)


def _distance_u(
    checked: CheckedInput,
    d_sac: float | None,
    d_sbd: float | None,
    d_s: float | None,
) -> float:
    u = checked.s_u_mm
    if d_sac is not None and d_sbd is not None:
        return math.hypot(d_sac * u, d_sbd * u)
    return abs(d_s or 0.0) * u


def _alignment_u(checked: CheckedInput, distances: Distances) -> float:
    """|Δ|·u(η)/s: readings along directions turned by η from the fiducial axes pick up the
    radial gap (s_ac − s_bd)/2 between the images (found by simulation)."""
    difference = distances.difference_mm
    if difference is None:
        return 0.0
    return abs(difference) * checked.alignment_u_rad / distances.s_mm


def set_results(
    checked: CheckedInput,
    sets: CheckedSets,
    distances: Distances,
    values: SetValues,
    inp: FiducialInput,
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
                label=set_label(reading_set, i),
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


def session_budget(
    checked: CheckedInput, sets: CheckedSets, distances: Distances, values: SetValues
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
        budget_line(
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
            budget_line(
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
            budget_line(
                "division constant k",
                "B",
                u_k,
                f"u(k) = {plain(checked.division_u_mm)} mm per division; ϑ scales with k"
                if checked.division_u_mm > 0
                else "u(k) not stated for the microscope",
                stated=checked.division_u_mm > 0,
            )
        )
    d_sac = None if values.d_sac is None else float(values.d_sac[measuring].mean())
    d_sbd = None if values.d_sbd is None else float(values.d_sbd[measuring].mean())
    d_s = None if values.d_s is None else float(values.d_s[measuring].mean())
    u_s = _distance_u(checked, d_sac, d_sbd, d_s)
    squares += u_s**2
    what = "each diagonal" if distances.has_diagonals else "s"
    budget.append(
        budget_line(
            "distance between opposite marks",
            "B",
            u_s,
            f"u = {plain(checked.s_u_mm)} mm for {what} (from {distances.source})"
            if checked.s_u_mm > 0
            else f"u not stated for {what} (from {distances.source})",
            stated=checked.s_u_mm > 0,
        )
    )
    if checked.method is Method.RIGHT_ANGLE_MASTER:
        squares += checked.master_u_rad**2
        budget.append(
            budget_line(
                "right-angle master",
                "B",
                checked.master_u_rad,
                "certified uncertainty of the master's deviation, common to all sets"
                if checked.master_u_rad > 0
                else "the uncertainty of the master's deviation is not stated",
                stated=checked.master_u_rad > 0,
            )
        )
    if distances.has_diagonals:
        u_align = _alignment_u(checked, distances)
        squares += u_align**2
        budget.append(
            budget_line(
                "alignment of the micrometer with the fiducial axes",
                "B",
                u_align,
                f"|s_ac − s_bd| · u(η) / s, u(η) = {rad_to_arcmin(checked.alignment_u_rad):g}′",
                stated=checked.alignment_u_rad > 0,
            )
        )
    return math.sqrt(squares), budget
