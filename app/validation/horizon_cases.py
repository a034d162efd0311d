"""Validation of the horizon reduction: the method's worked cases and forward simulations.

The simulations here build attitudes and mounts by turning axis triads with Rodrigues'
formula and place horizon points by intersecting film columns with the dip cone; they
share no code with :mod:`app.reductions.horizon` beyond its public entry points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.reductions import horizon
from app.validation.cases import ValidationCase

FloatArray = NDArray[np.float64]

SUITE = "horizon"
_ARCSEC = 3600.0
_FT = 0.3048
# Film coordinates of the worked cases are rounded to 1 nm; that alone moves the results
# by up to 0.003″ (method document, test cases).
_FILM_ROUNDING_ARCSEC = 0.003


@dataclass(frozen=True)
class _WorkedCase:
    name: str
    heading_deg: float
    mount_deg: tuple[float, float, float]
    points_mm: tuple[tuple[float, float], tuple[float, float]]
    paper_deg: tuple[str, str]
    exact_deg: tuple[str, str]
    roll_pitch_deg: tuple[str, str]
    asp_kappa_deg: float
    asp_omega_phi_deg: tuple[str, str]


_WORKED = (
    _WorkedCase(
        "T1", 0.0, (90.0, 0.0, 0.0), ((-25.0, -2.940235), (25.0, -2.940235)),
        ("0.050256", "0"), ("0", "0"), ("0", "0"), 90.0, ("0", "0"),
    ),
    _WorkedCase(
        "T2", 0.0, (90.0, 0.0, 0.0), ((-25.0, -6.438640), (25.0, -6.438640)),
        ("2.050095", "0"), ("2", "0"), ("0", "2"), 90.0, ("2", "0"),
    ),
    _WorkedCase(
        "T3", 0.0, (90.0, 0.0, 0.0), ((-25.0, -1.633248), (25.0, -4.255775)),
        ("0.052705", "3.002443"), ("0", "3"), ("3", "0"), 90.0, ("0", "3"),
    ),
    _WorkedCase(
        "T4", 37.0, (90.3, 0.5, -0.4), ((-25.0, 1.039217), (25.0, 0.091212)),
        ("-1.957729", "1.086204"), ("-2.007987", "1.086373"), ("1.5", "-2.5"),
        52.993071, ("-1.093935", "2.702362"),
    ),
    _WorkedCase(
        "T5", 217.0, (90.3, 0.5, -0.4), ((-25.0, 1.039217), (25.0, 0.091212)),
        ("-1.957729", "1.086204"), ("-2.007987", "1.086373"), ("1.5", "-2.5"),
        -127.006929, ("1.093935", "-2.702362"),
    ),
)  # fmt: skip


def _limit_for(printed: str) -> float:
    """The film rounding, plus half a unit in the last digit for values the method prints
    rounded to 1e-6° (shorter ones, like the attitudes 1.5 or −2.5, are exact truths)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    if decimals < 6:
        return _FILM_ROUNDING_ARCSEC
    return 0.5 * 10.0**-decimals * _ARCSEC + _FILM_ROUNDING_ARCSEC


def _angle_case(name: str, printed: str, obtained_deg: float) -> ValidationCase:
    error = abs(float(obtained_deg) - float(printed)) * _ARCSEC
    return ValidationCase(
        suite=SUITE,
        name=name,
        expected=f"{printed}°",
        obtained=f"{obtained_deg:.7f}°",
        error=error if np.isfinite(error) else float("inf"),
        limit=_limit_for(printed),
        unit="arcsec",
    )


def _worked_cases() -> list[ValidationCase]:
    cases: list[ValidationCase] = []
    for case in _WORKED:
        camera = horizon.HorizonCamera("horizon", 100.0, *case.mount_deg)
        points = np.array([case.points_mm, case.points_mm], dtype=np.float64)
        # Row 0 is given the ASP κ, row 1 the true heading: both must give ASP ω, φ.
        batch = horizon.ExposureBatch(
            ids=(f"{case.name}-kappa", f"{case.name}-heading"),
            altitude_m=np.full(2, 10_000.0 * _FT),
            heading_deg=np.array([np.nan, case.heading_deg]),
            asp_kappa_deg=np.array([case.asp_kappa_deg, np.nan]),
            points_mm={"horizon": points},
        )
        result = horizon.reduce_batch([camera], batch)
        cam = result.per_camera["horizon"]
        n = case.name
        cases += [
            _angle_case(f"{n} roll ϕ", case.roll_pitch_deg[0], result.roll_deg[0]),
            _angle_case(f"{n} pitch θ", case.roll_pitch_deg[1], result.pitch_deg[0]),
            _angle_case(f"{n} exact ω*", case.exact_deg[0], cam.omega_exact_deg[0]),
            _angle_case(f"{n} exact κ*", case.exact_deg[1], cam.kappa_exact_deg[0]),
            _angle_case(f"{n} paper ω* (eq. 1.8)", case.paper_deg[0], cam.omega_paper_deg[0]),
            _angle_case(f"{n} paper κ* (eq. 1.8)", case.paper_deg[1], cam.kappa_paper_deg[0]),
            _angle_case(f"{n} ASP ω, κ given", case.asp_omega_phi_deg[0], result.asp_omega_deg[0]),
            _angle_case(f"{n} ASP φ, κ given", case.asp_omega_phi_deg[1], result.asp_phi_deg[0]),
            _angle_case(
                f"{n} ASP ω, heading given", case.asp_omega_phi_deg[0], result.asp_omega_deg[1]
            ),
            _angle_case(
                f"{n} ASP φ, heading given", case.asp_omega_phi_deg[1], result.asp_phi_deg[1]
            ),
        ]
        if n == "T1":
            bias = (cam.omega_paper_deg[0] - cam.omega_exact_deg[0]) * _ARCSEC
            cases.append(
                ValidationCase(
                    SUITE,
                    "T1 paper flat-line bias of ω* (D·(1/cos β − 1))",
                    "+181″",
                    f"{bias:+.2f}″",
                    abs(bias - 181.0),
                    0.5,
                    "arcsec",
                )
            )
    return cases


def _rodrigues(axis: FloatArray, angle_rad: FloatArray) -> FloatArray:
    """Active rotation matrices (n, 3, 3) about unit axes (n, 3) by angles (n,)."""
    k = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    cross = np.zeros((*k.shape[:-1], 3, 3))
    cross[..., 0, 1], cross[..., 0, 2] = -k[..., 2], k[..., 1]
    cross[..., 1, 0], cross[..., 1, 2] = k[..., 2], -k[..., 0]
    cross[..., 2, 0], cross[..., 2, 1] = -k[..., 1], k[..., 0]
    s = np.sin(angle_rad)[..., None, None]
    c = np.cos(angle_rad)[..., None, None]
    result: FloatArray = np.eye(3) + s * cross + (1.0 - c) * (cross @ cross)
    return result


def _turn(axes: FloatArray, about: FloatArray, angle_rad: FloatArray) -> FloatArray:
    """Turn a triad (rows = axes, (n, 3, 3)) about the vectors ``about`` (n, 3)."""
    rot = _rodrigues(about, angle_rad)
    result: FloatArray = np.einsum("nij,nkj->nki", rot, axes)
    return result


def _mapping_axes_in_level(heading: FloatArray, pitch: FloatArray, roll: FloatArray) -> FloatArray:
    """Rows: mapping-camera forward, left, up in L (east, north, up); degrees in."""
    n = heading.shape[0]
    axes = np.broadcast_to(
        np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), (n, 3, 3)
    ).copy()
    # Heading clockwise seen from above; nose up is a negative turn about the left axis;
    # right wing down is a positive turn about the forward axis.
    axes = _turn(axes, np.broadcast_to([0.0, 0.0, 1.0], (n, 3)), -np.radians(heading))
    axes = _turn(axes, axes[:, 1], -np.radians(pitch))
    return _turn(axes, axes[:, 0], np.radians(roll))


def _mount_axes_in_c(azimuth: float, elevation: float, roll: float) -> FloatArray:
    """Rows: horizon-camera x, y, z in C; reference camera looks left with image up = up."""
    axes = np.array([[[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]])
    axes = _turn(axes, np.array([[0.0, 0.0, 1.0]]), np.radians([-azimuth]))
    axes = _turn(axes, axes[:, 0], np.radians([-elevation]))
    axes = _turn(axes, axes[:, 2], np.radians([roll]))
    return np.asarray(axes[0])


def _horizon_y(x: FloatArray, up: FloatArray, f: float, dip: FloatArray) -> FloatArray:
    """Film y where the column x meets the apparent horizon (p̂·u = −sin D)."""
    ux, uy, uz = up[..., 0], up[..., 1], up[..., 2]
    s = np.sin(dip)
    g = x * ux + f * uz
    a = uy * uy - s * s
    b = 2.0 * g * uy
    c = g * g - s * s * (x * x + f * f)
    root = np.sqrt(b * b - 4.0 * a * c)
    y1, y2 = (-b + root) / (2.0 * a), (-b - root) / (2.0 * a)
    result: FloatArray = np.where(g + y1 * uy < 0.0, y1, y2)
    return result


def _simulation_cases(seed: int) -> list[ValidationCase]:
    rng = np.random.default_rng(seed)
    worst_attitude = 0.0
    worst_asp = 0.0
    normalised: list[FloatArray] = []
    exposures = 0
    for n_cameras in (1, 2, 3, 4):
        for orientation in horizon.FilmOrientation:
            for noise_mm in (0.0, 0.002):
                n = 500
                start = rng.uniform(0.0, 360.0)
                cams = [
                    horizon.HorizonCamera(
                        f"c{k}",
                        float(rng.uniform(60.0, 150.0)),
                        float((start + 360.0 * k / n_cameras + rng.uniform(-15, 15)) % 360.0),
                        float(rng.uniform(-3.0, 3.0)),
                        float(rng.uniform(-3.0, 3.0)),
                    )
                    for k in range(n_cameras)
                ]
                heading = rng.uniform(0.0, 360.0, n)
                pitch = rng.uniform(-5.0, 5.0, n)
                roll = rng.uniform(-5.0, 5.0, n)
                height_ft = rng.uniform(2_000.0, 30_000.0, n)
                dip = np.radians(58.82 * np.sqrt(height_ft) / _ARCSEC)
                axes_l = _mapping_axes_in_level(heading, pitch, roll)
                up_c = axes_l[:, :, 2]
                points: dict[str, FloatArray] = {}
                for cam in cams:
                    mount = _mount_axes_in_c(cam.azimuth_deg, cam.elevation_deg, cam.roll_deg)
                    up_h = up_c @ mount.T
                    count = rng.integers(2, 5)
                    # Points spread across the frame, so that κ* rests on a real baseline.
                    half = 0.35 * cam.focal_length_mm
                    x = np.sort(rng.uniform(-half, half, (n, count)), axis=1)
                    x[:, 0] = rng.uniform(-half, -0.6 * half, n)
                    x[:, -1] = rng.uniform(0.6 * half, half, n)
                    y = _horizon_y(x, up_h[:, None, :], cam.focal_length_mm, dip[:, None])
                    x = x + rng.normal(0.0, noise_mm, x.shape) if noise_mm else x
                    y = y + rng.normal(0.0, noise_mm, y.shape) if noise_mm else y
                    if orientation is horizon.FilmOrientation.RIGHT_READING:
                        x = -x
                    points[cam.label] = np.stack([x, y], axis=-1)
                batch = horizon.ExposureBatch(
                    ids=tuple(str(i) for i in range(n)),
                    altitude_m=height_ft * _FT,
                    heading_deg=heading,
                    asp_kappa_deg=np.full(n, np.nan),
                    points_mm=points,
                )
                result = horizon.reduce_batch(
                    cams, batch, orientation, point_u_mm=max(noise_mm, 0.002)
                )
                d_roll = (result.roll_deg - roll) * _ARCSEC
                d_pitch = (result.pitch_deg - pitch) * _ARCSEC
                exposures += n
                if noise_mm == 0.0:
                    # Independent ASP extraction from the simulated attitude matrix.
                    true_phi = np.degrees(np.arcsin(axes_l[:, 2, 0]))
                    true_omega = np.degrees(np.arctan2(-axes_l[:, 2, 1], axes_l[:, 2, 2]))
                    worst_attitude = max(
                        worst_attitude, float(np.max(np.abs(np.concatenate([d_roll, d_pitch]))))
                    )
                    d_asp = np.concatenate(
                        [result.asp_omega_deg - true_omega, result.asp_phi_deg - true_phi]
                    )
                    worst_asp = max(worst_asp, float(np.max(np.abs(d_asp)) * _ARCSEC))
                else:
                    normalised += [d_roll / result.roll_u_arcsec, d_pitch / result.pitch_u_arcsec]
    z = np.concatenate(normalised)
    z_rms = float(np.sqrt(np.mean(z * z)))
    return [
        ValidationCase(
            SUITE,
            f"forward simulation, {exposures // 2} exposures, 1–4 cameras, both film "
            "orientations: worst roll/pitch error",
            "0″",
            f"{worst_attitude:.2e}″",
            worst_attitude if np.isfinite(worst_attitude) else float("inf"),
            1e-3,
            "arcsec",
        ),
        ValidationCase(
            SUITE,
            "forward simulation: worst ASP ω/φ error with the true heading given",
            "0″",
            f"{worst_asp:.2e}″",
            worst_asp if np.isfinite(worst_asp) else float("inf"),
            1e-3,
            "arcsec",
        ),
        ValidationCase(
            SUITE,
            f"forward simulation with 2 µm noise, {exposures // 2} exposures: rms of "
            "error / stated uncertainty of roll and pitch",
            "1",
            f"{z_rms:.3f}",
            abs(z_rms - 1.0) if np.isfinite(z_rms) else float("inf"),
            0.1,
            "ratio",
        ),
    ]


def _mount_cases(seed: int) -> list[ValidationCase]:
    rng = np.random.default_rng(seed + 1)
    cases: list[ValidationCase] = []
    f = 100.0
    truth = (float(rng.uniform(0.0, 360.0)), float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)))
    mount = _mount_axes_in_c(*truth)
    k = 24
    # A levelled stand tilted through ±10° in pitch and roll.
    pitch = rng.uniform(-10.0, 10.0, k)
    roll = rng.uniform(-10.0, 10.0, k)
    up_c = _mapping_axes_in_level(np.zeros(k), pitch, roll)[:, :, 2]
    up_h = up_c @ mount.T
    dip = np.full(k, np.radians(58.82 * np.sqrt(10_000.0) / _ARCSEC))
    x = np.column_stack([np.full(k, -30.0), np.full(k, 30.0)])
    y = _horizon_y(x, up_h[:, None, :], f, dip[:, None])
    for noise_mm in (0.0, 0.002):
        xn = x + rng.normal(0.0, noise_mm, x.shape) if noise_mm else x
        yn = y + rng.normal(0.0, noise_mm, y.shape) if noise_mm else y
        measured = horizon.up_vector_two_point(
            np.column_stack([xn[:, 0], yn[:, 0]]),
            np.column_stack([xn[:, 1], yn[:, 1]]),
            f,
            np.degrees(dip) * _ARCSEC,
        )
        fit = horizon.calibrate_mount(measured, up_c)
        d_az = (fit.azimuth_deg - truth[0] + 180.0) % 360.0 - 180.0
        errors = np.abs([d_az, fit.elevation_deg - truth[1], fit.roll_deg - truth[2]]) * _ARCSEC
        obtained = (
            f"({fit.azimuth_deg:.4f}, {fit.elevation_deg:.4f}, {fit.roll_deg:.4f})°, "
            f"rms residual {fit.rms_arcsec:.2f}″"
        )
        expected = "({:.4f}, {:.4f}, {:.4f})°".format(*truth)
        if noise_mm == 0.0:
            cases.append(
                ValidationCase(
                    SUITE,
                    f"mount calibration (noise-free, {k} stand attitudes): worst of α, ω, κ",
                    expected,
                    obtained,
                    float(np.max(errors)),
                    1e-3,
                    "arcsec",
                )
            )
        else:
            sigma = np.array([fit.azimuth_u_arcsec, fit.elevation_u_arcsec, fit.roll_u_arcsec])
            cases.append(
                ValidationCase(
                    SUITE,
                    f"mount calibration (2 µm noise, {k} stand attitudes): worst error of "
                    "α, ω, κ in units of their stated uncertainty",
                    expected,
                    obtained + ", u = ({:.1f}, {:.1f}, {:.1f})″".format(*sigma),
                    float(np.max(errors / sigma)),
                    # The isotropic error model understates κ's uncertainty by up to ~1.4.
                    5.0,
                    "σ",
                )
            )
    return cases


def run(seed: int = 20261214) -> list[ValidationCase]:
    """Every horizon validation case: the worked cases T1–T5 (roll, pitch, exact and paper
    ω*, κ*, ASP ω, φ from κ and from the heading, the paper's flat-line bias), seeded
    forward simulations (worst error, and the stated uncertainty checked against noise),
    and mount calibration recovering a simulated mount."""
    return _worked_cases() + _simulation_cases(seed) + _mount_cases(seed)
