"""The reduction against forward simulations of the plates (tests/reductions/plate_simulation)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.reductions import fiducial
from app.reductions.fiducial import (
    FiducialInput,
    Method,
    comparator_theta_rad,
    master_theta_rad,
    reduce_fiducial,
    superposition_theta_rad,
)
from app.validation import fiducial_cases
from tests.reductions import plate_simulation as sim

ARCSEC = sim.ARCSEC


def random_plate(rng: np.random.Generator, **fixed: float) -> sim.Plate:
    s = rng.uniform(150.0, 230.0)
    difference = fixed.get("difference", rng.uniform(-1.0, 1.0))
    return sim.Plate(
        theta_rad=fixed.get("theta", rng.uniform(-120.0, 120.0) * ARCSEC),
        s_ac_mm=s + difference / 2.0,
        s_bd_mm=s - difference / 2.0,
        n_fraction=rng.uniform(0.45, 0.55),
        w_fraction=rng.uniform(0.45, 0.55),
        origin_mm=(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)),
        frame_rad=fixed.get("frame", 0.0),
    )


def session(
    plate: sim.Plate, readings: dict[str, tuple[float, ...]], *, diagonals: bool = True
) -> FiducialInput:
    sets = tuple(sim.as_reading_set(orientation, q) for orientation, q in readings.items())
    if diagonals:
        return FiducialInput(
            Method.SUPERPOSITION, sets=sets, s_ac_mm=plate.s_ac_mm, s_bd_mm=plate.s_bd_mm
        )
    return FiducialInput(Method.SUPERPOSITION, sets=sets, s_mm=plate.s_ac_mm)


def test_shipped_model_matches_the_scalar_one() -> None:
    rng = np.random.default_rng(7)
    for _ in range(200):
        plate = random_plate(rng, frame=rng.uniform(-0.01, 0.01))
        marks = fiducial_cases.negative_marks(
            plate.theta_rad,
            plate.s_ac_mm,
            plate.s_bd_mm,
            n_fraction=plate.n_fraction,
            w_fraction=plate.w_fraction,
            origin_mm=plate.origin_mm,
            frame_rad=plate.frame_rad,
        )
        np.testing.assert_allclose(marks, np.array(sim.comparator_coordinates(plate)), atol=1e-12)
        orientation = str(rng.choice(list(sim.ORDER)))
        offset, centre = rng.uniform(-0.02, 0.02), tuple(rng.uniform(-30, 30, 2))
        shift = tuple(rng.uniform(-0.5, 0.5, 2))
        np.testing.assert_allclose(
            fiducial_cases.superposition_readings(
                marks, sim.QUARTER_TURNS[orientation], offset, centre, shift
            ),
            sim.superposition_readings(plate, orientation, offset, centre, shift),
            atol=1e-12,
        )
        deviation, rotation = rng.uniform(-5e-5, 5e-5), rng.uniform(-0.005, 0.005)
        np.testing.assert_allclose(
            fiducial_cases.master_readings(marks, deviation, rotation, centre),
            sim.master_readings(plate, deviation, rotation, centre),
            atol=1e-12,
        )


def simulated_errors(
    count: int, *, control: bool, tangential: bool = False, seed: int = 11
) -> tuple[np.ndarray, np.ndarray]:
    """Errors of the diagonal-corrected reduction (rad) and their second-order bound."""
    rng = np.random.default_rng(seed)
    errors, bounds = [], []
    for _ in range(count):
        plate = random_plate(rng)
        orientation = str(rng.choice(["N", "S"] if control else ["W", "E"]))
        offset = math.radians(rng.uniform(-1.0, 1.0))
        q = sim.superposition_readings(
            plate,
            orientation,
            offset,
            (rng.uniform(-30, 30), rng.uniform(-30, 30)),
            (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)),
            tangential=tangential,
        )
        theta, _ = superposition_theta_rad(q, plate.s_ac_mm, plate.s_bd_mm, control=control)
        errors.append(float(theta) - (0.0 if control else plate.theta_rad))
        # Left over: |ϑ|·ε²/4 in the stage frame; read along each tangent |ϑ|·ε²/2 and
        # |ϑ|·(Δ/Σ)²; and 2·sin(ϑ/2) against ϑ.
        size = abs(plate.theta_rad)
        if tangential:
            ratio = (plate.s_ac_mm - plate.s_bd_mm) / (plate.s_ac_mm + plate.s_bd_mm)
            bound = size * (offset**2 / 2.0 + ratio**2)
        else:
            bound = size * offset**2 / 4.0
        bounds.append(bound * 1.01 + size**3 / 6.0 + 1e-13)
    return np.array(errors), np.array(bounds)


def test_superposition_recovers_theta_on_2000_plates() -> None:
    errors, bounds = simulated_errors(2000, control=False)
    worst_arcsec = float(np.abs(errors).max()) / ARCSEC
    # Measured: 0.0090″ worst for |ϑ| ≤ 2′, offsets to 1°, diagonals differing by ≤ 1 mm.
    assert worst_arcsec < 0.0092
    assert np.all(np.abs(errors) <= bounds)


def test_control_sets_give_zero_on_2000_plates() -> None:
    errors, bounds = simulated_errors(2000, control=True, seed=12)
    assert float(np.abs(errors).max()) / ARCSEC < 0.0092
    assert np.all(np.abs(errors) <= bounds)


def test_readings_along_each_tangent_also_reduce() -> None:
    errors, bounds = simulated_errors(500, control=False, tangential=True, seed=13)
    assert float(np.abs(errors).max()) / ARCSEC < 0.019
    assert np.all(np.abs(errors) <= bounds)


def test_correction_for_unequal_diagonals() -> None:
    # Δ = 0.25 mm, ε = 20′: eq. 17 is off by Δ·ε/(2s) = 0.66″ (the specification's 1.3″ is
    # Δ·ε/s, twice that); with the diagonals the error vanishes, and a control set needs the
    # opposite sign of the correction term.
    plate = sim.Plate(0.0, 226.125, 225.875)
    offset = math.radians(20.0 / 60.0)
    for orientation, sign in (("E", 1.0), ("W", 1.0), ("N", -1.0), ("S", -1.0)):
        q = sim.superposition_readings(plate, orientation, offset)
        plain, _ = superposition_theta_rad(q, 226.0, 226.0)
        assert float(plain) / ARCSEC == pytest.approx(
            sign * 0.25 * offset / 452.0 / ARCSEC, rel=1e-3
        )
        assert abs(float(plain)) / ARCSEC == pytest.approx(0.664, abs=0.001)
        corrected, epsilon = superposition_theta_rad(
            q, plate.s_ac_mm, plate.s_bd_mm, control=orientation in "NS"
        )
        assert abs(float(corrected)) / ARCSEC < 1e-9
        assert float(epsilon) == pytest.approx(offset, rel=1e-3)
        wrong, _ = superposition_theta_rad(
            q, plate.s_ac_mm, plate.s_bd_mm, control=orientation not in "NS"
        )
        assert abs(float(wrong)) / ARCSEC == pytest.approx(2 * 0.664, abs=0.002)


def test_whole_sessions_through_reduce_fiducial() -> None:
    rng = np.random.default_rng(21)
    worst = 0.0
    for _ in range(200):
        plate = random_plate(rng)
        readings = {
            o: sim.superposition_readings(
                plate, o, math.radians(rng.uniform(0.05, 0.5)), (rng.uniform(-9, 9), 3.0)
            )
            for o in ("N", "W", "E")
        }
        result = reduce_fiducial(session(plate, readings))
        assert result.diagonal_correction_applied
        assert len(result.sets) == 2 and len(result.controls) == 1
        worst = max(
            worst, abs(result.theta_rad - plate.theta_rad), abs(result.controls[0].theta_rad)
        )
    assert worst / ARCSEC < 0.002


@settings(max_examples=60, deadline=None)
@given(sim.plates(), st.sampled_from(["W", "E", "N", "S"]), sim.offsets_rad, sim.points, sim.shifts)
def test_translation_and_centre_do_not_matter(
    plate: sim.Plate,
    orientation: str,
    offset: float,
    centre: sim.Point,
    shift: sim.Point,
) -> None:
    here = sim.superposition_readings(plate, orientation, offset, centre, shift)
    there = sim.superposition_readings(plate, orientation, offset)
    control = orientation in "NS"
    a, _ = superposition_theta_rad(here, plate.s_ac_mm, plate.s_bd_mm, control=control)
    b, _ = superposition_theta_rad(there, plate.s_ac_mm, plate.s_bd_mm, control=control)
    assert abs(float(a - b)) / ARCSEC < 1e-7


@settings(max_examples=60, deadline=None)
@given(sim.plates(), sim.offsets_rad, sim.points, sim.shifts)
def test_orientation_w_and_e_agree(
    plate: sim.Plate, offset: float, centre: sim.Point, shift: sim.Point
) -> None:
    w = sim.superposition_readings(plate, "W", offset, centre, shift)
    e = sim.superposition_readings(plate, "E", offset, centre, shift)
    theta_w, eps_w = superposition_theta_rad(w, plate.s_ac_mm, plate.s_bd_mm)
    theta_e, eps_e = superposition_theta_rad(e, plate.s_ac_mm, plate.s_bd_mm)
    assert abs(float(theta_w - theta_e)) / ARCSEC < 1e-7
    assert float(eps_w) == pytest.approx(float(eps_e), abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(sim.plates(), st.sampled_from(["N", "S"]), sim.offsets_rad, sim.points, sim.shifts)
def test_control_sets_give_zero(
    plate: sim.Plate, orientation: str, offset: float, centre: sim.Point, shift: sim.Point
) -> None:
    q = sim.superposition_readings(plate, orientation, offset, centre, shift)
    theta, _ = superposition_theta_rad(q, plate.s_ac_mm, plate.s_bd_mm, control=True)
    assert abs(float(theta)) <= abs(plate.theta_rad) * offset**2 / 4 * 1.01 + 1e-12
    equal = sim.Plate(plate.theta_rad, plate.s_ac_mm, plate.s_ac_mm, 0.5, 0.5)
    q = sim.superposition_readings(equal, orientation, offset, centre, shift)
    # Eq. 17 itself, with equal diagonals.
    assert (
        abs(float(fiducial.signed_sum(q)) / (2 * equal.s_ac_mm))
        < 1e-7 * ARCSEC + abs(plate.theta_rad) * offset**2 / 4 * 1.01
    )


@settings(max_examples=60, deadline=None)
@given(sim.plates(max_difference_mm=0.0), st.floats(-10.0, 10.0), st.floats(-0.3, 0.3), sim.shifts)
def test_master_deviation_sign(
    plate: sim.Plate, deviation_arcsec: float, rotation_deg: float, centre: sim.Point
) -> None:
    deviation = deviation_arcsec * ARCSEC
    for kind in ("lines", "marks"):
        # A master of point marks must carry them at the camera's radius (s/2).
        q = sim.master_readings(
            plate,
            deviation,
            math.radians(rotation_deg),
            centre,
            kind=kind,
            radius_mm=plate.s_ac_mm / 2,
        )
        theta = master_theta_rad(q, plate.s_ac_mm, deviation)
        # Second order: the master's rotation ε scales its deviation by 1 + ε² (lines) or
        # cos ε (marks); and the readings see 2·sin(ϑ/2), not ϑ.
        rotation = math.radians(rotation_deg)
        size = abs(plate.theta_rad)
        bound = (abs(deviation) + size) * rotation**2 * 1.05 + size**3 / 6 + 1e-13
        assert abs(float(theta) - plate.theta_rad) <= bound
        flipped = master_theta_rad(q, plate.s_ac_mm, -deviation)
        assert abs(float(flipped) - plate.theta_rad + 2 * deviation) <= bound


def test_master_with_unequal_diagonals_shifts_as_the_warning_says() -> None:
    plate = sim.Plate(30.0 * ARCSEC, 226.6, 225.4)
    rotation = math.radians(10.0 / 60.0)
    q = sim.master_readings(plate, 0.0, rotation, kind="lines")
    s = (plate.s_ac_mm + plate.s_bd_mm) / 2
    error = float(master_theta_rad(q, s)) - plate.theta_rad
    assert error == pytest.approx(-1.2 * rotation / s, rel=0.01)
    marks = sim.master_readings(plate, 0.0, rotation, kind="marks")
    assert abs(float(master_theta_rad(marks, s)) - plate.theta_rad) / ARCSEC < 1e-3
    result = reduce_fiducial(
        FiducialInput(
            Method.RIGHT_ANGLE_MASTER,
            sets=(sim.as_reading_set("E", q),),
            s_ac_mm=226.6,
            s_bd_mm=225.4,
        )
    )
    (warning,) = [w for w in result.warnings if w.code == "unequal_diagonals_uncorrected"]
    assert f"{abs(error) / ARCSEC:.1f}″" in warning.message


def test_misaligned_stage_with_unequal_diagonals() -> None:
    # Reading directions turned by η from the fiducial axes: error ≈ (s_ac − s_bd)·η/s.
    eta = math.radians(0.5)
    plate = sim.Plate(20.0 * ARCSEC, 226.25, 225.75, frame_rad=eta)
    q = sim.superposition_readings(plate, "E", math.radians(0.2))
    theta, _ = superposition_theta_rad(q, plate.s_ac_mm, plate.s_bd_mm)
    assert float(theta) - plate.theta_rad == pytest.approx(0.5 * eta / 226.0, rel=0.02)
    result = reduce_fiducial(
        FiducialInput(
            Method.SUPERPOSITION,
            sets=(sim.as_reading_set("E", q),),
            s_ac_mm=plate.s_ac_mm,
            s_bd_mm=plate.s_bd_mm,
            alignment_u_arcmin=30.0,
        )
    )
    line = next(c for c in result.budget if c.name.startswith("alignment"))
    assert line.standard_uncertainty_arcsec == pytest.approx(0.5 * eta / 226.0 / ARCSEC, rel=1e-9)


@settings(max_examples=100, deadline=None)
@given(
    sim.plates(max_theta_arcsec=3600.0),
    st.floats(-math.pi, math.pi),
    st.floats(-100.0, 100.0),
    st.floats(-100.0, 100.0),
)
def test_comparator_is_exact(plate: sim.Plate, turn: float, dx: float, dy: float) -> None:
    moved = sim.Plate(
        plate.theta_rad,
        plate.s_ac_mm,
        plate.s_bd_mm,
        plate.n_fraction,
        plate.w_fraction,
        (dx, dy),
        turn,
    )
    theta, s_ac, s_bd = comparator_theta_rad(np.array(sim.comparator_coordinates(moved)))
    assert abs(float(theta) - plate.theta_rad) / ARCSEC < 1e-6
    assert float(s_ac) == pytest.approx(plate.s_ac_mm, rel=1e-12)
    assert float(s_bd) == pytest.approx(plate.s_bd_mm, rel=1e-12)


def test_cores_broadcast() -> None:
    q = np.zeros((3, 5, 4))
    theta, epsilon = superposition_theta_rad(q, 226.0, np.full(5, 225.0))
    assert theta.shape == epsilon.shape == (3, 5)
    assert master_theta_rad(q, 226.0).shape == (3, 5)
    xy = np.broadcast_to(np.array([[1.0, 0], [0, 1], [-1, 0], [0, -1]]), (2, 3, 4, 2))
    theta, s_ac, _ = comparator_theta_rad(xy)
    assert theta.shape == s_ac.shape == (2, 3) and np.allclose(theta, 0.0)
    controls = superposition_theta_rad(np.ones((2, 4)), 226.5, 225.5, control=[True, False])[0]
    assert controls[0] == -controls[1]
