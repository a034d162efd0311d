"""The horizon reduction's public data: its cameras, exposures (as records and as arrays
over exposures) and results. Units are in the field names; NaN marks what was not given
or not computed."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.reductions.horizon.errors import HorizonInputError
from app.reductions.horizon.geometry import METRES_PER_FOOT, mount_matrix
from app.reductions.horizon.warnings import HorizonWarning, build_warnings

ALGORITHM_VERSION = "horizon-1.1.0"
# k of the expanded uncertainty, as the lab's certificates state it (about 95 %).
COVERAGE_FACTOR = 2.0

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
# A direction as its three components, each over the exposures of a chunk.
Vector = tuple[FloatArray, FloatArray, FloatArray]


class FilmOrientation(StrEnum):
    """How the horizon film coordinates were read.

    ``negative``: the paper's frame, the negative seen from its emulsion side with the sky
    up: +x to the left of the view, +y to the sky. ``right_reading``: a print or scan,
    +x to the right; its x is negated on input.
    """

    NEGATIVE = "negative"
    RIGHT_READING = "right_reading"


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
    # Standard uncertainties for the budget (None: not stated): of α, ω, κ in arcsec, and
    # of the focal length in mm.
    mount_u_arcsec: tuple[float | None, float | None, float | None] = (None, None, None)
    focal_length_u_mm: float | None = None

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
    # Standard uncertainty of the flying height, in either unit (None: not stated).
    altitude_u_ft: float | None = None
    altitude_u_m: float | None = None


def _as_vector(value: ArrayLike, n: int, name: str) -> FloatArray:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (n,):
        raise HorizonInputError(name, f"must have shape ({n},), not {array.shape}")
    return array


@dataclass(frozen=True)
class ExposureBatch:
    """All exposures of a flight (or any number of them), as arrays over exposures.

    ``altitude_m``, ``heading_deg`` (true heading, clockwise from north) and
    ``asp_kappa_deg``: shape (n,), NaN where not given; ``altitude_u_m`` likewise, the
    flying height's standard uncertainty (None: none stated). ``points_mm[label]``: shape
    (n, max_points, 2) of film ``(x, y)`` in mm, NaN-padded where a camera has fewer
    points on an exposure or is missing from it; a label absent from the mapping means
    that camera has no points at all.
    """

    ids: tuple[str, ...]
    altitude_m: FloatArray
    heading_deg: FloatArray
    asp_kappa_deg: FloatArray
    points_mm: Mapping[str, FloatArray]
    altitude_u_m: FloatArray | None = None

    def __post_init__(self) -> None:
        ids = self.ids if isinstance(self.ids, tuple) else tuple(self.ids)
        n = len(ids)
        object.__setattr__(self, "ids", ids)
        if self.altitude_u_m is None:
            object.__setattr__(self, "altitude_u_m", np.full(n, np.nan))
        for name in ("altitude_m", "heading_deg", "asp_kappa_deg", "altitude_u_m"):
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
        altitude_u = np.full(n, np.nan)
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
            if exposure.altitude_u_ft is not None and exposure.altitude_u_m is not None:
                problems.append(
                    (f"exposures[{i}].altitude_u_m", "give altitude_u_ft or altitude_u_m, not both")
                )
            elif exposure.altitude_u_ft is not None:
                altitude_u[i] = float(exposure.altitude_u_ft) * METRES_PER_FOOT
            elif exposure.altitude_u_m is not None:
                altitude_u[i] = float(exposure.altitude_u_m)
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
            altitude_u_m=altitude_u,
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
    ``consistency_chi2``: the largest χ² (2 degrees of freedom) of this camera's own roll
    and pitch against another camera's (NaN with no other camera to compare).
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
    consistency_chi2: FloatArray


@dataclass(frozen=True)
class HorizonBatchResult:
    """Results of :func:`reduce_batch`, arrays over exposures (NaN where not computed).

    ``roll_deg`` (right wing down +), ``pitch_deg`` (nose up +), ``tilt_deg``, and
    ``vertical`` (n, 3): the up direction in the mapping-camera frame. ``roll_u_arcsec``,
    ``pitch_u_arcsec``: combined standard uncertainties of every stated source (the
    film points always; the mounts, focal lengths, flying height and refraction where
    their uncertainty was stated). ``budget_roll_arcsec``, ``budget_pitch_arcsec``: per
    source (``film``, ``mount``, ``focal_length``, ``height``, ``refraction``), its
    contribution |c·u|; NaN where not stated or not computed. ``coverage_factor`` k
    of the expanded uncertainty U = k·u; ``not_stated``: the inputs without an
    uncertainty, in words.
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
    budget_roll_arcsec: Mapping[str, FloatArray] = field(default_factory=dict)
    budget_pitch_arcsec: Mapping[str, FloatArray] = field(default_factory=dict)
    coverage_factor: float = COVERAGE_FACTOR
    not_stated: tuple[str, ...] = ()
    refraction_u: float | None = None

    def __len__(self) -> int:
        return len(self.ids)

    @cached_property
    def warnings(self) -> tuple[tuple[HorizonWarning, ...], ...]:
        """Per exposure, its warnings (built on first use from the flag arrays)."""
        return build_warnings(
            self.warning_flags,
            {label: camera.warning_flags for label, camera in self.per_camera.items()},
            self.thresholds,
        )
