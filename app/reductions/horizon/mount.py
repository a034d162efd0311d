"""Calibration of a horizon-camera mount from exposures of known attitude (Wahba / Kabsch)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.reductions.horizon.errors import HorizonInputError
from app.reductions.horizon.geometry import ARCSEC_PER_RAD, mount_angles

FloatArray = NDArray[np.float64]

# Two verticals closer than this cannot fix the rotation about them: refuse.
MIN_SPREAD_DEG = 0.5
# Below this spread the roll about the mean vertical is poorly determined: warn.
WARN_SPREAD_DEG = 5.0


@dataclass(frozen=True)
class MountCalibration:
    """Mount angles recovered by :func:`calibrate_mount`.

    ``matrix`` is the mount M (C → H). ``residuals_arcsec[k]`` is the angle between the
    measured ``u_k`` and ``M·v_k``; ``rms_arcsec`` their root mean square. ``spread_deg``
    measures how far apart the verticals are (the smaller, the worse the rotation about
    them is determined). ``azimuth_u_arcsec`` etc. are standard uncertainties from the
    residuals (isotropic errors assumed, ``2k − 3`` degrees of freedom; NaN for k = 2 with
    an exact fit). ``warnings`` are plain sentences.
    """

    azimuth_deg: float
    elevation_deg: float
    roll_deg: float
    residuals_arcsec: FloatArray
    rms_arcsec: float
    matrix: FloatArray
    spread_deg: float
    azimuth_u_arcsec: float
    elevation_u_arcsec: float
    roll_u_arcsec: float
    warnings: tuple[str, ...]


def _unit_rows(value: ArrayLike, field: str) -> FloatArray:
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 3:
        raise HorizonInputError(field, f"must have shape (k, 3), not {array.shape}")
    bad = np.flatnonzero(~np.all(np.isfinite(array), axis=1))
    if bad.size:
        raise HorizonInputError(f"{field}[{bad[0]}]", "must be finite")
    norm = np.linalg.norm(array, axis=1)
    zero = np.flatnonzero(norm < 1e-12)
    if zero.size:
        raise HorizonInputError(f"{field}[{zero[0]}]", "is a zero vector")
    result: FloatArray = array / norm[:, None]
    return result


def _spread_deg(unit_rows: FloatArray) -> float:
    """2·atan(σ2/σ1) of the stacked unit vectors: the angle between two of them, and a
    comparable measure of their spread for more."""
    singular = np.linalg.svd(unit_rows, compute_uv=False)
    return float(np.degrees(2.0 * np.arctan2(singular[1], singular[0])))


def calibrate_mount(
    up_in_camera_h: ArrayLike,
    vertical_in_mapping_c: ArrayLike,
    weights: ArrayLike | None = None,
) -> MountCalibration:
    """Mount matrix M (C → H) and its angles from k ≥ 2 pairs ``u_k = M·v_k``.

    ``v_k`` is the up direction in the mapping camera (known: levelled stand or aerial
    triangulation), ``u_k`` the up direction the horizon camera measured (for instance
    :func:`app.reductions.horizon.up_vector_two_point` or ``per_camera[...].up`` of a
    reduction). Wahba's problem, minimise ``Σ w_k |u_k − M v_k|²``, is solved by the SVD
    of ``B = Σ w_k u_k v_kᵀ = U S Vᵀ``: ``M = U diag(1, 1, det U·det V) Vᵀ`` (Kabsch).
    Then ``α = atan2(D, E)``, ``ω = asin(F)``, ``κ = atan2(C, C′)``. Raises
    :class:`HorizonInputError` for fewer than two pairs or (nearly) parallel verticals.
    Source: G. Wahba, SIAM Review 7 (1965) 409; W. Kabsch, Acta Cryst. A32 (1976) 922.
    """
    u = _unit_rows(up_in_camera_h, "up_in_camera_h")
    v = _unit_rows(vertical_in_mapping_c, "vertical_in_mapping_c")
    if u.shape != v.shape:
        raise HorizonInputError(
            "vertical_in_mapping_c", f"has {v.shape[0]} rows but up_in_camera_h has {u.shape[0]}"
        )
    k = u.shape[0]
    if k < 2:
        raise HorizonInputError(
            "vertical_in_mapping_c", f"needs at least 2 non-parallel pairs, got {k}"
        )
    if weights is None:
        w = np.ones(k)
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (k,) or not bool(np.all(np.isfinite(w) & (w > 0.0))):
            raise HorizonInputError("weights", f"must be {k} positive finite numbers")
    spread_v = _spread_deg(v)
    spread_u = _spread_deg(u)
    for field, spread in (("vertical_in_mapping_c", spread_v), ("up_in_camera_h", spread_u)):
        if spread < MIN_SPREAD_DEG:
            raise HorizonInputError(
                field,
                f"the vectors are (nearly) parallel (spread {spread:.3f}° < {MIN_SPREAD_DEG}°): "
                "the rotation about them is undetermined; use attitudes tilted differently",
            )
    b = (u * w[:, None]).T @ v
    left, _, right_t = np.linalg.svd(b)
    sign = np.sign(np.linalg.det(left) * np.linalg.det(right_t))
    matrix: FloatArray = left @ np.diag([1.0, 1.0, sign]) @ right_t
    predicted = v @ matrix.T
    cross = np.linalg.norm(np.cross(predicted, u), axis=1)
    dot = np.sum(predicted * u, axis=1)
    residuals = np.arctan2(cross, dot) * ARCSEC_PER_RAD
    azimuth, elevation, roll = mount_angles(matrix)
    u_az, u_el, u_roll = _angle_uncertainties(matrix, v, w, residuals / ARCSEC_PER_RAD)
    warnings: list[str] = []
    if min(spread_v, spread_u) < WARN_SPREAD_DEG:
        warnings.append(
            f"the verticals span only {min(spread_v, spread_u):.2f}°: the rotation about them "
            "(mostly the azimuth) is determined about "
            f"{1.0 / np.sin(np.radians(min(spread_v, spread_u))):.0f} times worse than one "
            "horizon measurement"
        )
    if k == 2:
        warnings.append(
            "two pairs leave a single redundant quantity (the angle between them): "
            "the residuals are hardly a check; use more attitudes"
        )
    return MountCalibration(
        azimuth_deg=float(azimuth),
        elevation_deg=float(elevation),
        roll_deg=float(roll),
        residuals_arcsec=residuals,
        rms_arcsec=float(np.sqrt(np.mean(residuals**2))),
        matrix=matrix,
        spread_deg=min(spread_v, spread_u),
        azimuth_u_arcsec=u_az,
        elevation_u_arcsec=u_el,
        roll_u_arcsec=u_roll,
        warnings=tuple(warnings),
    )


def _angle_uncertainties(
    matrix: FloatArray, v: FloatArray, w: FloatArray, residuals_rad: FloatArray
) -> tuple[float, float, float]:
    """Standard uncertainties (″) of α, ω, κ propagated from the fit.

    With ``M_true = M·(I + [δ]×)``, δ a small rotation in C, each pair gives
    ``Mᵀu_k − v_k ≈ δ × v_k``: information ``Σ w_k (I − v_k v_kᵀ)``, variance factor
    ``Σ w_k r_k² / (2k − 3)``. The angles' Jacobian is taken by finite differences.
    """
    k = v.shape[0]
    dof = 2 * k - 3
    information = np.einsum("k,kij->ij", w, np.eye(3) - v[:, :, None] * v[:, None, :])
    variance = float(np.sum(w * residuals_rad**2)) / dof
    if variance == 0.0:
        return (float("nan"),) * 3
    covariance = variance * np.linalg.inv(information)
    step = 1e-7
    base = np.array(mount_angles(matrix), dtype=np.float64)
    jacobian = np.empty((3, 3))
    for j in range(3):
        delta = np.zeros(3)
        delta[j] = step
        skew = np.array(
            [[0.0, -delta[2], delta[1]], [delta[2], 0.0, -delta[0]], [-delta[1], delta[0], 0.0]]
        )
        moved = np.array(mount_angles(matrix @ (np.eye(3) + skew)), dtype=np.float64)
        change = (moved - base + 180.0) % 360.0 - 180.0
        jacobian[:, j] = change / step
    angle_cov = jacobian @ covariance @ jacobian.T
    sigma = np.sqrt(np.diag(angle_cov)) * 3600.0
    return float(sigma[0]), float(sigma[1]), float(sigma[2])
