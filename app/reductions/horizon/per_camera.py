"""Each camera's own outputs in a chunk (:mod:`kernel`): ω*, κ* (exact and the
paper's eq. 1.8), the attitude it implies alone, its residuals against the combined
solution and its flags; and how far the cameras' own verticals disagree."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from app.reductions.horizon.combined_fit import CombinedFit
from app.reductions.horizon.geometry import (
    ARCSEC_PER_RAD,
)
from app.reductions.horizon.layout import CameraData, Outputs, Settings
from app.reductions.horizon.types import FloatArray, Vector
from app.reductions.horizon.warnings import CameraFlag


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
