"""The plot for checking a flight: tilt, roll and pitch against time (when the flight's
file gave times) or exposure number, with the tolerance band, warnings marked, each
camera's own roll and pitch on request, a range of frames on request, and the summary
beneath.

One SVG image, for the page and the report alike. Its size is bounded whatever the
flight's: beyond two exposures per pixel column a trace becomes its envelope (the lowest
and highest value of each column, filled), which keeps every spike a reader must see;
warnings are marked once per column. So a 20 000-exposure flight draws no more elements
than a 1400-exposure one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app import svg
from app.horizon.flight_series import FlightSeries, FlightSummary, summarise

FloatArray = NDArray[np.float64]

WIDTH = 760
LEFT, RIGHT = 62, 14
PLOT_W = WIDTH - LEFT - RIGHT
PANEL_H = 120
GAP = 24
TOP = 30
AXIS_H = 34
SUMMARY_H = 58
# Beyond this many exposures per pixel column, a trace is drawn as its envelope.
MAX_PER_COLUMN = 2
COMBINED = "#1f2933"
BAND = "#dcefe0"
LIMIT = "#2f7d46"
WARNING = "#c4320a"
CAMERA_COLOURS = ("#0b5cad", "#b54708", "#6941c6", "#067647", "#c11574", "#475467")
GRID = "#e1e5ea"
INK = "#3c4650"


@dataclass(frozen=True)
class Panel:
    name: str
    values: FloatArray
    band: tuple[float, float]
    cameras: dict[str, FloatArray]


@dataclass(frozen=True)
class Axes:
    """One panel's mapping from data to pixels."""

    top: float
    x_low: float
    x_span: float
    y_low: float
    y_high: float

    def px(self, x: float) -> float:
        return LEFT + (x - self.x_low) / self.x_span * PLOT_W

    def py(self, y: float) -> float:
        return self.top + (self.y_high - y) / (self.y_high - self.y_low) * PANEL_H

    def column(self, x: FloatArray) -> NDArray[np.int64]:
        column = np.floor((x - self.x_low) / self.x_span * (PLOT_W - 1) + 0.5)
        return np.clip(column.astype(np.int64), 0, PLOT_W - 1)


def envelope(axes: Axes, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The lowest and highest finite y of each pixel column (NaN where a column has none)."""
    keep = np.isfinite(y) & np.isfinite(x)
    column = axes.column(x[keep])
    low = np.full(PLOT_W, np.inf)
    high = np.full(PLOT_W, -np.inf)
    np.minimum.at(low, column, y[keep])
    np.maximum.at(high, column, y[keep])
    empty = ~np.isfinite(low)
    low[empty] = np.nan
    high[empty] = np.nan
    return low, high


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """[start, stop) of each run of True."""
    padded = np.concatenate([[0], mask.astype(np.int8), [0]])
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def trace(axes: Axes, x: FloatArray, y: FloatArray, colour: str, css: str) -> list[str]:
    """A line through the values, or their envelope when there are too many to see."""
    finite = np.isfinite(y)
    parts: list[str] = []
    if int(finite.sum()) > MAX_PER_COLUMN * PLOT_W:
        low, high = envelope(axes, x, y)
        for a, b in _runs(np.isfinite(low)):
            upper = [f"{LEFT + c:.1f},{axes.py(high[c]):.1f}" for c in range(a, b)]
            lower = [f"{LEFT + c:.1f},{axes.py(low[c]):.1f}" for c in range(b - 1, a - 1, -1)]
            parts.append(
                svg.tag(
                    "polygon",
                    points=" ".join(upper + lower),
                    fill=colour,
                    fill_opacity="0.35",
                    stroke=colour,
                    stroke_width="0.7",
                    class_=f"envelope {css}",
                )
            )
        return parts
    for a, b in _runs(finite):
        if b - a == 1:
            parts.append(
                svg.tag(
                    "circle",
                    cx=axes.px(float(x[a])),
                    cy=axes.py(float(y[a])),
                    r="1.8",
                    fill=colour,
                    class_=f"line {css}",
                )
            )
            continue
        points = " ".join(
            f"{axes.px(float(u)):.1f},{axes.py(float(v)):.1f}"
            for u, v in zip(x[a:b], y[a:b], strict=True)
        )
        parts.append(
            svg.tag(
                "polyline",
                points=points,
                fill="none",
                stroke=colour,
                stroke_width="1.3",
                stroke_linejoin="round",
                class_=f"line {css}",
            )
        )
    return parts


def _panel_frame(axes: Axes, name: str, unit: str, band: tuple[float, float]) -> list[str]:
    parts = []
    low, high = max(band[0], axes.y_low), min(band[1], axes.y_high)
    if high > low:
        parts.append(
            svg.tag(
                "rect",
                x=float(LEFT),
                y=axes.py(high),
                width=float(PLOT_W),
                height=axes.py(low) - axes.py(high),
                fill=BAND,
                class_="tolerance-band",
            )
        )
    for tick in svg.nice_ticks(axes.y_low, axes.y_high, 4):
        if not axes.y_low <= tick <= axes.y_high:
            continue
        y = axes.py(tick)
        parts.append(
            svg.tag(
                "line",
                x1=float(LEFT),
                y1=y,
                x2=float(LEFT + PLOT_W),
                y2=y,
                stroke="#8c96a0" if tick == 0 else GRID,
            )
        )
        parts.append(
            svg.text(
                LEFT - 6,
                y + 4,
                f"{svg.tick_label(tick)}{unit}",
                text_anchor="end",
                font_size="11",
                fill=INK,
            )
        )
    parts.append(
        svg.text(LEFT, axes.top - 6, name, font_size="12", font_weight="bold", fill=COMBINED)
    )
    return parts


def _limits(axes: Axes, band: tuple[float, float]) -> list[str]:
    """The tolerance's edges as dashed lines over the traces: a dense envelope hides the
    band's fill, never its limits."""
    parts = []
    for edge in band:
        if edge == 0.0 or not axes.y_low <= edge <= axes.y_high:
            continue
        y = axes.py(edge)
        parts.append(
            svg.tag(
                "line",
                x1=float(LEFT),
                y1=y,
                x2=float(LEFT + PLOT_W),
                y2=y,
                stroke=LIMIT,
                stroke_width="1.2",
                stroke_dasharray="6 3",
                class_="tolerance-limit",
            )
        )
    return parts


def _y_range(values: list[FloatArray], band: tuple[float, float]) -> tuple[float, float]:
    finite = [v[np.isfinite(v)] for v in values]
    known = np.concatenate(finite) if finite else np.empty(0)
    low = float(known.min()) if known.size else band[0]
    high = float(known.max()) if known.size else band[1]
    # The band is always in view, so a flight well inside it is seen to be.
    low, high = min(low, band[0]), max(high, band[1])
    if high - low < 1e-9:
        low, high = low - 1.0, high + 1.0
    ticks = svg.nice_ticks(low, high, 4)
    return min(ticks[0], low), max(ticks[-1], high)


def _x_axis(axes: Axes, x: FloatArray, frames: list[str], timed: bool, bottom: float) -> list[str]:
    parts = []
    count = len(x)
    indices = sorted({round(k * (count - 1) / 5) for k in range(6)}) if count else []
    for index in indices:
        at = axes.px(float(x[index]))
        name = frames[index] if not timed else f"{x[index]:.0f} s"
        anchor = "start" if index == 0 else "end" if index == count - 1 else "middle"
        parts.append(svg.tag("line", x1=at, y1=bottom, x2=at, y2=bottom + 4, stroke="#8c96a0"))
        parts.append(svg.text(at, bottom + 16, name, text_anchor=anchor, font_size="11", fill=INK))
    label = "time since the first exposure (s)" if timed else "exposures in flight order (frame)"
    parts.append(
        svg.text(
            LEFT + PLOT_W / 2, bottom + 30, label, text_anchor="middle", font_size="11", fill=INK
        )
    )
    return parts


def _warning_marks(axes: Axes, x: FloatArray, warned: NDArray[np.bool_], y: float) -> list[str]:
    """One small triangle per pixel column that holds a warned exposure."""
    columns = np.unique(axes.column(x[warned])) if warned.any() else np.empty(0, np.int64)
    parts = []
    for c in columns.tolist():
        cx = LEFT + c
        parts.append(
            svg.tag(
                "path",
                d=f"M{cx:.1f},{y:.1f}l-3,-6h6z",
                fill=WARNING,
                class_="warning-mark",
            )
        )
    return parts


def fmt(value: float | None, decimals: int = 2, unit: str = "°") -> str:
    if value is None or not math.isfinite(value):
        return "—"
    return f"{value:.{decimals}f}{unit}".replace("-", svg.MINUS)


def summary_lines(summary: FlightSummary) -> list[str]:
    share = summary.share_over
    d = summary.disagreement
    return [
        f"Largest tilt {fmt(summary.largest_tilt_deg, 3)}"
        + (f" (frame {summary.largest_tilt_frame})" if summary.largest_tilt_frame else "")
        + f"; {summary.over_tolerance} of {summary.computed} exposures over the tolerance "
        f"of {fmt(summary.tolerance_deg, 2)}"
        + ("" if share is None else f" ({100 * share:.1f} %)"),
        f"Cameras' disagreement: median {fmt(d.median_deg and d.median_deg * 3600, 1, '″')}, "
        f"95 % {fmt(d.p95_deg and d.p95_deg * 3600, 1, '″')}, "
        f"largest {fmt(d.max_deg and d.max_deg * 3600, 1, '″')}; "
        f"{summary.warned} exposures with warnings",
    ]


def flight_plot_svg(
    series: FlightSeries,
    tolerance_deg: float,
    *,
    first: int | None = None,
    last: int | None = None,
    cameras: bool = False,
    title: str = "The flight's attitude",
) -> str:
    """Tilt, roll and pitch of exposures ``first`` … ``last`` (positions in flight order,
    1-based, inclusive; all when None), with ``cameras`` each horizon camera's own roll
    and pitch. The summary beneath is of the exposures shown."""
    n = len(series)
    lo = max(1, first or 1) - 1
    hi = min(n, last or n)
    shown = slice(lo, max(hi, lo))
    timed = series.time_s is not None
    source = series.time_s if series.time_s is not None else series.sequence.astype(np.float64)
    x = np.asarray(source[shown], dtype=np.float64)
    frames = series.frames[shown]
    warned = series.warned[shown]
    panels = [
        Panel("tilt", series.tilt_deg[shown], (0.0, tolerance_deg), {}),
        Panel(
            "roll (right wing down +)",
            series.roll_deg[shown],
            (-tolerance_deg, tolerance_deg),
            {k: v[0][shown] for k, v in series.per_camera.items()} if cameras else {},
        ),
        Panel(
            "pitch (nose up +)",
            series.pitch_deg[shown],
            (-tolerance_deg, tolerance_deg),
            {k: v[1][shown] for k, v in series.per_camera.items()} if cameras else {},
        ),
    ]
    summary = summarise(
        FlightSeries(
            sequence=series.sequence[shown],
            frames=frames,
            tilt_deg=series.tilt_deg[shown],
            roll_deg=series.roll_deg[shown],
            pitch_deg=series.pitch_deg[shown],
            disagreement_deg=series.disagreement_deg[shown],
            roll_u_arcsec=series.roll_u_arcsec[shown],
            pitch_u_arcsec=series.pitch_u_arcsec[shown],
            warned=warned,
        ),
        tolerance_deg,
    )
    height = TOP + 3 * PANEL_H + 2 * GAP + AXIS_H + SUMMARY_H
    parts: list[str] = []
    if x.size == 0:
        x_low, x_span = 0.0, 1.0
    else:
        x_low, x_span = float(x[0]), max(float(x[-1] - x[0]), 1e-9 if timed else 1.0)
    legend = [("combined", COMBINED)]
    labels = sorted(series.per_camera) if cameras else []
    legend += [(label, CAMERA_COLOURS[k % len(CAMERA_COLOURS)]) for k, label in enumerate(labels)]
    for k, (name, colour) in enumerate(legend):
        at = LEFT + 180 + k * 96
        parts.append(
            svg.tag(
                "line",
                x1=float(at),
                y1=14.0,
                x2=float(at + 18),
                y2=14.0,
                stroke=colour,
                stroke_width="2.5",
            )
        )
        parts.append(svg.text(at + 22, 18, name, font_size="11", fill=COMBINED, class_="legend"))
    parts.append(svg.tag("path", d=f"M{WIDTH - 150},{19}l-3,-6h6z", fill=WARNING))
    parts.append(svg.text(WIDTH - 144, 18, "warning", font_size="11", fill=COMBINED))
    parts.append(svg.tag("rect", x=float(WIDTH - 84), y=9.0, width=14.0, height=10.0, fill=BAND))
    parts.append(svg.text(WIDTH - 66, 18, "tolerance", font_size="11", fill=COMBINED))
    for k, panel in enumerate(panels):
        top = TOP + k * (PANEL_H + GAP)
        y_low, y_high = _y_range([panel.values, *panel.cameras.values()], panel.band)
        axes = Axes(top, x_low, x_span, y_low, y_high)
        parts.append(f'<g class="panel panel-{panel.name.split()[0]}">')
        parts += _panel_frame(axes, panel.name, "°", panel.band)
        for j, label in enumerate(labels):
            if label not in panel.cameras:
                continue
            colour = CAMERA_COLOURS[j % len(CAMERA_COLOURS)]
            parts += trace(axes, x, panel.cameras[label], colour, f"camera-trace camera-{j}")
        parts += trace(axes, x, panel.values, COMBINED, "combined-trace")
        parts += _limits(axes, panel.band)
        parts += _warning_marks(axes, x, warned, top + PANEL_H)
        parts.append(
            svg.tag(
                "rect",
                x=float(LEFT),
                y=float(top),
                width=float(PLOT_W),
                height=float(PANEL_H),
                fill="none",
                stroke="#8c96a0",
            )
        )
        parts.append("</g>")
    bottom = TOP + 3 * PANEL_H + 2 * GAP
    parts += _x_axis(Axes(bottom, x_low, x_span, 0.0, 1.0), x, frames, timed, bottom)
    lines = summary_lines(summary)
    for k, line in enumerate(lines):
        parts.append(
            svg.text(
                LEFT,
                bottom + AXIS_H + 16 + 16 * k,
                line,
                font_size="11.5",
                fill=COMBINED,
                class_="summary",
            )
        )
    range_text = (
        f"frames {frames[0]} to {frames[-1]} ({len(frames)} of {n} exposures)"
        if frames
        else "no exposures"
    )
    description = (
        f"Tilt, roll and pitch in degrees for {range_text}, against "
        f"{'time' if timed else 'exposure order'}; the shaded band is the tolerance of "
        f"{fmt(tolerance_deg)}; triangles mark exposures with warnings. " + " ".join(lines)
    )
    return svg.document(WIDTH, height, title, description, "flight-plot", parts)
