"""The vectorised formulas of the three methods and their sensitivities.

Every function broadcasts over leading axes; readings and coordinates in mm, ϑ in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.reductions.fiducial.types import SIGNS


def _floats(x: ArrayLike) -> NDArray[np.float64]:
    return np.asarray(x, dtype=np.float64)


def signed_sum(q: ArrayLike) -> NDArray[np.float64]:
    """``−q1 + q2 − q3 + q4`` over the last axis (length 4), in the readings' unit."""
    result: NDArray[np.float64] = _floats(q) @ SIGNS
    return result


def superposition_theta_rad(
    q_mm: ArrayLike,
    s_ac_mm: ArrayLike,
    s_bd_mm: ArrayLike,
    *,
    control: ArrayLike = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """ϑ and the rotation offset ε (radians) of superposition sets (Barth's method).

    ``q_mm[..., 4]`` are the readings q1..q4 in mm at negative N, W, S, E, positive
    counterclockwise; ``s_ac_mm`` (N–S) and ``s_bd_mm`` (W–E) the diagonals in mm (pass
    ``s`` for both when only the distance between opposite marks is known). With
    ``Σ = s_ac + s_bd`` and ``Δ = s_ac − s_bd``::

        ε = (q1 + q2 + q3 + q4) / Σ
        ϑ = [(−q1 + q2 − q3 + q4) − σ · Δ · ε] / Σ

    σ = +1 for a measuring set (positive W or E over negative N) and −1 for a control set
    (positive N or S over negative N, ``control=True``). With ``Δ = 0`` this is Barth's
    eq. 17, ``ϑ = (−q1 + q2 − q3 + q4) / (2 s)``; a control set then gives zero.

    Why σ: with the positive turned by a quarter, its W–E diagonal lies along the
    negative's N–S one and the offset ε adds ``+Δ·ε`` to the numerator; unturned (or
    turned by a half) the diagonals lie on their own kind and ε adds ``−Δ·ε``. The signs
    were checked by forward simulation of the plates (tests/reductions), which also gives
    the residual: below ``|ϑ|·ε²/2`` (0.01″ for ϑ = 2′, ε = 1°).
    """
    q = _floats(q_mm)
    total = _floats(s_ac_mm) + _floats(s_bd_mm)
    difference = _floats(s_ac_mm) - _floats(s_bd_mm)
    sigma = np.where(np.asarray(control, dtype=bool), -1.0, 1.0)
    epsilon = q.sum(axis=-1) / total
    theta = (signed_sum(q) - sigma * difference * epsilon) / total
    return theta, epsilon


def superposition_sensitivities(
    q_mm: NDArray[np.float64],
    s_ac_mm: float,
    s_bd_mm: float,
    control: NDArray[np.bool_],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """∂ϑ/∂q_i (shape [..., 4]), ∂ϑ/∂s_ac and ∂ϑ/∂s_bd of :func:`superposition_theta_rad`.

    With N = S − σΔQ/Σ: ∂ϑ/∂q_i = (c_i − σΔ/Σ)/Σ; ∂ϑ/∂s_ac = −σQ/Σ² + σΔQ/Σ³ − ϑ/Σ;
    ∂ϑ/∂s_bd = +σQ/Σ² + σΔQ/Σ³ − ϑ/Σ.
    """
    total = s_ac_mm + s_bd_mm
    difference = s_ac_mm - s_bd_mm
    sigma = np.where(control, -1.0, 1.0)
    theta, _ = superposition_theta_rad(q_mm, s_ac_mm, s_bd_mm, control=control)
    q_sum = q_mm.sum(axis=-1)
    d_q = (SIGNS - (sigma * difference / total)[..., None]) / total
    common = sigma * difference * q_sum / total**3 - theta / total
    d_sac = -sigma * q_sum / total**2 + common
    d_sbd = sigma * q_sum / total**2 + common
    return d_q, d_sac, d_sbd


def master_theta_rad(
    q_mm: ArrayLike,
    s_mm: ArrayLike,
    master_deviation_rad: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """ϑ (radians) against a right-angle master (Washer & Case; Barth eq. 18).

    ``ϑ = (−q1 + q2 − q3 + q4) / s + ϑ_m``, readings in mm taken as in the superposition
    method, ``s`` in mm, ``ϑ_m`` the certified deviation of the master's quadrant lying
    over negative N–O–W (its angle ``90° − ϑ_m``). The readings measure ``ϑ − ϑ_m``; the
    sign of ϑ_m was checked by forward simulation. Unequal diagonals are not corrected:
    how they enter depends on the master (radial lines: by ``−Δ·ε/s``; point marks on a
    circle: not at all), which the readings do not reveal.
    """
    return signed_sum(q_mm) / _floats(s_mm) + _floats(master_deviation_rad)


def comparator_theta_rad(
    xy_mm: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """ϑ (radians) and the diagonals s_ac, s_bd (mm) from comparator coordinates, exactly.

    ``xy_mm[..., 4, 2]`` holds (x, y) in mm of N, W, S, E in a right-handed frame. With
    ``u = N − S`` and ``v = W − E``: ``φ1 = atan2(u × v, u · v)``, ``ϑ = π/2 − φ1``,
    ``s_ac = |u|``, ``s_bd = |v|``. No small-angle approximation.
    """
    xy = _floats(xy_mm)
    u = xy[..., 0, :] - xy[..., 2, :]
    v = xy[..., 1, :] - xy[..., 3, :]
    cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    dot = u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1]
    theta: NDArray[np.float64] = np.pi / 2.0 - np.arctan2(cross, dot)
    return theta, np.hypot(u[..., 0], u[..., 1]), np.hypot(v[..., 0], v[..., 1])


def comparator_theta_u_rad(xy_mm: ArrayLike, coordinate_u_mm: ArrayLike) -> NDArray[np.float64]:
    """Standard uncertainty of :func:`comparator_theta_rad` from the coordinates (radians).

    Each of the eight coordinates independent with standard uncertainty ``u_xy`` (mm).
    The direction of ``u`` has gradient ``(−u_y, u_x)/|u|²`` with respect to N and the
    opposite with respect to S, each of norm ``1/|u|``; likewise for ``v``. Hence
    (GUM eq. 10) ``u(ϑ) = u_xy · √(2/s_ac² + 2/s_bd²)``, ``2·u_xy/s`` for equal diagonals.
    """
    _, s_ac, s_bd = comparator_theta_rad(xy_mm)
    result: NDArray[np.float64] = _floats(coordinate_u_mm) * np.sqrt(2.0 / s_ac**2 + 2.0 / s_bd**2)
    return result
