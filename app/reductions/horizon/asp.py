"""The ASP angles of a chunk (:mod:`kernel`): ω, φ from the vertical and the ASP κ,
given or implied by the true heading, with the check of one against the other."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from app.reductions.horizon.geometry import (
    ARCSEC_PER_RAD,
    asp_kappa_from_heading_components,
    asp_omega_phi_components,
)
from app.reductions.horizon.layout import Outputs
from app.reductions.horizon.types import ExposureBatch, FloatArray, Vector
from app.reductions.horizon.warnings import ExposureFlag

HEADING_KAPPA_TOLERANCE_ARCSEC = 60.0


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


def wrap_rad(angle: FloatArray) -> FloatArray:
    result: FloatArray = np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi
    return result
