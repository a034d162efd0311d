"""The figures' derivatives against finite differences, and the invariants of the plate."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from app.reductions.fiducial_calibration import comparator as correction
from app.reductions.fiducial_calibration import (
    distances_jacobian,
    distances_mm,
    intersection_jacobian,
    intersection_mm,
    pair_theta_rad,
    reduce_fiducial_calibration,
    theta_jacobian,
)
from app.validation import comparator_plates as plates

ARCSEC = math.pi / 648000.0
STEP_MM = 1e-6


def numeric_jacobian(f, xy: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Central differences of f by each of the 8 coordinates: shape f's + [4, 2]."""
    columns = []
    for j in range(4):
        for c in range(2):
            up, down = xy.copy(), xy.copy()
            up[j, c] += STEP_MM
            down[j, c] -= STEP_MM
            columns.append((np.asarray(f(up)) - np.asarray(f(down))) / (2 * STEP_MM))
    stacked = np.stack(columns, axis=-1)
    return stacked.reshape(*stacked.shape[:-1], 4, 2)


def random_pair(rng: np.random.Generator) -> np.ndarray:
    made = plates.random_plates(rng, 1)
    turn = rng.uniform(-math.pi, math.pi)
    read = plates.comparator_readings(made.marks_mm, turn)[0]
    offset = rng.uniform(-50, 50, 2)
    which = int(rng.integers(0, 2))
    return read[4 * which : 4 * which + 4] + offset


def test_jacobians_match_finite_differences() -> None:
    rng = np.random.default_rng(17)
    for _ in range(30):
        xy = random_pair(rng)
        np.testing.assert_allclose(
            theta_jacobian(xy), numeric_jacobian(pair_theta_rad, xy), rtol=1e-5, atol=1e-9
        )
        np.testing.assert_allclose(
            distances_jacobian(xy), numeric_jacobian(distances_mm, xy), rtol=1e-6, atol=1e-8
        )
        np.testing.assert_allclose(
            intersection_jacobian(xy), numeric_jacobian(intersection_mm, xy), rtol=1e-5, atol=1e-7
        )


def test_intersection_derivatives_add_up_to_a_translation() -> None:
    rng = np.random.default_rng(18)
    xy = np.stack([random_pair(rng) for _ in range(20)])
    np.testing.assert_allclose(
        intersection_jacobian(xy).sum(axis=-2), np.broadcast_to(np.eye(2), (20, 2, 2)), atol=1e-12
    )
    # ϑ and the distances do not move with a translation either.
    np.testing.assert_allclose(theta_jacobian(xy).sum(axis=-2), 0.0, atol=1e-15)
    np.testing.assert_allclose(distances_jacobian(xy).sum(axis=-2), 0.0, atol=1e-15)


def test_the_correction_undoes_the_modelled_comparator() -> None:
    rng = np.random.default_rng(19)
    points = rng.uniform(-160, 160, (50, 2))
    m, delta = 35.0, 25.0 * ARCSEC
    read = plates.comparator_readings(points, 0.0, m, delta)
    np.testing.assert_allclose(correction.correct_coordinates(read, m, delta), points, atol=1e-10)
    d_scale, d_squareness = correction.correction_derivatives(read, m, delta)
    h_m, h_d = 1e-3, 1e-5
    np.testing.assert_allclose(
        d_scale,
        (
            correction.correct_coordinates(read, m + h_m, delta)
            - correction.correct_coordinates(read, m - h_m, delta)
        )
        / (2 * h_m),
        rtol=1e-6,
        atol=1e-12,
    )
    np.testing.assert_allclose(
        d_squareness,
        (
            correction.correct_coordinates(read, m, delta + h_d)
            - correction.correct_coordinates(read, m, delta - h_d)
        )
        / (2 * h_d),
        rtol=1e-5,
        atol=1e-9,
    )


def test_an_uncorrected_square_cross_reads_plus_delta_in_position_zero() -> None:
    square = plates.make_plates(
        0.0, 0.0, [[0.0, 0.0]], [[0.0, 0.0]], [[224.0] * 2 + [300.0] * 2], [[0.5] * 4]
    )
    delta = 20.0 * ARCSEC
    at_zero = plates.comparator_readings(square.marks_mm, 0.0, 0.0, delta)[0]
    at_ninety = plates.comparator_readings(square.marks_mm, math.pi / 2, 0.0, delta)[0]
    assert float(pair_theta_rad(at_zero[:4])) / ARCSEC == np.float64(20.0).round(6) or math.isclose(
        float(pair_theta_rad(at_zero[:4])) / ARCSEC, 20.0, rel_tol=1e-6
    )
    assert math.isclose(float(pair_theta_rad(at_ninety[:4])) / ARCSEC, -20.0, rel_tol=1e-6)
    # The corner lines, at 45°, feel it only to second order (δ² = 0.002″): it turns both alike.
    assert abs(float(pair_theta_rad(at_zero[4:]))) / ARCSEC < 0.003


coordinate = st.floats(-500.0, 500.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    turn_deg=st.floats(-9.0, 9.0),
    shift=st.tuples(coordinate, coordinate),
)
def test_moving_the_whole_plate_changes_neither_theta_nor_distances(
    seed: int, turn_deg: float, shift: tuple[float, float]
) -> None:
    """Translation and rotation of the plate: ϑ and distances stay, the centre moves with it."""
    made = plates.random_plates(np.random.default_rng(seed), 1)
    marks = made.marks_mm[0]
    turn = math.radians(turn_deg)
    moved = plates.comparator_readings(marks, turn) + np.array(shift)
    here = reduce_fiducial_calibration(plates.coordinate_sets(marks[None], (0,)))
    there = reduce_fiducial_calibration(plates.coordinate_sets(moved[None], (0,)))
    assert here.midside is not None and there.midside is not None
    assert here.corner is not None and there.corner is not None
    assert abs(there.midside.theta_rad - here.midside.theta_rad) < 1e-12
    assert abs(there.corner.theta_rad - here.corner.theta_rad) < 1e-12
    for name, distance in here.distances_mm.items():
        assert abs(there.distances_mm[name] - distance) < 1e-9
    c, s = math.cos(turn), math.sin(turn)
    for mine, theirs in ((here.midside, there.midside), (here.corner, there.corner)):
        x, y = mine.centre_mm
        expected = (c * x - s * y + shift[0], s * x + c * y + shift[1])
        assert math.dist(theirs.centre_mm, expected) < 1e-9
