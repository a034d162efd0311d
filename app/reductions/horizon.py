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
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from enum import IntFlag, StrEnum
from functools import cached_property
from typing import TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.reductions.horizon_errors import HorizonInputError
from app.reductions.horizon_fit import VerticalFit, fit_vertical
from app.reductions.horizon_geometry import (
    ARCSEC_PER_RAD,
    DIP_ARCSEC_PER_SQRT_FT,
    METRES_PER_FOOT,
    asp_angles,
    asp_kappa_from_heading_components,
    asp_matrix,
    asp_omega_phi,
    asp_omega_phi_components,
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
    up_vector_from_directions,
    up_vector_two_point,
    vertical_from_roll_pitch,
)
from app.reductions.horizon_mount import MountCalibration, calibrate_mount

__all__ = [
    "ALGORITHM_VERSION",
    "ARCSEC_PER_RAD",
    "DIP_ARCSEC_PER_SQRT_FT",
    "METRES_PER_FOOT",
    "Exposure",
    "ExposureBatch",
    "ExposureRecord",
    "FilmOrientation",
    "HorizonBatchResult",
    "HorizonCamera",
    "HorizonInputError",
    "HorizonWarning",
    "HorizonWarningCode",
    "MountCalibration",
    "PerCameraRecord",
    "PerCameraResult",
    "WarningRecord",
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

ALGORITHM_VERSION = "horizon-1.0.0"

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

# An estimated dip less certain than this (≈ 100 ft of height at 10 000 ft) is not used.
DIP_SIGMA_LIMIT_ARCSEC = 30.0
# Allowance for refraction between the dip formula and an estimated dip: D goes as √(1 − k),
# so k between 0.10 and 0.20 already moves it by ±3 %.
DIP_MODEL_FRACTION = 0.10
HEADING_KAPPA_TOLERANCE_ARCSEC = 60.0
_CHUNK = 65536


class FilmOrientation(StrEnum):
    """How the horizon film coordinates were read.

    ``negative``: the paper's frame, the negative seen from its emulsion side with the sky
    up: +x to the left of the view, +y to the sky. ``right_reading``: a print or scan,
    +x to the right; its x is negated on input.
    """

    NEGATIVE = "negative"
    RIGHT_READING = "right_reading"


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


class _ExposureFlag(IntFlag):
    ALTITUDE_MISSING = 1
    RESIDUALS_HIGH = 2
    TILT_IMPLAUSIBLE = 4
    DIP_POORLY_DETERMINED = 8
    DIP_DISAGREES = 16
    HEADING_KAPPA_MISMATCH = 32
    UNDETERMINED = 64


class _CameraFlag(IntFlag):
    UPSIDE_DOWN = 1
    IMPLAUSIBLE = 2
    POINTS_TOO_CLOSE = 4
    SINGLE_POINT = 8


@dataclass(frozen=True)
class HorizonWarning:
    """One warning on one exposure: a stable ``code``, a plain ``message``, and the
    horizon camera it concerns (None for the exposure as a whole)."""

    code: str
    message: str
    camera: str | None = None


@dataclass(frozen=True)
class HorizonCamera:
    """A horizon camera and its calibrated mount relative to the mapping camera.

    ``azimuth_deg`` α from the mapping camera's +y (left) towards +x (forward): 0° looks
    left, 90° forward; ``elevation_deg`` ω above the mapping camera's xy-plane;
    ``roll_deg`` κ > 0 clockwise as seen from behind the horizon camera.
    """

    label: str
    focal_length_mm: float
    azimuth_deg: float
    elevation_deg: float
    roll_deg: float

    @property
    def mount(self) -> FloatArray:
        """The mount matrix C → H (:func:`mount_matrix`)."""
        return mount_matrix(self.azimuth_deg, self.elevation_deg, self.roll_deg)


@dataclass(frozen=True)
class Exposure:
    """One exposure in record form (as in the REST body), for :meth:`ExposureBatch.from_exposures`.

    Give at most one of ``altitude_ft`` and ``altitude_m`` (flying height above the
    surface at the horizon). ``points_mm`` maps a camera label to its ``[x, y]`` film
    points in the chosen film orientation.
    """

    id: str
    points_mm: Mapping[str, Sequence[Sequence[float]]]
    altitude_ft: float | None = None
    altitude_m: float | None = None
    heading_deg: float | None = None
    asp_kappa_deg: float | None = None


def _as_vector(value: ArrayLike, n: int, name: str) -> FloatArray:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (n,):
        raise HorizonInputError(name, f"must have shape ({n},), not {array.shape}")
    return array


@dataclass(frozen=True)
class ExposureBatch:
    """All exposures of a flight (or any number of them), as arrays over exposures.

    ``altitude_m``, ``heading_deg`` (true heading, clockwise from north) and
    ``asp_kappa_deg``: shape (n,), NaN where not given. ``points_mm[label]``: shape
    (n, max_points, 2) of film ``(x, y)`` in mm, NaN-padded where a camera has fewer
    points on an exposure or is missing from it; a label absent from the mapping means
    that camera has no points at all.
    """

    ids: tuple[str, ...]
    altitude_m: FloatArray
    heading_deg: FloatArray
    asp_kappa_deg: FloatArray
    points_mm: Mapping[str, FloatArray]

    def __post_init__(self) -> None:
        ids = self.ids if isinstance(self.ids, tuple) else tuple(self.ids)
        n = len(ids)
        object.__setattr__(self, "ids", ids)
        for name in ("altitude_m", "heading_deg", "asp_kappa_deg"):
            object.__setattr__(self, name, _as_vector(getattr(self, name), n, f"exposures.{name}"))
        points: dict[str, FloatArray] = {}
        for label, value in self.points_mm.items():
            array = np.asarray(value, dtype=np.float64)
            if array.ndim != 3 or array.shape[0] != n or array.shape[2] != 2:
                raise HorizonInputError(
                    f"exposures.points_mm.{label}",
                    f"must have shape ({n}, max_points, 2), not {array.shape}",
                )
            points[str(label)] = array
        object.__setattr__(self, "points_mm", points)

    def __len__(self) -> int:
        return len(self.ids)

    @classmethod
    def from_exposures(cls, exposures: Sequence[Exposure]) -> ExposureBatch:
        """Pack exposure records into arrays (feet converted with 0.3048 m/ft).

        Raises :class:`HorizonInputError` naming ``exposures[i]....`` for malformed points
        or an altitude given in both units.
        """
        n = len(exposures)
        altitude = np.full(n, np.nan)
        heading = np.full(n, np.nan)
        kappa = np.full(n, np.nan)
        longest: dict[str, int] = {}
        problems: list[tuple[str, str]] = []
        for i, exposure in enumerate(exposures):
            if exposure.altitude_ft is not None and exposure.altitude_m is not None:
                problems.append(
                    (f"exposures[{i}].altitude_m", "give altitude_ft or altitude_m, not both")
                )
            elif exposure.altitude_ft is not None:
                altitude[i] = float(exposure.altitude_ft) * METRES_PER_FOOT
            elif exposure.altitude_m is not None:
                altitude[i] = float(exposure.altitude_m)
            if exposure.heading_deg is not None:
                heading[i] = float(exposure.heading_deg)
            if exposure.asp_kappa_deg is not None:
                kappa[i] = float(exposure.asp_kappa_deg)
            for label, pts in exposure.points_mm.items():
                longest[label] = max(longest.get(label, 0), len(pts))
                for j, point in enumerate(pts):
                    if len(point) != 2:
                        problems.append(
                            (f"exposures[{i}].points_mm.{label}[{j}]", "must be a pair [x, y]")
                        )
        if problems:
            raise HorizonInputError(*problems[0], errors=problems)
        points = {label: np.full((n, k, 2), np.nan) for label, k in longest.items()}
        for i, exposure in enumerate(exposures):
            for label, pts in exposure.points_mm.items():
                if len(pts):
                    points[label][i, : len(pts)] = np.asarray(pts, dtype=np.float64)
        return cls(
            ids=tuple(e.id for e in exposures),
            altitude_m=altitude,
            heading_deg=heading,
            asp_kappa_deg=kappa,
            points_mm=points,
        )


@dataclass(frozen=True)
class PerCameraResult:
    """One horizon camera's own results over all exposures (NaN where it had < 2 points).

    ``omega_exact_deg``, ``kappa_exact_deg``: elevation ω* and roll κ* of the horizon
    camera relative to the horizon, from the exact up vector (two points: closed form;
    more: this camera's least-squares fit). ``omega_paper_deg``, ``kappa_paper_deg``: the
    paper's flat-line approximation (eq. 1.8) from its two outermost points, for
    comparison only. ``roll_deg``, ``pitch_deg``: the mapping camera's attitude from this
    camera alone. ``up`` (n, 3): u in H; ``vertical`` (n, 3): v_i = Mᵀ·u in C.
    ``residual_rms_arcsec``: this camera's points against the combined solution.
    """

    label: str
    n_points: IntArray
    omega_exact_deg: FloatArray
    kappa_exact_deg: FloatArray
    omega_paper_deg: FloatArray
    kappa_paper_deg: FloatArray
    roll_deg: FloatArray
    pitch_deg: FloatArray
    up: FloatArray
    vertical: FloatArray
    residual_rms_arcsec: FloatArray
    warning_flags: NDArray[np.uint8]


_EXPOSURE_MESSAGES: dict[_ExposureFlag, tuple[HorizonWarningCode, str]] = {
    _ExposureFlag.ALTITUDE_MISSING: (
        HorizonWarningCode.ALTITUDE_MISSING,
        "no altitude: the dip of the horizon is unknown, so no attitude was computed",
    ),
    _ExposureFlag.RESIDUALS_HIGH: (
        HorizonWarningCode.RESIDUALS_HIGH,
        "the horizon points fit worse than their stated uncertainty explains "
        "(normalised residual rms above {residual_factor:g}): a misread point, a wrong "
        "mount or film orientation, or a point uncertainty set too small",
    ),
    _ExposureFlag.TILT_IMPLAUSIBLE: (
        HorizonWarningCode.TILT_IMPLAUSIBLE,
        "the mapping camera comes out tilted more than {max_tilt_deg:g}°: check the mounts, the "
        "film orientation and the points",
    ),
    _ExposureFlag.DIP_POORLY_DETERMINED: (
        HorizonWarningCode.DIP_POORLY_DETERMINED,
        "the dip could not be estimated to {dip_sigma_limit_arcsec:g}″ (cameras do not "
        "look in roughly opposite directions, or too few points): the altitude's dip was "
        "used where given",
    ),
    _ExposureFlag.DIP_DISAGREES: (
        HorizonWarningCode.DIP_DISAGREES,
        "the estimated dip differs from the altitude's dip by more than the refraction "
        "model and the measurement explain: check the altitude",
    ),
    _ExposureFlag.HEADING_KAPPA_MISMATCH: (
        HorizonWarningCode.HEADING_KAPPA_MISMATCH,
        "the ASP κ given and the κ implied by the heading differ by more than 1′: "
        "ASP ω, φ were computed with the κ given",
    ),
    _ExposureFlag.UNDETERMINED: (
        HorizonWarningCode.UNDETERMINED,
        "the points do not determine the vertical (coincident points or degenerate "
        "geometry): no attitude was computed",
    ),
}

_CAMERA_MESSAGES: dict[_CameraFlag, tuple[HorizonWarningCode, str]] = {
    _CameraFlag.UPSIDE_DOWN: (
        HorizonWarningCode.CAMERA_UPSIDE_DOWN,
        "{label}: the horizon puts the sky below the film's +y or the mapping camera "
        "looking upward: camera or film apparently upside down",
    ),
    _CameraFlag.IMPLAUSIBLE: (
        HorizonWarningCode.CAMERA_IMPLAUSIBLE,
        "{label}: this camera alone implies a mapping-camera tilt above {max_tilt_deg:g}°: "
        "check its mount, the film orientation and its points",
    ),
    _CameraFlag.POINTS_TOO_CLOSE: (
        HorizonWarningCode.POINTS_TOO_CLOSE,
        "{label}: its outermost points are less than {min_point_span_deg:g}° apart, so its roll κ* "
        "is poorly determined: measure points further apart",
    ),
    _CameraFlag.SINGLE_POINT: (
        HorizonWarningCode.SINGLE_POINT,
        "{label}: only one point, used in the combination but giving no result of its own",
    ),
}


class PerCameraRecord(TypedDict):
    """One camera's results of one exposure in :meth:`HorizonBatchResult.records`."""

    n_points: int
    omega_exact_deg: float | None
    kappa_exact_deg: float | None
    omega_paper_deg: float | None
    kappa_paper_deg: float | None
    roll_deg: float | None
    pitch_deg: float | None
    residual_rms_arcsec: float | None


class WarningRecord(TypedDict):
    code: str
    message: str
    camera: str | None


class ExposureRecord(TypedDict):
    """One exposure's results as plain JSON values (None where NaN)."""

    id: str
    roll_deg: float | None
    pitch_deg: float | None
    tilt_deg: float | None
    vertical: list[float] | None
    roll_u_arcsec: float | None
    pitch_u_arcsec: float | None
    asp_omega_deg: float | None
    asp_phi_deg: float | None
    asp_kappa_deg: float | None
    disagreement_deg: float | None
    residual_rms_arcsec: float | None
    dip_arcsec: float | None
    dip_u_arcsec: float | None
    dip_estimated: bool
    per_camera: dict[str, PerCameraRecord]
    warnings: list[WarningRecord]


@dataclass(frozen=True)
class HorizonBatchResult:
    """Results of :func:`reduce_batch`, arrays over exposures (NaN where not computed).

    ``roll_deg`` (right wing down +), ``pitch_deg`` (nose up +), ``tilt_deg``, and
    ``vertical`` (n, 3): the up direction in the mapping-camera frame. ``roll_u_arcsec``,
    ``pitch_u_arcsec``: standard uncertainties propagated from ``point_u_mm``.
    ``asp_omega_deg``, ``asp_phi_deg``: ASP ω, φ when an ASP κ or a heading was given,
    with ``asp_kappa_deg`` the κ used. ``disagreement_deg``: largest angle between two
    cameras' own verticals. ``residual_rms_arcsec``: rms of ``asin(v·s) + D`` over all
    points. ``dip_arcsec``: the dip used (estimated where ``dip_estimated``).
    ``warnings``: per exposure, a tuple of :class:`HorizonWarning`; ``thresholds``: the
    limits the warnings applied (``residual_factor``, ``max_tilt_deg``,
    ``min_point_span_deg``, ``dip_sigma_limit_arcsec``).
    """

    ids: tuple[str, ...]
    roll_deg: FloatArray
    pitch_deg: FloatArray
    tilt_deg: FloatArray
    vertical: FloatArray
    roll_u_arcsec: FloatArray
    pitch_u_arcsec: FloatArray
    asp_omega_deg: FloatArray
    asp_phi_deg: FloatArray
    asp_kappa_deg: FloatArray
    disagreement_deg: FloatArray
    residual_rms_arcsec: FloatArray
    dip_arcsec: FloatArray
    dip_u_arcsec: FloatArray
    dip_estimated: BoolArray
    n_points: IntArray
    per_camera: Mapping[str, PerCameraResult]
    warning_flags: NDArray[np.uint16]
    film_orientation: FilmOrientation
    point_u_mm: float
    thresholds: Mapping[str, float] = field(default_factory=dict)
    algorithm_version: str = ALGORITHM_VERSION

    def __len__(self) -> int:
        return len(self.ids)

    @cached_property
    def warnings(self) -> tuple[tuple[HorizonWarning, ...], ...]:
        """Per exposure, its warnings (built on first use from the flag arrays)."""
        n = len(self.ids)
        labels = list(self.per_camera)
        flags = np.empty((n, 1 + len(labels)), dtype=np.int64)
        flags[:, 0] = self.warning_flags
        for k, label in enumerate(labels):
            flags[:, 1 + k] = self.per_camera[label].warning_flags
        warned = np.flatnonzero(np.any(flags != 0, axis=1))
        out: list[tuple[HorizonWarning, ...]] = [()] * n
        if warned.size == 0:
            return tuple(out)
        patterns, inverse = np.unique(flags[warned], axis=0, return_inverse=True)
        built = [self._warnings_for(row.tolist(), labels) for row in patterns]
        for index, pattern in zip(warned.tolist(), inverse.ravel().tolist(), strict=True):
            out[index] = built[pattern]
        return tuple(out)

    def _warnings_for(self, row: list[int], labels: list[str]) -> tuple[HorizonWarning, ...]:
        values = dict(self.thresholds)
        result: list[HorizonWarning] = []
        for label, bits in zip(labels, row[1:], strict=True):
            for camera_flag, (code, text) in _CAMERA_MESSAGES.items():
                if bits & camera_flag:
                    result.append(HorizonWarning(code, text.format(label=label, **values), label))
        for exposure_flag, (code, text) in _EXPOSURE_MESSAGES.items():
            if row[0] & exposure_flag:
                result.append(HorizonWarning(code, text.format(**values)))
        return tuple(result)

    def records(self) -> list[ExposureRecord]:
        """Per exposure, a JSON-ready dict in the REST response's field names (None for NaN)."""

        def column(values: FloatArray) -> list[float | None]:
            return [None if math.isnan(v) else v for v in values.tolist()]

        def rows(values: FloatArray) -> list[list[float] | None]:
            return [None if any(math.isnan(c) for c in row) else row for row in values.tolist()]

        roll, pitch, tilt = column(self.roll_deg), column(self.pitch_deg), column(self.tilt_deg)
        roll_u, pitch_u = column(self.roll_u_arcsec), column(self.pitch_u_arcsec)
        omega, phi, kappa = (
            column(self.asp_omega_deg),
            column(self.asp_phi_deg),
            column(self.asp_kappa_deg),
        )
        disagreement, rms = column(self.disagreement_deg), column(self.residual_rms_arcsec)
        dip, dip_u = column(self.dip_arcsec), column(self.dip_u_arcsec)
        vertical = rows(self.vertical)
        estimated = self.dip_estimated.tolist()
        cameras = {
            label: (
                cam.n_points.tolist(),
                column(cam.omega_exact_deg),
                column(cam.kappa_exact_deg),
                column(cam.omega_paper_deg),
                column(cam.kappa_paper_deg),
                column(cam.roll_deg),
                column(cam.pitch_deg),
                column(cam.residual_rms_arcsec),
            )
            for label, cam in self.per_camera.items()
        }
        warnings = self.warnings
        records: list[ExposureRecord] = []
        for i, exposure_id in enumerate(self.ids):
            per_camera: dict[str, PerCameraRecord] = {
                label: {
                    "n_points": c[0][i],
                    "omega_exact_deg": c[1][i],
                    "kappa_exact_deg": c[2][i],
                    "omega_paper_deg": c[3][i],
                    "kappa_paper_deg": c[4][i],
                    "roll_deg": c[5][i],
                    "pitch_deg": c[6][i],
                    "residual_rms_arcsec": c[7][i],
                }
                for label, c in cameras.items()
            }
            records.append(
                {
                    "id": exposure_id,
                    "roll_deg": roll[i],
                    "pitch_deg": pitch[i],
                    "tilt_deg": tilt[i],
                    "vertical": vertical[i],
                    "roll_u_arcsec": roll_u[i],
                    "pitch_u_arcsec": pitch_u[i],
                    "asp_omega_deg": omega[i],
                    "asp_phi_deg": phi[i],
                    "asp_kappa_deg": kappa[i],
                    "disagreement_deg": disagreement[i],
                    "residual_rms_arcsec": rms[i],
                    "dip_arcsec": dip[i],
                    "dip_u_arcsec": dip_u[i],
                    "dip_estimated": bool(estimated[i]),
                    "per_camera": per_camera,
                    "warnings": [
                        {"code": str(w.code), "message": w.message, "camera": w.camera}
                        for w in warnings[i]
                    ],
                }
            )
        return records


@dataclass(frozen=True)
class _Camera:
    label: str
    f: float
    matrix: FloatArray
    points: FloatArray | None


@dataclass
class _CameraData:
    """One camera's points in a chunk, laid out (points, exposures).

    ``x1, y1, x2, y2``: film coordinates of the outermost two points (NaN if absent);
    ``d1``, ``d2``: their unit directions in H; ``sx, sy, sz``: every point's direction
    in C (0 where padded, with weight 0).
    """

    camera: _Camera
    count: IntArray
    x1: FloatArray
    y1: FloatArray
    x2: FloatArray
    y2: FloatArray
    d1: tuple[FloatArray, FloatArray, FloatArray]
    d2: tuple[FloatArray, FloatArray, FloatArray]
    sx: FloatArray
    sy: FloatArray
    sz: FloatArray
    weight: FloatArray


@dataclass(frozen=True)
class _Settings:
    negate_x: bool
    point_u_mm: float
    estimate_dip: bool
    max_tilt_deg: float
    min_span_deg: float
    residual_factor: float


@dataclass
class _CameraOutputs:
    count: IntArray
    omega_exact: FloatArray
    kappa_exact: FloatArray
    omega_paper: FloatArray
    kappa_paper: FloatArray
    roll: FloatArray
    pitch: FloatArray
    up: FloatArray
    vertical: FloatArray
    rms: FloatArray
    flags: NDArray[np.uint8]

    @classmethod
    def allocate(cls, n: int) -> _CameraOutputs:
        # Every chunk writes every element, so no fill is needed.
        def e(*shape: int) -> FloatArray:
            return np.empty(shape, dtype=np.float64)

        return cls(
            count=np.empty(n, dtype=np.int64),
            omega_exact=e(n),
            kappa_exact=e(n),
            omega_paper=e(n),
            kappa_paper=e(n),
            roll=e(n),
            pitch=e(n),
            # Components as rows: each chunk writes contiguous runs; results show (n, 3).
            up=e(3, n),
            vertical=e(3, n),
            rms=e(n),
            flags=np.empty(n, dtype=np.uint8),
        )

    def clear(self, sl: slice) -> None:
        for array in (
            self.omega_exact,
            self.kappa_exact,
            self.omega_paper,
            self.kappa_paper,
            self.roll,
            self.pitch,
            self.rms,
        ):
            array[sl] = np.nan
        self.up[:, sl] = np.nan
        self.vertical[:, sl] = np.nan
        self.count[sl] = 0
        self.flags[sl] = 0


@dataclass
class _Outputs:
    roll: FloatArray
    pitch: FloatArray
    tilt: FloatArray
    vertical: FloatArray
    roll_u: FloatArray
    pitch_u: FloatArray
    asp_omega: FloatArray
    asp_phi: FloatArray
    asp_kappa: FloatArray
    disagreement: FloatArray
    rms: FloatArray
    dip: FloatArray
    dip_u: FloatArray
    dip_estimated: BoolArray
    n_points: IntArray
    flags: NDArray[np.uint16]
    cam: dict[str, _CameraOutputs]

    @classmethod
    def allocate(cls, n: int, labels: Sequence[str]) -> _Outputs:
        def e(*shape: int) -> FloatArray:
            return np.empty(shape, dtype=np.float64)

        return cls(
            roll=e(n),
            pitch=e(n),
            tilt=e(n),
            vertical=e(3, n),
            roll_u=e(n),
            pitch_u=e(n),
            asp_omega=e(n),
            asp_phi=e(n),
            asp_kappa=e(n),
            disagreement=e(n),
            rms=e(n),
            dip=e(n),
            dip_u=e(n),
            dip_estimated=np.empty(n, dtype=np.bool_),
            n_points=np.empty(n, dtype=np.int64),
            flags=np.empty(n, dtype=np.uint16),
            cam={label: _CameraOutputs.allocate(n) for label in labels},
        )


def _check_cameras(cameras: Sequence[HorizonCamera]) -> list[tuple[str, str]]:
    problems: list[tuple[str, str]] = []
    if len(cameras) == 0:
        problems.append(("horizon_cameras", "at least one horizon camera is needed"))
    seen: set[str] = set()
    for i, camera in enumerate(cameras):
        where = f"horizon_cameras[{i}]"
        if not camera.label:
            problems.append((f"{where}.label", "must not be empty"))
        elif camera.label in seen:
            problems.append((f"{where}.label", f"duplicate label {camera.label!r}"))
        seen.add(camera.label)
        f = float(camera.focal_length_mm)
        if not math.isfinite(f) or f <= 0.0:
            problems.append((f"{where}.focal_length_mm", f"must be a finite number > 0, not {f}"))
        for name, value in (
            ("azimuth", camera.azimuth_deg),
            ("elevation", camera.elevation_deg),
            ("roll", camera.roll_deg),
        ):
            if not math.isfinite(float(value)):
                problems.append((f"{where}.mount_deg.{name}", "must be finite"))
    return problems


def _first_rows(mask: BoolArray, limit: int = HorizonInputError.MAX_REPORTED) -> list[int]:
    return [int(i) for i in np.flatnonzero(mask)[:limit]]


def _check_batch(cameras: Sequence[HorizonCamera], batch: ExposureBatch) -> list[tuple[str, str]]:
    problems: list[tuple[str, str]] = []
    labels = {c.label for c in cameras}
    for name in ("altitude_m", "heading_deg", "asp_kappa_deg"):
        values: FloatArray = getattr(batch, name)
        for i in _first_rows(np.isinf(values)):
            problems.append((f"exposures[{i}].{name}", "must be finite (or absent)"))
    for i in _first_rows(batch.altitude_m < 0.0):
        problems.append((f"exposures[{i}].altitude_m", "must not be negative"))
    total = np.zeros(len(batch), dtype=np.int64)
    for label, points in batch.points_mm.items():
        x, y = points[..., 0], points[..., 1]
        both = x + y
        if label not in labels:
            rows = np.flatnonzero(~np.isnan(both).all(axis=1))
            where = f"exposures[{int(rows[0]) if rows.size else 0}].points_mm.{label}"
            problems.append((where, f"unknown horizon camera {label!r}"))
            continue
        if bool(np.isfinite(both).all()):
            total += points.shape[1]
            continue
        missing_x = np.isnan(x)
        bad = ~np.isfinite(both) & ~(missing_x & np.isnan(y))
        if bad.any():
            rows, cols = np.nonzero(bad)
            limit = HorizonInputError.MAX_REPORTED
            for i, j in zip(rows[:limit].tolist(), cols[:limit].tolist(), strict=True):
                problems.append(
                    (
                        f"exposures[{i}].points_mm.{label}[{j}]",
                        "must be two finite numbers [x, y] (or both absent)",
                    )
                )
        total += points.shape[1] - np.count_nonzero(missing_x, axis=1)
    for i in _first_rows(total < 2):
        problems.append(
            (
                f"exposures[{i}].points_mm",
                f"needs at least 2 horizon points in all, has {int(total[i])}",
            )
        )
    return problems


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
    problems: list[tuple[str, str]] = []
    try:
        orientation = FilmOrientation(film_orientation)
    except ValueError:
        problems.append(
            ("film_orientation", f"must be 'negative' or 'right_reading', not {film_orientation!r}")
        )
        orientation = FilmOrientation.NEGATIVE
    for name, value in (
        ("point_u_mm", point_u_mm),
        ("max_tilt_deg", max_tilt_deg),
        ("min_point_span_deg", min_point_span_deg),
        ("residual_factor", residual_factor),
    ):
        if not math.isfinite(float(value)) or float(value) <= 0.0:
            problems.append((name, "must be a finite number > 0"))
    problems += _check_cameras(cameras)
    if not problems:
        problems += _check_batch(cameras, batch)
    if problems:
        raise HorizonInputError(*problems[0], errors=problems)

    settings = _Settings(
        negate_x=orientation is FilmOrientation.RIGHT_READING,
        point_u_mm=float(point_u_mm),
        estimate_dip=estimate_dip,
        max_tilt_deg=float(max_tilt_deg),
        min_span_deg=float(min_point_span_deg),
        residual_factor=float(residual_factor),
    )
    cams = [
        _Camera(
            label=c.label,
            f=float(c.focal_length_mm),
            matrix=c.mount,
            points=batch.points_mm.get(c.label),
        )
        for c in cameras
    ]
    n = len(batch)
    out = _Outputs.allocate(n, [c.label for c in cams])
    bounds = [(lo, min(lo + _CHUNK, n)) for lo in range(0, n, _CHUNK)]
    threads = workers if workers is not None else min(4, os.cpu_count() or 1)
    if threads > 1 and len(bounds) > 1:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            for _ in pool.map(lambda b: _reduce_chunk(cams, batch, settings, out, *b), bounds):
                pass
    else:
        for lo, hi in bounds:
            _reduce_chunk(cams, batch, settings, out, lo, hi)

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


def _camera_data(camera: _Camera, lo: int, hi: int, settings: _Settings) -> _CameraData | None:
    if camera.points is None or camera.points.shape[1] == 0:
        return None
    block = camera.points[lo:hi]
    # (points, exposures) layout: sums over an exposure's points add contiguous rows.
    x = np.ascontiguousarray(block[:, :, 0].T)
    y = np.ascontiguousarray(block[:, :, 1].T)
    if settings.negate_x:
        np.negative(x, out=x)
    missing = np.isnan(x)
    k = x.shape[0]
    any_missing = bool(missing.any())
    if any_missing:
        count = (k - missing.sum(axis=0)).astype(np.int64)
    else:
        count = np.full(x.shape[1], k, dtype=np.int64)
    f = camera.f
    m = camera.matrix
    xf2 = x * x
    xf2 += f * f
    rho2 = y * y
    rho2 += xf2
    inv = 1.0 / np.sqrt(rho2)
    dx, dy, dz = x * inv, y * inv, f * inv
    if k == 2:
        x1, y1, x2, y2 = x[0], y[0], x[1], y[1]
        d1 = (dx[0], dy[0], dz[0])
        d2 = (dx[1], dy[1], dz[1])
    else:
        low = np.argmin(np.where(missing, np.inf, x), axis=0)[None, :]
        high = np.argmax(np.where(missing, -np.inf, x), axis=0)[None, :]

        def pick(a: FloatArray, at: NDArray[np.intp]) -> FloatArray:
            picked: FloatArray = np.take_along_axis(a, at, axis=0)[0]
            return picked

        x1, y1, x2, y2 = pick(x, low), pick(y, low), pick(x, high), pick(y, high)
        d1 = (pick(dx, low), pick(dy, low), pick(dz, low))
        d2 = (pick(dx, high), pick(dy, high), pick(dz, high))
    if any_missing:
        # New arrays: d1 and d2 may be views of these rows and must keep their NaN.
        dx, dy, dz = (np.where(missing, 0.0, a) for a in (dx, dy, dz))
    sx = m[0, 0] * dx + m[1, 0] * dy + m[2, 0] * dz
    sy = m[0, 1] * dx + m[1, 1] * dy + m[2, 1] * dz
    sz = m[0, 2] * dx + m[1, 2] * dy + m[2, 2] * dz
    # Angular standard deviation of a point across the horizon: u·√(x² + f²)/ρ².
    weight = rho2 * rho2
    weight /= xf2 * settings.point_u_mm**2
    if any_missing:
        weight[missing] = 0.0
    return _CameraData(camera, count, x1, y1, x2, y2, d1, d2, sx, sy, sz, weight)


@dataclass
class _CameraSolution:
    ux: FloatArray
    uy: FloatArray
    uz: FloatArray
    vx: FloatArray
    vy: FloatArray
    vz: FloatArray
    span2: FloatArray


def _camera_solution(data: _CameraData, dip_rad: FloatArray) -> _CameraSolution:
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
    return _CameraSolution(ux, uy, uz, vx, vy, vz, span2)


def _reduce_chunk(
    cams: Sequence[_Camera],
    batch: ExposureBatch,
    settings: _Settings,
    out: _Outputs,
    lo: int,
    hi: int,
) -> None:
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        _reduce_chunk_inner(cams, batch, settings, out, lo, hi)


def _reduce_chunk_inner(
    cams: Sequence[_Camera],
    batch: ExposureBatch,
    settings: _Settings,
    out: _Outputs,
    lo: int,
    hi: int,
) -> None:
    m = hi - lo
    sl = slice(lo, hi)
    altitude = batch.altitude_m[sl]
    has_altitude = ~np.isnan(altitude)
    dip_altitude = np.sqrt(altitude * (1.0 / METRES_PER_FOOT))
    dip_altitude *= DIP_ARCSEC_PER_SQRT_FT / ARCSEC_PER_RAD
    all_altitudes = bool(has_altitude.all())
    dip = dip_altitude if all_altitudes else np.where(has_altitude, dip_altitude, 0.0)

    data: list[_CameraData] = []
    for camera in cams:
        d = _camera_data(camera, lo, hi, settings)
        if d is None:
            out.cam[camera.label].clear(sl)
        else:
            data.append(d)
    total = np.zeros(m, dtype=np.int64)
    for d in data:
        total += d.count

    solutions = [_camera_solution(d, dip) for d in data]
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

    sx = np.concatenate([d.sx for d in data], axis=0)
    sy = np.concatenate([d.sy for d in data], axis=0)
    sz = np.concatenate([d.sz for d in data], axis=0)
    weight = np.concatenate([d.weight for d in data], axis=0)

    flags = np.zeros(m, dtype=np.uint16)
    fit = fit_vertical(sx, sy, sz, weight, dip, roll0, pitch0, estimate_dip=settings.estimate_dip)
    if settings.estimate_dip:
        dip_sigma = np.sqrt(fit.var_dip_rad2) * ARCSEC_PER_RAD
        dip_ok = fit.determined & (total >= 3) & (dip_sigma <= DIP_SIGMA_LIMIT_ARCSEC)
        flags[~dip_ok] |= np.uint16(_ExposureFlag.DIP_POORLY_DETERMINED)
        fallback = np.flatnonzero(~dip_ok & has_altitude)
        fit = _merge_fallback(fit, fallback, sx, sy, sz, weight, dip, roll0, pitch0)
        valid = fit.determined & (dip_ok | has_altitude)
        dip_used = np.where(dip_ok, fit.dip_rad, np.where(has_altitude, dip_altitude, np.nan))
        out.dip_estimated[sl] = dip_ok
        out.dip_u[sl] = np.where(dip_ok, dip_sigma, np.nan)
        model = DIP_MODEL_FRACTION * dip_altitude * ARCSEC_PER_RAD
        off = np.abs(fit.dip_rad - dip_altitude) * ARCSEC_PER_RAD
        flags[dip_ok & has_altitude & (off > 3.0 * dip_sigma + model)] |= np.uint16(
            _ExposureFlag.DIP_DISAGREES
        )
        flags[~dip_ok & ~has_altitude] |= np.uint16(_ExposureFlag.ALTITUDE_MISSING)
        if dip_ok.any():
            dip_cam = np.where(np.isnan(dip_used), 0.0, dip_used)
            solutions = [_camera_solution(d, dip_cam) for d in data]
        known_dip = dip_ok | has_altitude
        unknowns = np.where(dip_ok, 3, 2)
    else:
        valid = fit.determined & has_altitude
        dip_used = dip_altitude
        out.dip_estimated[sl] = False
        out.dip_u[sl] = np.nan
        flags[~has_altitude] |= np.uint16(_ExposureFlag.ALTITUDE_MISSING)
        known_dip = has_altitude
        unknowns = np.full(m, 2)
    flags[known_dip & ~fit.determined] |= np.uint16(_ExposureFlag.UNDETERMINED)
    all_valid = bool(valid.all())

    def only_valid(values: FloatArray) -> FloatArray:
        return values if all_valid else np.where(valid, values, np.nan)

    roll = only_valid(fit.roll_rad)
    pitch = only_valid(fit.pitch_rad)
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    vx, vy, vz = sp, sr * cp, cr * cp
    tilt = np.arctan2(np.hypot(vx, vy), vz)
    flags[tilt > math.radians(settings.max_tilt_deg)] |= np.uint16(_ExposureFlag.TILT_IMPLAUSIBLE)

    res2 = fit.residual_rad * fit.residual_rad
    chi2 = np.einsum("ij,ij->j", res2, weight)
    dof = total - unknowns
    high = valid & (dof > 0) & (chi2 > settings.residual_factor**2 * np.maximum(dof, 1))
    flags[high] |= np.uint16(_ExposureFlag.RESIDUALS_HIGH)

    kappa_given = np.radians(batch.asp_kappa_deg[sl])
    heading = np.radians(batch.heading_deg[sl])
    has_kappa = ~np.isnan(kappa_given)
    has_heading = ~np.isnan(heading)
    if bool((has_kappa | has_heading).any()):
        kappa_heading = asp_kappa_from_heading_components(vx, vy, vz, heading)
        kappa = np.where(has_kappa, kappa_given, kappa_heading)
        asp_omega, asp_phi = asp_omega_phi_components(vx, vy, vz, kappa)
        both = np.flatnonzero(has_kappa & has_heading)
        if both.size:
            gap = np.abs(_wrap_rad(kappa_given[both] - kappa_heading[both])) * ARCSEC_PER_RAD
            flags[both[gap > HEADING_KAPPA_TOLERANCE_ARCSEC]] |= np.uint16(
                _ExposureFlag.HEADING_KAPPA_MISMATCH
            )
        np.degrees(asp_omega, out=out.asp_omega[sl])
        np.degrees(asp_phi, out=out.asp_phi[sl])
        np.degrees(only_valid(kappa), out=out.asp_kappa[sl])
    else:
        out.asp_omega[sl] = np.nan
        out.asp_phi[sl] = np.nan
        out.asp_kappa[sl] = np.nan

    np.degrees(roll, out=out.roll[sl])
    np.degrees(pitch, out=out.pitch[sl])
    np.degrees(tilt, out=out.tilt[sl])
    out.vertical[0, sl] = vx
    out.vertical[1, sl] = vy
    out.vertical[2, sl] = vz
    out.roll_u[sl] = np.sqrt(only_valid(fit.var_roll_rad2)) * ARCSEC_PER_RAD
    out.pitch_u[sl] = np.sqrt(only_valid(fit.var_pitch_rad2)) * ARCSEC_PER_RAD
    out.rms[sl] = only_valid(np.sqrt(res2.sum(axis=0) / np.maximum(total, 1)) * ARCSEC_PER_RAD)
    out.dip[sl] = dip_used * ARCSEC_PER_RAD
    out.n_points[sl] = total
    out.flags[sl] = flags

    dip_known = np.isfinite(dip_used)
    dip_arcsec_used = dip_used * ARCSEC_PER_RAD
    cos_max_tilt = math.cos(math.radians(settings.max_tilt_deg))
    sin2_min_span = math.sin(math.radians(settings.min_span_deg)) ** 2
    verticals: list[tuple[FloatArray, FloatArray, FloatArray]] = []
    row = 0
    for d, sol in zip(data, solutions, strict=True):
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
        cflags[upside] |= np.uint8(_CameraFlag.UPSIDE_DOWN)
        cflags[~upside & (cvz < cos_max_tilt)] |= np.uint8(_CameraFlag.IMPLAUSIBLE)
        cflags[two & ~(sol.span2 >= sin2_min_span)] |= np.uint8(_CameraFlag.POINTS_TOO_CLOSE)
        cflags[d.count == 1] |= np.uint8(_CameraFlag.SINGLE_POINT)
        cam.flags[sl] = cflags

    disagreement = np.full(m, np.nan)
    for i, (ax, ay, az) in enumerate(verticals):
        for bx, by, bz in verticals[i + 1 :]:
            cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            angle = np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)
            disagreement = np.fmax(disagreement, angle)
    np.degrees(disagreement, out=out.disagreement[sl])


def _wrap_rad(angle: FloatArray) -> FloatArray:
    result: FloatArray = np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi
    return result


def _merge_fallback(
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
