"""Pitch and roll of a mapping camera from horizon-camera film measurements.

Public entry point of the horizon reduction. One call reduces every exposure of a flight
at once: the arithmetic runs on arrays over exposures (in chunks, on a few threads), with
Python loops only over cameras, points and Gauss–Newton iterations.

Per exposure and horizon camera i, the exact up vector ``u_i`` (H frame) is solved from
the film points on the dip cone, ``v_i = M_iᵀ·u_i`` is that camera's vertical in the
mapping camera C, and the cameras are combined by least squares over all their points.
Pitch θ = asin(v_x) and roll ϕ = atan2(v_y, v_z) need no heading; ASP ω, φ do, and are
given only when an ASP κ or a true heading is supplied.

Source: G. H. Rosenfield, "Horizon Camera Orientation", Photogrammetric Engineering, as
checked and corrected in docs/methods/horizon.md (frames, signs, the exact up vector,
what a horizon can and cannot give); mount calibration by Wahba's problem (Kabsch SVD).

The package: ``types`` (cameras, exposures, results), ``checks`` (input checks, every
problem in one pass), ``warnings`` (codes, texts, flags), ``geometry`` (rotations, dip,
up vectors), ``fit`` (the weighted Gauss–Newton fit of the vertical), ``layout`` (the
kernel's working arrays), ``kernel`` (one chunk in named steps: ``dip``, ``combined_fit``,
``asp``, ``per_camera``, then the budget), ``batch`` (the entry point: chunks on
threads), ``mount`` (mount calibration). A result as JSON records (the API's response and
a stored flight's figures alike) is ``app.reductions.horizon_records``.
"""

from __future__ import annotations

from app.reductions.horizon.batch import reduce_batch
from app.reductions.horizon.errors import HorizonInputError
from app.reductions.horizon.geometry import (
    ARCSEC_PER_RAD,
    DIP_ARCSEC_PER_SQRT_FT,
    METRES_PER_FOOT,
    asp_angles,
    asp_matrix,
    asp_omega_phi,
    attitude_matrix,
    dip_arcsec,
    elevation_roll_from_up,
    mount_angles,
    mount_matrix,
    paper_elevation_roll,
    r1,
    r2,
    r3,
    roll_pitch_tilt,
    up_vector_two_point,
    vertical_from_roll_pitch,
)
from app.reductions.horizon.mount import MountCalibration, calibrate_mount
from app.reductions.horizon.types import (
    ALGORITHM_VERSION,
    Exposure,
    ExposureBatch,
    FilmOrientation,
    HorizonBatchResult,
    HorizonCamera,
    PerCameraResult,
)
from app.reductions.horizon.warnings import HorizonWarning, HorizonWarningCode

__all__ = [
    "ALGORITHM_VERSION",
    "ARCSEC_PER_RAD",
    "DIP_ARCSEC_PER_SQRT_FT",
    "METRES_PER_FOOT",
    "Exposure",
    "ExposureBatch",
    "FilmOrientation",
    "HorizonBatchResult",
    "HorizonCamera",
    "HorizonInputError",
    "HorizonWarning",
    "HorizonWarningCode",
    "MountCalibration",
    "PerCameraResult",
    "asp_angles",
    "asp_matrix",
    "asp_omega_phi",
    "attitude_matrix",
    "calibrate_mount",
    "dip_arcsec",
    "elevation_roll_from_up",
    "mount_angles",
    "mount_matrix",
    "paper_elevation_roll",
    "r1",
    "r2",
    "r3",
    "reduce_batch",
    "roll_pitch_tilt",
    "up_vector_two_point",
    "vertical_from_roll_pitch",
]
