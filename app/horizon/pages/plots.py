"""SVG line plots of a flight: how far the horizon cameras disagree (the attitude has a
plot of its own, app.horizon.pages.flight_plot). Pure functions: numbers in, an SVG
string out.

A flight has thousands of exposures; beyond a few per pixel a line is drawn through each
column's lowest and highest value, which keeps every spike a reader must see.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

from app.svg import nice_ticks

WIDTH = 760
HEIGHT = 260
LEFT, RIGHT, TOP, BOTTOM = 58, 14, 30, 34
# Points kept per trace: about two per horizontal pixel of the plot area.
MAX_POINTS = 2 * (WIDTH - LEFT - RIGHT)
MINUS = "\u2212"

__all__ = ["Trace", "disagreement_svg", "line_plot", "nice_ticks"]


@dataclass(frozen=True)
class Trace:
    name: str
    colour: str
    values: Sequence[float | None]
    dash: str = ""


def _label(value: float) -> str:
    text = f"{value:g}"
    return text.replace("-", MINUS)


def _decimate(
    sequence: Sequence[int], values: Sequence[float | None]
) -> list[list[tuple[float, float]]]:
    """Runs of (x, y) without gaps; at most MAX_POINTS points, min and max per column."""
    n = len(values)
    runs: list[list[tuple[float, float]]] = []
    current: list[tuple[float, float]] = []
    if n <= MAX_POINTS:
        for x, y in zip(sequence, values, strict=True):
            if y is None or not math.isfinite(y):
                if current:
                    runs.append(current)
                current = []
            else:
                current.append((float(x), y))
        if current:
            runs.append(current)
        return runs
    columns = MAX_POINTS // 2
    for c in range(columns):
        lo, hi = c * n // columns, (c + 1) * n // columns
        known = [
            (float(sequence[i]), v)
            for i in range(lo, hi)
            if (v := values[i]) is not None and math.isfinite(v)
        ]
        if not known:
            if current:
                runs.append(current)
            current = []
            continue
        low = min(known, key=lambda p: p[1])
        high = max(known, key=lambda p: p[1])
        current += sorted({low, high})
    if current:
        runs.append(current)
    return runs


def line_plot(
    title: str,
    description: str,
    ident: str,
    sequence: Sequence[int],
    traces: Sequence[Trace],
    unit: str,
    *,
    height: int = HEIGHT,
    x_labels: Sequence[str] | None = None,
) -> str:
    """An accessible inline SVG of ``traces`` against the exposure sequence."""
    finite = [v for t in traces for v in t.values if v is not None and math.isfinite(v)]
    plot_w, plot_h = WIDTH - LEFT - RIGHT, height - TOP - BOTTOM
    parts: list[str] = []
    if not finite or not sequence:
        parts.append(
            f'<text x="{WIDTH / 2:.0f}" y="{height / 2:.0f}" text-anchor="middle" '
            'fill="#5b6570">No results to plot.</text>'
        )
    else:
        low, high = min(finite), max(finite)
        if high - low < 1e-9:
            low, high = low - 1.0, high + 1.0
        ticks = nice_ticks(low, high)
        y_low, y_high = min(ticks[0], low), max(ticks[-1], high)
        x_low, x_high = float(sequence[0]), float(sequence[-1])
        x_span = max(x_high - x_low, 1.0)

        def px(x: float) -> float:
            return LEFT + (x - x_low) / x_span * plot_w

        def py(y: float) -> float:
            return TOP + (y_high - y) / (y_high - y_low) * plot_h

        for tick in ticks:
            y = py(tick)
            stroke = "#8c96a0" if tick == 0 else "#e1e5ea"
            parts.append(
                f'<line x1="{LEFT}" y1="{y:.1f}" x2="{WIDTH - RIGHT}" y2="{y:.1f}" '
                f'stroke="{stroke}" stroke-width="1"/>'
                f'<text x="{LEFT - 6}" y="{y + 4:.1f}" text-anchor="end" font-size="11" '
                f'fill="#3c4650">{_label(tick)}{escape(unit)}</text>'
            )
        count = len(sequence)
        indices = sorted({round(k * (count - 1) / 5) for k in range(6)})
        for index in indices:
            x = px(float(sequence[index]))
            name = x_labels[index] if x_labels is not None else str(sequence[index])
            # The outermost labels align with the plot's edges, so neither is cut off.
            anchor = "start" if index == 0 else "end" if index == count - 1 else "middle"
            parts.append(
                f'<line x1="{x:.1f}" y1="{TOP + plot_h}" x2="{x:.1f}" y2="{TOP + plot_h + 4}" '
                'stroke="#8c96a0"/>'
                f'<text x="{x:.1f}" y="{TOP + plot_h + 17}" text-anchor="{anchor}" '
                f'font-size="11" fill="#3c4650">{escape(name)}</text>'
            )
        for trace in traces:
            dash = f' stroke-dasharray="{trace.dash}"' if trace.dash else ""
            for run in _decimate(sequence, trace.values):
                if len(run) == 1:
                    x, y = run[0]
                    parts.append(
                        f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="2" fill="{trace.colour}"/>'
                    )
                    continue
                points = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in run)
                parts.append(
                    f'<polyline points="{points}" fill="none" stroke="{trace.colour}" '
                    f'stroke-width="1.5" stroke-linejoin="round"{dash}/>'
                )
        for k, trace in enumerate(traces):
            x = LEFT + k * 150
            dash = f' stroke-dasharray="{trace.dash}"' if trace.dash else ""
            parts.append(
                f'<line x1="{x}" y1="{TOP - 14}" x2="{x + 22}" y2="{TOP - 14}" '
                f'stroke="{trace.colour}" stroke-width="2.5"{dash}/>'
                f'<text x="{x + 28}" y="{TOP - 10}" font-size="12" fill="#1f2933">'
                f"{escape(trace.name)}</text>"
            )
    parts.append(
        f'<rect x="{LEFT}" y="{TOP}" width="{plot_w}" height="{plot_h}" fill="none" '
        'stroke="#8c96a0"/>'
    )
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {height}" '
        f'class="drawing {escape(ident)}" role="img" aria-labelledby="{ident}-t {ident}-d">'
        f'<title id="{ident}-t">{escape(title)}</title>'
        f'<desc id="{ident}-d">{escape(description)}</desc>' + "".join(parts) + "</svg>"
    )


def disagreement_svg(
    sequence: Sequence[int], frames: Sequence[str], disagreement_deg: Sequence[float | None]
) -> str:
    """The largest angle between two cameras' own verticals, in seconds of arc."""
    arcsec = [None if v is None else v * 3600.0 for v in disagreement_deg]
    return line_plot(
        "Disagreement between the horizon cameras",
        "The largest angle between the verticals two horizon cameras give on their own, in "
        "seconds of arc, in flight order.",
        "disagreement-plot",
        sequence,
        [Trace("cameras' disagreement", "#6941c6", arcsec)],
        "″",
        height=180,
        x_labels=frames,
    )
