"""Each coordinate set reduced alone, and turned back into the plate's own frame.

What "turned through 90°" means here. The plate's own frame is the frame of its
coordinates in position 0°: N towards +x, W towards +y, the frame the principal point is
given in. Turned counterclockwise by α on the comparator, about the point of the plate to
which every set's coordinates are referred (normally the principal point, on which the
comparator is zeroed in each position), the plate's point P reads ``R(α)·P``. Angles
between lines and distances between marks do not change, so ϑ and the distances of a
turned set need no turning back; a *point* does. The centre X found in position α is
``R(α)·X_plate``: a centre 6 µm towards N reads 6 µm towards −y at 90° and towards −x at
180°, so averaging the sets' centres as read would cancel the very offset they measure.
Each centre, and each mark, is therefore turned back by ``R(−γ)`` before averaging.

γ is the turn as measured, not the nominal α: a plate turned by hand lies 90° ± a few
tenths of a degree, which would move a point 100 mm out by 0.5 mm, so ``γ = α + η − η₀``
with η the set's deviation from its nominal position (from the directions of its
lines, :func:`geometry.turn_rad`) and η₀ the mean deviation of the sets in position 0°
(of all sets, when none is in 0°), which defines the plate's frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.reductions.angles import deg_to_rad
from app.reductions.fiducial_calibration import comparator, geometry
from app.reductions.fiducial_calibration.checks import CheckedCalibration
from app.reductions.fiducial_calibration.combine import PerSet, from_jacobian
from app.reductions.fiducial_calibration.types import PAIR_DIRECTION_RAD, Pair

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PairPerSet:
    """A pair's figures per set: ϑ (rad, d = 1), distances (mm, d = 2), centre (mm, plate)."""

    theta: PerSet
    distances: PerSet
    centre: PerSet


@dataclass(frozen=True)
class Measured:
    """Every set reduced alone. ``marks`` holds all marks' (x, y) in the plate's frame,
    flattened to ``[n, 2·marks]`` in ``CheckedCalibration.mark_names`` order.

    ``turn_rad``: how each set lay turned on the comparator (from its marks); ``back_rad``:
    γ, the turn undone to bring it into the plate's own frame.
    """

    pairs: Mapping[Pair, PairPerSet]
    marks: PerSet
    turn_rad: Array
    back_rad: Array


def _pair(
    checked: CheckedCalibration,
    xy: Array,
    correction: Array,
    d_scale: Array,
    d_squareness: Array,
    back: Array,
) -> PairPerSet:
    u = checked.coordinate_u_mm

    def per_set(values: Array, jacobian: Array) -> PerSet:
        return from_jacobian(values, jacobian, correction, u, d_scale, d_squareness)

    theta = per_set(
        geometry.pair_theta_rad(xy)[..., None], geometry.theta_jacobian(xy)[..., None, :, :]
    )
    distances = per_set(geometry.distances_mm(xy), geometry.distances_jacobian(xy))
    centre = per_set(geometry.intersection_mm(xy), geometry.intersection_jacobian(xy))
    return PairPerSet(theta, distances, centre.turned(back))


def _wrapped(angle_rad: Array) -> Array:
    """The angle in [−π, π)."""
    result: Array = np.remainder(angle_rad + math.pi, 2.0 * math.pi) - math.pi
    return result


def measured_turns(checked: CheckedCalibration, corrected_xy: Array) -> tuple[Array, Array]:
    """Each set's turn on the comparator, and γ, the turn that brings it back (radians)."""
    turns = [
        geometry.turn_rad(corrected_xy[..., checked.pair_slice(p), :], PAIR_DIRECTION_RAD[p])
        for p in checked.pairs
    ]
    turn = turns[0] if len(turns) == 1 else turns[0] + _wrapped(turns[1] - turns[0]) / 2.0
    nominal = deg_to_rad(np.array(checked.positions_deg, dtype=np.float64))
    deviation = _wrapped(turn - nominal)
    in_zero = nominal == 0.0
    reference = deviation[..., in_zero] if in_zero.any() else deviation
    return turn, nominal + deviation - reference.mean(axis=-1, keepdims=True)


def measure(checked: CheckedCalibration) -> Measured:
    """Correct each set for the comparator, reduce each pair, turn points back.

    ``checked.read_xy_mm`` may carry leading axes before the set axis: many sessions of
    the same positions and marks at once, as the forward simulations reduce them.
    """
    m, delta = checked.scale_error_ppm, checked.squareness_rad
    read = checked.read_xy_mm
    correction = comparator.correction_matrix(m, delta)
    corrected = comparator.correct_coordinates(read, m, delta)
    d_scale, d_squareness = comparator.correction_derivatives(read, m, delta)
    turn, back = measured_turns(checked, corrected)
    rotation_back = geometry.rotation_matrix(-back)
    pairs = {}
    for pair in checked.pairs:
        sl = checked.pair_slice(pair)
        pairs[pair] = _pair(
            checked,
            corrected[..., sl, :],
            correction,
            d_scale[..., sl, :],
            d_squareness[..., sl, :],
            rotation_back,
        )
    marks = _marks(checked, corrected, correction, d_scale, d_squareness, rotation_back)
    return Measured(pairs=pairs, marks=marks, turn_rad=turn, back_rad=back)


def _marks(
    checked: CheckedCalibration,
    corrected: Array,
    correction: Array,
    d_scale: Array,
    d_squareness: Array,
    rotation_back: Array,
) -> PerSet:
    """Every mark turned back: ``R(−γ)·P``, each coordinate's u through ``R(−γ)·∂P/∂R``."""
    *lead, count, _ = corrected.shape
    flat = (*lead, 2 * count)
    by_reading = rotation_back @ correction
    block = checked.coordinate_u_mm**2 * by_reading @ np.swapaxes(by_reading, -1, -2)
    # Marks are independent: the covariance is block-diagonal, one 2 × 2 block per mark.
    cov = np.einsum("jk,...ab->...jakb", np.eye(count), block).reshape(*flat, 2 * count)

    def turned(points: Array) -> Array:
        result: Array = np.einsum("...ab,...jb->...ja", rotation_back, points).reshape(flat)
        return result

    return PerSet(turned(corrected), cov, turned(d_scale), turned(d_squareness))
