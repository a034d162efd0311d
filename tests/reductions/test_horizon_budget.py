"""The horizon uncertainty budget and the cameras' consistency, against forward
simulations of known truth: analytic sensitivities against central differences through
the whole reduction, budget lines against a Monte Carlo of the inputs, and a film read
upside down among two and among four cameras."""

from __future__ import annotations

import numpy as np
import pytest

from app.reductions import horizon
from app.reductions.horizon.budget import mount_derivatives
from tests.reductions.horizon_simulation import SimCamera, c_to_level, horizon_y, mount_axes

Code = horizon.HorizonWarningCode
F = 100.0
XS = (-30.0, 0.0, 30.0)
K0 = 0.15


def sim(label: str, azimuth: float, elevation: float = 0.0, roll: float = 0.0) -> SimCamera:
    return SimCamera(label, F, azimuth, elevation, roll)


FORWARD, LEFT, RIGHT, AFT = (
    sim("forward", 90.3, 0.5, -0.4),
    sim("left", 0.2),
    sim("right", 180.0, -0.3),
    sim("aft", 270.2, -0.3, 0.6),
)


def to_camera(
    s: SimCamera, mount_u: float | None = None, focal_u: float | None = None
) -> horizon.HorizonCamera:
    return horizon.HorizonCamera(
        s.label,
        s.focal_length_mm,
        s.azimuth_deg,
        s.elevation_deg,
        s.roll_deg,
        mount_u_arcsec=(mount_u, mount_u, mount_u),
        focal_length_u_mm=focal_u,
    )


def mount_of(c: horizon.HorizonCamera) -> tuple[float, float, float]:
    return c.azimuth_deg, c.elevation_deg, c.roll_deg


def film(
    cameras: list[SimCamera],
    pitch_deg: np.ndarray,
    roll_deg: np.ndarray,
    altitude_ft: np.ndarray,
    *,
    k: np.ndarray | float = K0,
    focal: dict[str, float] | None = None,
) -> dict[str, np.ndarray]:
    """Film points of each camera (n, len(XS), 2), the dip with refraction coefficient
    k (D ∝ √(1 − k)), each camera with its true focal length."""
    n = len(pitch_deg)
    c_to_l = c_to_level(np.full(n, 30.0), pitch_deg, roll_deg)
    up_c = c_to_l.transpose(0, 2, 1) @ np.array([0.0, 0.0, 1.0])
    dip = np.radians(58.82 * np.sqrt(altitude_ft) / 3600.0) * np.sqrt((1.0 - k) / (1.0 - K0))
    points: dict[str, np.ndarray] = {}
    for cam in cameras:
        f = (focal or {}).get(cam.label, cam.focal_length_mm)
        up_h = up_c @ mount_axes(cam).T
        ys = [horizon_y(np.full(n, x), up_h, f, dip) for x in XS]
        points[cam.label] = np.stack(
            [np.stack([np.full(n, x), y], axis=1) for x, y in zip(XS, ys, strict=True)], axis=1
        )
    return points


def batch(
    points: dict[str, np.ndarray], altitude_ft: np.ndarray, altitude_u_ft: float | None = None
) -> horizon.ExposureBatch:
    n = len(altitude_ft)
    return horizon.ExposureBatch(
        ids=tuple(str(i) for i in range(n)),
        altitude_m=altitude_ft * horizon.METRES_PER_FOOT,
        heading_deg=np.full(n, np.nan),
        asp_kappa_deg=np.full(n, np.nan),
        points_mm=points,
        altitude_u_m=None
        if altitude_u_ft is None
        else np.full(n, altitude_u_ft * horizon.METRES_PER_FOOT),
    )


def test_the_mount_derivatives_are_the_mount_matrix_differentiated() -> None:
    angles = (90.3, 0.5, -0.4)
    m = horizon.mount_matrix(*angles)
    h = 1e-5
    for p in range(3):
        up, down = list(angles), list(angles)
        up[p] += h
        down[p] -= h
        numeric = (horizon.mount_matrix(*up) - horizon.mount_matrix(*down)) / (2 * np.radians(h))
        assert np.allclose(m.T @ numeric, mount_derivatives(*angles)[p], atol=1e-9)


def test_a_stated_mount_uncertainty_reaches_u_roll() -> None:
    """The first worked case (T1) with u(mount) = 60″: u(roll) is no longer the film's
    11.7″, and the budget says which inputs were not stated."""
    exposure = horizon.Exposure(
        "T1", {"forward": [[-25.0, -2.940235], [25.0, -2.940235]]}, altitude_ft=10000
    )
    one = horizon.ExposureBatch.from_exposures([exposure])
    bare = horizon.reduce_batch([horizon.HorizonCamera("forward", F, 90.0, 0.0, 0.0)], one)
    assert bare.roll_u_arcsec[0] == pytest.approx(11.66, abs=0.01)
    assert np.isnan(bare.budget_roll_arcsec["mount"][0])
    stated = horizon.HorizonCamera("forward", F, 90.0, 0.0, 0.0, mount_u_arcsec=(60.0,) * 3)
    result = horizon.reduce_batch([stated], one)
    assert result.budget_roll_arcsec["film"][0] == bare.roll_u_arcsec[0]
    assert result.budget_roll_arcsec["mount"][0] == pytest.approx(60.0, rel=1e-6)
    assert result.roll_u_arcsec[0] == pytest.approx(np.hypot(11.6586, 60.0), abs=0.01)
    assert result.pitch_u_arcsec[0] == pytest.approx(np.hypot(2.9147, 60.0), abs=0.01)
    for name in ("focal_length", "height", "refraction"):
        assert np.isnan(result.budget_roll_arcsec[name][0])
    assert result.not_stated == (
        "forward: focal length",
        "flying height",
        "refraction coefficient",
    )
    assert result.coverage_factor == 2.0


def test_no_stated_input_leaves_u_as_the_film_alone() -> None:
    """A client stating nothing new gets the very bits it got before the budget."""
    rng = np.random.default_rng(3)
    n = 50
    pitch, roll = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
    altitude = rng.uniform(3000, 20000, n)
    cams = [FORWARD, AFT]
    result = horizon.reduce_batch(
        [to_camera(c) for c in cams], batch(film(cams, pitch, roll, altitude), altitude)
    )
    assert np.array_equal(result.roll_u_arcsec, result.budget_roll_arcsec["film"])
    assert np.array_equal(result.pitch_u_arcsec, result.budget_pitch_arcsec["film"])


def _reduce(
    cams: list[horizon.HorizonCamera], b: horizon.ExposureBatch, **kw: float
) -> horizon.HorizonBatchResult:
    return horizon.reduce_batch(cams, b, **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize("estimate_dip", [False, True])
def test_analytic_sensitivities_agree_with_central_differences(estimate_dip: bool) -> None:
    """Each line |c·u| against (x(p + h) − x(p − h))/2h·u through the whole reduction."""
    rng = np.random.default_rng(11)
    n = 20
    pitch, roll = rng.uniform(-4, 4, n), rng.uniform(-4, 4, n)
    altitude = rng.uniform(3000, 20000, n)
    sims = [FORWARD, LEFT, AFT]
    u_mount, u_f, u_h, u_k = 20.0, 0.01, 50.0, 0.03
    points = film(sims, pitch, roll, altitude)
    cams = [to_camera(c, u_mount, u_f) for c in sims]
    result = horizon.reduce_batch(
        cams, batch(points, altitude, u_h), refraction_u=u_k, estimate_dip=estimate_dip
    )

    def attitude(cameras: list[horizon.HorizonCamera], alt: np.ndarray) -> np.ndarray:
        r = horizon.reduce_batch(cameras, batch(points, alt), estimate_dip=estimate_dip)
        return np.radians(np.stack([r.roll_deg, r.pitch_deg])) * horizon.ARCSEC_PER_RAD

    lines: dict[str, np.ndarray] = {"mount": np.zeros((2, n)), "focal_length": np.zeros((2, n))}
    h_deg = 1e-4
    for i, cam in enumerate(cams):
        for field in ("azimuth_deg", "elevation_deg", "roll_deg"):
            moved = []
            for sign in (1.0, -1.0):
                values = {field: getattr(cam, field) + sign * h_deg}
                changed = horizon.HorizonCamera(
                    cam.label,
                    cam.focal_length_mm,
                    values.get("azimuth_deg", cam.azimuth_deg),
                    values.get("elevation_deg", cam.elevation_deg),
                    values.get("roll_deg", cam.roll_deg),
                )
                moved.append(attitude([*cams[:i], changed, *cams[i + 1 :]], altitude))
            slope = (moved[0] - moved[1]) / (2 * h_deg * 3600.0)  # arcsec per arcsec
            lines["mount"] += (slope * u_mount) ** 2
        moved = []
        for sign in (1.0, -1.0):
            changed = horizon.HorizonCamera(
                cam.label, cam.focal_length_mm + sign * 1e-3, *mount_of(cam)
            )
            moved.append(attitude([*cams[:i], changed, *cams[i + 1 :]], altitude))
        lines["focal_length"] += ((moved[0] - moved[1]) / 2e-3 * u_f) ** 2
    h_ft = 1.0
    slope = (attitude(cams, (altitude + h_ft) * 1.0) - attitude(cams, altitude - h_ft)) / (2 * h_ft)
    lines["height"] = (slope * u_h) ** 2
    # A refraction coefficient k' is the dip of the height H·(1 − k')/(1 − k).
    dk = 1e-4
    scale_up, scale_down = (1 - (K0 + dk)) / (1 - K0), (1 - (K0 - dk)) / (1 - K0)
    slope = (attitude(cams, altitude * scale_up) - attitude(cams, altitude * scale_down)) / (2 * dk)
    lines["refraction"] = (slope * u_k) ** 2
    for name, squared in lines.items():
        numeric = np.sqrt(squared)
        analytic = np.stack([result.budget_roll_arcsec[name], result.budget_pitch_arcsec[name]])
        assert analytic == pytest.approx(numeric, rel=2e-3, abs=2e-3), name


def test_budget_lines_agree_with_a_monte_carlo_of_the_inputs() -> None:
    """One exposure, four cameras, every input drawn from its stated distribution (film
    points, mounts, focal lengths, flying height, refraction coefficient): the spread of
    the reduced roll and pitch matches the combined u within 10 % (1000 draws: the
    standard error of a standard deviation is 2.2 %), and each line alone likewise."""
    rng = np.random.default_rng(2026)
    draws = 1000
    sims = [FORWARD, LEFT, RIGHT, AFT]
    pitch, roll, altitude = np.array([1.0]), np.array([-2.0]), np.array([9000.0])
    u_point, u_mount, u_f, u_h, u_k = 0.003, 15.0, 0.02, 80.0, 0.04
    truth = film(sims, pitch, roll, altitude)
    cams = [to_camera(c, u_mount, u_f) for c in sims]
    nominal = horizon.reduce_batch(
        cams, batch(truth, altitude, u_h), point_u_mm=u_point, refraction_u=u_k
    )

    def spread(source: str) -> np.ndarray:
        ones = np.ones(draws)
        k = K0 + (rng.normal(0, u_k, draws) if source in ("all", "refraction") else 0.0)
        focal = {
            c.label: F + (rng.normal(0, u_f, draws) if source in ("all", "focal") else 0.0)
            for c in sims
        }
        # The truth is taken with the drawn focal lengths and k; the reduction keeps the
        # nominal ones: an error in the value used is the same as an error in the truth.
        points: dict[str, np.ndarray] = {}
        for c in sims:
            points[c.label] = film(
                [c],
                pitch * ones,
                roll * ones,
                altitude * ones,
                k=k,
                focal={c.label: focal[c.label]},
            )[c.label]
            if source in ("all", "film"):
                points[c.label][..., 1] += rng.normal(0, u_point, points[c.label][..., 1].shape)
        stated_alt = altitude * ones + (
            rng.normal(0, u_h, draws) if source in ("all", "height") else 0.0
        )
        if source in ("all", "mount"):
            # Mount errors differ per draw: one reduction per draw.
            rows = []
            for j in range(draws):
                drawn = [
                    horizon.HorizonCamera(
                        c.label,
                        c.focal_length_mm,
                        *(v + rng.normal(0, u_mount / 3600.0) for v in mount_of(c)),
                    )
                    for c in cams
                ]
                one = {label: p[j : j + 1] for label, p in points.items()}
                r = horizon.reduce_batch(
                    drawn, batch(one, stated_alt[j : j + 1]), point_u_mm=u_point
                )
                rows.append([r.roll_deg[0], r.pitch_deg[0]])
            values = np.asarray(rows).T
        else:
            r = horizon.reduce_batch(cams, batch(points, stated_alt), point_u_mm=u_point)
            values = np.stack([r.roll_deg, r.pitch_deg])
        return np.asarray(values.std(axis=1, ddof=1) * 3600.0)

    expected = {
        "all": (nominal.roll_u_arcsec[0], nominal.pitch_u_arcsec[0]),
        **{
            name: (nominal.budget_roll_arcsec[key][0], nominal.budget_pitch_arcsec[key][0])
            for name, key in (
                ("film", "film"),
                ("mount", "mount"),
                ("focal", "focal_length"),
                ("height", "height"),
                ("refraction", "refraction"),
            )
        },
    }
    for source, (u_roll, u_pitch) in expected.items():
        got = spread(source)
        assert got[0] == pytest.approx(u_roll, rel=0.10), source
        assert got[1] == pytest.approx(u_pitch, rel=0.10), source


def _upside_down(points: np.ndarray) -> np.ndarray:
    """A film read turned half a turn: x and y both negated."""
    return -points


def test_two_cameras_one_film_upside_down_disagree() -> None:
    """The issue's case: the forward film read upside down; with two cameras the
    reduction cannot tell which is wrong, but says that they disagree."""
    pitch, roll, altitude = np.array([1.0]), np.array([0.5]), np.array([10000.0])
    sims = [FORWARD, AFT]
    points = film(sims, pitch, roll, altitude)
    points["forward"] = _upside_down(points["forward"])
    cams = [to_camera(c, 30.0) for c in sims]
    result = horizon.reduce_batch(cams, batch(points, altitude, 50.0), refraction_u=0.03)
    assert result.disagreement_deg[0] > 5.0
    codes = {w.code for w in result.warnings[0]}
    assert Code.CAMERAS_DISAGREE in codes
    assert Code.CAMERA_LIKELY_WRONG not in codes
    # Its own roll and pitch are there to compare: aft's alone is the truth.
    assert result.per_camera["aft"].pitch_deg[0] == pytest.approx(1.0, abs=1e-6)
    assert abs(result.per_camera["forward"].pitch_deg[0] - 1.0) > 2.0


def test_three_or_more_cameras_name_the_one_read_upside_down() -> None:
    rng = np.random.default_rng(5)
    n = 40
    pitch, roll = np.full(n, 1.0), rng.uniform(-3, 3, n)
    altitude = rng.uniform(4000, 20000, n)
    sims = [FORWARD, LEFT, RIGHT, AFT]
    points = film(sims, pitch, roll, altitude)
    points["forward"][:20] = _upside_down(points["forward"][:20])
    points = {k: v + rng.normal(0, 0.002, v.shape) for k, v in points.items()}
    cams = [to_camera(c, 20.0) for c in sims]
    result = horizon.reduce_batch(cams, batch(points, altitude, 50.0), refraction_u=0.03)
    for i in range(n):
        warnings = result.warnings[i]
        named = {w.camera for w in warnings if w.code == Code.CAMERA_LIKELY_WRONG}
        if i < 20:
            assert named == {"forward"}, i
            assert Code.CAMERAS_DISAGREE in {w.code for w in warnings}
        else:
            assert not {w.code for w in warnings} & {Code.CAMERAS_DISAGREE}, i
    assert np.all(result.per_camera["forward"].consistency_chi2[:20] > 1e3)
    assert np.all(result.per_camera["left"].consistency_chi2[20:] < 13.8)
