"""The plain-language warnings of a session: they never change a number.

Each tells the technician what to check; docs/methods/fiducial.md lists them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from app.reductions.angles import rad_to_arcmin, rad_to_arcsec
from app.reductions.fiducial.budget import SetValues
from app.reductions.fiducial.checks import CheckedInput, CheckedSets, Distances
from app.reductions.fiducial.types import (
    DIAGONAL_DIFFERENCE_WARN_MM,
    DIAGONAL_EFFECT_WARN_ARCSEC,
    DOT_DIAMETER_MISMATCH_MM,
    DOT_DIAMETER_MISMATCH_READING_SIGMAS,
    LARGE_ROTATION_OFFSET_ARCMIN,
    MARKS,
    SET_SCATTER_WARN_RATIO,
    FiducialWarning,
    Method,
    SetResult,
)


def set_warnings(
    checked: CheckedInput,
    sets: CheckedSets,
    distances: Distances,
    results: Sequence[SetResult],
) -> list[FiducialWarning]:
    warnings: list[FiducialWarning] = []
    turned = "positive plate" if checked.method is Method.SUPERPOSITION else "master"
    for i, result in enumerate(results):
        name = result.label[:1].upper() + result.label[1:]
        negative = [MARKS[j] for j in range(4) if sets.q_mm[i, j] < 0]
        if negative:
            if len(negative) == 1:
                what = f"the reading at {negative[0]} is negative: there the image was"
            else:
                marks = ", ".join(negative[:-1]) + " and " + negative[-1]
                what = f"the readings at {marks} are negative: there the images were"
            warnings.append(
                FiducialWarning(
                    "negative_reading",
                    f"{name}: {what} found on the clockwise side of the negative mark. The "
                    f"reduction uses the sign, but this usually means the {turned} was not "
                    "turned far enough counterclockwise (or was shifted past the mark); "
                    "check the setting, and that the sign was entered as intended.",
                )
            )
        epsilon = result.rotation_offset_rad
        if epsilon is not None and abs(rad_to_arcmin(epsilon)) > LARGE_ROTATION_OFFSET_ARCMIN:
            if distances.has_diagonals:
                consequence = "the correction for the diagonals then carries more weight"
            else:
                bias = rad_to_arcsec(
                    abs(epsilon) * DIAGONAL_DIFFERENCE_WARN_MM / (2.0 * distances.s_mm)
                )
                consequence = (
                    "without the diagonals s_ac and s_bd it cannot be corrected, and a "
                    f"{DIAGONAL_DIFFERENCE_WARN_MM:g} mm difference between them would bias "
                    f"ϑ by {bias:.1f}″ at this offset"
                )
            warnings.append(
                FiducialWarning(
                    "large_rotation_offset",
                    f"{name}: the positive plate is turned {rad_to_arcmin(epsilon):+.1f}′ "
                    "beyond the exact quarter or half turn (the rotation offset ε), more than "
                    f"{LARGE_ROTATION_OFFSET_ARCMIN:g}′; {consequence}. Set the plates closer "
                    "to registration and read again.",
                )
            )
        warnings.extend(_dot_warning(sets, i, name))
        if result.is_control and abs(result.theta_arcsec) > result.expanded_uncertainty_arcsec:
            warnings.append(
                FiducialWarning(
                    "control_set_nonzero",
                    f"{name} is a control set and should give zero, but gives "
                    f"{result.theta_arcsec:+.1f}″, more than its own expanded uncertainty "
                    f"({result.expanded_uncertainty_arcsec:.1f}″). Check the readings, the "
                    "stated reading uncertainty and the microscope before trusting the result.",
                )
            )
    return warnings


def _dot_warning(sets: CheckedSets, i: int, name: str) -> list[FiducialWarning]:
    """Dots of one plate share one size, so far − near must agree across the four marks.

    Threshold on the range of a set's diameters: the larger of 0.005 mm (a single edge
    misread by that much moves the reading by 0.0025 mm, ϑ by about 1″ at s = 226 mm)
    and 5·√2·u, five standard deviations of a difference of two readings.
    """
    present = [(MARKS[j], d) for j, d in enumerate(sets.diameters_mm[i]) if d is not None]
    if len(present) < 2:
        return []
    values = np.array([d for _, d in present])
    limit = max(
        DOT_DIAMETER_MISMATCH_MM,
        DOT_DIAMETER_MISMATCH_READING_SIGMAS * math.sqrt(2.0) * float(sets.per_reading_u_mm[i]),
    )
    spread = float(values.max() - values.min())
    if spread <= limit:
        return []
    odd = present[int(np.argmax(np.abs(values - np.median(values))))][0]
    listed = ", ".join(f"{d:.3f} mm at {mark}" for mark, d in present)
    return [
        FiducialWarning(
            "dot_diameter_mismatch",
            f"{name}: the dot measures {listed} across (far − near); they differ by "
            f"{spread:.3f} mm, more than {limit:.3f} mm. The dots are all one size, so a "
            f"near or far reading is probably misread, most likely at {odd}: read it again.",
            set_index=i,
            mark=odd,
        )
    ]


def session_warnings(
    checked: CheckedInput,
    sets: CheckedSets,
    distances: Distances,
    values: SetValues,
) -> list[FiducialWarning]:
    warnings: list[FiducialWarning] = []
    measuring = ~sets.control
    if checked.method is Method.SUPERPOSITION and not bool(sets.control.any()):
        warnings.append(
            FiducialWarning(
                "no_control_set",
                "This session has no control set. Add one (positive N or S over negative N, "
                "turned slightly counterclockwise, read the same way): it should give zero "
                "and is the check on the readings that goes on the certificate.",
            )
        )
    difference = distances.difference_mm
    if checked.method is Method.RIGHT_ANGLE_MASTER and difference is not None:
        q_sum = sets.q_mm[measuring].sum(axis=-1)
        effect = rad_to_arcsec(float(np.abs(difference * q_sum / (2.0 * distances.s_mm**2)).max()))
        if abs(difference) > DIAGONAL_DIFFERENCE_WARN_MM or effect > DIAGONAL_EFFECT_WARN_ARCSEC:
            warnings.append(
                FiducialWarning(
                    "unequal_diagonals_uncorrected",
                    f"The diagonals differ by {abs(difference):.3f} mm (N–S "
                    f"{distances.s_ac_mm:.3f}, W–E {distances.s_bd_mm:.3f} mm). Against a "
                    "right-angle master this cannot be corrected: with a master of radial "
                    "lines it shifts ϑ by up to "
                    f"{effect:.1f}″ at the offset of these readings. Turn the master closer "
                    "to registration with the marks, or use the superposition or comparator "
                    "method.",
                )
            )
    n = int(measuring.sum())
    if n >= 2:
        per_set_u = math.sqrt(float((values.u_reading[measuring] ** 2).mean()))
        spread = float(np.std(values.theta[measuring], ddof=1))
        if spread > SET_SCATTER_WARN_RATIO * per_set_u:
            warnings.append(
                FiducialWarning(
                    "set_scatter_large",
                    f"The measuring sets scatter by {rad_to_arcsec(spread):.1f}″ (standard "
                    f"deviation), more than {SET_SCATTER_WARN_RATIO:g} times the "
                    f"{rad_to_arcsec(per_set_u):.1f}″ the reading uncertainty explains. "
                    "The scatter is used in the uncertainty, but look for a misread set or "
                    "plates that moved.",
                )
            )
    return warnings
