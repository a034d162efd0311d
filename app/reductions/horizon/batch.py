"""The horizon reduction's entry point: check the input, reduce it chunk by chunk on a few
threads (numpy releases the interpreter lock in its loops), and assemble the result."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from app.reductions.horizon.budget import BUDGET_SOURCES, CONSISTENCY_CHI2, mount_derivatives
from app.reductions.horizon.checks import check_batch, check_cameras, check_settings
from app.reductions.horizon.combined_fit import DIP_SIGMA_LIMIT_ARCSEC
from app.reductions.horizon.errors import HorizonInputError
from app.reductions.horizon.geometry import ARCSEC_PER_RAD
from app.reductions.horizon.kernel import reduce_chunk
from app.reductions.horizon.layout import CameraSetup, Outputs, Settings
from app.reductions.horizon.types import (
    COVERAGE_FACTOR,
    ExposureBatch,
    FilmOrientation,
    HorizonBatchResult,
    HorizonCamera,
    PerCameraResult,
)

# Exposures per chunk: large enough that numpy's per-call cost vanishes, small enough that
# a chunk's working arrays stay in cache-friendly tens of MB.
CHUNK_EXPOSURES = 65536


def reduce_batch(
    cameras: Sequence[HorizonCamera],
    batch: ExposureBatch,
    film_orientation: FilmOrientation | str = FilmOrientation.NEGATIVE,
    *,
    point_u_mm: float = 0.002,
    estimate_dip: bool = False,
    max_tilt_deg: float = 20.0,
    min_point_span_deg: float = 10.0,
    residual_factor: float = 3.0,
    refraction_u: float | None = None,
    workers: int | None = None,
) -> HorizonBatchResult:
    """Pitch, roll and vertical of the mapping camera for every exposure of ``batch``.

    Per camera i and exposure: the exact up vector ``u_i`` in H (two points: closed form
    on the dip cone ``u·d = −sin D``; more: this camera's least squares), the paper's
    approximate ω*, κ* (eq. 1.8), and ``v_i = M_iᵀ·u_i``. Then, over all points of all
    cameras, least squares in roll ϕ and pitch θ (and the dip D if ``estimate_dip``) with
    residual ``asin(v·s_ij) + D``, ``s_ij = M_iᵀ·(x, y, f)/|·|``, weighted by the angular
    uncertainty of each point (``point_u_mm`` on the film), started from
    ``normalise(Σ v_i)``. Outputs ``θ = asin(v_x)``, ``ϕ = atan2(v_y, v_z)``,
    ``tilt = acos(v_z)``; ASP ω, φ from ``w = R3(κ)ᵀ·v`` with the given ASP κ or the κ of
    ``Mbar = R1(ϕ)·R2(−θ)·R3(90° − ψ)`` for a given heading ψ. Dip
    ``D″ = 58.82·√H_ft``.

    ``film_orientation``: ``negative`` (paper's frame, x left) or ``right_reading``
    (x right, negated on input). ``estimate_dip`` needs cameras looking in roughly
    opposite directions; where the dip is not determined to 30″ the altitude's is used.
    Warnings flag implausible tilt (> ``max_tilt_deg``), points closer than
    ``min_point_span_deg``, residuals above ``residual_factor`` times expectation.
    With two or more cameras, every two cameras' own roll and pitch are compared with
    their joint uncertainty (``cameras_disagree``; the camera every disagreeing pair
    shares is ``camera_likely_wrong``).

    The uncertainty budget (:mod:`budget`): the film points (``point_u_mm``), each
    camera's mount and focal length (``HorizonCamera.mount_u_arcsec``,
    ``focal_length_u_mm``), the flying height (``batch.altitude_u_m``) and the
    refraction coefficient (``refraction_u``, of k in ``D ∝ √(1 − k)``) through
    analytic sensitivity coefficients; what is not stated is NaN in its line, never 0.
    Raises :class:`HorizonInputError` for invalid input. Source: Rosenfield, "Horizon
    Camera Orientation" (corrected, see docs/methods/horizon.md).
    """
    orientation, problems = check_settings(
        film_orientation,
        point_u_mm=point_u_mm,
        max_tilt_deg=max_tilt_deg,
        min_point_span_deg=min_point_span_deg,
        residual_factor=residual_factor,
    )
    problems += check_cameras(cameras)
    if refraction_u is not None and not 0.0 <= float(refraction_u) < 1.0:
        problems.append(("refraction_k_u", "must be a number from 0 to below 1"))
    if not problems:
        problems += check_batch(cameras, batch)
    if problems:
        raise HorizonInputError(*problems[0], errors=problems)

    settings = Settings(
        negate_x=orientation is FilmOrientation.RIGHT_READING,
        point_u_mm=float(point_u_mm),
        estimate_dip=estimate_dip,
        max_tilt_deg=float(max_tilt_deg),
        min_span_deg=float(min_point_span_deg),
        residual_factor=float(residual_factor),
        refraction_u=math.nan if refraction_u is None else float(refraction_u),
    )
    cams = [
        CameraSetup(
            label=c.label,
            f=float(c.focal_length_mm),
            matrix=c.mount,
            points=batch.points_mm.get(c.label),
            mount_u_rad=_mount_u_rad(c),
            focal_u_mm=math.nan if c.focal_length_u_mm is None else float(c.focal_length_u_mm),
            mount_derivatives=mount_derivatives(c.azimuth_deg, c.elevation_deg, c.roll_deg),
        )
        for c in cameras
    ]
    n = len(batch)
    out = Outputs.allocate(n, [c.label for c in cams], BUDGET_SOURCES)
    bounds = [(lo, min(lo + CHUNK_EXPOSURES, n)) for lo in range(0, n, CHUNK_EXPOSURES)]
    threads = workers if workers is not None else min(4, os.cpu_count() or 1)
    if threads > 1 and len(bounds) > 1:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            for _ in pool.map(lambda b: reduce_chunk(cams, batch, settings, out, *b), bounds):
                pass
    else:
        for lo, hi in bounds:
            reduce_chunk(cams, batch, settings, out, lo, hi)

    per_camera = {
        c.label: PerCameraResult(
            label=c.label,
            n_points=o.count,
            omega_exact_deg=o.omega_exact,
            kappa_exact_deg=o.kappa_exact,
            omega_paper_deg=o.omega_paper,
            kappa_paper_deg=o.kappa_paper,
            roll_deg=o.roll,
            pitch_deg=o.pitch,
            up=o.up.T,
            vertical=o.vertical.T,
            residual_rms_arcsec=o.rms,
            warning_flags=o.flags,
            consistency_chi2=o.consistency_chi2,
        )
        for c in cams
        for o in (out.cam[c.label],)
    }
    return HorizonBatchResult(
        ids=batch.ids,
        roll_deg=out.roll,
        pitch_deg=out.pitch,
        tilt_deg=out.tilt,
        vertical=out.vertical.T,
        roll_u_arcsec=out.roll_u,
        pitch_u_arcsec=out.pitch_u,
        asp_omega_deg=out.asp_omega,
        asp_phi_deg=out.asp_phi,
        asp_kappa_deg=out.asp_kappa,
        disagreement_deg=out.disagreement,
        residual_rms_arcsec=out.rms,
        dip_arcsec=out.dip,
        dip_u_arcsec=out.dip_u,
        dip_estimated=out.dip_estimated,
        n_points=out.n_points,
        per_camera=per_camera,
        warning_flags=out.flags,
        film_orientation=orientation,
        point_u_mm=settings.point_u_mm,
        thresholds={
            "residual_factor": settings.residual_factor,
            "max_tilt_deg": settings.max_tilt_deg,
            "min_point_span_deg": settings.min_span_deg,
            "dip_sigma_limit_arcsec": DIP_SIGMA_LIMIT_ARCSEC,
            "disagreement_chi2": CONSISTENCY_CHI2,
        },
        budget_roll_arcsec=out.budget_roll,
        budget_pitch_arcsec=out.budget_pitch,
        coverage_factor=COVERAGE_FACTOR,
        not_stated=not_stated(cameras, batch, refraction_u),
        refraction_u=None if refraction_u is None else float(refraction_u),
    )


def _mount_u_rad(camera: HorizonCamera) -> tuple[float, float, float]:
    a, w, k = (math.nan if u is None else float(u) / ARCSEC_PER_RAD for u in camera.mount_u_arcsec)
    return a, w, k


def not_stated(
    cameras: Sequence[HorizonCamera], batch: ExposureBatch, refraction_u: float | None
) -> tuple[str, ...]:
    """The inputs whose uncertainty was not stated, in words, for the budget's reader."""
    out: list[str] = []
    for c in cameras:
        missing = [
            name
            for name, u in zip(("azimuth", "elevation", "roll"), c.mount_u_arcsec, strict=True)
            if u is None
        ]
        if missing:
            out.append(f"{c.label}: mount {', '.join(missing)}")
        if c.focal_length_u_mm is None:
            out.append(f"{c.label}: focal length")
    assert batch.altitude_u_m is not None
    given = int(np.count_nonzero(~np.isnan(batch.altitude_u_m)))
    if given == 0:
        out.append("flying height")
    elif given < len(batch):
        out.append(f"flying height on {len(batch) - given} of {len(batch)} exposures")
    if refraction_u is None:
        out.append("refraction coefficient")
    return tuple(out)
