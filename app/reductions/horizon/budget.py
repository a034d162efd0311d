"""The uncertainty budget of each exposure's roll and pitch, and the cameras' consistency.

GUM (JCGM 100:2008) law of propagation with the sensitivity coefficients taken
**analytically** from the linearised least squares at the solution: the fitted
``x = (ϕ, θ)`` (and D where it is estimated) makes ``Σ w·a·r = 0`` with
``r = asin(v·s) + D`` and ``a = ∂r/∂x``, so an input ``p`` moves it by
``∂x/∂p = −N⁻¹·Σ w·a·∂r/∂p`` (``N = Σ w·a·aᵀ``, the fit's normal matrix). Per point:

- a mount angle p of camera i: ``∂(v·s)/∂p = s·(Mᵀ·∂M/∂p·v)``, ``s`` the point in C;
- its focal length: ``∂(v·s)/∂f = (U_z − (v·s)·d_z)·d_z/f`` with ``U = M·v`` and
  ``d_z = (M·s)_z`` (the point's direction in H is ``(x, y, f)/ρ``);
- the dip: ``∂r/∂D = 1``, with ``D = 58.82″·√H_ft`` standing for
  ``√(2H(1 − k)/R)``: ``∂D/∂H = D/(2H)`` and ``∂D/∂k = −D/(2(1 − k))`` at k = 0.15.

The film line is the fit's own ``N⁻¹`` (the point uncertainty as weight). The inputs are
taken as uncorrelated (a mount calibration's covariance between its angles is not
kept); a source whose uncertainty is not stated gives NaN, "not stated", never 0.

The consistency test compares every two cameras' own roll and pitch: their difference
``Δ`` against its covariance ``S`` (each camera's film ``N_i⁻¹`` and the mount, focal
length and dip terms through each camera's own sensitivities), ``χ² = Δᵀ·S⁻¹·Δ`` with 2
degrees of freedom. A pair beyond ``CONSISTENCY_CHI2`` disagrees; the camera shared by
every disagreeing pair, when at least two pairs disagree, is the one most likely wrong.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.reductions.horizon.geometry import ARCSEC_PER_RAD
from app.reductions.horizon.layout import CameraData, Outputs
from app.reductions.horizon.types import BoolArray, FloatArray
from app.reductions.horizon.warnings import CameraFlag, ExposureFlag

# χ² of 2 degrees of freedom exceeded with probability 0.001: −2·ln(0.001).
CONSISTENCY_CHI2 = -2.0 * math.log(0.001)
# The refraction coefficient the dip formula's 58.82″/√ft stands for.
REFRACTION_K = 0.15
BUDGET_SOURCES = ("film", "mount", "focal_length", "height", "refraction")


@functools.lru_cache(maxsize=256)
def mount_derivatives(azimuth_deg: float, elevation_deg: float, roll_deg: float) -> FloatArray:
    """``Mᵀ·∂M/∂p`` for p = α, ω, κ (per radian), shape (3, 3, 3), read-only; M as in
    :func:`app.reductions.horizon.geometry.mount_matrix`, differentiated by hand. Kept
    per mount: a flight's cameras are few, and calls of one exposure many."""
    a, w, k = (math.radians(v) for v in (azimuth_deg, elevation_deg, roll_deg))
    ca, sa, cw, sw, ck, sk = (
        math.cos(a),
        math.sin(a),
        math.cos(w),
        math.sin(w),
        math.cos(k),
        math.sin(k),
    )
    m = np.array(
        [
            [-ca * ck - sa * sw * sk, sa * ck - ca * sw * sk, cw * sk],
            [ca * sk - sa * sw * ck, -sa * sk - ca * sw * ck, cw * ck],
            [sa * cw, ca * cw, sw],
        ]
    )
    d_alpha = np.array(
        [
            [sa * ck - ca * sw * sk, ca * ck + sa * sw * sk, 0.0],
            [-sa * sk - ca * sw * ck, -ca * sk + sa * sw * ck, 0.0],
            [ca * cw, -sa * cw, 0.0],
        ]
    )
    d_omega = np.array(
        [
            [-sa * cw * sk, -ca * cw * sk, -sw * sk],
            [-sa * cw * ck, -ca * cw * ck, -sw * ck],
            [-sa * sw, -ca * sw, cw],
        ]
    )
    d_kappa = np.array(
        [
            [ca * sk - sa * sw * ck, -sa * sk - ca * sw * ck, cw * ck],
            [ca * ck + sa * sw * sk, -sa * ck + ca * sw * sk, -cw * sk],
            [0.0, 0.0, 0.0],
        ]
    )
    result = np.stack([m.T @ d for d in (d_alpha, d_omega, d_kappa)])
    result.flags.writeable = False
    return result


@dataclass
class CameraTerms:
    """One camera's share of the fit at the solution, arrays over the chunk's exposures:
    its normal matrix ``n11, n12, n22`` (and with the dip ``n13, n23, n33``), and per
    stated input ``(b1, b2, b3, u)``: ``Σ w·a·∂r/∂p`` and the input's standard
    uncertainty (rad, or mm for the focal length)."""

    n11: FloatArray
    n12: FloatArray
    n22: FloatArray
    n13: FloatArray
    n23: FloatArray
    n33: FloatArray
    inputs: dict[str, tuple[FloatArray, FloatArray, FloatArray, float]]


def camera_terms(
    d: CameraData, v: tuple[FloatArray, FloatArray, FloatArray], roll: FloatArray
) -> CameraTerms:
    """:class:`CameraTerms` of camera ``d`` at the combined vertical ``v``."""
    vx, vy, vz = v
    sx, sy, sz = d.sx, d.sy, d.sz
    cr, sr = np.cos(roll), np.sin(roll)
    cp = np.hypot(vy, vz)
    sp = vx
    t = sy * sr
    t += sz * cr
    c = t * cp
    c += sx * sp
    root_w = np.sqrt(d.weight)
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

    def dot(a: FloatArray, b: FloatArray) -> FloatArray:
        result: FloatArray = np.einsum("ij,ij->j", a, b)
        return result

    inputs: dict[str, tuple[FloatArray, FloatArray, FloatArray, float]] = {}
    setup = d.camera
    for p, name in enumerate(("azimuth", "elevation", "roll")):
        u = setup.mount_u_rad[p]
        if math.isnan(u):
            continue
        k = setup.mount_derivatives[p]
        kx = k[0, 0] * vx + k[0, 1] * vy + k[0, 2] * vz
        ky = k[1, 0] * vx + k[1, 1] * vy + k[1, 2] * vz
        kz = k[2, 0] * vx + k[2, 1] * vy + k[2, 2] * vz
        e = sx * kx
        e += sy * ky
        e += sz * kz
        e *= scale
        inputs[f"mount.{name}"] = (dot(j_roll, e), dot(j_pitch, e), dot(root_w, e), u)
    if not math.isnan(setup.focal_u_mm):
        m = setup.matrix
        dz = m[2, 0] * sx + m[2, 1] * sy + m[2, 2] * sz
        big_uz = m[2, 0] * vx + m[2, 1] * vy + m[2, 2] * vz
        e = big_uz - c * dz
        e *= dz
        e *= scale * (1.0 / setup.f)
        inputs["focal_length"] = (dot(j_roll, e), dot(j_pitch, e), dot(root_w, e), setup.focal_u_mm)
    return CameraTerms(
        n11=dot(j_roll, j_roll),
        n12=dot(j_roll, j_pitch),
        n22=dot(j_pitch, j_pitch),
        n13=dot(j_roll, root_w),
        n23=dot(j_pitch, root_w),
        n33=dot(root_w, root_w),
        inputs=inputs,
    )


def _solve2(
    n11: FloatArray, n12: FloatArray, n22: FloatArray, b1: FloatArray, b2: FloatArray
) -> tuple[FloatArray, FloatArray]:
    det = n11 * n22 - n12 * n12
    return (n22 * b1 - n12 * b2) / det, (n11 * b2 - n12 * b1) / det


def _solve3_first2(
    t: CameraTerms | _Sum, b1: FloatArray, b2: FloatArray, b3: FloatArray
) -> tuple[FloatArray, FloatArray]:
    a, b, c, d, e, f = t.n11, t.n12, t.n13, t.n22, t.n23, t.n33
    c11 = d * f - e * e
    c12 = c * e - b * f
    c13 = b * e - c * d
    c22 = a * f - c * c
    c23 = b * c - a * e
    det = a * c11 + b * c12 + c * c13
    return (c11 * b1 + c12 * b2 + c13 * b3) / det, (c12 * b1 + c22 * b2 + c23 * b3) / det


@dataclass
class _Sum:
    n11: FloatArray
    n12: FloatArray
    n22: FloatArray
    n13: FloatArray
    n23: FloatArray
    n33: FloatArray


def _sensitivity(
    total: _Sum,
    b: tuple[FloatArray, FloatArray, FloatArray],
    dip_estimated: BoolArray | None,
) -> tuple[FloatArray, FloatArray]:
    """∂(ϕ, θ)/∂p = −N⁻¹·b, with the 3×3 system where the dip was estimated."""
    g_roll, g_pitch = _solve2(total.n11, total.n12, total.n22, b[0], b[1])
    if dip_estimated is not None and bool(dip_estimated.any()):
        e_roll, e_pitch = _solve3_first2(total, *b)
        g_roll = np.where(dip_estimated, e_roll, g_roll)
        g_pitch = np.where(dip_estimated, e_pitch, g_pitch)
    return -g_roll, -g_pitch


@dataclass
class DipInputs:
    """What the dip's uncertainty comes from, for one chunk: the dip used (rad), the
    flying height (m) and its standard uncertainty (NaN: not stated), the refraction
    coefficient's (NaN: not stated), and where the dip was estimated instead."""

    dip_rad: FloatArray
    altitude_m: FloatArray
    altitude_u_m: FloatArray
    refraction_u: float
    estimated: BoolArray | None


def budget_step(
    data: Sequence[CameraData],
    terms: Sequence[CameraTerms],
    dip: DipInputs,
    var_roll_film: FloatArray,
    var_pitch_film: FloatArray,
    valid: BoolArray,
    out: Outputs,
    sl: slice,
) -> tuple[FloatArray, FloatArray]:
    """Each budget line of roll and pitch into ``out`` (arcsec; NaN where not stated or
    not computed) and the combined standard uncertainties (returned, radians²)."""
    m = len(valid)
    z = np.zeros(m)
    total = _Sum(z.copy(), z.copy(), z.copy(), z.copy(), z.copy(), z.copy())
    for t in terms:
        for name in ("n11", "n12", "n22", "n13", "n23", "n33"):
            getattr(total, name).__iadd__(getattr(t, name))
    var_roll = var_roll_film.copy()
    var_pitch = var_pitch_film.copy()

    def line(name: str, roll2: FloatArray | None, pitch2: FloatArray | None) -> None:
        target_roll, target_pitch = out.budget_roll[name], out.budget_pitch[name]
        if roll2 is None or pitch2 is None:
            target_roll[sl] = np.nan
            target_pitch[sl] = np.nan
            return
        var_roll[:] += roll2
        var_pitch[:] += pitch2
        target_roll[sl] = np.where(valid, np.sqrt(roll2) * ARCSEC_PER_RAD, np.nan)
        target_pitch[sl] = np.where(valid, np.sqrt(pitch2) * ARCSEC_PER_RAD, np.nan)

    out.budget_roll["film"][sl] = np.where(valid, np.sqrt(var_roll_film) * ARCSEC_PER_RAD, np.nan)
    out.budget_pitch["film"][sl] = np.where(valid, np.sqrt(var_pitch_film) * ARCSEC_PER_RAD, np.nan)
    for group in ("mount", "focal_length"):
        roll2, pitch2 = np.zeros(m), np.zeros(m)
        stated = False
        for t in terms:
            for key, (b1, b2, b3, u) in t.inputs.items():
                if key.split(".")[0] != group:
                    continue
                stated = True
                g_roll, g_pitch = _sensitivity(total, (b1, b2, b3), dip.estimated)
                roll2 += (g_roll * u) ** 2
                pitch2 += (g_pitch * u) ** 2
        line(group, roll2 if stated else None, pitch2 if stated else None)

    b_dip = (total.n13, total.n23, total.n33)
    height_u = dip.dip_rad / (2.0 * dip.altitude_m) * dip.altitude_u_m
    refraction_u = dip.dip_rad / (2.0 * (1.0 - REFRACTION_K)) * dip.refraction_u
    if dip.estimated is not None:
        # An estimated dip owes nothing to the height or refraction: its own
        # uncertainty is in the film line, through the fit's 3×3 inverse.
        height_u = np.where(dip.estimated, 0.0, height_u)
        refraction_u = np.where(dip.estimated, 0.0, refraction_u)
    g_roll, g_pitch = _sensitivity(total, b_dip, None)
    has_height = ~np.isnan(dip.altitude_u_m)
    if bool(has_height.any()):
        roll2, pitch2 = (g_roll * height_u) ** 2, (g_pitch * height_u) ** 2
        line("height", np.where(has_height, roll2, 0.0), np.where(has_height, pitch2, 0.0))
        # An exposure without a stated height uncertainty: "not stated" for it alone.
        out.budget_roll["height"][sl][~has_height] = np.nan
        out.budget_pitch["height"][sl][~has_height] = np.nan
    else:
        line("height", None, None)
    if math.isnan(dip.refraction_u):
        line("refraction", None, None)
    else:
        line("refraction", (g_roll * refraction_u) ** 2, (g_pitch * refraction_u) ** 2)
    return var_roll, var_pitch


def consistency_step(
    data: Sequence[CameraData],
    terms: Sequence[CameraTerms],
    own: Sequence[tuple[FloatArray, FloatArray]],
    dip_u2: FloatArray,
    flags: NDArray[np.uint16],
    out: Outputs,
    sl: slice,
) -> None:
    """Every two cameras' own roll and pitch against their joint uncertainty; flags the
    exposures where a pair disagrees, and the camera every disagreeing pair shares."""
    k = len(data)
    m = len(flags)
    for d in data:
        out.cam[d.camera.label].consistency_chi2[sl] = np.nan
    if k < 2:
        return
    usable = [
        (d.count >= 2) & np.isfinite(r) & np.isfinite(p)
        for d, (r, p) in zip(data, own, strict=True)
    ]
    fails = np.zeros((k, m), dtype=np.int64)
    n_fail = np.zeros(m, dtype=np.int64)
    worst = np.full((k, m), np.nan)

    def covariance(t: CameraTerms) -> tuple[FloatArray, FloatArray, FloatArray]:
        det = t.n11 * t.n22 - t.n12 * t.n12
        return t.n22 / det, -t.n12 / det, t.n11 / det

    def own_sensitivity(
        t: CameraTerms, b1: FloatArray, b2: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        g1, g2 = _solve2(t.n11, t.n12, t.n22, b1, b2)
        return -g1, -g2

    cov = [covariance(t) for t in terms]
    dip_g = [own_sensitivity(t, t.n13, t.n23) for t in terms]
    for a in range(k):
        for b in range(a + 1, k):
            both = usable[a] & usable[b]
            if not bool(both.any()):
                continue
            d_roll = own[a][0] - own[b][0]
            d_pitch = own[a][1] - own[b][1]
            s11 = cov[a][0] + cov[b][0]
            s12 = cov[a][1] + cov[b][1]
            s22 = cov[a][2] + cov[b][2]
            for i in (a, b):
                for b1, b2, _b3, u in terms[i].inputs.values():
                    g1, g2 = own_sensitivity(terms[i], b1, b2)
                    s11 = s11 + (g1 * u) ** 2
                    s12 = s12 + g1 * g2 * u * u
                    s22 = s22 + (g2 * u) ** 2
            # The dip is common to both: its effect on their difference.
            g1 = dip_g[a][0] - dip_g[b][0]
            g2 = dip_g[a][1] - dip_g[b][1]
            s11 = s11 + g1 * g1 * dip_u2
            s12 = s12 + g1 * g2 * dip_u2
            s22 = s22 + g2 * g2 * dip_u2
            det = s11 * s22 - s12 * s12
            chi2 = (s22 * d_roll * d_roll - 2.0 * s12 * d_roll * d_pitch + s11 * d_pitch**2) / det
            failed = both & (chi2 > CONSISTENCY_CHI2)
            fails[a] += failed
            fails[b] += failed
            n_fail += failed
            chi2 = np.where(both, chi2, np.nan)
            worst[a] = np.fmax(worst[a], chi2)
            worst[b] = np.fmax(worst[b], chi2)
    flags[n_fail > 0] |= np.uint16(ExposureFlag.CAMERAS_DISAGREE)
    for i, d in enumerate(data):
        cam = out.cam[d.camera.label]
        cam.consistency_chi2[sl] = worst[i]
        named = (n_fail >= 2) & (fails[i] == n_fail)
        cam.flags[sl] |= np.where(named, np.uint8(CameraFlag.LIKELY_WRONG), np.uint8(0))
