"""The figures of one pair of lines, and their derivatives, vectorised over leading axes.

A pair's marks come as ``xy_mm[..., 4, 2]``, counterclockwise: for the midside pair
N, W, S, E; for the corner pair NW, SW, SE, NE. The first line joins marks 0 and 2
(``u = P0 − P2``), the second marks 1 and 3 (``v = P1 − P3``). Every Jacobian has the
shape of its quantity followed by ``[4, 2]``: the derivative by each mark's x and y.
Source: ``fiducial-calibration.md`` of the specification (the figures and the
intersection); the derivatives are by hand and checked against finite differences in
tests/reductions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.reductions.fiducial import comparator_theta_rad

Array = NDArray[np.float64]


def _floats(x: ArrayLike) -> Array:
    return np.asarray(x, dtype=np.float64)


def _cross(p: Array, q: Array) -> Array:
    result: Array = p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]
    return result


def _perp(p: Array) -> Array:
    """``p`` turned by +90°: ``(−p_y, p_x)``; ``perp(p) · q = p × q``."""
    return np.stack([-p[..., 1], p[..., 0]], axis=-1)


def pair_theta_rad(xy_mm: ArrayLike) -> Array:
    """ϑ of the pair (radians): ``ϑ = 90° − atan2(u × v, u · v)``, exactly.

    The same formula, and the same code, as Method C (:func:`comparator_theta_rad`),
    so four midside marks give the same ϑ by either reduction.
    """
    theta, _, _ = comparator_theta_rad(xy_mm)
    return theta


def theta_jacobian(xy_mm: ArrayLike) -> Array:
    """∂ϑ/∂(x, y) of each mark (rad/mm), shape ``[..., 4, 2]``.

    ``ϑ = π/2 − (arg v − arg u)`` and ``∂ arg u/∂u = perp(u)/|u|²``, so
    ``∂ϑ/∂P0 = perp(u)/|u|² = −∂ϑ/∂P2`` and ``∂ϑ/∂P1 = −perp(v)/|v|² = −∂ϑ/∂P3``.
    """
    xy = _floats(xy_mm)
    u = xy[..., 0, :] - xy[..., 2, :]
    v = xy[..., 1, :] - xy[..., 3, :]
    d_u = _perp(u) / (u * u).sum(axis=-1, keepdims=True)
    d_v = -_perp(v) / (v * v).sum(axis=-1, keepdims=True)
    return np.stack([d_u, d_v, -d_u, -d_v], axis=-2)


def distances_mm(xy_mm: ArrayLike) -> Array:
    """``|P0 − P2|`` and ``|P1 − P3|`` (mm), shape ``[..., 2]``."""
    xy = _floats(xy_mm)
    u = xy[..., 0, :] - xy[..., 2, :]
    v = xy[..., 1, :] - xy[..., 3, :]
    return np.stack([np.hypot(u[..., 0], u[..., 1]), np.hypot(v[..., 0], v[..., 1])], axis=-1)


def distances_jacobian(xy_mm: ArrayLike) -> Array:
    """∂ of both distances by each mark's (x, y), shape ``[..., 2, 4, 2]``: ``±u/|u|``."""
    xy = _floats(xy_mm)
    u = xy[..., 0, :] - xy[..., 2, :]
    v = xy[..., 1, :] - xy[..., 3, :]
    u_hat = u / np.hypot(u[..., 0], u[..., 1])[..., None]
    v_hat = v / np.hypot(v[..., 0], v[..., 1])[..., None]
    zero = np.zeros_like(u_hat)
    first = np.stack([u_hat, zero, -u_hat, zero], axis=-2)
    second = np.stack([zero, v_hat, zero, -v_hat], axis=-2)
    return np.stack([first, second], axis=-3)


def _intersection_parameters(xy: Array) -> tuple[Array, Array, Array, Array]:
    p0, p1 = xy[..., 0, :], xy[..., 1, :]
    a = xy[..., 2, :] - p0
    b = xy[..., 3, :] - p1
    w = p1 - p0
    denominator = _cross(a, b)
    return _cross(w, b) / denominator, _cross(w, a) / denominator, a, b


def intersection_mm(xy_mm: ArrayLike) -> Array:
    """Where the two lines meet (mm), shape ``[..., 2]``.

    Solve ``P0 + t·(P2 − P0) = P1 + r·(P3 − P1)``: with ``a = P2 − P0``, ``b = P3 − P1``
    and ``w = P1 − P0``, ``t = (w × b)/(a × b)`` and ``X = P0 + t·a``.
    """
    xy = _floats(xy_mm)
    t, _, a, _ = _intersection_parameters(xy)
    result: Array = xy[..., 0, :] + t[..., None] * a
    return result


def intersection_jacobian(xy_mm: ArrayLike) -> Array:
    """∂X/∂(x, y) of each mark, shape ``[..., 2, 4, 2]`` (X's component first).

    Moving a mark of the first line moves X along the second line ``b``, by the shift of
    the first line at X: ``∂X/∂P0 = (1 − t)·b ⊗ perp(a)/(a × b)``,
    ``∂X/∂P2 = t·b ⊗ perp(a)/(a × b)``; likewise ``∂X/∂P1 = (1 − r)·a ⊗ perp(b)/(b × a)``
    and ``∂X/∂P3 = r·a ⊗ perp(b)/(b × a)`` with ``r = (w × a)/(a × b)``. The four add up
    to the identity: a translation of the plate moves X with it.
    """
    xy = _floats(xy_mm)
    t, r, a, b = _intersection_parameters(xy)
    denominator = _cross(a, b)[..., None, None]
    along_b = b[..., :, None] * _perp(a)[..., None, :] / denominator
    along_a = -a[..., :, None] * _perp(b)[..., None, :] / denominator
    t_, r_ = t[..., None, None], r[..., None, None]
    # Each term is [..., component, coordinate]; stacking on axis −2 puts the mark between.
    return np.stack(
        [(1.0 - t_) * along_b, (1.0 - r_) * along_a, t_ * along_b, r_ * along_a], axis=-2
    )


def turn_rad(xy_mm: ArrayLike, first_line_rad: float) -> Array:
    """How far the pair lies turned from its nominal directions (radians, in (−π, π]).

    The mean direction of the first line less ``first_line_rad`` and of the second line
    less ``first_line_rad + 90°``: the two lines deviate from square by ±ϑ/2, so the mean
    is the direction of the pair's bisecting frame, whatever ϑ is.
    """
    xy = _floats(xy_mm)
    u = xy[..., 0, :] - xy[..., 2, :]
    v = xy[..., 1, :] - xy[..., 3, :]
    to_nominal = rotation_matrix(-first_line_rad)
    u_n = u @ to_nominal.T
    v_n = -_perp(v) @ to_nominal.T
    u_hat = u_n / np.hypot(u_n[..., 0], u_n[..., 1])[..., None]
    v_hat = v_n / np.hypot(v_n[..., 0], v_n[..., 1])[..., None]
    mean = u_hat + v_hat
    result: Array = np.arctan2(mean[..., 1], mean[..., 0])
    return result


def rotation_matrix(angle_rad: ArrayLike) -> Array:
    """The counterclockwise rotation by ``angle_rad``, shape ``[..., 2, 2]``."""
    angle = _floats(angle_rad)
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)
