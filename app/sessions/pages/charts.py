"""The charts of a session's result and a camera's history: ϑ against its tolerance (the
gauge), ϑ across past sessions, and the fiducial frame with each mark's offset (the
measured cross is ``app.cross``, shared with the certificate).

Pure functions: plain numbers in, an SVG string out; no database, no web framework.

Plate coordinates are those of ``app.reductions.plate``: x to the right, y up, marks N, W,
S, E counterclockwise with N on +x. SVG's y axis points down, so every point goes through
:func:`app.svg.plate_point` once, and nothing else flips signs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from app.cross import nice_factor, times
from app.reductions.plate import (
    MARK_POSITION,
    Point,
)
from app.svg import arrow_document, circle, element, line, plate_point, text


def _gauge_range(theta: float, expanded: float, tolerance: float) -> float:
    return max(tolerance, abs(theta) + expanded) * 1.15


def gauge_svg(
    theta_arcsec: float, expanded_arcsec: float, tolerance_arcsec: float, guard_band: bool
) -> str:
    """ϑ with its interval ±U on a scale, against the tolerance band ±T (and, for the
    guarded rule, the acceptance limits ±(T − U))."""
    width, left, right = 360.0, 20.0, 340.0
    span = _gauge_range(theta_arcsec, expanded_arcsec, tolerance_arcsec)

    def x(v: float) -> float:
        return left + (v + span) / (2 * span) * (right - left)

    body = [
        element(
            "rect",
            {
                "x": x(-tolerance_arcsec),
                "y": 20.0,
                "width": x(tolerance_arcsec) - x(-tolerance_arcsec),
                "height": 26.0,
                "class": "band",
            },
        ),
        line((left, 46.0), (right, 46.0), class_="axis"),
        line((x(0), 16.0), (x(0), 50.0), class_="zero"),
    ]
    if guard_band and tolerance_arcsec > expanded_arcsec:
        for v in (-(tolerance_arcsec - expanded_arcsec), tolerance_arcsec - expanded_arcsec):
            body.append(line((x(v), 20.0), (x(v), 46.0), class_="guard"))
    for v in (-tolerance_arcsec, tolerance_arcsec):
        body.append(
            text(x(v), 64.0, f"{v:+.0f}″".replace("-", "−"), class_="small", text_anchor="middle")
        )
    body.append(text(x(0), 64.0, "0", class_="small", text_anchor="middle"))
    lo, hi = x(theta_arcsec - expanded_arcsec), x(theta_arcsec + expanded_arcsec)
    body.append(line((lo, 33.0), (hi, 33.0), class_="interval"))
    body.append(line((lo, 27.0), (lo, 39.0), class_="interval"))
    body.append(line((hi, 27.0), (hi, 39.0), class_="interval"))
    body.append(circle((x(theta_arcsec), 33.0), 5.0, class_="value"))
    body.append(
        text(
            x(theta_arcsec),
            13.0,
            f"ϑ = {theta_arcsec:+.1f}″".replace("-", "−"),
            class_="small strong",
            text_anchor="middle",
        )
    )
    return arrow_document(
        int(width),
        72,
        "ϑ against the tolerance",
        f"ϑ = {theta_arcsec:+.1f}″ with U = {expanded_arcsec:.1f}″; the tolerance band is "
        f"±{tolerance_arcsec:g}″.",
        body,
        "gauge",
    )


@dataclass(frozen=True)
class HistoryPoint:
    label: str
    theta_arcsec: float
    expanded_arcsec: float
    tolerance_arcsec: float
    verdict: str


def history_svg(points: Sequence[HistoryPoint]) -> str:
    """ϑ of each past session with ±U, inside each session's own tolerance band ±T.

    A band per point rather than one for all: a session judged by the older 30″
    specification keeps its own narrower band.
    """
    width, height = 640, 250
    left, right, top, bottom = 56.0, 624.0, 16.0, 200.0
    if not points:
        return arrow_document(
            width,
            80,
            "No results yet",
            "No session of this camera has a stored result yet.",
            [text(20, 40, "No results yet.", class_="label")],
            "history",
        )
    span = max(_gauge_range(p.theta_arcsec, p.expanded_arcsec, p.tolerance_arcsec) for p in points)
    step = (right - left) / len(points)

    def y(v: float) -> float:
        return top + (span - v) / (2 * span) * (bottom - top)

    body: list[str] = []
    for i, p in enumerate(points):
        x0 = left + i * step
        body.append(
            element(
                "rect",
                {
                    "x": x0,
                    "y": y(p.tolerance_arcsec),
                    "width": step,
                    "height": y(-p.tolerance_arcsec) - y(p.tolerance_arcsec),
                    "class": "band",
                },
            )
        )
    body.append(line((left, y(0)), (right, y(0)), class_="zero"))
    body.append(line((left, top), (left, bottom), class_="axis"))
    ticks = sorted({0.0, *(t for p in points for t in (p.tolerance_arcsec, -p.tolerance_arcsec))})
    for t in ticks:
        body.append(
            text(
                left - 6,
                y(t) + 4,
                f"{t:+.0f}″".replace("-", "−") if t else "0″",
                class_="small",
                text_anchor="end",
            )
        )
    for i, p in enumerate(points):
        cx = left + (i + 0.5) * step
        lo, hi = y(p.theta_arcsec - p.expanded_arcsec), y(p.theta_arcsec + p.expanded_arcsec)
        body.append(line((cx, lo), (cx, hi), class_="interval"))
        body.append(line((cx - 5, lo), (cx + 5, lo), class_="interval"))
        body.append(line((cx - 5, hi), (cx + 5, hi), class_="interval"))
        body.append(circle((cx, y(p.theta_arcsec)), 5.0, class_=f"value {p.verdict}"))
        body.append(text(cx, bottom + 18, p.label, class_="small", text_anchor="middle"))
        body.append(
            text(
                cx,
                bottom + 34,
                f"{p.theta_arcsec:+.1f}″".replace("-", "−"),
                class_="small strong",
                text_anchor="middle",
            )
        )
    desc = "; ".join(
        f"{p.label}: ϑ = {p.theta_arcsec:+.1f}″ ± {p.expanded_arcsec:.1f}″ "
        f"(tolerance ±{p.tolerance_arcsec:g}″, {p.verdict.replace('_', ' ')})"
        for p in points
    )
    return arrow_document(width, height, "ϑ across past sessions", desc, body, "history")


FRAME_POSITION: dict[str, Point] = {
    **MARK_POSITION,
    "NW": (0.8, 0.8),
    "SW": (-0.8, 0.8),
    "SE": (-0.8, -0.8),
    "NE": (0.8, -0.8),
}
"""Where each of the eight marks is drawn: midside on the axes, corners between them."""


def _side(value: float) -> str:
    return "+" if value > 0 else "−" if value < 0 else "0"


def _mark_label(mark: str, numbers: dict[str, int]) -> str:
    return f"{mark} ({numbers[mark]})" if mark in numbers else mark


def fiducial_frame_svg(marks: Sequence[str], numbers: dict[str, int]) -> str:
    """The camera's marks in the comparator's frame (x right, y up), each named and, where
    the camera record numbers them, with the maker's number: which mark is which."""
    o, r = (150.0, 130.0), 85.0
    body = [
        line(
            plate_point((-1.3, 0), o, r),
            plate_point((1.3, 0), o, r),
            class_="axis",
            marker_end="url(#arrow)",
        ),
        line(
            plate_point((0, -1.3), o, r),
            plate_point((0, 1.3), o, r),
            class_="axis",
            marker_end="url(#arrow)",
        ),
        text(o[0] + 1.3 * r + 4, o[1] + 16, "+x", class_="small"),
        text(o[0] - 8, o[1] - 1.3 * r + 8, "+y", class_="small", text_anchor="end"),
    ]
    for m in marks:
        p = plate_point(FRAME_POSITION[m], o, r)
        body.append(circle(p, 5.0, class_="mark here"))
        body.append(text(p[0] + 9, p[1] - 9, _mark_label(m, numbers), class_="label strong"))
    desc = "; ".join(
        f"{_mark_label(m, numbers)} at x {_side(FRAME_POSITION[m][0])}, "
        f"y {_side(FRAME_POSITION[m][1])}"
        for m in marks
    )
    return arrow_document(300, 260, "Expected layout of the marks", desc, body, "frame")


def fiducial_result_svg(
    marks_mm: dict[str, Point],
    centre_mm: Point | None,
    corner_centre_mm: Point | None,
    principal_point_mm: Point,
    numbers: dict[str, int],
) -> tuple[str, float]:
    """The measured marks, the lines joining opposite ones, where they meet and the
    principal point. The centres' offsets from the principal point are micrometres on a
    frame of 200 mm, so they are drawn exaggerated; the factor is returned with the SVG."""
    o, size = (170.0, 160.0), 110.0
    extent = max((max(abs(x), abs(y)) for x, y in marks_mm.values()), default=1.0) or 1.0
    scale = size / extent
    offsets = [c for c in (centre_mm, corner_centre_mm) if c is not None]
    largest = max(
        (math.hypot(c[0] - principal_point_mm[0], c[1] - principal_point_mm[1]) for c in offsets),
        default=0.0,
    )
    # The largest offset drawn as a quarter of the frame's half-width, in round numbers.
    factor = nice_factor(0.25 * extent / largest) if largest > 0 else 1.0

    def at(p: Point) -> Point:
        return plate_point((p[0] * scale, p[1] * scale), o, 1.0)

    def exaggerated(c: Point) -> Point:
        dx, dy = c[0] - principal_point_mm[0], c[1] - principal_point_mm[1]
        return at((principal_point_mm[0] + dx * factor, principal_point_mm[1] + dy * factor))

    body: list[str] = []
    for a, b in (("N", "S"), ("W", "E"), ("NW", "SE"), ("SW", "NE")):
        if a in marks_mm and b in marks_mm:
            cls = "line midside" if len(a) == 1 else "line corner"
            body.append(line(at(marks_mm[a]), at(marks_mm[b]), class_=cls))
    for m, p in marks_mm.items():
        q = at(p)
        body.append(circle(q, 4.0, class_="mark here"))
        body.append(text(q[0] + 8, q[1] - 8, _mark_label(m, numbers), class_="label strong"))
    pp = at(principal_point_mm)
    body.append(line((pp[0] - 7, pp[1]), (pp[0] + 7, pp[1]), class_="pp"))
    body.append(line((pp[0], pp[1] - 7), (pp[0], pp[1] + 7), class_="pp"))
    for c, name in ((centre_mm, "centre"), (corner_centre_mm, "corner centre")):
        if c is None:
            continue
        q = exaggerated(c)
        body.append(line(pp, q, class_="offset", marker_end="url(#arrow)"))
        body.append(circle(q, 3.0, class_="centre"))
        body.append(text(q[0] + 6, q[1] + 14, name, class_="small"))
    body.append(
        text(8, 312, f"offsets from the principal point (+) drawn {times(factor)}", class_="small")
    )
    desc = "Measured marks, the lines between opposite marks, the fiducial centre"
    if centre_mm is not None:
        dx = (centre_mm[0] - principal_point_mm[0]) * 1000
        dy = (centre_mm[1] - principal_point_mm[1]) * 1000
        desc += f" {dx:+.1f} µm in x and {dy:+.1f} µm in y from the principal point"
    return arrow_document(
        380, 320, "The fiducial centre", desc + f", drawn {times(factor)}.", body, "fiducial-result"
    ), factor
