"""The combined fit of a chunk (:mod:`kernel`): each camera's own up vector and
vertical, then least squares in roll and pitch (and the dip, where it is estimated)
over every point of every camera, falling back to the altitude's dip where an estimate
is poorly determined."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.reductions.horizon.dip import AltitudeDip
from app.reductions.horizon.fit import VerticalFit, fit_vertical
from app.reductions.horizon.geometry import (
    ARCSEC_PER_RAD,
    up_vector_from_directions,
)
from app.reductions.horizon.layout import CameraData, Outputs, Settings
from app.reductions.horizon.types import BoolArray, FloatArray, IntArray
from app.reductions.horizon.warnings import ExposureFlag

# An estimated dip less certain than this (≈ 100 ft of height at 10 000 ft) is not used.
DIP_SIGMA_LIMIT_ARCSEC = 30.0


# Allowance for refraction between the dip formula and an estimated dip: D goes as √(1 − k),
# so k between 0.10 and 0.20 already moves it by ±3 %.
DIP_MODEL_FRACTION = 0.10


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
class CombinedFit:
    """The combined fit of a chunk and what follows from it for every exposure."""

    fit: VerticalFit
    valid: BoolArray
    dip_used: FloatArray
    known_dip: BoolArray
    unknowns: IntArray
    solutions: list[CameraSolution]
    weight: FloatArray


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
