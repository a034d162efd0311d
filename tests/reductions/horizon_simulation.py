"""Forward model of the horizon image, independent of app.reductions.horizon.

Attitudes are composed with scipy's aerospace convention (heading-pitch-roll, body axes
forward-right-down in north-east-down), horizon-camera mounts by turning a reference
camera about C's axes with rotation vectors, and the horizon points by intersecting
each chosen film column with the dip cone (a quadratic in y). Nothing here uses the
reduction's matrices or its up-vector formula.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

FloatArray = NDArray[np.float64]

# Body (forward, right, down) → C (forward, left, up), and NED → ENU (L).
_BODY_TO_C = np.diag([1.0, -1.0, -1.0])
_NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
# Reference horizon camera (α = ω = κ = 0) in C: looks along +y (left), image up = +z,
# image x = y × z = −x (aft).
_REFERENCE_AXES_IN_C = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class SimCamera:
    label: str
    focal_length_mm: float
    azimuth_deg: float
    elevation_deg: float
    roll_deg: float


def mount_axes(camera: SimCamera) -> FloatArray:
    """Rows: the horizon camera's x, y, z axes in C (so also the C → H matrix)."""
    axes = _REFERENCE_AXES_IN_C.copy()
    # Azimuth runs from +y towards +x: a negative turn about C's z.
    turn = Rotation.from_rotvec([0.0, 0.0, -np.radians(camera.azimuth_deg)])
    axes = turn.apply(axes)
    # Raise the optical axis towards the image's up: a negative turn about the image x.
    axes = Rotation.from_rotvec(-np.radians(camera.elevation_deg) * axes[0]).apply(axes)
    # Roll clockwise as seen from behind = positive turn about the optical axis.
    axes = Rotation.from_rotvec(np.radians(camera.roll_deg) * axes[2]).apply(axes)
    return np.asarray(axes, dtype=np.float64)


def c_to_level(heading_deg: FloatArray, pitch_deg: FloatArray, roll_deg: FloatArray) -> FloatArray:
    """Active rotation matrices (n, 3, 3) taking C components to L (east, north, up)."""
    body_to_ned = Rotation.from_euler(
        "ZYX", np.column_stack([heading_deg, pitch_deg, roll_deg]), degrees=True
    ).as_matrix()
    return np.asarray(_NED_TO_ENU @ body_to_ned @ _BODY_TO_C, dtype=np.float64)


def true_asp_angles(c_to_l: FloatArray) -> FloatArray:
    """ASP ω, φ, κ (degrees, (n, 3)) with Mbar = R3(κ)R2(φ)R1(ω) passive L → C.

    Mbarᵀ = Rx(ω)·Ry(φ)·Rz(κ) as active rotations, i.e. intrinsic 'XYZ'.
    """
    return np.asarray(Rotation.from_matrix(c_to_l).as_euler("XYZ", degrees=True))


def dip_rad(altitude_ft: FloatArray) -> FloatArray:
    return np.asarray(np.radians(58.82 * np.sqrt(altitude_ft) / 3600.0), dtype=np.float64)


def horizon_y(x_mm: FloatArray, up_h: FloatArray, f: float, dip: FloatArray) -> FloatArray:
    """Film y of the apparent horizon at film x, for up vectors ``up_h`` (..., 3) in H.

    The direction p = (x, y, f) lies on the dip cone when p̂·u = −sin D; squared, a
    quadratic in y. Of its two roots, the one with p·u < 0 is the apparent horizon.
    """
    ux, uy, uz = up_h[..., 0], up_h[..., 1], up_h[..., 2]
    s = np.sin(dip)
    g = x_mm * ux + f * uz
    a = uy * uy - s * s
    b = 2.0 * g * uy
    c = g * g - s * s * (x_mm * x_mm + f * f)
    root = np.sqrt(b * b - 4.0 * a * c)
    candidates = np.stack([(-b + root) / (2.0 * a), (-b - root) / (2.0 * a)])
    below = (g + candidates * uy) < 0.0
    y = np.where(below[0], candidates[0], candidates[1])
    return np.asarray(y, dtype=np.float64)


@dataclass(frozen=True)
class Flight:
    heading_deg: FloatArray
    pitch_deg: FloatArray
    roll_deg: FloatArray
    altitude_ft: FloatArray
    asp_deg: FloatArray
    up_in_c: FloatArray
    up_in_h: dict[str, FloatArray]
    points_mm: dict[str, FloatArray]


def simulate_flight(
    rng: np.random.Generator,
    n: int,
    cameras: list[SimCamera],
    *,
    max_attitude_deg: float = 5.0,
    altitude_ft: tuple[float, float] = (2000.0, 30000.0),
    points: tuple[int, int] = (2, 4),
    half_width_mm: float = 40.0,
    noise_mm: float = 0.0,
    right_reading: bool = False,
    missing_fraction: float = 0.0,
    min_span_mm: float = 0.0,
) -> Flight:
    """Random flight: heading uniform, pitch and roll within ±max_attitude_deg, points at
    random x across ±half_width_mm (the first two at least ``min_span_mm`` apart),
    NaN-padded to the largest count; optionally some cameras missing. Every exposure
    keeps at least two points in all."""
    heading = rng.uniform(0.0, 360.0, n)
    pitch = rng.uniform(-max_attitude_deg, max_attitude_deg, n)
    roll = rng.uniform(-max_attitude_deg, max_attitude_deg, n)
    height = rng.uniform(*altitude_ft, n)
    rot = c_to_level(heading, pitch, roll)
    up_c = np.einsum("nji,j->ni", rot, np.array([0.0, 0.0, 1.0]))
    dip = dip_rad(height)
    missing = rng.random((n, len(cameras))) < missing_fraction
    counts = rng.integers(points[0], points[1] + 1, (n, len(cameras)))
    short = np.where(missing, 0, counts).sum(axis=1) < 2
    missing[short, 0] = False
    counts[short, 0] = max(2, points[0])
    width = max(int(points[1]), 2)
    up_h: dict[str, FloatArray] = {}
    pts: dict[str, FloatArray] = {}
    for k, cam in enumerate(cameras):
        axes = mount_axes(cam)
        u = up_c @ axes.T
        up_h[cam.label] = u
        count = counts[:, k]
        x = rng.uniform(-half_width_mm, half_width_mm, (n, width))
        if min_span_mm > 0.0:
            x[:, 0] = rng.uniform(-half_width_mm, -0.5 * min_span_mm, n)
            x[:, 1] = rng.uniform(0.5 * min_span_mm, half_width_mm, n)
        y = horizon_y(x, u[:, None, :], cam.focal_length_mm, dip[:, None])
        if noise_mm > 0.0:
            x = x + rng.normal(0.0, noise_mm, x.shape)
            y = y + rng.normal(0.0, noise_mm, y.shape)
        if right_reading:
            x = -x
        block = np.stack([x, y], axis=-1)
        block[np.arange(width)[None, :] >= count[:, None]] = np.nan
        block[missing[:, k]] = np.nan
        pts[cam.label] = block
    return Flight(
        heading_deg=heading,
        pitch_deg=pitch,
        roll_deg=roll,
        altitude_ft=height,
        asp_deg=true_asp_angles(rot),
        up_in_c=up_c,
        up_in_h=up_h,
        points_mm=pts,
    )


def random_cameras(rng: np.random.Generator, count: int) -> list[SimCamera]:
    """``count`` horizon cameras spread in azimuth, with small mount errors."""
    start = rng.uniform(0.0, 360.0)
    return [
        SimCamera(
            label=f"cam{k}",
            focal_length_mm=float(rng.uniform(60.0, 150.0)),
            azimuth_deg=float((start + 360.0 * k / count + rng.uniform(-20.0, 20.0)) % 360.0),
            elevation_deg=float(rng.uniform(-3.0, 3.0)),
            roll_deg=float(rng.uniform(-3.0, 3.0)),
        )
        for k in range(count)
    ]
