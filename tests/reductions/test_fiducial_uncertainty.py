"""Monte Carlo checks of the uncertainty (GUM Supplement 1, JCGM 101:2008).

Readings are simulated from plates with a known ϑ and disturbed as the stated uncertainty
says; the interval ϑ ± U that reduce_fiducial reports must hold the truth about 95 % of
the time, and the first-order u_c must match the spread of the propagated distribution.
Seeds are fixed, so the bands below are checks of the method, not flaky statistics.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.reductions.fiducial import (
    FiducialInput,
    Method,
    master_theta_rad,
    reduce_fiducial,
    superposition_theta_rad,
)
from app.validation import fiducial_cases as model
from tests.reductions import plate_simulation as sim

K_MM = 0.0454
ARCSEC = math.pi / (180 * 3600)


def test_one_set_with_normal_reading_errors() -> None:
    percent = model.coverage_percent(np.random.default_rng(101), 4000)
    # Expected 95.45 %; the binomial standard deviation over 4000 trials is 0.33 %.
    assert 94.0 <= percent <= 96.9


def test_three_sets_with_the_larger_of_scatter_and_reading() -> None:
    percent = model.coverage_percent(np.random.default_rng(102), 2000, sets=3)
    # Taking the larger of the two evaluations errs on the safe side: measured 97.0 %.
    assert 94.0 <= percent <= 98.0


def test_near_far_pairs_count_as_two_readings() -> None:
    percent = model.coverage_percent(np.random.default_rng(103), 2000, pairs=True)
    assert 93.5 <= percent <= 97.0


@pytest.mark.parametrize("pairs", [False, True])
def test_default_uncertainty_covers_rounding_to_the_step(pairs: bool) -> None:
    percent = model.coverage_percent(
        np.random.default_rng(104),
        2000,
        noise_div=0.0,
        stated_u_div=None,
        pairs=pairs,
        step_div=0.05,
    )
    assert 93.5 <= percent <= 97.5


def test_first_order_matches_propagated_distribution_superposition() -> None:
    """GUM S1: draw every input from its distribution, push it through the model."""
    rng = np.random.default_rng(105)
    plate_theta = 110.0 * ARCSEC
    s_ac, s_bd = 226.6, 225.4
    marks = model.negative_marks(plate_theta, s_ac, s_bd)
    q_div = model.superposition_readings(marks, 1, math.radians(0.9), (5.0, 2.0), (0.1, 0.1)) / K_MM
    u_div, u_k, u_s = 0.03, 0.01 * K_MM, 0.3
    result = reduce_fiducial(
        FiducialInput(
            Method.SUPERPOSITION,
            sets=(sim.as_reading_set("E", q_div, "div"),),
            s_ac_mm=s_ac,
            s_bd_mm=s_bd,
            s_u_mm=u_s,
            division_mm=K_MM,
            division_u_mm=u_k,
            reading_u_div=u_div,
        )
    )
    draws = 200_000
    k = rng.normal(K_MM, u_k, draws)[:, None]
    q = (q_div + rng.normal(0.0, u_div, (draws, 4))) * k
    theta, _ = superposition_theta_rad(
        q, rng.normal(s_ac, u_s, draws), rng.normal(s_bd, u_s, draws)
    )
    assert float(np.std(theta)) == pytest.approx(result.standard_uncertainty_rad, rel=0.02)
    assert float(np.mean(theta)) == pytest.approx(result.theta_rad, abs=0.02 * ARCSEC)
    low, high = np.quantile(theta, [0.025, 0.975])
    assert (high - low) / 2 == pytest.approx(result.expanded_uncertainty_rad, rel=0.03)
    names = {c.name: c.standard_uncertainty_arcsec for c in result.budget}
    assert names["division constant k"] == pytest.approx(abs(result.theta_arcsec) * 0.01, rel=1e-6)


def test_first_order_matches_propagated_distribution_master() -> None:
    rng = np.random.default_rng(106)
    values = (12.00, 12.30, 11.50, 11.60)
    u_div, u_master, u_s = 0.04, 0.8, 0.2
    result = reduce_fiducial(
        FiducialInput(
            Method.RIGHT_ANGLE_MASTER,
            sets=(sim.as_reading_set("N", values, "div"),),
            s_mm=226.0,
            s_u_mm=u_s,
            division_mm=K_MM,
            reading_u_div=u_div,
            master_deviation_arcsec=2.0,
            master_u_arcsec=u_master,
        )
    )
    draws = 200_000
    q = (np.array(values) + rng.normal(0.0, u_div, (draws, 4))) * K_MM
    theta = master_theta_rad(
        q, rng.normal(226.0, u_s, draws), rng.normal(2.0, u_master, draws) * ARCSEC
    )
    assert float(np.std(theta)) == pytest.approx(result.standard_uncertainty_rad, rel=0.02)


def test_comparator_coverage() -> None:
    rng = np.random.default_rng(107)
    trials, inside = 2000, 0
    for _ in range(trials):
        theta = rng.uniform(-120.0, 120.0) * ARCSEC
        s = rng.uniform(150.0, 230.0)
        xy = model.negative_marks(
            theta, s, s + rng.uniform(-1, 1), frame_rad=rng.uniform(-3, 3), origin_mm=(4.0, -7.0)
        )
        noisy = xy + rng.normal(0.0, 0.002, xy.shape)
        result = reduce_fiducial(
            FiducialInput(
                Method.COMPARATOR,
                coordinates_mm=tuple((float(x), float(y)) for x, y in noisy),
                reading_u_mm=0.002,
            )
        )
        inside += abs(result.theta_rad - theta) <= result.expanded_uncertainty_rad
    assert 94.0 <= 100.0 * inside / trials <= 97.0
