"""Many sessions of one measuring plan reduced at once, as arrays: for forward simulations.

:func:`reduce_fiducial_calibration` checks one session and states everything about it;
the Monte Carlo checks of its uncertainty need thousands of sessions, which one call each
would take minutes to reduce. :func:`reduce_batch` runs the same steps (``per_set.measure``
and ``combine``), on arrays with a leading axis of sessions, and returns the figures the
simulations compare with their truth. It checks nothing: give it what the forward model
made. The tests hold it to the public call: the same ϑ, the rest equal to 10⁻¹⁴.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.reductions.angles import arcsec_to_rad
from app.reductions.conformity import DecisionRule
from app.reductions.fiducial_calibration.checks import CheckedCalibration
from app.reductions.fiducial_calibration.combine import (
    combine,
    expanded_components,
    parts,
    radial_parts,
)
from app.reductions.fiducial_calibration.per_set import measure
from app.reductions.fiducial_calibration.types import (
    COVERAGE_FACTOR,
    DEFAULT_COORDINATE_U_MM,
    PAIR_MARKS,
    ComparatorCalibration,
    FiducialLimits,
    Pair,
)

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BatchResult:
    """Each session's figures; ``[...]`` is the input's leading shape, U with k = 2.

    Per pair: ``theta_rad[...]``, ``distances_mm[..., 2]``, ``centre_mm[..., 2]`` (plate
    frame) and their U (per component). The offset is the midside centre's (the corner
    centre's without midside marks) from the principal point, in mm.
    """

    theta_rad: Mapping[Pair, Array]
    theta_expanded_rad: Mapping[Pair, Array]
    distances_mm: Mapping[Pair, Array]
    distances_expanded_mm: Mapping[Pair, Array]
    centre_mm: Mapping[Pair, Array]
    centre_expanded_mm: Mapping[Pair, Array]
    offset_mm: Array
    offset_expanded_mm: Array
    radial_mm: Array
    radial_expanded_mm: Array


def reduce_batch(
    read_xy_mm: ArrayLike,
    positions_deg: tuple[int, ...],
    pairs: tuple[Pair, ...],
    *,
    principal_point_mm: ArrayLike = (0.0, 0.0),
    principal_point_u_mm: float = 0.0,
    comparator: ComparatorCalibration | None = None,
    coordinate_u_mm: float = DEFAULT_COORDINATE_U_MM,
) -> BatchResult:
    """Reduce ``read_xy_mm[..., sets, marks, 2]`` as :func:`reduce_fiducial_calibration` does.

    The marks are those of ``pairs`` in :data:`PAIR_MARKS` order (midside first); every
    session has the sets of ``positions_deg``. ``principal_point_mm`` broadcasts against
    the leading shape.
    """
    calibration = comparator or ComparatorCalibration()
    read = np.asarray(read_xy_mm, dtype=np.float64)
    checked = CheckedCalibration(
        pairs=pairs,
        mark_names=tuple(m for p in pairs for m in PAIR_MARKS[p]),
        read_xy_mm=read,
        positions_deg=positions_deg,
        labels=tuple(f"set {k + 1}" for k in range(len(positions_deg))),
        principal_point_mm=(0.0, 0.0),
        principal_point_u_mm=principal_point_u_mm,
        coordinate_u_mm=coordinate_u_mm,
        coordinate_u_note="stated",
        scale_error_ppm=calibration.scale_error_ppm,
        scale_error_u_ppm=calibration.scale_error_u_ppm,
        squareness_rad=arcsec_to_rad(calibration.squareness_arcsec),
        squareness_u_rad=arcsec_to_rad(calibration.squareness_u_arcsec),
        comparator_stated=comparator is not None,
        limits=FiducialLimits(),
        rule=DecisionRule.SIMPLE,
    )
    u_m, u_d = checked.scale_error_u_ppm, checked.squareness_u_rad
    measured = measure(checked)
    out: dict[str, dict[Pair, Array]] = {
        k: {} for k in ("theta", "theta_u", "dist", "dist_u", "centre", "centre_u")
    }
    for pair, figures in measured.pairs.items():
        theta = combine(figures.theta)
        out["theta"][pair] = theta.mean[..., 0]
        out["theta_u"][pair] = COVERAGE_FACTOR * parts(theta, [1.0], u_m, u_d).total
        distances = combine(figures.distances)
        out["dist"][pair] = distances.mean
        out["dist_u"][pair] = expanded_components(distances, u_m, u_d, COVERAGE_FACTOR)
        centre = combine(figures.centre)
        out["centre"][pair] = centre.mean
        out["centre_u"][pair] = expanded_components(centre, u_m, u_d, COVERAGE_FACTOR)
    main = Pair.MIDSIDE if Pair.MIDSIDE in pairs else Pair.CORNER
    centre = combine(measured.pairs[main].centre)
    offset = centre.mean - np.asarray(principal_point_mm, dtype=np.float64)
    radial, along_x, along_y, along_offset = radial_parts(
        centre, offset, u_m, u_d, principal_point_u_mm
    )
    return BatchResult(
        theta_rad=out["theta"],
        theta_expanded_rad=out["theta_u"],
        distances_mm=out["dist"],
        distances_expanded_mm=out["dist_u"],
        centre_mm=out["centre"],
        centre_expanded_mm=out["centre_u"],
        offset_mm=offset,
        offset_expanded_mm=COVERAGE_FACTOR * np.stack([along_x.total, along_y.total], axis=-1),
        radial_mm=radial,
        radial_expanded_mm=COVERAGE_FACTOR * along_offset.total,
    )
