"""The fiducial calibration against plates made from a known truth (forward simulation).

The plates come from app/validation/comparator_plates.py, which is first held to a
scalar construction written here. Noise-free plates must come back within 0.01″ and
0.1 µm (they come back to about 10⁻¹⁰); with noise the stated U must cover the truth
about 95 % of the time. Seeds are fixed, so the bands are checks, not flaky statistics.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.reductions.fiducial_calibration import (
    ComparatorCalibration,
    Pair,
    reduce_batch,
    reduce_fiducial_calibration,
)
from app.validation import comparator_plates as plates
from app.validation import fiducial_calibration_cases as cases
from app.validation import report

ARCSEC = math.pi / 648000.0
POSITIONS = (0, 90, 180, 270)
BOTH = (Pair.MIDSIDE, Pair.CORNER)


def scalar_intersection(p0, p1, p2, p3):  # type: ignore[no-untyped-def]
    """Cramer's rule on P0 + t(P2 − P0) = P1 + r(P3 − P1)."""
    a = (p2[0] - p0[0], p2[1] - p0[1])
    b = (p3[0] - p1[0], p3[1] - p1[1])
    w = (p1[0] - p0[0], p1[1] - p0[1])
    t = (w[0] * b[1] - w[1] * b[0]) / (a[0] * b[1] - a[1] * b[0])
    return (p0[0] + t * a[0], p0[1] + t * a[1])


def test_the_plate_model_has_the_truth_it_was_made_with() -> None:
    made = plates.random_plates(np.random.default_rng(41), 50)
    for i in range(50):
        marks = {m: tuple(made.marks_mm[i, j]) for j, m in enumerate(plates.MARK_ORDER)}
        for pair, names, theta, centre, lengths in (
            (
                "midside",
                ("N", "W", "S", "E"),
                made.midside_theta_rad[i],
                made.midside_centre_mm[i],
                made.distances_mm[i, :2],
            ),
            (
                "corner",
                ("NW", "SW", "SE", "NE"),
                made.corner_theta_rad[i],
                made.corner_centre_mm[i],
                made.distances_mm[i, 2:],
            ),
        ):
            p0, p1, p2, p3 = (marks[n] for n in names)
            angle_u = math.atan2(p0[1] - p2[1], p0[0] - p2[0])
            angle_v = math.atan2(p1[1] - p3[1], p1[0] - p3[0])
            first_quadrant = math.remainder(angle_v - angle_u, 2 * math.pi)
            assert first_quadrant == pytest.approx(math.pi / 2 - theta, abs=1e-14), pair
            assert math.dist(p0, p2) == pytest.approx(lengths[0], abs=1e-12)
            assert math.dist(p1, p3) == pytest.approx(lengths[1], abs=1e-12)
            assert math.dist(scalar_intersection(p0, p1, p2, p3), tuple(centre)) < 1e-12


def test_the_comparator_model_reads_along_its_own_axes() -> None:
    """A point P is read as (x', y') with (1 + m)·P = x'·e_x + y'·e_y, e_y at 90° + δ."""
    rng = np.random.default_rng(42)
    m, delta, turn = 40.0, 30.0 * ARCSEC, math.radians(90.3)
    points = rng.uniform(-150, 150, (20, 2))
    read = plates.comparator_readings(points, turn, m, delta)
    e_x, e_y = np.array([1.0, 0.0]), np.array([-math.sin(delta), math.cos(delta)])
    for point, (x, y) in zip(points, read, strict=True):
        turned = np.array(
            [
                math.cos(turn) * point[0] - math.sin(turn) * point[1],
                math.sin(turn) * point[0] + math.cos(turn) * point[1],
            ]
        )
        np.testing.assert_allclose((1 + m * 1e-6) * turned, x * e_x + y * e_y, atol=1e-10)


def test_noise_free_plates_come_back_whatever_the_positions_and_the_comparator() -> None:
    rng = np.random.default_rng(43)
    made = plates.random_plates(rng, 60)
    worst_theta, worst_length = 0.0, 0.0
    for i in range(60):
        positions = (0, 90, 180, 270)[: int(rng.integers(1, 5))]
        by_hand = rng.uniform(-0.5, 0.5, len(positions)) * (np.array(positions) != 0)
        m, d = rng.uniform(-50, 50), rng.uniform(-20, 20)
        read = plates.comparator_readings(
            np.broadcast_to(made.marks_mm[i], (len(positions), 8, 2)),
            np.radians(np.array(positions) + by_hand),
            m,
            d * ARCSEC,
        )
        marks = (plates.MIDSIDE, plates.CORNERS, plates.MARK_ORDER)[i % 3]
        p = tuple(rng.uniform(-0.01, 0.01, 2))
        r = reduce_fiducial_calibration(
            plates.coordinate_sets(read, positions, marks),
            principal_point_mm=p,
            comparator=plates.comparator(m, d),
        )
        truth = {
            Pair.MIDSIDE: (
                made.midside_theta_rad[i],
                made.midside_centre_mm[i],
                made.distances_mm[i, :2],
            ),
            Pair.CORNER: (
                made.corner_theta_rad[i],
                made.corner_centre_mm[i],
                made.distances_mm[i, 2:],
            ),
        }
        for result in (r.midside, r.corner):
            if result is None:
                continue
            theta, centre, lengths = truth[result.pair]
            worst_theta = max(worst_theta, abs(result.theta_rad - theta) / ARCSEC)
            worst_length = max(
                worst_length,
                math.dist(result.centre_mm, centre) * 1000,
                *(
                    abs(d.distance_mm - s) * 1000
                    for d, s in zip(result.distances, lengths, strict=True)
                ),
            )
        main = Pair.MIDSIDE if r.midside is not None else Pair.CORNER
        offset = (truth[main][1] - np.array(p)) * 1000
        worst_length = max(worst_length, math.dist(r.centre_offset_um, offset))
        for mark in r.marks:
            j = plates.MARK_ORDER.index(mark.name)
            worst_length = max(
                worst_length, math.dist((mark.x_mm, mark.y_mm), made.marks_mm[i, j]) * 1000
            )
    # Measured: about 1e-10″ and 1e-10 µm; the brief asks 0.01″ and 0.1 µm.
    assert worst_theta < 1e-8
    assert worst_length < 1e-6


def test_centres_are_turned_back_before_they_are_averaged() -> None:
    """A centre 6 µm towards N reads 6 µm towards −x at 180°: averaging as read gives 0."""
    made = plates.make_plates(
        0.0, 0.0, [[0.006, 0.0]], [[0.006, 0.0]], [[224.0, 224.0, 300.0, 300.0]], [[0.5] * 4]
    )
    read = plates.comparator_readings(
        np.broadcast_to(made.marks_mm[0], (2, 8, 2)), np.radians([0.0, 180.0])
    )
    r = reduce_fiducial_calibration(plates.coordinate_sets(read, (0, 180)))
    as_read = [s.fiducial_centre_mm for s in r.sets]
    assert as_read[0] == pytest.approx((0.006, 0.0), abs=1e-12)
    assert as_read[1] == pytest.approx((0.006, 0.0), abs=1e-12)
    assert r.centre_offset_um == pytest.approx((6.0, 0.0), abs=1e-9)
    naive = (read[0, :4] + read[1, :4]).mean(axis=0) / 2
    assert np.hypot(*naive) < 1e-9


def test_squareness_enters_the_budget_one_to_one_in_one_position_and_cancels_in_two() -> None:
    made = plates.random_plates(np.random.default_rng(44), 1)
    calibration = ComparatorCalibration(squareness_arcsec=10.0, squareness_u_arcsec=3.0)
    one = reduce_fiducial_calibration(
        plates.coordinate_sets(plates.comparator_readings(made.marks_mm, 0.0), (0,)),
        comparator=calibration,
    )
    two_read = plates.comparator_readings(
        np.broadcast_to(made.marks_mm[0], (2, 8, 2)), np.radians([0.0, 90.0])
    )
    two = reduce_fiducial_calibration(
        plates.coordinate_sets(two_read, (0, 90)), comparator=calibration
    )
    assert one.midside is not None and two.midside is not None
    line = {c.name: c for c in one.midside.budget}["squareness of the comparator"]
    assert line.standard_uncertainty_arcsec == pytest.approx(3.0, rel=1e-3)
    line = {c.name: c for c in two.midside.budget}["squareness of the comparator"]
    assert line.standard_uncertainty_arcsec < 1e-3


def test_batch_and_public_call_agree_to_rounding() -> None:
    rng = np.random.default_rng(45)
    made = plates.random_plates(rng, 10)
    turn = np.radians(np.array(POSITIONS) + rng.uniform(-0.5, 0.5, (10, 4)))
    read = plates.comparator_readings(
        np.broadcast_to(made.marks_mm[:, None], (10, 4, 8, 2)), turn, 20.0, 5e-5
    )
    read = read + rng.normal(0, 0.001, read.shape)
    calibration = plates.comparator(20.0, 10.0, u_ppm=3.0, u_arcsec=2.0)
    p = np.array([0.001, -0.002])
    batch = reduce_batch(
        read,
        POSITIONS,
        BOTH,
        principal_point_mm=p,
        principal_point_u_mm=0.0005,
        comparator=calibration,
    )
    for i in range(10):
        r = reduce_fiducial_calibration(
            plates.coordinate_sets(read[i], POSITIONS),
            principal_point_mm=(float(p[0]), float(p[1])),
            principal_point_u_mm=0.0005,
            comparator=calibration,
        )
        assert r.midside is not None and r.corner is not None
        assert r.midside.theta_rad == batch.theta_rad[Pair.MIDSIDE][i]
        assert r.corner.theta_rad == batch.theta_rad[Pair.CORNER][i]
        same = pytest.approx
        assert 2 * r.corner.standard_uncertainty_rad == same(
            batch.theta_expanded_rad[Pair.CORNER][i], rel=1e-14
        )
        assert r.centre_offset.radial_expanded_u_um == same(
            1000 * batch.radial_expanded_mm[i], rel=1e-14
        )
        assert r.centre_offset_um == same(tuple(1000 * batch.offset_mm[i]), rel=1e-14)
        assert r.centre_offset.expanded_u_um == same(
            tuple(1000 * batch.offset_expanded_mm[i]), rel=1e-14
        )
        assert [d.expanded_uncertainty_mm for d in r.corner.distances] == same(
            list(batch.distances_expanded_mm[Pair.CORNER][i]), rel=1e-14
        )
        assert r.midside.centre_mm == same(tuple(batch.centre_mm[Pair.MIDSIDE][i]), rel=1e-14)


@pytest.mark.parametrize(
    ("positions", "low", "high"), [((0,), 94.0, 96.9), (POSITIONS, 94.0, 99.5)]
)
def test_stated_uncertainties_cover_the_truth(
    positions: tuple[int, ...], low: float, high: float
) -> None:
    """4000 noisy sessions: 1 µm per coordinate, comparator and principal point drawn from their u.

    Expected 95.45 % for one position (binomial σ 0.33 % over 4000 trials); more for
    several, where the larger of scatter and coordinate component errs on the safe side.
    """
    percents = cases.coverage(np.random.default_rng(46), 4000, positions)
    for quantity, percent in percents.items():
        assert low <= percent <= high, (quantity, percent)


def test_a_misread_mark_flags_its_set_only() -> None:
    rng = np.random.default_rng(47)
    made = plates.random_plates(rng, 1)
    read = plates.comparator_readings(
        np.broadcast_to(made.marks_mm[0], (4, 8, 2)), np.radians(POSITIONS)
    )
    read = read + rng.normal(0, 0.001, read.shape)
    read[1, 0] += (0.03, 0.0)
    r = reduce_fiducial_calibration(plates.coordinate_sets(read, POSITIONS))
    assert [s.flagged for s in r.sets] == [False, True, False, False]
    assert [w.code for w in r.warnings].count("set_outlier") == 1


def test_the_validation_suite_passes_and_is_reported() -> None:
    assert cases.run in report.SUITES
    validated = report.run_validation([cases.run])
    assert [c.name for c in validated.cases if not c.passed] == []
    assert {c.suite for c in validated.cases} == {"fiducial_calibration"}
    assert "fiducial_calibration" not in validated.unvalidated_algorithms
    text = report.format_report(validated)
    assert "### fiducial_calibration (fiducial-calibration-1.0.0)" in text
    assert "worked check (fiducial-calibration.md): ϑ of the midside pair" in text
    assert [c.error for c in cases.run()] == [c.error for c in validated.cases]
