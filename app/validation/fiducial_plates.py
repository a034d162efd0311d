"""The forward model of the plates on the microscope stage, for the 90° condition.

It builds what the technician has on the microscope stage — a negative fiducial cross
with a known ϑ and unequal diagonals, its contact positive (the mirror image, turned over,
so that the images coincide), turned by a quarter or half turn plus an offset about a
point off the cross and shifted — and reads q1..q4 as the method prescribes: at negative
N, W, S, E the coordinate difference to the covering positive image along the
counterclockwise stage direction (+y, −x, −y, +x). The reductions must recover the ϑ it
was built with. The model shares no code with :mod:`app.reductions.fiducial`; the test
suite checks it against a second, scalar implementation.

Stage frame: unless ``frame_rad`` says otherwise, the stage's x axis bisects the
fiducial cross (N–S at +ϑ/2, W–E at 90° − ϑ/2), the setting the method asks for.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

QUARTER_TURNS = {"N": 0, "E": 1, "S": 2, "W": -1}
"""Quarter turns (counterclockwise) of the positive that put the named mark over negative N."""


def _rotation(angle_rad: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(angle_rad, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def _apply(matrix: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    result: NDArray[np.float64] = np.einsum("...ij,...kj->...ki", matrix, points)
    return result


def negative_marks(
    theta_rad: ArrayLike,
    s_ac_mm: ArrayLike,
    s_bd_mm: ArrayLike,
    *,
    n_fraction: ArrayLike = 0.5,
    w_fraction: ArrayLike = 0.5,
    origin_mm: ArrayLike = (0.0, 0.0),
    frame_rad: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    """The negative's marks N, W, S, E as (x, y) in mm, shape ``[..., 4, 2]``.

    N–S points at ``+ϑ/2 + frame`` from the stage x axis, W–E at ``90° − ϑ/2 + frame``, so
    the first quadrant N–O–W is ``90° − ϑ`` exactly. N lies ``n_fraction·s_ac`` from the
    intersection O (S the rest), W ``w_fraction·s_bd`` (E the rest); O is at ``origin_mm``.
    """
    theta = np.asarray(theta_rad, dtype=np.float64)
    frame = np.asarray(frame_rad, dtype=np.float64)
    s_ac, s_bd = np.asarray(s_ac_mm, dtype=np.float64), np.asarray(s_bd_mm, dtype=np.float64)
    f_n, f_w = np.asarray(n_fraction, dtype=np.float64), np.asarray(w_fraction, dtype=np.float64)
    ns = frame + theta / 2.0
    we = frame + np.pi / 2.0 - theta / 2.0
    u = np.stack([np.cos(ns), np.sin(ns)], axis=-1)
    v = np.stack([np.cos(we), np.sin(we)], axis=-1)
    marks = np.stack(
        [
            u * (f_n * s_ac)[..., None],
            v * (f_w * s_bd)[..., None],
            -u * ((1.0 - f_n) * s_ac)[..., None],
            -v * ((1.0 - f_w) * s_bd)[..., None],
        ],
        axis=-2,
    )
    result: NDArray[np.float64] = marks + np.asarray(origin_mm, dtype=np.float64)[..., None, :]
    return result


def read_counterclockwise(
    negative_xy_mm: NDArray[np.float64], covering_xy_mm: NDArray[np.float64]
) -> NDArray[np.float64]:
    """q1..q4 per the method's table: ``+Δy`` at N, ``−Δx`` at W, ``−Δy`` at S, ``+Δx`` at E.

    ``covering_xy_mm[..., i, :]`` is the image lying over negative mark i.
    """
    delta = covering_xy_mm - negative_xy_mm
    q: NDArray[np.float64] = np.stack(
        [delta[..., 0, 1], -delta[..., 1, 0], -delta[..., 2, 1], delta[..., 3, 0]], axis=-1
    )
    return q


def superposition_readings(
    negative_xy_mm: NDArray[np.float64],
    quarter_turns: ArrayLike,
    offset_rad: ArrayLike,
    centre_mm: ArrayLike,
    shift_mm: ArrayLike,
) -> NDArray[np.float64]:
    """Readings q1..q4 (mm) of a negative and its contact positive laid over it.

    The print is the mirror image of the negative in the plate's own coordinates
    (x → −x); laid emulsion to emulsion it is turned over about the same axis, so its
    images first coincide with the negative's. It is then turned counterclockwise by
    ``quarter_turns·90° + offset`` about ``centre_mm`` and shifted by ``shift_mm``.
    """
    marks = np.asarray(negative_xy_mm, dtype=np.float64)
    mirror = np.array([[-1.0, 0.0], [0.0, 1.0]])
    printed = marks @ mirror.T
    laid = printed @ mirror.T
    turns = np.asarray(quarter_turns, dtype=np.int64)
    angle = turns * (np.pi / 2.0) + np.asarray(offset_rad, dtype=np.float64)
    centre = np.asarray(centre_mm, dtype=np.float64)[..., None, :]
    moved = (
        _apply(_rotation(angle), laid - centre)
        + centre
        + np.asarray(shift_mm, dtype=np.float64)[..., None, :]
    )
    # The positive mark j lands over negative mark j + turns (counterclockwise order).
    index = (np.arange(4) - turns[..., None]) % 4
    covering = np.take_along_axis(moved, index[..., None], axis=-2)
    return read_counterclockwise(marks, covering)


def master_readings(
    negative_xy_mm: NDArray[np.float64],
    master_deviation_rad: ArrayLike,
    master_rotation_rad: ArrayLike,
    centre_mm: ArrayLike,
) -> NDArray[np.float64]:
    """Readings q1..q4 (mm) against a master of two straight lines crossing at ``centre_mm``.

    The line over N and S points at ``rotation + ϑ_m/2``, the one over W and E at
    ``90° + rotation − ϑ_m/2``: the master's quadrant over N–O–W is ``90° − ϑ_m``. Each
    reading runs from the negative mark along the counterclockwise stage direction to
    the line (Washer & Case's radial lines, read at the marks).
    """
    marks = np.asarray(negative_xy_mm, dtype=np.float64)
    deviation = np.asarray(master_deviation_rad, dtype=np.float64)
    rotation = np.asarray(master_rotation_rad, dtype=np.float64)
    centre = np.asarray(centre_mm, dtype=np.float64)
    along_ns = np.tan(rotation + deviation / 2.0)
    along_we = np.tan(rotation - deviation / 2.0)
    covering = marks.copy()
    for i in (0, 2):
        covering[..., i, 1] = centre[..., 1] + (marks[..., i, 0] - centre[..., 0]) * along_ns
    for i in (1, 3):
        covering[..., i, 0] = centre[..., 0] - (marks[..., i, 1] - centre[..., 1]) * along_we
    return read_counterclockwise(marks, covering)
