"""Checks of the horizon reduction's input, every problem of a flight found in one pass and
named by the path of its field in the REST request body."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from app.reductions.horizon.errors import HorizonInputError
from app.reductions.horizon.types import (
    BoolArray,
    ExposureBatch,
    FilmOrientation,
    FloatArray,
    HorizonCamera,
)


def check_cameras(cameras: Sequence[HorizonCamera]) -> list[tuple[str, str]]:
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


def check_batch(cameras: Sequence[HorizonCamera], batch: ExposureBatch) -> list[tuple[str, str]]:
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


def check_settings(
    film_orientation: FilmOrientation | str, **positive: float
) -> tuple[FilmOrientation, list[tuple[str, str]]]:
    """The film orientation parsed (the paper's ``negative`` if unreadable, with a problem
    listed) and each of ``positive`` checked to be a finite number > 0."""
    problems: list[tuple[str, str]] = []
    try:
        orientation = FilmOrientation(film_orientation)
    except ValueError:
        problems.append(
            ("film_orientation", f"must be 'negative' or 'right_reading', not {film_orientation!r}")
        )
        orientation = FilmOrientation.NEGATIVE
    for name, value in positive.items():
        if not math.isfinite(float(value)) or float(value) <= 0.0:
            problems.append((name, "must be a finite number > 0"))
    return orientation, problems
