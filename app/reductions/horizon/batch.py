"""The horizon reduction's entry point: check the input, reduce it chunk by chunk on a few
threads (numpy releases the interpreter lock in its loops), and assemble the result."""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

from app.reductions.horizon.checks import check_batch, check_cameras, check_settings
from app.reductions.horizon.errors import HorizonInputError
from app.reductions.horizon.kernel import DIP_SIGMA_LIMIT_ARCSEC, reduce_chunk
from app.reductions.horizon.layout import CameraSetup, Outputs, Settings
from app.reductions.horizon.types import (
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
    )
    cams = [
        CameraSetup(
            label=c.label,
            f=float(c.focal_length_mm),
            matrix=c.mount,
            points=batch.points_mm.get(c.label),
        )
        for c in cameras
    ]
    n = len(batch)
    out = Outputs.allocate(n, [c.label for c in cams])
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
        },
    )
