"""The comparator's own calibration: the correction of its coordinates, and its derivatives.

Model (see :class:`ComparatorCalibration`): the comparator's x carriage runs along
``e_x = (1, 0)``, its y carriage along ``e_y = (−sin δ, cos δ)``, 90° + δ from it, and both
scales read ``1 + m·10⁻⁶`` times the true length. A point P of the plate is read as
``(x', y')`` with ``(1 + m·10⁻⁶)·P = x'·e_x + y'·e_y``, so the corrected coordinates are

    P = A·R / (1 + m·10⁻⁶),   A = [[1, −sin δ], [0, cos δ]],   R = (x', y')

about the comparator's origin. Uncorrected, a square cross read with N along +x gives
ϑ = +δ; turned by 90° on the stage it gives ϑ = −δ, which is why positions 90° apart
cancel the squareness. Coordinates in mm, m in ppm, δ in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
PPM = 1.0e-6


def correction_matrix(scale_error_ppm: float, squareness_rad: float) -> Array:
    """``∂P/∂R = A/(1 + m·10⁻⁶)``, shape ``[2, 2]``: the correction is linear."""
    a = np.array([[1.0, -np.sin(squareness_rad)], [0.0, np.cos(squareness_rad)]])
    result: Array = a / (1.0 + scale_error_ppm * PPM)
    return result


def correct_coordinates(
    read_xy_mm: ArrayLike, scale_error_ppm: float, squareness_rad: float
) -> Array:
    """The plate's coordinates (mm) from the comparator's, ``[..., 2]``: ``P = A·R/(1 + m)``."""
    read = np.asarray(read_xy_mm, dtype=np.float64)
    result: Array = read @ correction_matrix(scale_error_ppm, squareness_rad).T
    return result


def correction_derivatives(
    read_xy_mm: ArrayLike, scale_error_ppm: float, squareness_rad: float
) -> tuple[Array, Array]:
    """∂P/∂m (mm per ppm) and ∂P/∂δ (mm per radian) of each point, both ``[..., 2]``.

    ``∂P/∂m = −P·10⁻⁶/(1 + m·10⁻⁶)`` and ``∂P/∂δ = (−cos δ, −sin δ)·y'/(1 + m·10⁻⁶)``.
    """
    read = np.asarray(read_xy_mm, dtype=np.float64)
    scale = 1.0 + scale_error_ppm * PPM
    corrected = correct_coordinates(read, scale_error_ppm, squareness_rad)
    d_scale = -corrected * (PPM / scale)
    y_read = read[..., 1]
    d_squareness = (
        np.stack([-np.cos(squareness_rad) * y_read, -np.sin(squareness_rad) * y_read], axis=-1)
        / scale
    )
    return d_scale, d_squareness
