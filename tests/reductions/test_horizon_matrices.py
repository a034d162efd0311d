"""Matrices, dip and up vector against scipy and the independent forward model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from app.reductions import horizon

from .horizon_simulation import SimCamera, c_to_level, mount_axes, true_asp_angles

angles = st.floats(-179.0, 179.0)
small = st.floats(-80.0, 80.0)


def test_elementary_rotations_match_scipy() -> None:
    a = np.linspace(-3.0, 3.0, 13)
    for fn, axis in ((horizon.r1, "x"), (horizon.r2, "y"), (horizon.r3, "z")):
        # Passive R = transpose of scipy's active rotation about the same axis.
        expected = np.transpose(Rotation.from_euler(axis, a[:, None]).as_matrix(), (0, 2, 1))
        np.testing.assert_allclose(fn(a), expected, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 359.9), st.floats(-60.0, 60.0), angles)
def test_mount_matrix_matches_independent_composition(az: float, el: float, roll: float) -> None:
    m = horizon.mount_matrix(az, el, roll)
    np.testing.assert_allclose(m, mount_axes(SimCamera("c", 100.0, az, el, roll)), atol=1e-14)
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(m) == pytest.approx(1.0, abs=1e-14)
    a2, e2, r2 = horizon.mount_angles(m)
    assert (float(a2) - az + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-9)
    assert float(e2) == pytest.approx(el, abs=1e-9)
    assert float(r2) == pytest.approx(roll, abs=1e-9)


def test_mount_viewing_directions() -> None:
    expected = {0.0: [0, 1, 0], 90.0: [1, 0, 0], 180.0: [0, -1, 0], 270.0: [-1, 0, 0]}
    for az, direction in expected.items():
        np.testing.assert_allclose(horizon.mount_matrix(az, 0.0, 0.0)[2], direction, atol=1e-15)
    # Image x is to the left when looking along the axis; image y is up.
    forward = horizon.mount_matrix(90.0, 0.0, 0.0)
    np.testing.assert_allclose(forward[0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(forward[1], [0, 0, 1], atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 360.0), st.floats(-30.0, 30.0), st.floats(-30.0, 30.0))
def test_attitude_matrix_matches_scipy_aerospace(heading: float, pitch: float, roll: float) -> None:
    mbar = horizon.attitude_matrix(heading, pitch, roll)
    expected = c_to_level(np.array([heading]), np.array([pitch]), np.array([roll]))[0].T
    np.testing.assert_allclose(mbar, expected, atol=1e-14)
    # The third column, the vertical, does not depend on the heading.
    np.testing.assert_allclose(
        mbar[:, 2], horizon.vertical_from_roll_pitch(roll, pitch), atol=1e-14
    )
    r, p, tilt = horizon.roll_pitch_tilt(mbar[:, 2])
    assert float(r) == pytest.approx(roll, abs=1e-10)
    assert float(p) == pytest.approx(pitch, abs=1e-10)
    cos_tilt = np.cos(np.radians(roll)) * np.cos(np.radians(pitch))
    assert float(tilt) == pytest.approx(np.degrees(np.arccos(cos_tilt)), abs=1e-6)


@settings(max_examples=60, deadline=None)
@given(small, small, angles)
def test_asp_matrix_round_trip_and_scipy(omega: float, phi: float, kappa: float) -> None:
    mbar = horizon.asp_matrix(omega, phi, kappa)
    expected = Rotation.from_euler("XYZ", [omega, phi, kappa], degrees=True).as_matrix().T
    np.testing.assert_allclose(mbar, expected, atol=1e-14)
    o, p, k = horizon.asp_angles(mbar)
    assert (float(o), float(p), float(k)) == pytest.approx((omega, phi, kappa), abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 360.0), st.floats(-10.0, 10.0), st.floats(-10.0, 10.0))
def test_asp_from_vertical_needs_heading(heading: float, pitch: float, roll: float) -> None:
    rot = c_to_level(np.array([heading]), np.array([pitch]), np.array([roll]))
    truth = true_asp_angles(rot)[0]
    v = horizon.vertical_from_roll_pitch(roll, pitch)
    omega, phi, kappa = horizon.asp_omega_phi(v, heading_deg=heading)
    assert (float(omega), float(phi)) == pytest.approx((truth[0], truth[1]), abs=1e-9)
    assert (float(kappa) - truth[2] + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-9)
    omega_k, phi_k, _ = horizon.asp_omega_phi(v, kappa_deg=truth[2])
    assert (float(omega_k), float(phi_k)) == pytest.approx((truth[0], truth[1]), abs=1e-9)
    with pytest.raises(ValueError, match="heading"):
        horizon.asp_omega_phi(v)


def test_dip() -> None:
    assert float(horizon.dip_arcsec(10_000.0)) == pytest.approx(5882.0, abs=1e-9)
    assert float(horizon.dip_arcsec(3048.0, unit="m")) == pytest.approx(5882.0, abs=1e-9)
    per_100_ft = float(horizon.dip_arcsec(10_050.0) - horizon.dip_arcsec(9_950.0))
    assert per_100_ft == pytest.approx(5882.0 / (2 * 10_000) * 100, rel=1e-4)  # ≈ 29″
    assert np.isnan(horizon.dip_arcsec(np.nan))
    with pytest.raises(ValueError):
        horizon.dip_arcsec(-1.0)


@settings(max_examples=100, deadline=None)
@given(
    st.floats(-45.0, -1.0),
    st.floats(1.0, 45.0),
    st.floats(-5.0, 5.0),
    st.floats(-5.0, 5.0),
    st.floats(0.0, 2.0),
)
def test_up_vector_solves_the_cone(x1: float, x2: float, y1: float, y2: float, dip: float) -> None:
    f = 100.0
    u = horizon.up_vector_two_point([x1, y1], [x2, y2], f, dip * 3600.0)
    assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-14)
    assert u[1] > 0.0
    for x, y in ((x1, y1), (x2, y2)):
        d = np.array([x, y, f]) / np.linalg.norm([x, y, f])
        assert float(u @ d) == pytest.approx(-np.sin(np.radians(dip)), abs=1e-14)
    omega, kappa = horizon.elevation_roll_from_up(u)
    assert float(omega) == pytest.approx(np.degrees(np.arcsin(u[2])), abs=1e-9)
    assert float(kappa) == pytest.approx(np.degrees(np.arctan2(u[0], u[1])), abs=1e-9)
    # The flat-line formula is symmetric in the two points.
    a = horizon.paper_elevation_roll([x1, y1], [x2, y2], f, dip * 3600.0)
    b = horizon.paper_elevation_roll([x2, y2], [x1, y1], f, dip * 3600.0)
    assert np.allclose(a, b)
