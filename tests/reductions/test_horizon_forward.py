"""Reduce horizon images made by the independent forward model and compare with the truth."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.reductions import horizon

from .horizon_simulation import Flight, SimCamera, random_cameras, simulate_flight

ARCSEC = 3600.0
FT = 0.3048
# Worst noise-free error seen over these batches is below 1e-7″; the bound leaves 100×.
NOISE_FREE_BOUND_ARCSEC = 1e-5


def cameras_of(sims: list[SimCamera]) -> list[horizon.HorizonCamera]:
    return [
        horizon.HorizonCamera(
            c.label, c.focal_length_mm, c.azimuth_deg, c.elevation_deg, c.roll_deg
        )
        for c in sims
    ]


def batch_of(
    flight: Flight, *, altitude: bool = True, heading: bool = True
) -> horizon.ExposureBatch:
    n = flight.heading_deg.shape[0]
    return horizon.ExposureBatch(
        ids=tuple(f"e{i}" for i in range(n)),
        altitude_m=flight.altitude_ft * FT if altitude else np.full(n, np.nan),
        heading_deg=flight.heading_deg if heading else np.full(n, np.nan),
        asp_kappa_deg=np.full(n, np.nan),
        points_mm=flight.points_mm,
    )


def worst(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) * ARCSEC)


@pytest.mark.parametrize("n_cameras", [1, 2, 3, 4])
@pytest.mark.parametrize("orientation", list(horizon.FilmOrientation))
def test_noise_free_flights(n_cameras: int, orientation: horizon.FilmOrientation) -> None:
    rng = np.random.default_rng(100 * n_cameras + len(orientation))
    sims = random_cameras(rng, n_cameras)
    flight = simulate_flight(
        rng,
        3000,
        sims,
        right_reading=orientation is horizon.FilmOrientation.RIGHT_READING,
        missing_fraction=0.25 if n_cameras > 1 else 0.0,
    )
    result = horizon.reduce_batch(cameras_of(sims), batch_of(flight), orientation)
    errors = {
        "roll": worst(result.roll_deg, flight.roll_deg),
        "pitch": worst(result.pitch_deg, flight.pitch_deg),
        "asp_omega": worst(result.asp_omega_deg, flight.asp_deg[:, 0]),
        "asp_phi": worst(result.asp_phi_deg, flight.asp_deg[:, 1]),
        "asp_kappa": float(
            np.max(np.abs((result.asp_kappa_deg - flight.asp_deg[:, 2] + 180) % 360 - 180)) * ARCSEC
        ),
        "residual": float(np.max(result.residual_rms_arcsec)),
    }
    tilt = np.degrees(
        np.arccos(np.cos(np.radians(flight.roll_deg)) * np.cos(np.radians(flight.pitch_deg)))
    )
    errors["tilt"] = worst(result.tilt_deg, tilt)
    errors["vertical"] = float(np.max(np.abs(result.vertical - flight.up_in_c)) * 206265.0)
    for label, truth_u in flight.up_in_h.items():
        cam = result.per_camera[label]
        has = cam.n_points >= 2
        errors[f"{label} ω*"] = worst(
            cam.omega_exact_deg[has], np.degrees(np.arcsin(truth_u[has, 2]))
        )
        errors[f"{label} κ*"] = worst(
            cam.kappa_exact_deg[has], np.degrees(np.arctan2(truth_u[has, 0], truth_u[has, 1]))
        )
        errors[f"{label} roll"] = worst(cam.roll_deg[has], flight.roll_deg[has])
        errors[f"{label} pitch"] = worst(cam.pitch_deg[has], flight.pitch_deg[has])
        assert np.all(np.isnan(cam.roll_deg[~has]))
    print(f"{n_cameras} cameras, {orientation}: worst errors (″) {errors}")
    assert max(errors.values()) < NOISE_FREE_BOUND_ARCSEC, errors
    assert not np.any(result.warning_flags)
    assert np.all(np.isfinite(result.roll_deg))


def test_noise_matches_stated_uncertainty() -> None:
    """With 2 µm of noise the errors scatter as the propagated uncertainty says."""
    rng = np.random.default_rng(7)
    sims = random_cameras(rng, 2)
    flight = simulate_flight(rng, 20_000, sims, points=(3, 5), noise_mm=0.002, half_width_mm=40.0)
    result = horizon.reduce_batch(cameras_of(sims), batch_of(flight), point_u_mm=0.002)
    z = np.concatenate(
        [
            (result.roll_deg - flight.roll_deg) * ARCSEC / result.roll_u_arcsec,
            (result.pitch_deg - flight.pitch_deg) * ARCSEC / result.pitch_u_arcsec,
        ]
    )
    assert float(np.sqrt(np.mean(z * z))) == pytest.approx(1.0, abs=0.05)
    high = result.warning_flags & np.uint16(2)
    # The chi-square test at 3× expectation should fire rarely on honest noise.
    assert np.count_nonzero(high) < 0.01 * len(result)


def test_estimated_dip_with_opposite_cameras() -> None:
    rng = np.random.default_rng(11)
    sims = [
        SimCamera("forward", 100.0, 90.2, 0.4, -0.3),
        SimCamera("aft", 100.0, 269.7, -0.2, 0.5),
    ]
    flight = simulate_flight(rng, 2000, sims, points=(2, 3), half_width_mm=35.0, min_span_mm=40.0)
    result = horizon.reduce_batch(
        cameras_of(sims), batch_of(flight, altitude=False), estimate_dip=True
    )
    assert result.dip_estimated.all()
    true_dip = 58.82 * np.sqrt(flight.altitude_ft)
    assert float(np.max(np.abs(result.dip_arcsec - true_dip))) < 1e-4
    assert worst(result.roll_deg, flight.roll_deg) < NOISE_FREE_BOUND_ARCSEC
    assert worst(result.pitch_deg, flight.pitch_deg) < NOISE_FREE_BOUND_ARCSEC
    assert not any(result.warnings)


def test_estimated_dip_falls_back_without_opposite_cameras() -> None:
    rng = np.random.default_rng(12)
    sims = [SimCamera("forward", 100.0, 90.0, 0.0, 0.0)]
    flight = simulate_flight(rng, 50, sims, points=(3, 3), half_width_mm=35.0, min_span_mm=40.0)
    result = horizon.reduce_batch(cameras_of(sims), batch_of(flight), estimate_dip=True)
    assert not result.dip_estimated.any()
    assert worst(result.roll_deg, flight.roll_deg) < NOISE_FREE_BOUND_ARCSEC
    codes = {w.code for ws in result.warnings for w in ws}
    assert codes == {horizon.HorizonWarningCode.DIP_POORLY_DETERMINED}


def test_chunks_threads_and_single_exposures_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(3)
    sims = random_cameras(rng, 3)
    flight = simulate_flight(rng, 200, sims, points=(1, 4), missing_fraction=0.3, noise_mm=0.003)
    cams = cameras_of(sims)
    batch = batch_of(flight)
    whole = horizon.reduce_batch(cams, batch, workers=1)
    monkeypatch.setattr(horizon.batch, "CHUNK_EXPOSURES", 7)
    chunked = horizon.reduce_batch(cams, batch, workers=2)
    for name in ("roll_deg", "pitch_deg", "residual_rms_arcsec", "disagreement_deg", "asp_phi_deg"):
        np.testing.assert_allclose(getattr(chunked, name), getattr(whole, name), atol=1e-9)
    np.testing.assert_array_equal(chunked.warning_flags, whole.warning_flags)
    for i in (0, 17, 199):
        one = horizon.ExposureBatch(
            ids=(batch.ids[i],),
            altitude_m=batch.altitude_m[i : i + 1],
            heading_deg=batch.heading_deg[i : i + 1],
            asp_kappa_deg=batch.asp_kappa_deg[i : i + 1],
            points_mm={k: v[i : i + 1] for k, v in batch.points_mm.items()},
        )
        single = horizon.reduce_batch(cams, one)
        assert single.roll_deg[0] == pytest.approx(whole.roll_deg[i], abs=1e-12)
        assert single.warnings[0] == whole.warnings[i]
        for label in single.per_camera:
            np.testing.assert_allclose(
                single.per_camera[label].kappa_exact_deg[0],
                whole.per_camera[label].kappa_exact_deg[i],
                atol=1e-12,
            )


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3))
def test_invariants(seed: int, n_cameras: int) -> None:
    """Point order, film orientation (with x negated) and heading leave roll/pitch alone."""
    rng = np.random.default_rng(seed)
    sims = random_cameras(rng, n_cameras)
    flight = simulate_flight(rng, 8, sims, points=(2, 4), noise_mm=0.002)
    cams = cameras_of(sims)
    base = horizon.reduce_batch(cams, batch_of(flight))
    shuffled = {k: v[:, rng.permutation(v.shape[1])] for k, v in flight.points_mm.items()}
    mirrored = {k: v * np.array([-1.0, 1.0]) for k, v in flight.points_mm.items()}
    for points, orientation in (
        (shuffled, horizon.FilmOrientation.NEGATIVE),
        (mirrored, horizon.FilmOrientation.RIGHT_READING),
    ):
        batch = horizon.ExposureBatch(
            ids=batch_of(flight).ids,
            altitude_m=flight.altitude_ft * FT,
            heading_deg=(flight.heading_deg + 123.0) % 360.0,
            asp_kappa_deg=np.full(8, np.nan),
            points_mm=points,
        )
        other = horizon.reduce_batch(cams, batch, orientation)
        np.testing.assert_allclose(other.roll_deg, base.roll_deg, atol=1e-9)
        np.testing.assert_allclose(other.pitch_deg, base.pitch_deg, atol=1e-9)
        np.testing.assert_allclose(other.residual_rms_arcsec, base.residual_rms_arcsec, atol=1e-6)
    assert not np.allclose(other.asp_omega_deg, base.asp_omega_deg, atol=1e-6)


def test_extra_points_on_the_horizon_change_nothing() -> None:
    rng = np.random.default_rng(5)
    sims = random_cameras(rng, 2)
    flight = simulate_flight(rng, 300, sims, points=(4, 4))
    cams = cameras_of(sims)
    full = horizon.reduce_batch(cams, batch_of(flight))
    first_two = horizon.ExposureBatch(
        ids=batch_of(flight).ids,
        altitude_m=flight.altitude_ft * FT,
        heading_deg=flight.heading_deg,
        asp_kappa_deg=np.full(300, np.nan),
        points_mm={k: v[:, :2] for k, v in flight.points_mm.items()},
    )
    two = horizon.reduce_batch(cams, first_two)
    for result in (full, two):
        assert worst(result.roll_deg, flight.roll_deg) < NOISE_FREE_BOUND_ARCSEC
        assert worst(result.pitch_deg, flight.pitch_deg) < NOISE_FREE_BOUND_ARCSEC
    for label in full.per_camera:
        assert full.per_camera[label].n_points.min() == 4
        np.testing.assert_allclose(
            full.per_camera[label].kappa_exact_deg, two.per_camera[label].kappa_exact_deg, atol=1e-7
        )
