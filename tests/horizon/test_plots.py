"""The flight plots: well-formed, accessible SVG that keeps every spike of a long flight."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from app.horizon.pages import plots


def _attitude(
    sequence: list[int], frames: list[str], roll: list[float | None], pitch: list[float | None]
) -> str:
    traces = [plots.Trace("roll", "#0b5cad", roll), plots.Trace("pitch", "#b54708", pitch)]
    return plots.line_plot("Roll and pitch", "", "a", sequence, traces, "°", x_labels=frames)


def _values(svg: str) -> list[float]:
    """The y pixel of every plotted point (smaller is higher)."""
    return [float(y) for y in re.findall(r"[\d.]+,([\d.]+)", svg)]


def test_a_long_flight_keeps_its_spikes_and_is_decimated() -> None:
    n = 20_000
    roll: list[float | None] = [0.0] * n
    roll[12_345] = 5.0
    roll[777] = None
    svg = _attitude(list(range(1, n + 1)), [f"F{i}" for i in range(n)], roll, [1.0] * n)
    root = ET.fromstring(svg)
    assert root.get("role") == "img"
    points = sum(len(p.split()) for p in re.findall(r'points="([^"]+)"', svg))
    assert points <= 2 * plots.MAX_POINTS
    heights = sorted(set(_values(svg)))
    assert heights[0] < heights[1] - 50  # the one 5° spike stands out above everything


def test_gaps_break_the_line_and_nothing_plots_as_a_message() -> None:
    svg = _attitude([1, 2, 3, 4], list("abcd"), [1.0, None, 2.0, 3.0], [0.0] * 4)
    # Roll: a lone point before the gap, a line after it; pitch: one line.
    assert svg.count("<polyline") == 2
    assert svg.count("<circle") == 1
    empty = _attitude([1], ["a"], [None], [None])
    assert "No results to plot" in empty
    ET.fromstring(empty)


def test_nice_ticks() -> None:
    assert plots.nice_ticks(-2.3, 2.4) == [-4.0, -2.0, 0.0, 2.0, 4.0]
    assert plots.nice_ticks(0.0, 0.07) == [0.0, 0.02, 0.04, 0.06, 0.08]
