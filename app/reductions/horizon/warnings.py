"""The horizon reduction's warnings: stable codes, their texts, and the bit flags the kernel
sets per exposure and per camera (flags are cheap over a million exposures; the texts
are built once per distinct pattern of flags)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntFlag, StrEnum

import numpy as np
from numpy.typing import NDArray


class HorizonWarningCode(StrEnum):
    """Codes of :class:`HorizonWarning`; stable strings for clients."""

    ALTITUDE_MISSING = "altitude_missing"
    RESIDUALS_HIGH = "residuals_high"
    TILT_IMPLAUSIBLE = "tilt_implausible"
    DIP_POORLY_DETERMINED = "dip_poorly_determined"
    DIP_DISAGREES = "dip_disagrees"
    HEADING_KAPPA_MISMATCH = "heading_kappa_mismatch"
    UNDETERMINED = "undetermined"
    CAMERA_UPSIDE_DOWN = "camera_upside_down"
    CAMERA_IMPLAUSIBLE = "camera_implausible"
    POINTS_TOO_CLOSE = "points_too_close"
    SINGLE_POINT = "single_point"
    CAMERAS_DISAGREE = "cameras_disagree"
    CAMERA_LIKELY_WRONG = "camera_likely_wrong"


class ExposureFlag(IntFlag):
    ALTITUDE_MISSING = 1
    RESIDUALS_HIGH = 2
    TILT_IMPLAUSIBLE = 4
    DIP_POORLY_DETERMINED = 8
    DIP_DISAGREES = 16
    HEADING_KAPPA_MISMATCH = 32
    UNDETERMINED = 64
    CAMERAS_DISAGREE = 128


class CameraFlag(IntFlag):
    UPSIDE_DOWN = 1
    IMPLAUSIBLE = 2
    POINTS_TOO_CLOSE = 4
    SINGLE_POINT = 8
    LIKELY_WRONG = 16


@dataclass(frozen=True)
class HorizonWarning:
    """One warning on one exposure: a stable ``code``, a plain ``message``, and the
    horizon camera it concerns (None for the exposure as a whole)."""

    code: str
    message: str
    camera: str | None = None


_EXPOSURE_MESSAGES: dict[ExposureFlag, tuple[HorizonWarningCode, str]] = {
    ExposureFlag.ALTITUDE_MISSING: (
        HorizonWarningCode.ALTITUDE_MISSING,
        "no altitude: the dip of the horizon is unknown, so no attitude was computed",
    ),
    ExposureFlag.RESIDUALS_HIGH: (
        HorizonWarningCode.RESIDUALS_HIGH,
        "the horizon points fit worse than their stated uncertainty explains "
        "(normalised residual rms above {residual_factor:g}): a misread point, a wrong "
        "mount or film orientation, or a point uncertainty set too small",
    ),
    ExposureFlag.TILT_IMPLAUSIBLE: (
        HorizonWarningCode.TILT_IMPLAUSIBLE,
        "the mapping camera comes out tilted more than {max_tilt_deg:g}°: check the mounts, the "
        "film orientation and the points",
    ),
    ExposureFlag.DIP_POORLY_DETERMINED: (
        HorizonWarningCode.DIP_POORLY_DETERMINED,
        "the dip could not be estimated to {dip_sigma_limit_arcsec:g}″ (cameras do not "
        "look in roughly opposite directions, or too few points): the altitude's dip was "
        "used where given",
    ),
    ExposureFlag.DIP_DISAGREES: (
        HorizonWarningCode.DIP_DISAGREES,
        "the estimated dip differs from the altitude's dip by more than the refraction "
        "model and the measurement explain: check the altitude",
    ),
    ExposureFlag.HEADING_KAPPA_MISMATCH: (
        HorizonWarningCode.HEADING_KAPPA_MISMATCH,
        "the ASP κ given and the κ implied by the heading differ by more than 1′: "
        "ASP ω, φ were computed with the κ given",
    ),
    ExposureFlag.UNDETERMINED: (
        HorizonWarningCode.UNDETERMINED,
        "the points do not determine the vertical (coincident points or degenerate "
        "geometry): no attitude was computed",
    ),
    ExposureFlag.CAMERAS_DISAGREE: (
        HorizonWarningCode.CAMERAS_DISAGREE,
        "the horizon cameras' own roll and pitch disagree beyond their uncertainties "
        "(χ² above {disagreement_chi2:.1f} for 2 degrees of freedom, 1 in 1000 by chance): "
        "one camera's film, points or mount is wrong and the combined attitude is not to "
        "be trusted; where no camera is named as likely wrong (two cameras cannot tell), "
        "compare each camera's own roll and pitch",
    ),
}

_CAMERA_MESSAGES: dict[CameraFlag, tuple[HorizonWarningCode, str]] = {
    CameraFlag.UPSIDE_DOWN: (
        HorizonWarningCode.CAMERA_UPSIDE_DOWN,
        "{label}: the horizon puts the sky below the film's +y or the mapping camera "
        "looking upward: camera or film apparently upside down",
    ),
    CameraFlag.IMPLAUSIBLE: (
        HorizonWarningCode.CAMERA_IMPLAUSIBLE,
        "{label}: this camera alone implies a mapping-camera tilt above {max_tilt_deg:g}°: "
        "check its mount, the film orientation and its points",
    ),
    CameraFlag.POINTS_TOO_CLOSE: (
        HorizonWarningCode.POINTS_TOO_CLOSE,
        "{label}: its outermost points are less than {min_point_span_deg:g}° apart, so its roll κ* "
        "is poorly determined: measure points further apart",
    ),
    CameraFlag.SINGLE_POINT: (
        HorizonWarningCode.SINGLE_POINT,
        "{label}: only one point, used in the combination but giving no result of its own",
    ),
    CameraFlag.LIKELY_WRONG: (
        HorizonWarningCode.CAMERA_LIKELY_WRONG,
        "{label}: most likely the wrong camera: it disagrees with each other camera beyond "
        "the uncertainties while they agree with one another; check its film orientation "
        "(upside down, mirrored), its mount and its points",
    ),
}


def build_warnings(
    exposure_flags: NDArray[np.uint16],
    camera_flags: Mapping[str, NDArray[np.uint8]],
    thresholds: Mapping[str, float],
) -> tuple[tuple[HorizonWarning, ...], ...]:
    """Per exposure, its warnings, from the flag arrays of the exposure and each camera."""
    n = len(exposure_flags)
    labels = list(camera_flags)
    flags = np.empty((n, 1 + len(labels)), dtype=np.int64)
    flags[:, 0] = exposure_flags
    for k, label in enumerate(labels):
        flags[:, 1 + k] = camera_flags[label]
    warned = np.flatnonzero(np.any(flags != 0, axis=1))
    out: list[tuple[HorizonWarning, ...]] = [()] * n
    if warned.size == 0:
        return tuple(out)
    patterns, inverse = np.unique(flags[warned], axis=0, return_inverse=True)
    built = [_warnings_for(row.tolist(), labels, thresholds) for row in patterns]
    for index, pattern in zip(warned.tolist(), inverse.ravel().tolist(), strict=True):
        out[index] = built[pattern]
    return tuple(out)


def _warnings_for(
    row: list[int], labels: list[str], thresholds: Mapping[str, float]
) -> tuple[HorizonWarning, ...]:
    values = dict(thresholds)
    result: list[HorizonWarning] = []
    for label, bits in zip(labels, row[1:], strict=True):
        for camera_flag, (code, text) in _CAMERA_MESSAGES.items():
            if bits & camera_flag:
                result.append(HorizonWarning(code, text.format(label=label, **values), label))
    for exposure_flag, (code, text) in _EXPOSURE_MESSAGES.items():
        if row[0] & exposure_flag:
            result.append(HorizonWarning(code, text.format(**values)))
    return tuple(result)
