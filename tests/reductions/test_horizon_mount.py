"""Mount calibration (Wahba / Kabsch) recovers simulated mounts and refuses degenerate input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.reductions import horizon

from .horizon_simulation import SimCamera, c_to_level, dip_rad, horizon_y, mount_axes

ARCSEC = 3600.0


def stand_verticals(rng: np.random.Generator, k: int, tilt_deg: float) -> np.ndarray:
    pitch = rng.uniform(-tilt_deg, tilt_deg, k)
    roll = rng.uniform(-tilt_deg, tilt_deg, k)
    rot = c_to_level(np.zeros(k), pitch, roll)
    return np.asarray(rot[:, 2, :])  # rows of Lᵀ: e_Z in C


def angle_errors_arcsec(fit: horizon.MountCalibration, truth: SimCamera) -> np.ndarray:
    d_az = (fit.azimuth_deg - truth.azimuth_deg + 180.0) % 360.0 - 180.0
    return (
        np.abs([d_az, fit.elevation_deg - truth.elevation_deg, fit.roll_deg - truth.roll_deg])
        * ARCSEC
    )


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 359.0), st.floats(-20.0, 20.0), st.floats(-20.0, 20.0), st.integers(2, 10))
def test_recovers_mount_exactly(az: float, el: float, roll: float, k: int) -> None:
    truth = SimCamera("c", 100.0, az, el, roll)
    v = stand_verticals(np.random.default_rng(k), k, 8.0)
    u = v @ mount_axes(truth).T
    fit = horizon.calibrate_mount(u, v)
    assert np.max(angle_errors_arcsec(fit, truth)) < 1e-6
    assert fit.rms_arcsec < 1e-6
    np.testing.assert_allclose(fit.matrix, horizon.mount_matrix(az, el, roll), atol=1e-12)


def test_recovers_mount_from_noisy_horizon_images() -> None:
    """u measured from noisy film points; errors within 5 stated standard uncertainties."""
    rng = np.random.default_rng(2026)
    f = 100.0
    for _ in range(20):
        truth = SimCamera("c", f, rng.uniform(0, 360), rng.uniform(-3, 3), rng.uniform(-3, 3))
        k = 16
        v = stand_verticals(rng, k, 10.0)
        u_true = v @ mount_axes(truth).T
        dip = dip_rad(np.full(k, 10_000.0))
        x = np.column_stack([np.full(k, -30.0), np.full(k, 30.0)])
        y = horizon_y(x, u_true[:, None, :], f, dip[:, None])
        x = x + rng.normal(0, 0.002, x.shape)
        y = y + rng.normal(0, 0.002, y.shape)
        u = horizon.up_vector_two_point(
            np.column_stack([x[:, 0], y[:, 0]]),
            np.column_stack([x[:, 1], y[:, 1]]),
            f,
            np.degrees(dip) * ARCSEC,
        )
        fit = horizon.calibrate_mount(u, v)
        sigma = np.array([fit.azimuth_u_arcsec, fit.elevation_u_arcsec, fit.roll_u_arcsec])
        errors = angle_errors_arcsec(fit, truth)
        assert np.all(errors < 5.0 * sigma), (errors, sigma)
        assert np.all(errors < 30.0)
        assert 3.0 < fit.rms_arcsec < 20.0


def test_calibration_from_a_reduction() -> None:
    """The per-camera up vectors of a reduction feed the calibration directly."""
    rng = np.random.default_rng(8)
    truth = SimCamera("side", 120.0, 3.0, 1.5, -0.8)
    k = 10
    pitch = rng.uniform(-6, 6, k)
    roll = rng.uniform(-6, 6, k)
    v = c_to_level(np.zeros(k), pitch, roll)[:, 2, :]
    u = v @ mount_axes(truth).T
    height = np.full(k, 12_000.0)
    x = np.column_stack([np.full(k, -40.0), np.zeros(k), np.full(k, 35.0)])
    y = horizon_y(x, u[:, None, :], truth.focal_length_mm, dip_rad(height)[:, None])
    batch = horizon.ExposureBatch(
        ids=tuple(str(i) for i in range(k)),
        altitude_m=height * 0.3048,
        heading_deg=np.full(k, np.nan),
        asp_kappa_deg=np.full(k, np.nan),
        points_mm={"side": np.stack([x, y], axis=-1)},
    )
    provisional = horizon.HorizonCamera("side", truth.focal_length_mm, 0.0, 0.0, 0.0)
    result = horizon.reduce_batch([provisional], batch)
    fit = horizon.calibrate_mount(result.per_camera["side"].up, v)
    assert np.max(angle_errors_arcsec(fit, truth)) < 1e-5


@pytest.mark.parametrize(
    ("u", "v", "field", "match"),
    [
        ([[0, 1, 0]], [[0, 0, 1]], "vertical_in_mapping_c", "at least 2"),
        ([[0, 1, 0], [0, 1, 0]], [[0, 0, 1], [0, 0, 1]], "vertical_in_mapping_c", "parallel"),
        (
            [[0, 1, 0], [0, 0.99999999, 0.0001]],
            [[0, 0, 1], [0, 0.0001, 0.99999999]],
            "vertical_in_mapping_c",
            "parallel",
        ),
        ([[0, 1, 0], [1, 0, 0]], [[0, 0, 1]], "vertical_in_mapping_c", "rows"),
        ([[0, 1, 0], [np.nan, 0, 0]], [[0, 0, 1], [0, 1, 0]], "up_in_camera_h[1]", "finite"),
        ([[0, 1, 0], [0, 0, 0]], [[0, 0, 1], [0, 1, 0]], "up_in_camera_h[1]", "zero"),
        ([[0, 1], [1, 0]], [[0, 0, 1], [0, 1, 0]], "up_in_camera_h", "shape"),
    ],
)
def test_refuses_degenerate_input(
    u: list[list[float]], v: list[list[float]], field: str, match: str
) -> None:
    with pytest.raises(horizon.HorizonInputError, match=match) as caught:
        horizon.calibrate_mount(np.array(u, dtype=float), np.array(v, dtype=float))
    assert caught.value.field == field


def test_two_pairs_warn() -> None:
    v = np.array([[0.0, 0.0, 1.0], [np.sin(0.05), 0.0, np.cos(0.05)]])
    m = horizon.mount_matrix(90.0, 1.0, 0.5)
    fit = horizon.calibrate_mount(v @ m.T, v)
    assert any("two pairs" in w for w in fit.warnings)
    assert any("span only" in w for w in fit.warnings)
