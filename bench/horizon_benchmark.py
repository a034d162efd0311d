"""The horizon batch in-process: a million exposures with two horizon cameras, against
the same reduction called one exposure at a time (sampled), with its working memory."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
from numpy.typing import NDArray

from app.reductions.horizon import ExposureBatch, HorizonCamera, mount_matrix, reduce_batch
from bench.harness import Row

CAMERAS = (
    HorizonCamera("forward", 100.0, 90.3, 0.5, -0.4),
    HorizonCamera("aft", 100.0, 270.2, -0.3, 0.6),
)
FOCAL_MM = 100.0


def _horizon_y(
    up_h: NDArray[np.float64], x_mm: float, sin_dip: NDArray[np.float64]
) -> NDArray[np.float64]:
    """y on the film where the dip cone u·d = −sin D crosses the column x (forward model)."""
    a = up_h[:, 0] * x_mm + up_h[:, 2] * FOCAL_MM
    b = up_h[:, 1]
    r2 = x_mm**2 + FOCAL_MM**2
    qa = b**2 - sin_dip**2
    qb = 2 * a * b
    qc = a**2 - sin_dip**2 * r2
    root = np.sqrt(qb**2 - 4 * qa * qc)
    y1 = (-qb + root) / (2 * qa)
    y2 = (-qb - root) / (2 * qa)
    # The horizon is the root on the cone's lower sheet (a + b·y < 0), nearest the axis.
    y1_ok = a + b * y1 <= 0
    return np.where(y1_ok & (~(a + b * y2 <= 0) | (np.abs(y1) < np.abs(y2))), y1, y2)


def make_flight(n: int, seed: int = 7) -> ExposureBatch:
    rng = np.random.default_rng(seed)
    pitch = np.radians(rng.uniform(-3, 3, n))
    roll = np.radians(rng.uniform(-3, 3, n))
    vertical = np.stack(
        [np.sin(pitch), np.cos(pitch) * np.sin(roll), np.cos(pitch) * np.cos(roll)], axis=1
    )
    altitude_m = rng.uniform(2000, 5000, n)
    dip = np.radians(58.82 * np.sqrt(altitude_m / 0.3048) / 3600)
    points = {}
    for camera in CAMERAS:
        up_h = (
            vertical
            @ np.asarray(mount_matrix(camera.azimuth_deg, camera.elevation_deg, camera.roll_deg)).T
        )
        xs = (-25.0, 25.0)
        ys = [_horizon_y(up_h, x, np.sin(dip)) for x in xs]
        points[camera.label] = np.stack(
            [np.stack([np.full(n, x), y], axis=1) for x, y in zip(xs, ys, strict=True)], axis=1
        )
    return ExposureBatch(
        ids=tuple(str(i) for i in range(n)),
        altitude_m=altitude_m,
        heading_deg=np.full(n, np.nan),
        asp_kappa_deg=np.full(n, np.nan),
        points_mm=points,
    )


def _subset(batch: ExposureBatch, i: int) -> ExposureBatch:
    return ExposureBatch(
        ids=batch.ids[i : i + 1],
        altitude_m=batch.altitude_m[i : i + 1],
        heading_deg=batch.heading_deg[i : i + 1],
        asp_kappa_deg=batch.asp_kappa_deg[i : i + 1],
        points_mm={k: v[i : i + 1] for k, v in batch.points_mm.items()},
    )


def horizon_batch(n: int = 1_000_000, sample: int = 1000) -> list[Row]:
    flight = make_flight(n)
    reduce_batch(CAMERAS, _subset(flight, 0))
    started = time.perf_counter()
    reduce_batch(CAMERAS, flight)
    batch_s = time.perf_counter() - started

    singles = [_subset(flight, i) for i in range(sample)]
    started = time.perf_counter()
    for single in singles:
        reduce_batch(CAMERAS, single)
    loop_per_exposure_s = (time.perf_counter() - started) / sample
    speedup = loop_per_exposure_s * n / batch_s

    # Working memory: the peak of what the reduction allocates beyond what it returns
    # (the input is made before tracing starts). Measured at two sizes: the same figure at
    # both is a fixed ceiling (the batch works in chunks), not a cost per exposure.
    sizes = (min(n, 200_000), min(2 * n, 400_000))
    working = [_working_bytes(m) for m in sizes]
    ceiling = working[1] <= 1.1 * working[0]
    per_exposure = working[1] / sizes[1]
    return [
        Row(
            f"horizon batch, {n:,} exposures × 2 cameras, in-process",
            f"{batch_s:.2f} s",
            f"{loop_per_exposure_s * n:.0f} s one at a time (sampled over {sample})",
            speedup,
            "≤ 1 s and ≥ 100× the loop",
            batch_s <= 1.0 and speedup >= 100,
        ),
        Row(
            "horizon batch, working memory beyond input and output",
            f"{working[0] / 2**20:.0f} MiB at {sizes[0]:,}, {working[1] / 2**20:.0f} MiB at "
            f"{sizes[1]:,} ({per_exposure:.0f} bytes an exposure)",
            "output: 357 bytes an exposure",
            per_exposure / 100,
            "≤ 100 bytes an exposure, or a fixed ceiling",
            per_exposure <= 100 or ceiling,
        ),
    ]


def _working_bytes(n: int) -> int:
    flight = make_flight(n, seed=8)
    tracemalloc.start()
    result = reduce_batch(CAMERAS, flight)
    retained, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del result
    return peak - retained
