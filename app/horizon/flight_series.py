"""A result set along the flight, as arrays, and its summary: what the plot draws and the
report states, from one read (app.horizon.queries.series) so the two cannot disagree.
The times of a flight's file as seconds along it, and how far apart the cameras' own
verticals are over the flight. No database, no web framework.
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

# A vertical photograph's tilt is commonly specified not to exceed 3° (aerial survey
# contracts, e.g. ASPRS guidelines for vertical photography); a report or plot may state
# its own.
DEFAULT_TILT_TOLERANCE_DEG = 3.0
# The coverage factor of every expanded uncertainty the lab states (about 95 %).
COVERAGE_K = 2.0


@dataclass(frozen=True)
class FlightSeries:
    """Per exposure in flight order; NaN where the set has no figure."""

    sequence: NDArray[np.int64]
    frames: list[str]
    tilt_deg: FloatArray
    roll_deg: FloatArray
    pitch_deg: FloatArray
    disagreement_deg: FloatArray
    roll_u_arcsec: FloatArray
    pitch_u_arcsec: FloatArray
    warned: NDArray[np.bool_]
    # Seconds from the first exposure, when the flight's file gave times; else None and
    # the plot runs along the frames.
    time_s: FloatArray | None = None
    per_camera: dict[str, tuple[FloatArray, FloatArray]] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.frames)


def _seconds(text: str) -> float | None:
    """One time as a file writes it: seconds (``125.4``), a time of day (``12:34:56.7``,
    ``12:34``) or an ISO 8601 date and time; None when it is none of these."""
    text = text.strip()
    try:
        return float(text.replace(",", "."))
    except ValueError:
        pass
    parts = text.split(":")
    if 2 <= len(parts) <= 3:
        try:
            numbers = [float(p.replace(",", ".")) for p in parts]
        except ValueError:
            pass  # perhaps a date and time, which has colons too
        else:
            return sum(n * 60.0 ** (len(numbers) - 1 - k) for k, n in enumerate(numbers))
    try:
        moment = dt.datetime.fromisoformat(text)
    except ValueError:
        return None
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=dt.UTC)
    return moment.timestamp()


DAY_S = 86_400.0


def seconds_along(times: Sequence[object]) -> FloatArray | None:
    """Seconds from the first exposure, from the file's time column; None (the plot then
    runs along the frames) unless every exposure's time reads as a time. A time of day that
    drops by more than half a day has passed midnight."""
    values: list[float] = []
    for raw in times:
        value = _seconds(str(raw)) if raw not in (None, "") else None
        if value is None:
            return None
        values.append(value)
    if not values:
        return None
    seconds = np.asarray(values, dtype=np.float64)
    wraps = np.cumsum(np.concatenate(([0.0], np.diff(seconds) < -DAY_S / 2)))
    seconds = seconds + wraps * DAY_S
    along: FloatArray = seconds - seconds[0]
    return along


@dataclass(frozen=True)
class CameraDisagreement:
    """How far apart the cameras' own verticals are over the flight."""

    exposures: int
    median_deg: float | None
    p95_deg: float | None
    max_deg: float | None


def disagreement(values: list[float | None]) -> CameraDisagreement:
    known = sorted(v for v in values if v is not None and math.isfinite(v))
    if not known:
        return CameraDisagreement(0, None, None, None)

    def quantile(q: float) -> float:
        return known[min(len(known) - 1, int(q * (len(known) - 1) + 0.5))]

    return CameraDisagreement(len(known), quantile(0.5), quantile(0.95), known[-1])


@dataclass(frozen=True)
class FlightSummary:
    exposures: int
    computed: int
    tolerance_deg: float
    largest_tilt_deg: float | None
    largest_tilt_frame: str | None
    over_tolerance: int
    warned: int
    roll_min_deg: float | None
    roll_max_deg: float | None
    pitch_min_deg: float | None
    pitch_max_deg: float | None
    disagreement: CameraDisagreement
    roll_u_median_arcsec: float | None
    roll_u_max_arcsec: float | None
    pitch_u_median_arcsec: float | None
    pitch_u_max_arcsec: float | None
    k: float = COVERAGE_K

    @property
    def share_over(self) -> float | None:
        """The share of computed exposures whose tilt exceeds the tolerance (0 … 1)."""
        return None if self.computed == 0 else self.over_tolerance / self.computed


def _stat(values: FloatArray, how: str) -> float | None:
    known = values[np.isfinite(values)]
    if known.size == 0:
        return None
    if how == "min":
        return float(np.min(known))
    if how == "max":
        return float(np.max(known))
    return float(np.median(known))


def over_tolerance(series: FlightSeries, tolerance_deg: float) -> NDArray[np.bool_]:
    with np.errstate(invalid="ignore"):
        return np.isfinite(series.tilt_deg) & (series.tilt_deg > tolerance_deg)


def summarise(series: FlightSeries, tolerance_deg: float) -> FlightSummary:
    computed = np.isfinite(series.tilt_deg)
    largest: float | None = None
    frame: str | None = None
    if computed.any():
        k = int(np.nanargmax(np.where(computed, series.tilt_deg, -np.inf)))
        largest, frame = float(series.tilt_deg[k]), series.frames[k]
    return FlightSummary(
        exposures=len(series),
        computed=int(computed.sum()),
        tolerance_deg=tolerance_deg,
        largest_tilt_deg=largest,
        largest_tilt_frame=frame,
        over_tolerance=int(over_tolerance(series, tolerance_deg).sum()),
        warned=int(series.warned.sum()),
        roll_min_deg=_stat(series.roll_deg, "min"),
        roll_max_deg=_stat(series.roll_deg, "max"),
        pitch_min_deg=_stat(series.pitch_deg, "min"),
        pitch_max_deg=_stat(series.pitch_deg, "max"),
        disagreement=disagreement(
            [None if math.isnan(v) else float(v) for v in series.disagreement_deg]
        ),
        roll_u_median_arcsec=_stat(series.roll_u_arcsec, "median"),
        roll_u_max_arcsec=_stat(series.roll_u_arcsec, "max"),
        pitch_u_median_arcsec=_stat(series.pitch_u_arcsec, "median"),
        pitch_u_max_arcsec=_stat(series.pitch_u_arcsec, "max"),
    )
