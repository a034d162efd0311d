"""The kernel's working layout: one camera's points in a chunk, laid out (points, exposures)
so that sums over an exposure's points add contiguous rows; and the output arrays every
chunk writes its slice of."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from app.reductions.horizon.types import BoolArray, FloatArray, IntArray


@dataclass(frozen=True)
class CameraSetup:
    label: str
    f: float
    matrix: FloatArray
    points: FloatArray | None
    # Standard uncertainties of α, ω, κ (rad) and of f (mm); NaN: not stated.
    mount_u_rad: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    focal_u_mm: float = math.nan
    # Mᵀ·∂M/∂p for p = α, ω, κ (budget.mount_derivatives), shape (3, 3, 3).
    mount_derivatives: FloatArray = field(default_factory=lambda: np.zeros((3, 3, 3)))


@dataclass
class CameraData:
    """One camera's points in a chunk, laid out (points, exposures).

    ``x1, y1, x2, y2``: film coordinates of the outermost two points (NaN if absent);
    ``d1``, ``d2``: their unit directions in H; ``sx, sy, sz``: every point's direction
    in C (0 where padded, with weight 0).
    """

    camera: CameraSetup
    count: IntArray
    x1: FloatArray
    y1: FloatArray
    x2: FloatArray
    y2: FloatArray
    d1: tuple[FloatArray, FloatArray, FloatArray]
    d2: tuple[FloatArray, FloatArray, FloatArray]
    sx: FloatArray
    sy: FloatArray
    sz: FloatArray
    weight: FloatArray


@dataclass(frozen=True)
class Settings:
    negate_x: bool
    point_u_mm: float
    estimate_dip: bool
    max_tilt_deg: float
    min_span_deg: float
    residual_factor: float
    # Standard uncertainty of the refraction coefficient k; NaN: not stated.
    refraction_u: float = math.nan


@dataclass
class CameraOutputs:
    count: IntArray
    omega_exact: FloatArray
    kappa_exact: FloatArray
    omega_paper: FloatArray
    kappa_paper: FloatArray
    roll: FloatArray
    pitch: FloatArray
    up: FloatArray
    vertical: FloatArray
    rms: FloatArray
    flags: NDArray[np.uint8]
    consistency_chi2: FloatArray

    @classmethod
    def allocate(cls, n: int) -> CameraOutputs:
        # Every chunk writes every element, so no fill is needed.
        def e(*shape: int) -> FloatArray:
            return np.empty(shape, dtype=np.float64)

        return cls(
            count=np.empty(n, dtype=np.int64),
            omega_exact=e(n),
            kappa_exact=e(n),
            omega_paper=e(n),
            kappa_paper=e(n),
            roll=e(n),
            pitch=e(n),
            # Components as rows: each chunk writes contiguous runs; results show (n, 3).
            up=e(3, n),
            vertical=e(3, n),
            rms=e(n),
            flags=np.empty(n, dtype=np.uint8),
            consistency_chi2=e(n),
        )

    def clear(self, sl: slice) -> None:
        for array in (
            self.omega_exact,
            self.kappa_exact,
            self.omega_paper,
            self.kappa_paper,
            self.roll,
            self.pitch,
            self.rms,
            self.consistency_chi2,
        ):
            array[sl] = np.nan
        self.up[:, sl] = np.nan
        self.vertical[:, sl] = np.nan
        self.count[sl] = 0
        self.flags[sl] = 0


@dataclass
class Outputs:
    roll: FloatArray
    pitch: FloatArray
    tilt: FloatArray
    vertical: FloatArray
    roll_u: FloatArray
    pitch_u: FloatArray
    asp_omega: FloatArray
    asp_phi: FloatArray
    asp_kappa: FloatArray
    disagreement: FloatArray
    rms: FloatArray
    dip: FloatArray
    dip_u: FloatArray
    dip_estimated: BoolArray
    n_points: IntArray
    flags: NDArray[np.uint16]
    cam: dict[str, CameraOutputs]
    # Per source of the uncertainty budget (budget.BUDGET_SOURCES), arcsec.
    budget_roll: dict[str, FloatArray]
    budget_pitch: dict[str, FloatArray]

    @classmethod
    def allocate(cls, n: int, labels: Sequence[str], sources: Sequence[str]) -> Outputs:
        def e(*shape: int) -> FloatArray:
            return np.empty(shape, dtype=np.float64)

        return cls(
            roll=e(n),
            pitch=e(n),
            tilt=e(n),
            vertical=e(3, n),
            roll_u=e(n),
            pitch_u=e(n),
            asp_omega=e(n),
            asp_phi=e(n),
            asp_kappa=e(n),
            disagreement=e(n),
            rms=e(n),
            dip=e(n),
            dip_u=e(n),
            dip_estimated=np.empty(n, dtype=np.bool_),
            n_points=np.empty(n, dtype=np.int64),
            flags=np.empty(n, dtype=np.uint16),
            cam={label: CameraOutputs.allocate(n) for label in labels},
            budget_roll={name: e(n) for name in sources},
            budget_pitch={name: e(n) for name in sources},
        )


def camera_data(camera: CameraSetup, lo: int, hi: int, settings: Settings) -> CameraData | None:
    if camera.points is None or camera.points.shape[1] == 0:
        return None
    block = camera.points[lo:hi]
    # (points, exposures) layout: sums over an exposure's points add contiguous rows.
    x = np.ascontiguousarray(block[:, :, 0].T)
    y = np.ascontiguousarray(block[:, :, 1].T)
    if settings.negate_x:
        np.negative(x, out=x)
    missing = np.isnan(x)
    k = x.shape[0]
    any_missing = bool(missing.any())
    if any_missing:
        count = (k - missing.sum(axis=0)).astype(np.int64)
    else:
        count = np.full(x.shape[1], k, dtype=np.int64)
    f = camera.f
    m = camera.matrix
    xf2 = x * x
    xf2 += f * f
    rho2 = y * y
    rho2 += xf2
    inv = 1.0 / np.sqrt(rho2)
    dx, dy, dz = x * inv, y * inv, f * inv
    if k == 2:
        x1, y1, x2, y2 = x[0], y[0], x[1], y[1]
        d1 = (dx[0], dy[0], dz[0])
        d2 = (dx[1], dy[1], dz[1])
    else:
        low = np.argmin(np.where(missing, np.inf, x), axis=0)[None, :]
        high = np.argmax(np.where(missing, -np.inf, x), axis=0)[None, :]

        def pick(a: FloatArray, at: NDArray[np.intp]) -> FloatArray:
            picked: FloatArray = np.take_along_axis(a, at, axis=0)[0]
            return picked

        x1, y1, x2, y2 = pick(x, low), pick(y, low), pick(x, high), pick(y, high)
        d1 = (pick(dx, low), pick(dy, low), pick(dz, low))
        d2 = (pick(dx, high), pick(dy, high), pick(dz, high))
    if any_missing:
        # New arrays: d1 and d2 may be views of these rows and must keep their NaN.
        dx, dy, dz = (np.where(missing, 0.0, a) for a in (dx, dy, dz))
    sx = m[0, 0] * dx + m[1, 0] * dy + m[2, 0] * dz
    sy = m[0, 1] * dx + m[1, 1] * dy + m[2, 1] * dz
    sz = m[0, 2] * dx + m[1, 2] * dy + m[2, 2] * dz
    # Angular standard deviation of a point across the horizon: u·√(x² + f²)/ρ².
    weight = rho2 * rho2
    weight /= xf2 * settings.point_u_mm**2
    if any_missing:
        weight[missing] = 0.0
    return CameraData(camera, count, x1, y1, x2, y2, d1, d2, sx, sy, sz, weight)
