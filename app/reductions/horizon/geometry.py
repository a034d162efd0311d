"""Geometry of the horizon-camera method: dip, rotation matrices, up vector, ASP angles.

Frames and sign conventions (all matrices passive, ``v_B = M @ v_A``, rows of ``M`` are
B's axes written in A):

- L, local level: X east, Y north, Z up.
- C, mapping camera: x forward, y left, z up (the camera looks down -z).
- H, horizon camera: z out of the lens, y up on the upright image, x = y × z (left).

Horizon film coordinates are in the paper's "negative" frame: ``x = f·p_x/p_z`` and
``y = f·p_y/p_z`` for a direction ``p`` in H, so +y is the sky and +x the left of the view.

Source: G. H. Rosenfield, "Horizon Camera Orientation", Photogrammetric Engineering
(eqs. 1.1, 1.4, 1.8, 1.9, 1.12), as checked and corrected in the lab's horizon method
(docs/methods/horizon.md).

All functions broadcast over leading array dimensions; matrices have shape ``(..., 3, 3)``
and vectors ``(..., 3)``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

ARCSEC_PER_RAD = 180.0 * 3600.0 / np.pi
METRES_PER_FOOT = 0.3048
DIP_ARCSEC_PER_SQRT_FT = 58.82


def _f64(value: ArrayLike) -> FloatArray:
    return np.asarray(value, dtype=np.float64)


def dip_arcsec(altitude: ArrayLike, unit: Literal["ft", "m"] = "ft") -> FloatArray:
    """Dip of the apparent horizon below the true horizon, in arc seconds.

    ``D″ = 58.82·√H`` with H the flying height in feet above the surface at the horizon
    (Rosenfield eq. 1.1; the coefficient includes refraction, k ≈ 0.15). ``unit="m"``
    converts from metres with the international foot (0.3048 m). NaN stays NaN
    (altitude missing); a negative height is refused. dD/dH = D/(2H).
    """
    height = _f64(altitude)
    if unit == "m":
        height = height / METRES_PER_FOOT
    elif unit != "ft":
        raise ValueError(f"unit must be 'ft' or 'm', not {unit!r}")
    if np.any(height < 0.0):
        raise ValueError("altitude must not be negative")
    result: FloatArray = DIP_ARCSEC_PER_SQRT_FT * np.sqrt(height)
    return result


def _stack3x3(
    rows: tuple[
        tuple[FloatArray, FloatArray, FloatArray],
        tuple[FloatArray, FloatArray, FloatArray],
        tuple[FloatArray, FloatArray, FloatArray],
    ],
) -> FloatArray:
    shape = np.broadcast_shapes(*(np.shape(e) for row in rows for e in row))
    out = np.empty((*shape, 3, 3), dtype=np.float64)
    for i, row in enumerate(rows):
        for j, element in enumerate(row):
            out[..., i, j] = element
    return out


def r1(angle_rad: ArrayLike) -> FloatArray:
    """Passive rotation about x: ``[[1,0,0],[0,c,s],[0,−s,c]]`` (angle in radians)."""
    a = _f64(angle_rad)
    c, s = np.cos(a), np.sin(a)
    zero, one = np.zeros_like(a), np.ones_like(a)
    return _stack3x3(((one, zero, zero), (zero, c, s), (zero, -s, c)))


def r2(angle_rad: ArrayLike) -> FloatArray:
    """Passive rotation about y: ``[[c,0,−s],[0,1,0],[s,0,c]]`` (angle in radians)."""
    a = _f64(angle_rad)
    c, s = np.cos(a), np.sin(a)
    zero, one = np.zeros_like(a), np.ones_like(a)
    return _stack3x3(((c, zero, -s), (zero, one, zero), (s, zero, c)))


def r3(angle_rad: ArrayLike) -> FloatArray:
    """Passive rotation about z: ``[[c,s,0],[−s,c,0],[0,0,1]]`` (angle in radians)."""
    a = _f64(angle_rad)
    c, s = np.cos(a), np.sin(a)
    zero, one = np.zeros_like(a), np.ones_like(a)
    return _stack3x3(((c, s, zero), (-s, c, zero), (zero, zero, one)))


def mount_matrix(
    azimuth_deg: ArrayLike, elevation_deg: ArrayLike, roll_deg: ArrayLike
) -> FloatArray:
    """Mount matrix M, mapping camera C → horizon camera H (Rosenfield eq. 1.4).

    Layout ``[[A, B, C], [A′, B′, C′], [D, E, F]]`` with::

        A  = −cos α cos κ − sin α sin ω sin κ    B  =  sin α cos κ − cos α sin ω sin κ
        A′ =  cos α sin κ − sin α sin ω cos κ    B′ = −sin α sin κ − cos α sin ω cos κ
        C  =  cos ω sin κ    C′ = cos ω cos κ    D = sin α cos ω   E = cos α cos ω   F = sin ω

    (the OCR of the paper garbles B; this sign is the one that keeps M orthogonal).
    The third row is the viewing direction in C: azimuth α from +y (left) towards +x
    (forward), so 0° looks left, 90° forward, 180° right, 270° aft; elevation ω above C's
    xy-plane; roll κ > 0 turns the horizon camera clockwise as seen from behind it.
    Angles in degrees.
    """
    a, w, k = (
        np.radians(_f64(azimuth_deg)),
        np.radians(_f64(elevation_deg)),
        np.radians(_f64(roll_deg)),
    )
    ca, sa, cw, sw, ck, sk = np.cos(a), np.sin(a), np.cos(w), np.sin(w), np.cos(k), np.sin(k)
    return _stack3x3(
        (
            (-ca * ck - sa * sw * sk, sa * ck - ca * sw * sk, cw * sk),
            (ca * sk - sa * sw * ck, -sa * sk - ca * sw * ck, cw * ck),
            (sa * cw, ca * cw, sw),
        )
    )


def mount_angles(matrix: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Azimuth, elevation and roll (degrees) of a mount matrix C → H.

    ``α = atan2(D, E)`` (returned in [0°, 360°)), ``ω = asin(F)``, ``κ = atan2(C, C′)``:
    the inverse of :func:`mount_matrix` for |ω| < 90°.
    """
    m = _f64(matrix)
    azimuth = np.mod(np.degrees(np.arctan2(m[..., 2, 0], m[..., 2, 1])), 360.0)
    elevation = np.degrees(np.arcsin(np.clip(m[..., 2, 2], -1.0, 1.0)))
    roll = np.degrees(np.arctan2(m[..., 0, 2], m[..., 1, 2]))
    return azimuth, elevation, roll


def asp_matrix(omega_deg: ArrayLike, phi_deg: ArrayLike, kappa_deg: ArrayLike) -> FloatArray:
    """Mapping-camera attitude Mbar, L → C: ``R3(κ)·R2(φ)·R1(ω)`` (Rosenfield eq. 1.12).

    The ASP ω-φ-κ "aerial" sequence; angles in degrees.
    """
    omega, phi, kappa = (np.radians(_f64(x)) for x in (omega_deg, phi_deg, kappa_deg))
    result: FloatArray = r3(kappa) @ r2(phi) @ r1(omega)
    return result


def asp_angles(matrix: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """ASP ω, φ, κ (degrees) of an attitude matrix L → C.

    ``φ = asin(D̄)``, ``ω = atan2(−Ē, F̄)``, ``κ = atan2(−Ā′, Ā)`` (Rosenfield eq. 1.12,
    with atan2 throughout so that every quadrant comes out right).
    """
    m = _f64(matrix)
    phi = np.degrees(np.arcsin(np.clip(m[..., 2, 0], -1.0, 1.0)))
    omega = np.degrees(np.arctan2(-m[..., 2, 1], m[..., 2, 2]))
    kappa = np.degrees(np.arctan2(-m[..., 1, 0], m[..., 0, 0]))
    return omega, phi, kappa


def attitude_matrix(
    heading_deg: ArrayLike, pitch_deg: ArrayLike, roll_deg: ArrayLike
) -> FloatArray:
    """Mbar (L → C) from heading ψ (clockwise from north), pitch θ (nose up +) and roll ϕ
    (right wing down +), all in degrees: ``Mbar = R1(ϕ)·R2(−θ)·R3(90° − ψ)``.

    This is the aerospace heading-pitch-roll sequence (heading applied first) written in
    the frames L (east, north, up) and C (forward, left, up).
    """
    psi, theta, phi = (np.radians(_f64(x)) for x in (heading_deg, pitch_deg, roll_deg))
    result: FloatArray = r1(phi) @ r2(-theta) @ r3(np.pi / 2.0 - psi)
    return result


def vertical_from_roll_pitch(roll_deg: ArrayLike, pitch_deg: ArrayLike) -> FloatArray:
    """Unit up vector in C for roll ϕ and pitch θ (degrees).

    ``v = (sin θ, sin ϕ cos θ, cos ϕ cos θ)``: the third column of Mbar, which does not
    depend on the heading.
    """
    phi, theta = np.radians(_f64(roll_deg)), np.radians(_f64(pitch_deg))
    return np.stack(
        np.broadcast_arrays(
            np.sin(theta), np.sin(phi) * np.cos(theta), np.cos(phi) * np.cos(theta)
        ),
        axis=-1,
    )


def roll_pitch_tilt(vertical: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Roll ϕ, pitch θ and tilt (degrees) from the up vector ``v`` in C (any length).

    ``θ = asin(v_x)``, ``ϕ = atan2(v_y, v_z)``, ``tilt = acos(v_z)``, evaluated with atan2
    forms that stay accurate near level.
    """
    v = _f64(vertical)
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    roll = np.degrees(np.arctan2(vy, vz))
    pitch = np.degrees(np.arctan2(vx, np.hypot(vy, vz)))
    tilt = np.degrees(np.arctan2(np.hypot(vx, vy), vz))
    return roll, pitch, tilt


def up_vector_components(
    x1: FloatArray,
    y1: FloatArray,
    x2: FloatArray,
    y2: FloatArray,
    focal_length_mm: float | FloatArray,
    sin_dip: FloatArray | float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Component form of :func:`up_vector_two_point`: u_x, u_y, u_z and ``|d1 × d2|²``."""
    f = focal_length_mm
    inv1 = 1.0 / np.sqrt(x1 * x1 + y1 * y1 + f * f)
    inv2 = 1.0 / np.sqrt(x2 * x2 + y2 * y2 + f * f)
    return up_vector_from_directions(
        x1 * inv1, y1 * inv1, f * inv1, x2 * inv2, y2 * inv2, f * inv2, sin_dip
    )


def up_vector_from_directions(
    d1x: FloatArray,
    d1y: FloatArray,
    d1z: FloatArray | float,
    d2x: FloatArray,
    d2y: FloatArray,
    d2z: FloatArray | float,
    sin_dip: FloatArray | float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Exact up vector from two unit directions in H, and ``|d1 × d2|²``.

    With ``m = d1 + d2``, ``n = d1 × d2`` and ``c = d1·d2``: ``|m|² = 2(1 + c)``, so
    ``a/|m| = −sin D/(1 + c)``, ``a² = 2 sin²D/(1 + c)``, ``b/|n| = √((1 − a²)/|n|²)``
    and ``u = (a/|m|)·m + (b/|n|)·n``. The last value returned is
    the squared sine of the angle between the directions, the baseline of κ*. NaN where
    the directions coincide.
    """
    nx = d1y * d2z - d1z * d2y
    ny = d1z * d2x - d1x * d2z
    nz = d1x * d2y - d1y * d2x
    cos12 = d1x * d2x + d1y * d2y + d1z * d2z
    one_plus = 1.0 + cos12
    # From the cross product, not (1 − c)(1 + c): that cancels for close points.
    n_len2 = nx * nx + ny * ny + nz * nz
    a_over_m = -sin_dip / one_plus
    with np.errstate(invalid="ignore", divide="ignore"):
        b_over_n = np.sqrt((1.0 - 2.0 * sin_dip * sin_dip / one_plus) / n_len2)
    # Of the two mirror solutions, the one with the larger u_y has the sky up the film.
    b_over_n = np.where(n_len2 > 0.0, np.copysign(b_over_n, ny), np.nan)
    return (
        a_over_m * (d1x + d2x) + b_over_n * nx,
        a_over_m * (d1y + d2y) + b_over_n * ny,
        a_over_m * (d1z + d2z) + b_over_n * nz,
        n_len2,
    )


def up_vector_two_point(
    point1_mm: ArrayLike,
    point2_mm: ArrayLike,
    focal_length_mm: float,
    dip_arcsec_value: ArrayLike,
) -> FloatArray:
    """Exact up direction ``u`` in H from two horizon points (negative-frame film mm).

    With ``d_k = (x_k, y_k, f)/|·|``: ``m = d1 + d2``, ``n = d1 × d2``,
    ``a = −2 sin D/|m|``, ``b = √(1 − a²)``, ``u = a·m/|m| ± b·n/|n|``, the sign taken so
    that u_y is the larger (positive for an upright camera). ``u`` is the unit vector
    with ``u·d1 = u·d2 = −sin D``: both points lie on the dip cone, so no flat-line
    approximation is made. D in arc seconds. Points ``(..., 2)``; result ``(..., 3)``.
    """
    p1, p2 = _f64(point1_mm), _f64(point2_mm)
    sin_dip = np.sin(_f64(dip_arcsec_value) / ARCSEC_PER_RAD)
    ux, uy, uz, _ = up_vector_components(
        p1[..., 0], p1[..., 1], p2[..., 0], p2[..., 1], float(focal_length_mm), sin_dip
    )
    return np.stack(np.broadcast_arrays(ux, uy, uz), axis=-1)


def elevation_roll_from_up(up: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Elevation ω* and roll κ* (degrees) of a horizon camera from its up vector u in H.

    ``ω* = asin(u_z)``, ``κ* = atan2(u_x, u_y)`` (u normalised first).
    """
    u = _f64(up)
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    omega = np.degrees(np.arctan2(uz, np.hypot(ux, uy)))
    kappa = np.degrees(np.arctan2(ux, uy))
    return omega, kappa


def paper_elevation_roll(
    point1_mm: ArrayLike,
    point2_mm: ArrayLike,
    focal_length_mm: float,
    dip_arcsec_value: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """The paper's approximate ω*, κ* (degrees), Rosenfield eq. 1.8, for comparison only.

    ``ω* = −[D + atan(((y1 + y2)/2)/f)]``, ``κ* = atan((y1 − y2)/(x2 − x1))`` with the
    points ordered so that x2 > x1. It treats the horizon image as a straight line; the
    image is a conic, so ω* is biased by about ``D·(1/cos β − 1)`` for points at ±β off the
    axis (+181″ for ±25 mm, f = 100 mm, 10 000 ft) and κ* goes wrong for asymmetric points.
    """
    p1, p2 = _f64(point1_mm), _f64(point2_mm)
    omega, kappa = paper_components(
        p1[..., 0],
        p1[..., 1],
        p2[..., 0],
        p2[..., 1],
        float(focal_length_mm),
        _f64(dip_arcsec_value),
    )
    return np.degrees(omega), np.degrees(kappa)


def paper_components(
    x1: FloatArray,
    y1: FloatArray,
    x2: FloatArray,
    y2: FloatArray,
    focal_length_mm: float | FloatArray,
    dip_arcsec_value: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Component form of :func:`paper_elevation_roll`; returns radians."""
    swap = x2 < x1
    xa, xb = np.where(swap, x2, x1), np.where(swap, x1, x2)
    ya, yb = np.where(swap, y2, y1), np.where(swap, y1, y2)
    omega = -(dip_arcsec_value / ARCSEC_PER_RAD + np.arctan(0.5 * (ya + yb) / focal_length_mm))
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa = np.arctan((ya - yb) / (xb - xa))
    return omega, kappa


def asp_omega_phi_components(
    vx: FloatArray, vy: FloatArray, vz: FloatArray, kappa_rad: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """ASP ω, φ (radians) from the vertical in C and a known ASP κ.

    ``w = R3(κ)ᵀ·v``, ``ω = asin(w_y)``, ``φ = atan2(−w_x, w_z)``.
    """
    ck, sk = np.cos(kappa_rad), np.sin(kappa_rad)
    wx = ck * vx - sk * vy
    wy = sk * vx + ck * vy
    omega = np.arctan2(wy, np.hypot(wx, vz))
    phi = np.arctan2(-wx, vz)
    return omega, phi


def asp_kappa_from_heading_components(
    vx: FloatArray, vy: FloatArray, vz: FloatArray, heading_rad: FloatArray
) -> FloatArray:
    """ASP κ (radians) of ``Mbar = R1(ϕ)·R2(−θ)·R3(90° − ψ)`` for a true heading ψ.

    ``κ = atan2(−Ā′, Ā)`` written in terms of v = (sin θ, sin ϕ cos θ, cos ϕ cos θ):
    ``κ = atan2(v_x v_y sin ψ + v_z cos ψ, (v_y² + v_z²) sin ψ)``.
    """
    sp, cp = np.sin(heading_rad), np.cos(heading_rad)
    result: FloatArray = np.arctan2(vx * vy * sp + vz * cp, (vy * vy + vz * vz) * sp)
    return result


def asp_omega_phi(
    vertical: ArrayLike,
    *,
    kappa_deg: ArrayLike | None = None,
    heading_deg: ArrayLike | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """ASP ω, φ and κ (degrees) of the mapping camera from its vertical v in C.

    A horizon fixes only v, the third column of Mbar; ω and φ of the ASP sequence
    ``R3(κ)·R2(φ)·R1(ω)`` also depend on κ, i.e. on the heading. Give either the ASP κ
    (``w = R3(κ)ᵀ·v``, ``ω = asin(w_y)``, ``φ = atan2(−w_x, w_z)``) or the true heading ψ
    (Mbar built as ``R1(ϕ)·R2(−θ)·R3(90° − ψ)`` and its κ extracted); κ wins if both.
    """
    v = _f64(vertical)
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    norm = np.sqrt(vx * vx + vy * vy + vz * vz)
    vx, vy, vz = vx / norm, vy / norm, vz / norm
    if kappa_deg is not None:
        kappa = np.radians(_f64(kappa_deg))
    elif heading_deg is not None:
        kappa = asp_kappa_from_heading_components(vx, vy, vz, np.radians(_f64(heading_deg)))
    else:
        raise ValueError("give kappa_deg or heading_deg: ASP ω, φ depend on the heading")
    omega, phi = asp_omega_phi_components(vx, vy, vz, kappa)
    kappa_out = np.broadcast_to(kappa, np.shape(omega)).astype(np.float64)
    return np.degrees(omega), np.degrees(phi), np.degrees(kappa_out)
