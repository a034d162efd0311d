"""The kernel of the horizon reduction: one chunk of exposures, in named steps.

For a chunk: the dip from the flying height (:mod:`dip`); each camera's own up vector and
vertical, and the combined least-squares fit over every point of every camera, with the
dip estimated where asked, falling back to the altitude's dip where it is poorly
determined (:mod:`combined_fit`); the mapping camera's attitude (here) and ASP angles
(:mod:`asp`); each camera's own outputs and the largest disagreement between two cameras
(:mod:`per_camera`); the uncertainty budget and the cameras' consistency (here, through
:mod:`budget`). Every step works on arrays over the chunk's exposures; Python loops run
only over cameras (and, in :mod:`fit`, iterations).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from app.reductions.horizon.asp import asp_angles
from app.reductions.horizon.budget import (
    BUDGET_SOURCES,
    REFRACTION_K,
    DipInputs,
    budget_step,
    camera_terms,
    consistency_step,
)
from app.reductions.horizon.combined_fit import CombinedFit, combined_fit
from app.reductions.horizon.dip import altitude_dip
from app.reductions.horizon.geometry import ARCSEC_PER_RAD
from app.reductions.horizon.layout import CameraData, CameraSetup, Outputs, Settings, camera_data
from app.reductions.horizon.per_camera import disagreement, per_camera_outputs
from app.reductions.horizon.types import ExposureBatch, FloatArray, Vector
from app.reductions.horizon.warnings import ExposureFlag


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
