"""Batched Gauss–Newton fit of the vertical to horizon points, many exposures at once.

Each horizon point, as a unit direction ``s`` in the mapping-camera frame C, lies on the
dip cone around the vertical ``v``: ``asin(v·s) = −D``. The fit minimises
``Σ w·(asin(v·s) + D)²`` over ``v = (sin θ, sin ϕ cos θ, cos ϕ cos θ)`` (roll ϕ, pitch θ)
and optionally D. Arrays are laid out ``(points, exposures)`` so that the sums over the
few points of an exposure are additions of contiguous rows; the normal equations are
2×2 or 3×3 per exposure and solved in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

# Relative size of the normal-matrix determinant below which the geometry is taken as
# singular (e.g. all points of an exposure at one spot).
_SINGULAR = 1e-12


@dataclass(frozen=True)
class VerticalFit:
    """Result of :func:`fit_vertical` for m exposures (angles in radians).

    ``residual_rad`` is ``asin(v·s) + D`` at the solution, shape (points, m), 0 where masked.
    ``var_*_rad2`` are the diagonal of the inverse normal matrix, i.e. a priori variances
    when the weights are inverse variances. ``determined`` is False where the normal matrix
    was singular or the iteration did not converge.
    """

    roll_rad: FloatArray
    pitch_rad: FloatArray
    dip_rad: FloatArray
    residual_rad: FloatArray
    var_roll_rad2: FloatArray
    var_pitch_rad2: FloatArray
    var_dip_rad2: FloatArray
    determined: BoolArray
    iterations: int


def fit_vertical(
    sx: FloatArray,
    sy: FloatArray,
    sz: FloatArray,
    weight: FloatArray,
    dip_rad: FloatArray,
    roll0_rad: FloatArray,
    pitch0_rad: FloatArray,
    *,
    estimate_dip: bool = False,
    max_iterations: int = 20,
    tolerance_rad: float = 1e-8,
) -> VerticalFit:
    """Least-squares vertical (and dip) for each exposure, Gauss–Newton.

    ``sx, sy, sz, weight``: (points, m); padded points must have weight 0 (their s may be
    anything finite). ``dip_rad``: (m,) known dip, or the starting value when
    ``estimate_dip``. Residual ``r = asin(v·s) + D``, Jacobian
    ``∂r/∂ϕ = cos θ (s_y cos ϕ − s_z sin ϕ)/√(1 − (v·s)²)``,
    ``∂r/∂θ = (s_x cos θ − sin θ (s_y sin ϕ + s_z cos ϕ))/√(1 − (v·s)²)``, ``∂r/∂D = 1``.
    Each exposure iterates until its step is below ``tolerance_rad`` (1e-8 rad, 0.002″);
    near a close fit Gauss–Newton contracts the error by far more than 100 per step, so
    what remains is well below 1e-10 rad. Exposures still moving after
    ``max_iterations`` steps, or with a singular normal matrix, are not ``determined``.
    """
    roll = roll0_rad.astype(np.float64, copy=True)
    pitch = pitch0_rad.astype(np.float64, copy=True)
    dip = dip_rad.astype(np.float64, copy=True)
    m = roll.shape[0]
    determined = np.zeros(m, dtype=np.bool_)
    var_roll = np.full(m, np.nan)
    var_pitch = np.full(m, np.nan)
    var_dip = np.full(m, np.nan) if estimate_dip else np.zeros(m)
    root_w = np.sqrt(weight)
    # Most exposures converge in two or three steps; the rest (poor geometry) go on alone,
    # on a compacted copy of their columns.
    active = np.arange(m)
    work = (sx, sy, sz, root_w)
    iterations = 0
    while active.size and iterations < max_iterations:
        iterations += 1
        a_roll, a_pitch, a_dip = roll[active], pitch[active], dip[active]
        d_roll, d_pitch, d_dip, v_roll, v_pitch, v_dip, singular = _gauss_newton_step(
            *work, a_roll, a_pitch, a_dip, estimate_dip
        )
        roll[active] = a_roll - d_roll
        pitch[active] = a_pitch - d_pitch
        var_roll[active], var_pitch[active] = v_roll, v_pitch
        size = np.maximum(np.abs(d_roll), np.abs(d_pitch))
        if estimate_dip:
            dip[active] = a_dip - d_dip
            var_dip[active] = v_dip
            size = np.maximum(size, np.abs(d_dip))
        done = size < tolerance_rad
        determined[active[done & ~singular]] = True
        determined[active[singular]] = False
        still = ~(done | singular)
        remaining = np.count_nonzero(still)
        # Copying the columns still moving pays only once most have finished; until then
        # the finished ones are carried along (their further steps are negligible).
        if remaining == 0:
            break
        if remaining < 0.75 * still.size:
            work = tuple(a[:, still] for a in work)  # type: ignore[assignment]
            active = active[still]
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    c = sx * sp
    c += sy * (sr * cp)
    c += sz * (cr * cp)
    residual = np.arcsin(c)
    residual += dip
    residual[weight == 0.0] = 0.0
    return VerticalFit(
        roll_rad=roll,
        pitch_rad=pitch,
        dip_rad=dip,
        residual_rad=residual,
        var_roll_rad2=var_roll,
        var_pitch_rad2=var_pitch,
        var_dip_rad2=var_dip,
        determined=determined,
        iterations=iterations,
    )


def _gauss_newton_step(
    sx: FloatArray,
    sy: FloatArray,
    sz: FloatArray,
    root_w: FloatArray,
    roll: FloatArray,
    pitch: FloatArray,
    dip: FloatArray,
    estimate_dip: bool,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, BoolArray]:
    """One step: corrections to subtract, the inverse normal matrix's diagonal, singular."""
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    # v·s = s_x sin θ + cos θ (s_y sin ϕ + s_z cos ϕ); the bracket recurs in ∂/∂θ.
    t = sy * sr
    t += sz * cr
    c = t * cp
    c += sx * sp
    residual = np.arcsin(c)
    residual += dip
    residual *= root_w
    # Rows of the Jacobian and residuals scaled by √w make the normal equations plain
    # sums; 1/√(1 − c²) stays near 1 since c is the sine of a small elevation.
    scale = c * c
    np.subtract(1.0, scale, out=scale)
    np.sqrt(scale, out=scale)
    np.divide(root_w, scale, out=scale)
    j_roll = sy * (cr * cp)
    j_roll -= sz * (sr * cp)
    j_roll *= scale
    j_pitch = sx * cp
    j_pitch -= t * sp
    j_pitch *= scale
    n11 = np.einsum("ij,ij->j", j_roll, j_roll)
    n12 = np.einsum("ij,ij->j", j_roll, j_pitch)
    n22 = np.einsum("ij,ij->j", j_pitch, j_pitch)
    b1 = np.einsum("ij,ij->j", j_roll, residual)
    b2 = np.einsum("ij,ij->j", j_pitch, residual)
    if not estimate_dip:
        d_roll, d_pitch, v_roll, v_pitch, singular = _solve2(n11, n12, n22, b1, b2)
        zero = np.zeros_like(d_roll)
        return d_roll, d_pitch, zero, v_roll, v_pitch, zero, singular
    n13 = np.einsum("ij,ij->j", j_roll, root_w)
    n23 = np.einsum("ij,ij->j", j_pitch, root_w)
    n33 = np.einsum("ij,ij->j", root_w, root_w)
    b3 = np.einsum("ij,ij->j", root_w, residual)
    return _solve3(n11, n12, n13, n22, n23, n33, b1, b2, b3)


def _solve2(
    n11: FloatArray, n12: FloatArray, n22: FloatArray, b1: FloatArray, b2: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, BoolArray]:
    """Solve [[n11, n12], [n12, n22]]·x = b; singular rows come out non-finite."""
    det = n11 * n22
    det -= n12 * n12
    singular = ~(det > _SINGULAR * n11 * n22)
    inv_det = 1.0 / det
    x1 = n22 * b1
    x1 -= n12 * b2
    x1 *= inv_det
    x2 = n11 * b2
    x2 -= n12 * b1
    x2 *= inv_det
    return x1, x2, n22 * inv_det, n11 * inv_det, singular


def _solve3(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    e: FloatArray,
    f: FloatArray,
    r1: FloatArray,
    r2: FloatArray,
    r3: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, BoolArray]:
    """Solve the symmetric system [[a,b,c],[b,d,e],[c,e,f]]·x = r by cofactors; singular
    rows come out non-finite."""
    c11 = d * f - e * e
    c12 = c * e - b * f
    c13 = b * e - c * d
    c22 = a * f - c * c
    c23 = b * c - a * e
    c33 = a * d - b * b
    det = a * c11 + b * c12 + c * c13
    singular = ~(det > _SINGULAR * a * d * f)
    inv_det = 1.0 / det
    x1 = (c11 * r1 + c12 * r2 + c13 * r3) * inv_det
    x2 = (c12 * r1 + c22 * r2 + c23 * r3) * inv_det
    x3 = (c13 * r1 + c23 * r2 + c33 * r3) * inv_det
    return x1, x2, x3, c11 * inv_det, c22 * inv_det, c33 * inv_det, singular
