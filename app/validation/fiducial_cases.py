"""Validation cases for the fiducial-axis reduction (``camcal validate``, suite "fiducial").

Barth's worked examples, hand-computed and simulated masters, constructed comparator
crosses, simulated superposition plates and control sets, and the coverage of ϑ ± U by
Monte Carlo. The plates come from the forward model in :mod:`app.validation.fiducial_plates`
(re-exported here, where the tests have always found it).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from app.reductions import fiducial
from app.reductions.angles import (
    ARCSEC_PER_RAD,
    MICRORAD_PER_RAD,
    arcsec_to_rad,
    deg_to_rad,
)
from app.reductions.conformity import DecisionRule
from app.validation.cases import ValidationCase
from app.validation.fiducial_plates import (
    QUARTER_TURNS,
    master_readings,
    negative_marks,
    read_counterclockwise,
    superposition_readings,
)

__all__ = [
    "QUARTER_TURNS",
    "coverage_percent",
    "master_readings",
    "negative_marks",
    "paper_session",
    "read_counterclockwise",
    "run",
    "superposition_readings",
    "superposition_simulation",
    "worked_examples",
]

SUITE = "fiducial"

PAPER_DIVISION_MM = 0.0454
PAPER_S_MM = 226.0
PAPER_SET_1 = (15.15, 14.35, 7.10, 7.85)
PAPER_SET_2 = (14.40, 10.35, 6.05, 10.40)

SIMULATION_LIMIT_ARCSEC = 0.02
EXACT_LIMIT_ARCSEC = 1.0e-6
COVERAGE_BAND_PERCENT = 2.0


def _reading_set(
    orientation: fiducial.Orientation, readings: tuple[float, ...]
) -> fiducial.ReadingSet:
    values = tuple(fiducial.Reading(value=q) for q in readings)
    return fiducial.ReadingSet(
        orientation, fiducial.ReadingUnit.DIV, (values[0], values[1], values[2], values[3])
    )


def paper_session() -> fiducial.FiducialInput:
    """Barth's session: set 1 a control (positive N over N), set 2 positive W over N."""
    return fiducial.FiducialInput(
        method=fiducial.Method.SUPERPOSITION,
        sets=(
            _reading_set(fiducial.Orientation.N, PAPER_SET_1),
            _reading_set(fiducial.Orientation.W, PAPER_SET_2),
        ),
        s_mm=PAPER_S_MM,
        division_mm=PAPER_DIVISION_MM,
    )


def _number_case(
    name: str, expected: float, obtained: float, limit: float, unit: str, digits: int = 1
) -> ValidationCase:
    return ValidationCase(
        suite=SUITE,
        name=name,
        expected=f"{expected:+.{digits}f} {unit}",
        obtained=f"{obtained:+.{digits + 3}f} {unit}",
        error=abs(obtained - expected),
        limit=limit,
        unit=unit,
    )


def _text_case(name: str, expected: str, obtained: str) -> ValidationCase:
    return ValidationCase(
        suite=SUITE,
        name=name,
        expected=expected,
        obtained=obtained,
        error=0.0 if expected == obtained else 1.0,
        limit=0.0,
        unit="mismatch",
    )


def _worst_case(
    name: str, description: str, errors_arcsec: NDArray[np.float64], limit: float
) -> ValidationCase:
    worst = float(np.max(np.abs(errors_arcsec)))
    return ValidationCase(
        suite=SUITE,
        name=name,
        expected=description,
        obtained=f"worst error {worst:.2e}″ over {errors_arcsec.size} cases",
        error=worst,
        limit=limit,
        unit="arcsec",
    )


def worked_examples() -> list[ValidationCase]:
    """Barth's two sets, as checked in the specification (the control is −1.0″, not +1)."""
    measured = fiducial.reduce_fiducial(paper_session())
    c = measured.controls[0]
    # The published values are rounded to 0.1, so half a unit of the last digit is the limit.
    return [
        _number_case(
            "worked example, set 1 (control, positive N over negative N): signed sum",
            -0.05 * PAPER_DIVISION_MM,
            c.signed_sum_mm,
            1e-9,
            "mm",
            digits=5,
        ),
        _number_case("worked example, set 1 (control): ϑ", -1.0, c.theta_arcsec, 0.05, "arcsec"),
        _number_case(
            "worked example, set 1 (control): ϑ",
            -5.0,
            c.theta_rad * MICRORAD_PER_RAD,
            0.05,
            "µrad",
        ),
        _number_case(
            "worked example, set 2 (positive W over negative N): ϑ",
            6.2,
            measured.theta_arcsec,
            0.05,
            "arcsec",
        ),
        _number_case(
            "worked example, set 2: ϑ",
            30.1,
            measured.theta_rad * MICRORAD_PER_RAD,
            0.05,
            "µrad",
        ),
        _text_case(
            "worked example, set 2: first quadrant N–O–W",
            "89° 59′ 53.8″",
            measured.first_quadrant_dms,
        ),
        _text_case("worked example, set 2: verdict against 1′", "pass", measured.verdict.value),
    ]


def master_cases(rng: np.random.Generator, count: int) -> list[ValidationCase]:
    """Method B: a hand-computed eq. 18 case and simulated masters with a known deviation."""
    by_hand = (-12.00 + 12.30 - 11.50 + 11.60) * PAPER_DIVISION_MM / PAPER_S_MM
    by_hand_arcsec = by_hand * ARCSEC_PER_RAD + 2.0
    result = fiducial.reduce_fiducial(
        fiducial.FiducialInput(
            method=fiducial.Method.RIGHT_ANGLE_MASTER,
            sets=(_reading_set(fiducial.Orientation.E, (12.00, 12.30, 11.50, 11.60)),),
            s_mm=PAPER_S_MM,
            division_mm=PAPER_DIVISION_MM,
            master_deviation_arcsec=2.0,
        )
    )
    theta = arcsec_to_rad(rng.uniform(-120.0, 120.0, count))
    deviation = arcsec_to_rad(rng.uniform(-10.0, 10.0, count))
    s = rng.uniform(150.0, 230.0, count)
    marks = negative_marks(
        theta,
        s,
        s,
        n_fraction=rng.uniform(0.48, 0.52, count),
        w_fraction=rng.uniform(0.48, 0.52, count),
        origin_mm=rng.uniform(-5.0, 5.0, (count, 2)),
    )
    q = master_readings(
        marks,
        deviation,
        deg_to_rad(rng.uniform(-0.25, 0.25, count)),
        rng.uniform(-3, 3, (count, 2)),
    )
    errors = (fiducial.master_theta_rad(q, s, deviation) - theta) * ARCSEC_PER_RAD
    return [
        _number_case(
            "right-angle master, eq. 18 by hand (0.40 div, k = 0.0454 mm, s = 226 mm, "
            "master +2.0″)",
            by_hand_arcsec,
            result.theta_arcsec,
            1e-6,
            "arcsec",
            digits=6,
        ),
        _worst_case(
            "right-angle master, simulated masters with a known deviation",
            f"{count} plates, |ϑ| ≤ 2′, |ϑ_m| ≤ 10″, master turned ≤ 15′, equal diagonals",
            errors,
            SIMULATION_LIMIT_ARCSEC,
        ),
    ]


def comparator_cases(rng: np.random.Generator, count: int) -> list[ValidationCase]:
    """Method C: exact on constructed crosses; its first-order u(ϑ) against Monte Carlo."""
    theta = arcsec_to_rad(rng.uniform(-600.0, 600.0, count))
    s_ac = rng.uniform(150.0, 230.0, count)
    s_bd = s_ac + rng.uniform(-1.0, 1.0, count)
    xy = negative_marks(
        theta,
        s_ac,
        s_bd,
        n_fraction=rng.uniform(0.4, 0.6, count),
        w_fraction=rng.uniform(0.4, 0.6, count),
        origin_mm=rng.uniform(-50.0, 50.0, (count, 2)),
        frame_rad=rng.uniform(-np.pi, np.pi, count),
    )
    obtained, _, _ = fiducial.comparator_theta_rad(xy)
    errors = (obtained - theta) * ARCSEC_PER_RAD
    # GUM Supplement 1: propagate the coordinate distribution through the exact formula.
    u_xy = 0.001
    one = xy[:1]
    draws = one + rng.normal(0.0, u_xy, (20000, 4, 2))
    spread = float(np.std(fiducial.comparator_theta_rad(draws)[0], ddof=1))
    first_order = float(fiducial.comparator_theta_u_rad(one, u_xy)[0])
    return [
        _worst_case(
            "comparator, exact formula on constructed crosses",
            f"{count} crosses, |ϑ| ≤ 10′, any rotation and position, diagonals ±1 mm",
            errors,
            EXACT_LIMIT_ARCSEC,
        ),
        ValidationCase(
            suite=SUITE,
            name="comparator, u(ϑ) from coordinates: first order against Monte Carlo (GUM S1)",
            expected=f"{first_order * ARCSEC_PER_RAD:.3f}″ (GUM first order)",
            obtained=f"{spread * ARCSEC_PER_RAD:.3f}″ (20000 draws, u = 1 µm)",
            error=abs(spread / first_order - 1.0) * 100.0,
            limit=2.0,
            unit="percent",
        ),
    ]


def superposition_simulation(
    rng: np.random.Generator, count: int, *, control: bool
) -> NDArray[np.float64]:
    """Errors (arcsec) of the superposition reduction on ``count`` random plates.

    ϑ within ±2′, diagonals 150–230 mm differing by up to ±1 mm, marks off-centre, the
    positive turned by a quarter (W or E) or, for control sets, by none or a half (N or
    S), plus an offset within ±1°, about a point up to 30 mm off the cross, and shifted by
    up to 0.5 mm. A control set's truth is zero.
    """
    theta = arcsec_to_rad(rng.uniform(-120.0, 120.0, count))
    s_ac = rng.uniform(150.0, 230.0, count)
    s_bd = s_ac + rng.uniform(-1.0, 1.0, count)
    marks = negative_marks(
        theta,
        s_ac,
        s_bd,
        n_fraction=rng.uniform(0.45, 0.55, count),
        w_fraction=rng.uniform(0.45, 0.55, count),
        origin_mm=rng.uniform(-2.0, 2.0, (count, 2)),
    )
    choices = ("N", "S") if control else ("W", "E")
    turns = rng.choice(np.array([QUARTER_TURNS[o] for o in choices]), count)
    q = superposition_readings(
        marks,
        turns,
        deg_to_rad(rng.uniform(-1.0, 1.0, count)),
        rng.uniform(-30.0, 30.0, (count, 2)),
        rng.uniform(-0.5, 0.5, (count, 2)),
    )
    obtained, _ = fiducial.superposition_theta_rad(q, s_ac, s_bd, control=control)
    truth = np.zeros(count) if control else theta
    errors: NDArray[np.float64] = (obtained - truth) * ARCSEC_PER_RAD
    return errors


def coverage_percent(
    rng: np.random.Generator,
    trials: int,
    *,
    sets: int = 1,
    noise_div: float = 0.03,
    stated_u_div: float | None = 0.03,
    pairs: bool = False,
    step_div: float | None = None,
) -> float:
    """How often ϑ ± U from :func:`fiducial.reduce_fiducial` holds the true ϑ (percent).

    Each trial is a session of ``sets`` measuring sets (W or E) on one random plate
    (|ϑ| ≤ 2′, s 200–230 mm, offsets 3′–30′), k = 0.0454 mm. Every reading in divisions —
    or, with ``pairs``, each near and far edge of a 4.6-division dot — gets a normal error
    of ``noise_div`` and, with ``step_div``, is rounded to that step. The session is
    reduced with ``reading_u_div = stated_u_div`` (None: camcal's default).
    """
    k = PAPER_DIVISION_MM
    theta = arcsec_to_rad(rng.uniform(-120.0, 120.0, trials))
    s = rng.uniform(200.0, 230.0, trials)
    marks = negative_marks(theta, s, s)[:, None]
    turns = rng.choice(np.array((QUARTER_TURNS["W"], QUARTER_TURNS["E"])), (trials, sets))
    q_div = (
        superposition_readings(
            marks,
            turns,
            deg_to_rad(rng.uniform(0.05, 0.5, (trials, sets))),
            rng.uniform(-30.0, 30.0, (trials, sets, 2)),
            rng.uniform(-0.2, 0.2, (trials, sets, 2)),
        )
        / k
    )
    edges = [q_div - 2.3, q_div + 2.3] if pairs else [q_div]
    read = []
    for edge in edges:
        value = edge + rng.normal(0.0, noise_div, edge.shape)
        read.append(value if step_div is None else np.round(value / step_div) * step_div)
    inside = 0
    for i in range(trials):
        reading_sets = []
        for j in range(sets):
            if pairs:
                r = [
                    fiducial.Reading(near=float(a), far=float(b))
                    for a, b in zip(*(e[i, j] for e in read), strict=True)
                ]
            else:
                r = [fiducial.Reading(value=float(a)) for a in read[0][i, j]]
            orientation = (
                fiducial.Orientation.E
                if turns[i, j] == QUARTER_TURNS["E"]
                else fiducial.Orientation.W
            )
            reading_sets.append(
                fiducial.ReadingSet(orientation, fiducial.ReadingUnit.DIV, (r[0], r[1], r[2], r[3]))
            )
        result = fiducial.reduce_fiducial(
            fiducial.FiducialInput(
                method=fiducial.Method.SUPERPOSITION,
                sets=tuple(reading_sets),
                s_mm=float(s[i]),
                division_mm=k,
                reading_u_div=stated_u_div,
                decision_rule=DecisionRule.SIMPLE,
            )
        )
        inside += abs(result.theta_rad - theta[i]) <= result.expanded_uncertainty_rad
    return 100.0 * inside / trials


def run(seed: int = 20261214) -> list[ValidationCase]:
    """All fiducial validation cases, reproducible from ``seed``."""
    rng = np.random.default_rng(seed)
    count = 2000
    cases = worked_examples()
    cases.append(
        _worst_case(
            "superposition, simulated plates (positive W or E over negative N)",
            f"{count} plates, |ϑ| ≤ 2′, diagonals differ ≤ 1 mm, offset ≤ 1°, "
            "turned about a point off the cross and shifted",
            superposition_simulation(rng, count, control=False),
            SIMULATION_LIMIT_ARCSEC,
        )
    )
    cases.append(
        _worst_case(
            "superposition, simulated control sets (positive N or S over negative N)",
            f"{count} control settings of the same kind: ϑ = 0",
            superposition_simulation(rng, count, control=True),
            SIMULATION_LIMIT_ARCSEC,
        )
    )
    cases += master_cases(rng, count)
    cases += comparator_cases(rng, count)
    trials = 4000
    percent = coverage_percent(rng, trials)
    expected = 100.0 * math.erf(2.0 / math.sqrt(2.0))
    cases.append(
        ValidationCase(
            suite=SUITE,
            name="coverage of ϑ ± U (k = 2) by Monte Carlo (GUM S1), one set, normal readings",
            expected=f"{expected:.1f} %",
            obtained=f"{percent:.1f} % of {trials} trials",
            error=abs(percent - expected),
            limit=COVERAGE_BAND_PERCENT,
            unit="percent",
        )
    )
    return cases
