"""Validation cases for the fiducial calibration (``camcal validate``).

The worked check of the specification; agreement with Method C; noise-free plates made
from a known truth (4 and 8 marks, positions turned through 90°, 180° and 270° by hand,
a comparator with scale and squareness errors), which must come back within 0.01″ and
0.1 µm; the coverage of the stated U by Monte Carlo (GUM S1); an outlier; conformity.
The plates come from :mod:`app.validation.comparator_plates`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from app.reductions import fiducial
from app.reductions.angles import ARCSEC_PER_RAD, deg_to_rad
from app.reductions.conformity import DecisionRule
from app.reductions.fiducial_calibration import (
    CoordinateSet,
    FiducialCalibrationResult,
    FiducialLimits,
    Pair,
    reduce_batch,
    reduce_fiducial_calibration,
)
from app.validation import comparator_plates as plates
from app.validation.cases import ValidationCase

SUITE = "fiducial_calibration"
WORKED_CHECK = {
    "N": (112.006, 0.021),
    "W": (-0.021, 112.031),
    "S": (-111.994, -0.009),
    "E": (0.018, -111.987),
}
FOUR_POSITIONS = (0, 90, 180, 270)
BOTH = (Pair.MIDSIDE, Pair.CORNER)
THETA_LIMIT_ARCSEC = 0.01
LENGTH_LIMIT_UM = 0.1
COVERAGE_BAND_PERCENT = 2.0
NOMINAL_COVERAGE_PERCENT = 100.0 * math.erf(2.0 / math.sqrt(2.0))
HAND_TURN_DEG = 0.5
U_MM = 0.001


def _case(
    name: str, expected: str, obtained: str, error: float, limit: float, unit: str
) -> ValidationCase:
    return ValidationCase(SUITE, name, expected, obtained, error, limit, unit)


def _number(name: str, printed: float, obtained: float, digits: int, unit: str) -> ValidationCase:
    """Against a printed figure: half a unit of its last digit is the limit."""
    return _case(
        name,
        f"{printed:+.{digits}f} {unit}",
        f"{obtained:+.{digits + 3}f} {unit}",
        abs(obtained - printed),
        0.5 * 10.0**-digits,
        unit,
    )


def _worst(
    name: str, description: str, errors: NDArray[np.float64], limit: float, unit: str
) -> ValidationCase:
    worst = float(np.max(np.abs(errors)))
    return _case(
        name,
        description,
        f"worst error {worst:.2e} {unit} over {errors.size} values",
        worst,
        limit,
        unit,
    )


def worked_check() -> list[ValidationCase]:
    """The specification's worked check, to its printed digits."""
    r = reduce_fiducial_calibration([CoordinateSet(WORKED_CHECK)])
    x_mm, y_mm = r.fiducial_centre_mm or (math.nan, math.nan)
    name = "worked check (fiducial-calibration.md)"
    return [
        _number(f"{name}: ϑ of the midside pair", -8.285, r.theta_arcsec, 3, "arcsec"),
        _number(
            f"{name}: first quadrant beyond 90° (90° 00′ 08.28″)",
            8.28,
            -r.theta_arcsec,
            2,
            "arcsec",
        ),
        _number(f"{name}: distance N-S", 224.0000, r.distances_mm["N-S"], 4, "mm"),
        _number(f"{name}: distance W-E", 224.0180, r.distances_mm["W-E"], 4, "mm"),
        _number(f"{name}: centre x", -0.0015, x_mm, 4, "mm"),
        _number(f"{name}: centre y", +0.0060, y_mm, 4, "mm"),
        _number(f"{name}: radial offset from the origin", 6.2, r.centre_offset_radial_um, 1, "µm"),
    ]


def method_c_case(rng: np.random.Generator, count: int) -> ValidationCase:
    """Four midside marks give Method C's ϑ, exactly: the same formula by the same code."""
    made = plates.random_plates(rng, count)
    turn = deg_to_rad(rng.uniform(-5.0, 5.0, count))
    read = plates.comparator_readings(made.marks_mm, turn) + rng.uniform(-50, 50, (count, 1, 2))
    differences = []
    for i in range(count):
        coordinates = {
            m: (float(read[i, j, 0]), float(read[i, j, 1])) for j, m in enumerate(plates.MIDSIDE)
        }
        new = reduce_fiducial_calibration([CoordinateSet(coordinates)])
        old = fiducial.reduce_fiducial(
            fiducial.FiducialInput(
                fiducial.Method.COMPARATOR,
                coordinates_mm=tuple(coordinates[m] for m in plates.MIDSIDE),
            )
        )
        differences.append(new.theta_arcsec - old.theta_arcsec)
        differences.append(new.expanded_uncertainty_arcsec - old.expanded_uncertainty_arcsec)
    return _worst(
        "four midside marks: ϑ and U as Method C (comparator) gives them",
        f"{count} plates anywhere on the stage: equal",
        np.array(differences),
        1e-9,
        "arcsec",
    )


def _readings(
    rng: np.random.Generator,
    made: plates.Plates,
    positions: tuple[int, ...],
    scale_error_ppm: NDArray[np.float64] | float = 0.0,
    squareness_rad: NDArray[np.float64] | float = 0.0,
    noise_mm: float = 0.0,
) -> NDArray[np.float64]:
    """Each plate read in each position; positions other than 0° turned by hand (±0.5°)."""
    count, n = made.marks_mm.shape[0], len(positions)
    by_hand = rng.uniform(-HAND_TURN_DEG, HAND_TURN_DEG, (count, n)) * (np.array(positions) != 0)
    turn = deg_to_rad(np.array(positions, dtype=np.float64) + by_hand)
    marks = np.broadcast_to(made.marks_mm[:, None], (count, n, 8, 2))
    m = np.asarray(scale_error_ppm, dtype=np.float64)[..., None] * np.ones((count, 1))
    d = np.asarray(squareness_rad, dtype=np.float64)[..., None] * np.ones((count, 1))
    read = plates.comparator_readings(marks, turn, m, d)
    return read + rng.normal(0.0, noise_mm, read.shape) if noise_mm else read


def noise_free_cases(rng: np.random.Generator, count: int) -> list[ValidationCase]:
    """Plates made from a known truth come back exactly, however they were measured."""
    cases: list[ValidationCase] = []
    made = plates.random_plates(rng, count)
    one = reduce_batch(_readings(rng, made, (0,))[..., :4, :], (0,), (Pair.MIDSIDE,))
    cases.append(
        _worst(
            "4-mark plates, one position: ϑ",
            f"{count} plates, |ϑ| ≤ 1′, centres ≤ 20 µm off",
            (one.theta_rad[Pair.MIDSIDE] - made.midside_theta_rad) * ARCSEC_PER_RAD,
            THETA_LIMIT_ARCSEC,
            "arcsec",
        )
    )
    cases.append(
        _worst(
            "4-mark plates, one position: distances and centre",
            "N-S, W-E and the centre's x and y",
            np.concatenate(
                [
                    (one.distances_mm[Pair.MIDSIDE] - made.distances_mm[:, :2]).ravel(),
                    (one.offset_mm - made.midside_centre_mm).ravel(),
                ]
            )
            * 1000.0,
            LENGTH_LIMIT_UM,
            "µm",
        )
    )
    m = rng.uniform(-50.0, 50.0, count)
    d_arcsec = rng.uniform(-20.0, 20.0, count)
    read = _readings(rng, made, FOUR_POSITIONS, m, d_arcsec / ARCSEC_PER_RAD)
    thetas, lengths = [], []
    for i in range(count):
        r = reduce_fiducial_calibration(
            plates.coordinate_sets(read[i], FOUR_POSITIONS),
            comparator=plates.comparator(float(m[i]), float(d_arcsec[i])),
        )
        assert r.midside is not None and r.corner is not None
        thetas += [
            r.midside.theta_rad - made.midside_theta_rad[i],
            r.corner.theta_rad - made.corner_theta_rad[i],
        ]
        lengths += [
            a - b for a, b in zip(r.distances_mm.values(), made.distances_mm[i], strict=True)
        ]
        lengths += list(np.subtract(r.midside.centre_mm, made.midside_centre_mm[i]))
        lengths += list(np.subtract(r.corner.centre_mm, made.corner_centre_mm[i]))
        lengths += [mark.x_mm - made.marks_mm[i, j, 0] for j, mark in enumerate(r.marks)]
        lengths += [mark.y_mm - made.marks_mm[i, j, 1] for j, mark in enumerate(r.marks)]
    what = (
        f"{count} plates, 8 marks, in 0°, 90°, 180°, 270° (each ±{HAND_TURN_DEG:g}° by hand), "
        "comparator scale ±50 ppm and squareness ±20″, corrected"
    )
    cases.append(
        _worst(
            "8-mark plates, four positions, comparator corrected: ϑ of both pairs",
            what,
            np.array(thetas) * ARCSEC_PER_RAD,
            THETA_LIMIT_ARCSEC,
            "arcsec",
        )
    )
    cases.append(
        _worst(
            "8-mark plates, four positions, comparator corrected: distances, centres, marks",
            "four distances, both centres and all eight marks, x and y, in the plate's frame",
            np.array(lengths) * 1000.0,
            LENGTH_LIMIT_UM,
            "µm",
        )
    )
    # Uncorrected, δ enters the midside ϑ as δ·cos 2α and the corner ϑ as δ·sin 2α for a
    # plate turned by α: positions 90° apart cancel the first whatever the hand-turn η
    # (what is left is 2δη²), the second only as far as η is zero (2δη is left).
    unstated = reduce_batch(
        _readings(rng, made, FOUR_POSITIONS, 0.0, d_arcsec / ARCSEC_PER_RAD), FOUR_POSITIONS, BOTH
    )
    cases.append(
        _worst(
            "squareness not stated: the four positions cancel it in the midside ϑ",
            f"{count} plates, comparator squareness ±20″ unknown to the reduction, "
            f"turned by hand ±{HAND_TURN_DEG:g}°",
            (unstated.theta_rad[Pair.MIDSIDE] - made.midside_theta_rad) * ARCSEC_PER_RAD,
            THETA_LIMIT_ARCSEC,
            "arcsec",
        )
    )
    return cases


def coverage(rng: np.random.Generator, trials: int, positions: tuple[int, ...]) -> dict[str, float]:
    """How often the truth lies within the stated ± U (percent), per quantity.

    Each trial reads a random 8-mark plate with 1 µm normal noise per coordinate, a
    comparator whose true scale error and squareness differ from the stated 20 ppm and
    10″ by draws of their stated u (3 ppm, 2″), and a principal point that differs from
    the stated one by a draw of its u (0.5 µm). The radial offset counts the plates whose
    true offset exceeds 8 µm (the first order needs an offset well above its u).
    """
    made = plates.random_plates(rng, trials)
    u_m, u_d, u_p = 3.0, 2.0, 0.0005
    m_true = 20.0 + rng.normal(0.0, u_m, trials)
    d_true = (10.0 + rng.normal(0.0, u_d, trials)) / ARCSEC_PER_RAD
    p_stated = np.array([0.001, -0.002])
    p_true = p_stated + rng.normal(0.0, u_p, (trials, 2))
    read = _readings(rng, made, positions, m_true, d_true, noise_mm=U_MM)
    b = reduce_batch(
        read,
        positions,
        BOTH,
        principal_point_mm=p_stated,
        principal_point_u_mm=u_p,
        comparator=plates.comparator(20.0, 10.0, u_ppm=u_m, u_arcsec=u_d),
        coordinate_u_mm=U_MM,
    )
    true_offset = made.midside_centre_mm - p_true
    true_radial = np.hypot(true_offset[:, 0], true_offset[:, 1])
    far = true_radial > 0.008

    def within(error: NDArray[np.float64], expanded: NDArray[np.float64]) -> float:
        return float(100.0 * np.mean(np.abs(error) <= expanded))

    return {
        "midside ϑ": within(
            b.theta_rad[Pair.MIDSIDE] - made.midside_theta_rad, b.theta_expanded_rad[Pair.MIDSIDE]
        ),
        "corner ϑ": within(
            b.theta_rad[Pair.CORNER] - made.corner_theta_rad, b.theta_expanded_rad[Pair.CORNER]
        ),
        "distance N-S": within(
            b.distances_mm[Pair.MIDSIDE][:, 0] - made.distances_mm[:, 0],
            b.distances_expanded_mm[Pair.MIDSIDE][:, 0],
        ),
        "centre offset x": within(
            b.offset_mm[:, 0] - true_offset[:, 0], b.offset_expanded_mm[:, 0]
        ),
        "radial centre offset": within((b.radial_mm - true_radial)[far], b.radial_expanded_mm[far]),
    }


def coverage_cases(rng: np.random.Generator, trials: int) -> list[ValidationCase]:
    cases = []
    for quantity, percent in coverage(rng, trials, (0,)).items():
        cases.append(
            _case(
                f"coverage of ± U (k = 2) by Monte Carlo (GUM S1), one position: {quantity}",
                f"{NOMINAL_COVERAGE_PERCENT:.1f} %",
                f"{percent:.1f} % of {trials} trials",
                abs(percent - NOMINAL_COVERAGE_PERCENT),
                COVERAGE_BAND_PERCENT,
                "percent",
            )
        )
    for quantity, percent in coverage(rng, trials, FOUR_POSITIONS).items():
        cases.append(
            _case(
                f"coverage of ± U, four positions (the larger of scatter and coordinates): "
                f"{quantity}",
                f"at least {NOMINAL_COVERAGE_PERCENT - COVERAGE_BAND_PERCENT:.1f} %",
                f"{percent:.1f} % of {trials} trials",
                max(0.0, NOMINAL_COVERAGE_PERCENT - percent),
                COVERAGE_BAND_PERCENT,
                "percent",
            )
        )
    return cases


def _text(name: str, expected: str, obtained: str) -> ValidationCase:
    return _case(name, expected, obtained, 0.0 if expected == obtained else 1.0, 0.0, "mismatch")


def judgement_cases(rng: np.random.Generator) -> list[ValidationCase]:
    """An outlier is flagged; each criterion gets its verdict, the worst decides."""
    made = plates.random_plates(rng, 1)
    read = _readings(rng, made, FOUR_POSITIONS, noise_mm=U_MM)[0].copy()
    read[2, 1] += (0.030, 0.0)
    flagged = reduce_fiducial_calibration(plates.coordinate_sets(read, FOUR_POSITIONS))
    usgs = FiducialLimits(
        midside_theta_arcsec=30.0, corner_theta_arcsec=30.0, centre_radial_um=25.0
    )
    worked = reduce_fiducial_calibration([CoordinateSet(WORKED_CHECK)], limits=usgs)
    off = plates.make_plates(
        deg_to_rad(10.0 / 3600.0),
        deg_to_rad(40.0 / 3600.0),
        [[0.0245, 0.0]],
        [[0.0, 0.0]],
        [[224.0, 224.0, 300.0, 300.0]],
        [[0.5, 0.5, 0.5, 0.5]],
    )
    guarded = reduce_fiducial_calibration(
        plates.coordinate_sets(off.marks_mm, (0,)),
        limits=usgs,
        decision_rule=DecisionRule.GUARD_BAND,
    )

    def verdicts(r: FiducialCalibrationResult) -> str:
        overall = "none" if r.verdict is None else r.verdict.value
        return ", ".join(f"{c.name} {c.verdict.value}" for c in r.criteria) + f"; overall {overall}"

    return [
        _text(
            "outlier: mark W misread by 30 µm across its line in the 180° position",
            "flagged: position 180°",
            "flagged: " + ", ".join(s.label for s in flagged.sets if s.flagged),
        ),
        _text(
            "worked check against 30″ and 25 µm (simple acceptance; no corners to judge)",
            "midside_theta pass, centre_offset_radial pass; overall pass",
            verdicts(worked),
        ),
        _text(
            "plate with ϑ 10″ and 40″, centre 24.5 µm off, guard band",
            "midside_theta pass, corner_theta fail, centre_offset_radial conditional_pass; "
            "overall fail",
            verdicts(guarded),
        ),
    ]


def run(seed: int = 20261215) -> list[ValidationCase]:
    """All fiducial calibration cases, reproducible from ``seed``."""
    rng = np.random.default_rng(seed)
    cases = worked_check()
    cases.append(method_c_case(rng, 200))
    cases += noise_free_cases(rng, 200)
    cases += coverage_cases(rng, 4000)
    cases += judgement_cases(rng)
    return cases
