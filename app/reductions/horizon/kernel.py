"""The kernel of the horizon reduction: one chunk of exposures, in named steps.

For a chunk: the dip from the flying height; each camera's own up vector and vertical;
the combined least-squares fit over every point of every camera (with the dip estimated
where asked, falling back to the altitude's dip where it is poorly determined); the
mapping camera's attitude and ASP angles; each camera's own outputs; and the largest
disagreement between two cameras. Every step works on arrays over the chunk's exposures;
Python loops run only over cameras (and, in :mod:`fit`, iterations).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.reductions.horizon.budget import (
    BUDGET_SOURCES,
    REFRACTION_K,
    DipInputs,
    budget_step,
    camera_terms,
    consistency_step,
)
from app.reductions.horizon.fit import VerticalFit, fit_vertical
from app.reductions.horizon.geometry import (
    ARCSEC_PER_RAD,
    DIP_ARCSEC_PER_SQRT_FT,
    METRES_PER_FOOT,
    asp_kappa_from_heading_components,
    asp_omega_phi_components,
    up_vector_from_directions,
)
from app.reductions.horizon.layout import CameraData, CameraSetup, Outputs, Settings, camera_data
from app.reductions.horizon.types import BoolArray, ExposureBatch, FloatArray, IntArray
from app.reductions.horizon.warnings import CameraFlag, ExposureFlag

# An estimated dip less certain than this (≈ 100 ft of height at 10 000 ft) is not used.
DIP_SIGMA_LIMIT_ARCSEC = 30.0
# Allowance for refraction between the dip formula and an estimated dip: D goes as √(1 − k),
# so k between 0.10 and 0.20 already moves it by ±3 %.
DIP_MODEL_FRACTION = 0.10
HEADING_KAPPA_TOLERANCE_ARCSEC = 60.0

Vector = tuple[FloatArray, FloatArray, FloatArray]


@dataclass
class CameraSolution:
    ux: FloatArray
    uy: FloatArray
    uz: FloatArray
    vx: FloatArray
    vy: FloatArray
    vz: FloatArray
    span2: FloatArray


@dataclass
class AltitudeDip:
    """The dip of the horizon from the flying height (radians; 0 where no altitude)."""

    has_altitude: BoolArray
    from_altitude: FloatArray
    for_fit: FloatArray


@dataclass
class CombinedFit:
    """The combined fit of a chunk and what follows from it for every exposure."""

    fit: VerticalFit
    valid: BoolArray
    dip_used: FloatArray
    known_dip: BoolArray
    unknowns: IntArray
    solutions: list[CameraSolution]
    weight: FloatArray


def reduce_chunk(
    cams: Sequence[CameraSetup],
    batch: ExposureBatch,
    settings: Settings,
    out: Outputs,
    lo: int,
    hi: int,
) -> None:
    """Reduce exposures ``lo:hi`` of ``batch`` into their slice of ``out``."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        _reduce_chunk(cams, batch, settings, out, lo, hi)


def _reduce_chunk(
    cams: Sequence[CameraSetup],
    batch: ExposureBatch,
    settings: Settings,
    out: Outputs,
    lo: int,
    hi: int,
) -> None:
    m = hi - lo
    sl = slice(lo, hi)
    dip = altitude_dip(batch.altitude_m[sl])
    data: list[CameraData] = []
    for camera in cams:
        d = camera_data(camera, lo, hi, settings)
        if d is None:
            out.cam[camera.label].clear(sl)
        else:
            data.append(d)
    total = np.zeros(m, dtype=np.int64)
    for d in data:
        total += d.count

    flags = np.zeros(m, dtype=np.uint16)
    combined = combined_fit(data, dip, total, settings, flags, out, sl)
    fit, valid = combined.fit, combined.valid
    all_valid = bool(valid.all())

    def only_valid(values: FloatArray) -> FloatArray:
        return values if all_valid else np.where(valid, values, np.nan)

    roll = only_valid(fit.roll_rad)
    pitch = only_valid(fit.pitch_rad)
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    vx, vy, vz = sp, sr * cp, cr * cp
    tilt = np.arctan2(np.hypot(vx, vy), vz)
    flags[tilt > math.radians(settings.max_tilt_deg)] |= np.uint16(ExposureFlag.TILT_IMPLAUSIBLE)

    res2 = fit.residual_rad * fit.residual_rad
    chi2 = np.einsum("ij,ij->j", res2, combined.weight)
    dof = total - combined.unknowns
    high = valid & (dof > 0) & (chi2 > settings.residual_factor**2 * np.maximum(dof, 1))
    flags[high] |= np.uint16(ExposureFlag.RESIDUALS_HIGH)

    asp_angles(batch, sl, (vx, vy, vz), only_valid, flags, out)

    np.degrees(roll, out=out.roll[sl])
    np.degrees(pitch, out=out.pitch[sl])
    np.degrees(tilt, out=out.tilt[sl])
    out.vertical[0, sl] = vx
    out.vertical[1, sl] = vy
    out.vertical[2, sl] = vz
    out.rms[sl] = only_valid(np.sqrt(res2.sum(axis=0) / np.maximum(total, 1)) * ARCSEC_PER_RAD)
    out.dip[sl] = combined.dip_used * ARCSEC_PER_RAD
    out.n_points[sl] = total

    verticals = per_camera_outputs(data, combined, res2, settings, out, sl)
    np.degrees(disagreement(verticals, m), out=out.disagreement[sl])
    var_roll, var_pitch = uncertainty(
        data, combined, batch, settings, (roll, (vx, vy, vz)), verticals, flags, out, sl
    )
    out.roll_u[sl] = np.sqrt(only_valid(var_roll)) * ARCSEC_PER_RAD
    out.pitch_u[sl] = np.sqrt(only_valid(var_pitch)) * ARCSEC_PER_RAD
    out.flags[sl] = flags


def altitude_dip(altitude_m: FloatArray) -> AltitudeDip:
    """Dip D″ = 58.82·√H_ft, in radians; the fit takes 0 where the altitude is missing."""
    has_altitude = ~np.isnan(altitude_m)
    dip_altitude = np.sqrt(altitude_m * (1.0 / METRES_PER_FOOT))
    dip_altitude *= DIP_ARCSEC_PER_SQRT_FT / ARCSEC_PER_RAD
    all_altitudes = bool(has_altitude.all())
    dip = dip_altitude if all_altitudes else np.where(has_altitude, dip_altitude, 0.0)
    return AltitudeDip(has_altitude, dip_altitude, dip)


def camera_solution(data: CameraData, dip_rad: FloatArray) -> CameraSolution:
    """This camera's own up vector (H) and vertical (C), NaN where < 2 points."""
    ux, uy, uz, span2 = up_vector_from_directions(*data.d1, *data.d2, np.sin(dip_rad))
    m = data.camera.matrix
    vx = m[0, 0] * ux + m[1, 0] * uy + m[2, 0] * uz
    vy = m[0, 1] * ux + m[1, 1] * uy + m[2, 1] * uz
    vz = m[0, 2] * ux + m[1, 2] * uy + m[2, 2] * uz
    more = np.flatnonzero((data.count > 2) & np.isfinite(vx))
    if more.size:
        fit = fit_vertical(
            data.sx[:, more],
            data.sy[:, more],
            data.sz[:, more],
            data.weight[:, more],
            dip_rad[more],
            np.arctan2(vy[more], vz[more]),
            np.arctan2(vx[more], np.hypot(vy[more], vz[more])),
        )
        ok = fit.determined
        cr, sr = np.cos(fit.roll_rad), np.sin(fit.roll_rad)
        cp, sp = np.cos(fit.pitch_rad), np.sin(fit.pitch_rad)
        rx, ry, rz = (np.where(ok, c, np.nan) for c in (sp, sr * cp, cr * cp))
        vx[more], vy[more], vz[more] = rx, ry, rz
        ux[more] = m[0, 0] * rx + m[0, 1] * ry + m[0, 2] * rz
        uy[more] = m[1, 0] * rx + m[1, 1] * ry + m[1, 2] * rz
        uz[more] = m[2, 0] * rx + m[2, 1] * ry + m[2, 2] * rz
    return CameraSolution(ux, uy, uz, vx, vy, vz, span2)


def starting_attitude(solutions: Sequence[CameraSolution], m: int) -> tuple[FloatArray, FloatArray]:
    """Roll and pitch of ``normalise(Σ v_i)``, the combined fit's starting point."""
    sum_x, sum_y, sum_z = np.zeros(m), np.zeros(m), np.zeros(m)
    for sol in solutions:
        good = np.isfinite(sol.vx)
        if bool(good.all()):
            sum_x += sol.vx
            sum_y += sol.vy
            sum_z += sol.vz
        else:
            sum_x += np.where(good, sol.vx, 0.0)
            sum_y += np.where(good, sol.vy, 0.0)
            sum_z += np.where(good, sol.vz, 0.0)
    # With no camera of two points, start level: the problem is nearly linear.
    sum_z[(sum_x == 0.0) & (sum_y == 0.0) & (sum_z == 0.0)] = 1.0
    roll0 = np.arctan2(sum_y, sum_z)
    pitch0 = np.arctan2(sum_x, np.hypot(sum_y, sum_z))
    return roll0, pitch0


def combined_fit(
    data: Sequence[CameraData],
    dip: AltitudeDip,
    total: IntArray,
    settings: Settings,
    flags: NDArray[np.uint16],
    out: Outputs,
    sl: slice,
) -> CombinedFit:
    """Least squares in roll and pitch (and the dip if estimated) over every point of every
    camera. An estimated dip worse than DIP_SIGMA_LIMIT_ARCSEC falls back to the
    altitude's; the cameras' own solutions are redone with the dip finally used."""
    m = len(total)
    solutions = [camera_solution(d, dip.for_fit) for d in data]
    roll0, pitch0 = starting_attitude(solutions, m)
    sx = np.concatenate([d.sx for d in data], axis=0)
    sy = np.concatenate([d.sy for d in data], axis=0)
    sz = np.concatenate([d.sz for d in data], axis=0)
    weight = np.concatenate([d.weight for d in data], axis=0)
    has_altitude, dip_altitude = dip.has_altitude, dip.from_altitude

    fit = fit_vertical(
        sx, sy, sz, weight, dip.for_fit, roll0, pitch0, estimate_dip=settings.estimate_dip
    )
    if settings.estimate_dip:
        dip_sigma = np.sqrt(fit.var_dip_rad2) * ARCSEC_PER_RAD
        dip_ok = fit.determined & (total >= 3) & (dip_sigma <= DIP_SIGMA_LIMIT_ARCSEC)
        flags[~dip_ok] |= np.uint16(ExposureFlag.DIP_POORLY_DETERMINED)
        fallback = np.flatnonzero(~dip_ok & has_altitude)
        fit = merge_fallback(fit, fallback, sx, sy, sz, weight, dip.for_fit, roll0, pitch0)
        valid = fit.determined & (dip_ok | has_altitude)
        dip_used = np.where(dip_ok, fit.dip_rad, np.where(has_altitude, dip_altitude, np.nan))
        out.dip_estimated[sl] = dip_ok
        out.dip_u[sl] = np.where(dip_ok, dip_sigma, np.nan)
        model = DIP_MODEL_FRACTION * dip_altitude * ARCSEC_PER_RAD
        off = np.abs(fit.dip_rad - dip_altitude) * ARCSEC_PER_RAD
        flags[dip_ok & has_altitude & (off > 3.0 * dip_sigma + model)] |= np.uint16(
            ExposureFlag.DIP_DISAGREES
        )
        flags[~dip_ok & ~has_altitude] |= np.uint16(ExposureFlag.ALTITUDE_MISSING)
        if dip_ok.any():
            dip_cam = np.where(np.isnan(dip_used), 0.0, dip_used)
            solutions = [camera_solution(d, dip_cam) for d in data]
        known_dip = dip_ok | has_altitude
        unknowns = np.where(dip_ok, 3, 2)
    else:
        valid = fit.determined & has_altitude
        dip_used = dip_altitude
        out.dip_estimated[sl] = False
        out.dip_u[sl] = np.nan
        flags[~has_altitude] |= np.uint16(ExposureFlag.ALTITUDE_MISSING)
        known_dip = has_altitude
        unknowns = np.full(m, 2)
    flags[known_dip & ~fit.determined] |= np.uint16(ExposureFlag.UNDETERMINED)
    return CombinedFit(fit, valid, dip_used, known_dip, unknowns, solutions, weight)


def merge_fallback(
    fit: VerticalFit,
    rows: IntArray,
    sx: FloatArray,
    sy: FloatArray,
    sz: FloatArray,
    weight: FloatArray,
    dip: FloatArray,
    roll0: FloatArray,
    pitch0: FloatArray,
) -> VerticalFit:
    """Replace the dip-estimating fit by the known-dip fit on ``rows``."""
    if rows.size == 0:
        return fit
    sub = fit_vertical(
        sx[:, rows], sy[:, rows], sz[:, rows], weight[:, rows], dip[rows], roll0[rows], pitch0[rows]
    )
    roll, pitch, dip_out = fit.roll_rad.copy(), fit.pitch_rad.copy(), fit.dip_rad.copy()
    residual = fit.residual_rad.copy()
    var_roll, var_pitch = fit.var_roll_rad2.copy(), fit.var_pitch_rad2.copy()
    var_dip, determined = fit.var_dip_rad2.copy(), fit.determined.copy()
    roll[rows], pitch[rows], dip_out[rows] = sub.roll_rad, sub.pitch_rad, sub.dip_rad
    residual[:, rows] = sub.residual_rad
    var_roll[rows], var_pitch[rows], var_dip[rows] = sub.var_roll_rad2, sub.var_pitch_rad2, 0.0
    determined[rows] = sub.determined
    return VerticalFit(
        roll, pitch, dip_out, residual, var_roll, var_pitch, var_dip, determined, sub.iterations
    )


def asp_angles(
    batch: ExposureBatch,
    sl: slice,
    vertical: Vector,
    only_valid: Callable[[FloatArray], FloatArray],
    flags: NDArray[np.uint16],
    out: Outputs,
) -> None:
    """ASP ω, φ from ``w = R3(κ)ᵀ·v``, with the ASP κ given or else the κ implied by the
    true heading; flags a given κ more than HEADING_KAPPA_TOLERANCE_ARCSEC from the
    heading's. NaN where neither is given."""
    vx, vy, vz = vertical
    kappa_given = np.radians(batch.asp_kappa_deg[sl])
    heading = np.radians(batch.heading_deg[sl])
    has_kappa = ~np.isnan(kappa_given)
    has_heading = ~np.isnan(heading)
    if not bool((has_kappa | has_heading).any()):
        out.asp_omega[sl] = np.nan
        out.asp_phi[sl] = np.nan
        out.asp_kappa[sl] = np.nan
        return
    kappa_heading = asp_kappa_from_heading_components(vx, vy, vz, heading)
    kappa = np.where(has_kappa, kappa_given, kappa_heading)
    asp_omega, asp_phi = asp_omega_phi_components(vx, vy, vz, kappa)
    both = np.flatnonzero(has_kappa & has_heading)
    if both.size:
        gap = np.abs(wrap_rad(kappa_given[both] - kappa_heading[both])) * ARCSEC_PER_RAD
        flags[both[gap > HEADING_KAPPA_TOLERANCE_ARCSEC]] |= np.uint16(
            ExposureFlag.HEADING_KAPPA_MISMATCH
        )
    np.degrees(asp_omega, out=out.asp_omega[sl])
    np.degrees(asp_phi, out=out.asp_phi[sl])
    np.degrees(only_valid(kappa), out=out.asp_kappa[sl])


def per_camera_outputs(
    data: Sequence[CameraData],
    combined: CombinedFit,
    res2: FloatArray,
    settings: Settings,
    out: Outputs,
    sl: slice,
) -> list[Vector]:
    """Each camera's own ω*, κ* (exact and the paper's eq. 1.8), the attitude it implies
    alone, its residuals against the combined solution and its flags; returns each
    camera's vertical for the disagreement."""
    m = len(combined.valid)
    dip_used, valid = combined.dip_used, combined.valid
    dip_known = np.isfinite(dip_used)
    dip_arcsec_used = dip_used * ARCSEC_PER_RAD
    cos_max_tilt = math.cos(math.radians(settings.max_tilt_deg))
    sin2_min_span = math.sin(math.radians(settings.min_span_deg)) ** 2
    verticals: list[Vector] = []
    row = 0
    for d, sol in zip(data, combined.solutions, strict=True):
        k = d.sx.shape[0]
        two = d.count >= 2
        usable = two & dip_known
        if bool(usable.all()):
            ux, uy, uz, cvx, cvy, cvz = sol.ux, sol.uy, sol.uz, sol.vx, sol.vy, sol.vz
        else:
            ux, uy, uz, cvx, cvy, cvz = (
                np.where(usable, c, np.nan)
                for c in (sol.ux, sol.uy, sol.uz, sol.vx, sol.vy, sol.vz)
            )
        verticals.append((cvx, cvy, cvz))
        # Symmetric in the two points, so eq. 1.8 needs no ordering here.
        omega_paper = -(
            dip_arcsec_used / ARCSEC_PER_RAD + np.arctan(0.5 * (d.y1 + d.y2) / d.camera.f)
        )
        kappa_paper = np.arctan((d.y1 - d.y2) / (d.x2 - d.x1))
        cam = out.cam[d.camera.label]
        cam.count[sl] = d.count
        np.degrees(np.arcsin(np.clip(uz, -1.0, 1.0)), out=cam.omega_exact[sl])
        np.degrees(np.arctan2(ux, uy), out=cam.kappa_exact[sl])
        if not bool(two.all()):
            omega_paper = np.where(two, omega_paper, np.nan)
            kappa_paper = np.where(two, kappa_paper, np.nan)
        np.degrees(omega_paper, out=cam.omega_paper[sl])
        np.degrees(kappa_paper, out=cam.kappa_paper[sl])
        np.degrees(np.arctan2(cvy, cvz), out=cam.roll[sl])
        np.degrees(np.arcsin(np.clip(cvx, -1.0, 1.0)), out=cam.pitch[sl])
        cam.up[0, sl] = ux
        cam.up[1, sl] = uy
        cam.up[2, sl] = uz
        cam.vertical[0, sl] = cvx
        cam.vertical[1, sl] = cvy
        cam.vertical[2, sl] = cvz
        cam_res2 = res2[row : row + k].sum(axis=0)
        cam.rms[sl] = np.where(
            valid & (d.count > 0),
            np.sqrt(cam_res2 / np.maximum(d.count, 1)) * ARCSEC_PER_RAD,
            np.nan,
        )
        row += k
        cflags = np.zeros(m, dtype=np.uint8)
        upside = (uy <= 0.0) | (cvz <= 0.0)
        cflags[upside] |= np.uint8(CameraFlag.UPSIDE_DOWN)
        cflags[~upside & (cvz < cos_max_tilt)] |= np.uint8(CameraFlag.IMPLAUSIBLE)
        cflags[two & ~(sol.span2 >= sin2_min_span)] |= np.uint8(CameraFlag.POINTS_TOO_CLOSE)
        cflags[d.count == 1] |= np.uint8(CameraFlag.SINGLE_POINT)
        cam.flags[sl] = cflags
    return verticals


def uncertainty(
    data: Sequence[CameraData],
    combined: CombinedFit,
    batch: ExposureBatch,
    settings: Settings,
    attitude: tuple[FloatArray, Vector],
    verticals: Sequence[Vector],
    flags: NDArray[np.uint16],
    out: Outputs,
    sl: slice,
) -> tuple[FloatArray, FloatArray]:
    """The uncertainty budget of roll and pitch (:mod:`budget`) and the cameras'
    consistency; returns the combined variances (rad²) of roll and pitch."""
    roll, v = attitude
    fit = combined.fit
    assert batch.altitude_u_m is not None  # filled by ExposureBatch itself
    altitude_u = batch.altitude_u_m[sl]
    stated = (
        len(data) >= 2
        or not math.isnan(settings.refraction_u)
        or not bool(np.isnan(altitude_u).all())
        or any(
            not math.isnan(u) for d in data for u in (*d.camera.mount_u_rad, d.camera.focal_u_mm)
        )
    )
    if not stated:
        # Nothing but the film is stated (one camera): its line is all there is.
        for name in BUDGET_SOURCES:
            out.budget_roll[name][sl] = np.nan
            out.budget_pitch[name][sl] = np.nan
        out.budget_roll["film"][sl] = np.where(
            combined.valid, np.sqrt(fit.var_roll_rad2) * ARCSEC_PER_RAD, np.nan
        )
        out.budget_pitch["film"][sl] = np.where(
            combined.valid, np.sqrt(fit.var_pitch_rad2) * ARCSEC_PER_RAD, np.nan
        )
        for d in data:
            out.cam[d.camera.label].consistency_chi2[sl] = np.nan
        return fit.var_roll_rad2, fit.var_pitch_rad2
    terms = [camera_terms(d, v, roll) for d in data]
    estimated = out.dip_estimated[sl] if settings.estimate_dip else None
    dip = DipInputs(
        dip_rad=combined.dip_used,
        altitude_m=batch.altitude_m[sl],
        altitude_u_m=altitude_u,
        refraction_u=settings.refraction_u,
        estimated=estimated,
    )
    var_roll, var_pitch = budget_step(
        data, terms, dip, fit.var_roll_rad2, fit.var_pitch_rad2, combined.valid, out, sl
    )
    # The dip's variance for the consistency test: what the height and refraction say
    # (0 where not stated), or the estimate's own.
    height_u = np.nan_to_num(combined.dip_used / (2.0 * dip.altitude_m) * altitude_u)
    refraction_u = (
        0.0
        if math.isnan(settings.refraction_u)
        else combined.dip_used / (2.0 * (1.0 - REFRACTION_K)) * settings.refraction_u
    )
    dip_u2 = height_u * height_u + np.nan_to_num(refraction_u) ** 2
    if estimated is not None:
        dip_u2 = np.where(estimated, (out.dip_u[sl] / ARCSEC_PER_RAD) ** 2, dip_u2)
    own = [
        (np.arctan2(cvy, cvz), np.arcsin(np.clip(cvx, -1.0, 1.0))) for cvx, cvy, cvz in verticals
    ]
    consistency_step(data, terms, own, dip_u2, flags, out, sl)
    return var_roll, var_pitch


def disagreement(verticals: Sequence[Vector], m: int) -> FloatArray:
    """The largest angle between two cameras' own verticals (radians; NaN with fewer than
    two cameras)."""
    largest = np.full(m, np.nan)
    for i, (ax, ay, az) in enumerate(verticals):
        for bx, by, bz in verticals[i + 1 :]:
            cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            angle = np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)
            largest = np.fmax(largest, angle)
    return largest


def wrap_rad(angle: FloatArray) -> FloatArray:
    result: FloatArray = np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi
    return result
