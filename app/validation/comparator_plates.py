"""The forward model of a calibration plate with eight fiducial marks on a comparator.

It builds the plate from a known truth — ϑ of each pair of lines, where each pair's lines
meet, the distances between opposite marks, how the marks sit along their lines — turns
it on the comparator's stage as a technician does (0°, 90°, 180°, 270°, each a little
off), and reads it with a comparator whose scales and axes are off by a known scale error
and squareness, adding normal noise to each coordinate. The reductions must recover the
truth. The model shares no code with :mod:`app.reductions.fiducial_calibration`: the
comparator is modelled from its axes (``x' = (1 + m)(x + y·tan δ)``, ``y' = (1 + m)·y/cos δ``),
not by inverting the reduction's correction.

Frames: the truth is stated in the plate's own frame, N towards +x, W towards +y; the
coordinates of every position are referred to the plate's origin, as the method asks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.reductions.fiducial_calibration import ComparatorCalibration, CoordinateSet

Array = NDArray[np.float64]
MARK_ORDER = ("N", "W", "S", "E", "NW", "SW", "SE", "NE")
MIDSIDE = MARK_ORDER[:4]
CORNERS = MARK_ORDER[4:]
PPM = 1.0e-6


def _unit(angle_rad: Array) -> Array:
    return np.stack([np.cos(angle_rad), np.sin(angle_rad)], axis=-1)


def _cross_marks(
    theta_rad: Array, centre_mm: Array, first_line_rad: float, lengths_mm: Array, fractions: Array
) -> Array:
    """Four marks: lines through ``centre_mm`` at ``first_line + ϑ/2`` and ``+ 90° − ϑ/2``.

    The first quadrant between them is ``90° − ϑ``; mark 0 lies ``fractions[..., 0]`` of
    the first line's length from the centre, mark 2 the rest; marks 1 and 3 likewise.
    """
    u = _unit(first_line_rad + theta_rad / 2.0)
    v = _unit(first_line_rad + np.pi / 2.0 - theta_rad / 2.0)
    s_u, s_v = lengths_mm[..., 0, None], lengths_mm[..., 1, None]
    f_u, f_v = fractions[..., 0, None], fractions[..., 1, None]
    c = centre_mm
    return np.stack(
        [c + f_u * s_u * u, c + f_v * s_v * v, c - (1 - f_u) * s_u * u, c - (1 - f_v) * s_v * v],
        axis=-2,
    )


@dataclass(frozen=True)
class Plates:
    """Plates made from a known truth, over a leading axis of plates.

    ``*_theta_rad[p]``; ``*_centre_mm[p, 2]`` in the plate's frame; ``distances_mm[p, 4]``
    as N-S, W-E, NW-SE, SW-NE; ``marks_mm[p, 8, 2]`` in :data:`MARK_ORDER`.
    """

    midside_theta_rad: Array
    corner_theta_rad: Array
    midside_centre_mm: Array
    corner_centre_mm: Array
    distances_mm: Array
    marks_mm: Array


def make_plates(
    midside_theta_rad: ArrayLike,
    corner_theta_rad: ArrayLike,
    midside_centre_mm: ArrayLike,
    corner_centre_mm: ArrayLike,
    distances_mm: ArrayLike,
    fractions: ArrayLike,
) -> Plates:
    """Plates with the given truth; ``fractions[p, 4]`` place N, W, NW, SW along their lines."""
    theta_m = np.asarray(midside_theta_rad, dtype=np.float64)
    theta_c = np.asarray(corner_theta_rad, dtype=np.float64)
    centre_m = np.asarray(midside_centre_mm, dtype=np.float64)
    centre_c = np.asarray(corner_centre_mm, dtype=np.float64)
    lengths = np.asarray(distances_mm, dtype=np.float64)
    f = np.asarray(fractions, dtype=np.float64)
    midside = _cross_marks(theta_m, centre_m, 0.0, lengths[..., :2], f[..., :2])
    corners = _cross_marks(theta_c, centre_c, np.pi / 4.0, lengths[..., 2:], f[..., 2:])
    return Plates(
        theta_m, theta_c, centre_m, centre_c, lengths, np.concatenate([midside, corners], axis=-2)
    )


def random_plates(rng: np.random.Generator, count: int) -> Plates:
    """``count`` plates: |ϑ| ≤ 1′ each pair, centres within 20 µm of the origin, midside
    lines 224 ± 0.1 mm, corner lines 300 ± 0.1 mm, marks up to 2 mm off the middle."""
    return make_plates(
        rng.uniform(-60.0, 60.0, count) * np.pi / 648000.0,
        rng.uniform(-60.0, 60.0, count) * np.pi / 648000.0,
        rng.uniform(-0.02, 0.02, (count, 2)),
        rng.uniform(-0.02, 0.02, (count, 2)),
        np.concatenate(
            [rng.uniform(223.9, 224.1, (count, 2)), rng.uniform(299.9, 300.1, (count, 2))], axis=-1
        ),
        rng.uniform(0.49, 0.51, (count, 4)),
    )


def comparator_readings(
    plate_mm: ArrayLike,
    turn_rad: ArrayLike,
    scale_error_ppm: ArrayLike = 0.0,
    squareness_rad: ArrayLike = 0.0,
) -> Array:
    """What the comparator reads of the plate's points ``[..., marks, 2]`` (mm).

    The plate is turned counterclockwise by ``turn_rad`` about its origin; the comparator's
    y axis stands at 90° + δ from its x axis and both scales read ``1 + m`` times true.
    """
    points = np.asarray(plate_mm, dtype=np.float64)
    turn = np.asarray(turn_rad, dtype=np.float64)[..., None]
    c, s = np.cos(turn), np.sin(turn)
    x = c * points[..., 0] - s * points[..., 1]
    y = s * points[..., 0] + c * points[..., 1]
    scale = 1.0 + np.asarray(scale_error_ppm, dtype=np.float64)[..., None] * PPM
    delta = np.asarray(squareness_rad, dtype=np.float64)[..., None]
    return np.stack([scale * (x + y * np.tan(delta)), scale * y / np.cos(delta)], axis=-1)


def coordinate_sets(
    readings_mm: Array, positions_deg: tuple[int, ...], marks: tuple[str, ...] = MARK_ORDER
) -> tuple[CoordinateSet, ...]:
    """One :class:`CoordinateSet` per row of ``readings_mm[set, 8, 2]``, of the named marks."""
    index = [MARK_ORDER.index(m) for m in marks]
    return tuple(
        CoordinateSet(
            {
                m: (float(readings_mm[k, j, 0]), float(readings_mm[k, j, 1]))
                for m, j in zip(marks, index, strict=True)
            },
            position_deg=position,
            label=f"position {position}°",
        )
        for k, position in enumerate(positions_deg)
    )


def comparator(
    scale_error_ppm: float, squareness_arcsec: float, *, u_ppm: float = 0.0, u_arcsec: float = 0.0
) -> ComparatorCalibration:
    """The calibration the lab states for the simulated comparator."""
    return ComparatorCalibration(scale_error_ppm, u_ppm, squareness_arcsec, u_arcsec)
