"""The calibration's plain-language warnings: they never change a number."""

from __future__ import annotations

import numpy as np

from app.reductions.fiducial import FiducialWarning
from app.reductions.fiducial_calibration.checks import CheckedCalibration
from app.reductions.fiducial_calibration.combine import Combined
from app.reductions.fiducial_calibration.per_set import Measured
from app.reductions.fiducial_calibration.types import (
    ORIGIN_MOVED_MM,
    OUTLIER_FACTOR,
    CentreDifference,
    CoordinateSetResult,
    Pair,
    PairResult,
)

SQUARENESS_WEIGHT_WARN = 0.1
"""Warn of an unstated squareness when it enters the mean midside ϑ with at least this weight."""


def outlier_warnings(
    sets: tuple[CoordinateSetResult, ...], pairs: dict[Pair, PairResult]
) -> list[FiducialWarning]:
    warnings = []
    for s in sets:
        if not s.flagged:
            continue
        parts = []
        for pair, theta, expanded in (
            (Pair.MIDSIDE, s.midside_theta_arcsec, s.midside_expanded_u_arcsec),
            (Pair.CORNER, s.corner_theta_arcsec, s.corner_expanded_u_arcsec),
        ):
            if theta is None or expanded is None or pair not in pairs:
                continue
            mean = pairs[pair].theta_arcsec
            parts.append(
                f"its {pair.value} ϑ {theta:+.2f}″ lies {abs(theta - mean):.2f}″ from the mean "
                f"{mean:+.2f}″ (its own U {expanded:.2f}″)"
            )
        warnings.append(
            FiducialWarning(
                "set_outlier",
                f"{s.label[:1].upper()}{s.label[1:]} (position {s.position_deg}°): "
                + "; ".join(parts)
                + f", more than {OUTLIER_FACTOR:g} times its own U. It is kept in the mean "
                "and its scatter in the uncertainty, but look for a misread or misnamed "
                "mark, or a plate that moved, and measure that position again.",
            )
        )
    return warnings


def centre_difference_warning(difference: CentreDifference | None) -> list[FiducialWarning]:
    if difference is None or not difference.significant:
        return []
    dx, dy = difference.difference_um
    return [
        FiducialWarning(
            "centres_differ",
            f"The midside lines meet {difference.length_um:.1f} µm from where the corner lines "
            f"meet ({dx:+.1f}, {dy:+.1f} µm), more than the difference's expanded uncertainty "
            f"({difference.expanded_u_um:.1f} µm): the marks were not set symmetrically.",
        )
    ]


def origin_warning(checked: CheckedCalibration, measured: Measured) -> list[FiducialWarning]:
    """The marks' centroid, turned back, must stay put if every set has the same origin."""
    if len(checked.labels) < 2:
        return []
    n = len(checked.labels)
    centroids = measured.marks.values.reshape(n, -1, 2).mean(axis=1)
    spread = np.hypot(*(centroids - centroids.mean(axis=0)).T)
    limit = max(ORIGIN_MOVED_MM, 5.0 * checked.coordinate_u_mm)
    worst = int(np.argmax(spread))
    if float(spread[worst]) <= limit:
        return []
    return [
        FiducialWarning(
            "origin_moved",
            f"Turned back into the plate's frame, the marks of {checked.labels[worst]} are "
            f"centred {1000.0 * float(spread[worst]):.1f} µm from those of the other sets, "
            f"more than {1000.0 * limit:.1f} µm: the coordinates of every set must be referred "
            "to the same point of the plate (zero the comparator on the principal point in "
            "each position). The centres cannot be compared until they are.",
        )
    ]


def squareness_warning(
    checked: CheckedCalibration, midside_theta: Combined | None
) -> list[FiducialWarning]:
    if midside_theta is None or checked.squareness_u_rad > 0 or checked.squareness_rad != 0:
        return []
    weight = abs(float(midside_theta.per_squareness_rad[0]))
    if weight < SQUARENESS_WEIGHT_WARN:
        return []
    return [
        FiducialWarning(
            "comparator_squareness_unstated",
            "No squareness of the comparator is stated, and the plate positions do not "
            f"cancel it (it enters the midside ϑ with weight {weight:.2f}): ϑ carries the "
            "comparator's own squareness error, neither corrected nor budgeted. State the "
            "comparator's calibration, or measure the plate also turned by 90°.",
        )
    ]
