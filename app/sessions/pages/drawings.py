"""SVG drawings for the session pages: the mark guides, the gauge, a camera's history and
the fiducial frame (the measured cross is ``app.cross``, shared with the certificate).

Pure functions: plain numbers in, an SVG string out; no database, no web framework.

Plate coordinates are those of ``app.reductions.plate``: x to the right, y up, marks N, W,
S, E counterclockwise with N on +x. SVG's y axis points down, so every point goes through
:func:`_svg` once, and nothing else flips signs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from html import escape

from app.cross import nice_factor, times
from app.reductions.fiducial import MARKS
from app.reductions.plate import (
    MARK_POSITION,
    Point,
    ccw_direction,
    clockwise_neighbour,
    reading_name,
    towards,
)


def _svg(p: Point, origin: Point, scale: float) -> Point:
    return (origin[0] + p[0] * scale, origin[1] - p[1] * scale)


def _f(v: float) -> str:
    return f"{v:.1f}"


def _attrs(attrs: dict[str, str | float]) -> str:
    parts = []
    for key, value in attrs.items():
        text = _f(value) if isinstance(value, float) else str(value)
        parts.append(f'{key.rstrip("_").replace("_", "-")}="{escape(text)}"')
    return " ".join(parts)


def _tag(name: str, attrs: dict[str, str | float], body: str | None = None) -> str:
    if body is None:
        return f"<{name} {_attrs(attrs)}/>"
    return f"<{name} {_attrs(attrs)}>{body}</{name}>"


def _text(x: float, y: float, content: str, **attrs: str | float) -> str:
    return _tag("text", {"x": x, "y": y, **attrs}, escape(content))


def _line(a: Point, b: Point, **attrs: str | float) -> str:
    return _tag("line", {"x1": a[0], "y1": a[1], "x2": b[0], "y2": b[1], **attrs})


def _circle(c: Point, r: float, **attrs: str | float) -> str:
    return _tag("circle", {"cx": c[0], "cy": c[1], "r": r, **attrs})


def _document(width: int, height: int, title: str, desc: str, body: Iterable[str], css: str) -> str:
    """An accessible inline SVG: role img, a title and a description for screen readers."""
    ident = css.replace(" ", "-")
    markup = "".join(body).replace("url(#arrow)", f"url(#{ident}-arrow)")
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width} {height}" '
        f'class="drawing {escape(css)}" role="img" aria-labelledby="{ident}-t {ident}-d">'
        f'<title id="{ident}-t">{escape(title)}</title><desc id="{ident}-d">{escape(desc)}</desc>'
        f'<defs><marker id="{ident}-arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="9" '
        'markerHeight="9" markerUnits="userSpaceOnUse" orient="auto-start-reverse">'
        '<path d="M0,0 L10,5 L0,10 z" '
        'fill="context-stroke"/></marker></defs>' + markup + "</svg>"
    )


def _arc_path(centre: Point, radius: float, start_deg: float, end_deg: float) -> str:
    """An arc in plate angles (counterclockwise positive), drawn in SVG coordinates."""
    a0, a1 = math.radians(start_deg), math.radians(end_deg)
    x0, y0 = centre[0] + radius * math.cos(a0), centre[1] - radius * math.sin(a0)
    x1, y1 = centre[0] + radius * math.cos(a1), centre[1] - radius * math.sin(a1)
    large = 1 if abs(end_deg - start_deg) > 180 else 0
    sweep = 0 if end_deg > start_deg else 1  # SVG sweep 0 = counterclockwise on screen
    return f"M{_f(x0)},{_f(y0)} A{_f(radius)},{_f(radius)} 0 {large} {sweep} {_f(x1)},{_f(y1)}"


def _frame_overview(mark: str, body: list[str]) -> None:
    """The plate with its four marks, this one ringed, its counterclockwise direction."""
    o, half = (96.0, 108.0), 62.0
    body.append(
        _tag(
            "rect",
            {
                "x": o[0] - half,
                "y": o[1] - half,
                "width": 2 * half,
                "height": 2 * half,
                "class": "plate",
            },
        )
    )
    for m in MARKS:
        here = m == mark
        body.append(
            _circle(
                _svg(MARK_POSITION[m], o, half - 9),
                5.5 if here else 3.5,
                class_="mark here" if here else "mark",
            )
        )
        at = _svg(MARK_POSITION[m], o, half + 13)
        body.append(
            _text(
                at[0],
                at[1] + 5,
                m,
                class_="label strong" if here else "label",
                text_anchor="middle",
            )
        )
    body.append(_circle(o, 2.0, class_="centre"))
    body.append(_text(o[0] + 5, o[1] + 14, "O", class_="small"))
    ring = _svg(MARK_POSITION[mark], o, half - 9)
    ccw = ccw_direction(mark)
    body.append(_circle(ring, 11.0, class_="ring"))
    tip = (ring[0] + ccw[0] * 30, ring[1] - ccw[1] * 30)
    body.append(_line(ring, tip, class_="ccw-arrow", marker_end="url(#arrow)"))
    body.append(
        _tag(
            "path",
            {"d": _arc_path(o, 26.0, -40.0, 220.0), "class": "sense", "marker-end": "url(#arrow)"},
        )
    )
    body.append(
        _text(o[0], o[1] + half + 34, "counterclockwise:", class_="small", text_anchor="middle")
    )
    body.append(
        _text(o[0], o[1] + half + 48, "N → W → S → E", class_="small strong", text_anchor="middle")
    )


def _dot_label(
    body: list[str], at: Point, lines: tuple[str, str], css: str, vertical: bool, above: bool
) -> None:
    """Two short lines beside a dot: to its right when the reading axis is vertical,
    above or below it when the axis is horizontal, so no two labels can meet."""
    if vertical:
        x, y, anchor = at[0] + 15, at[1] - 2, "start"
    else:
        x, anchor = at[0], "middle"
        y = at[1] - 28 if above else at[1] + 24
    body.append(_text(x, y, lines[0], class_=f"small strong {css}", text_anchor=anchor))
    body.append(_text(x, y + 12, lines[1], class_=f"small {css}", text_anchor=anchor))


def _microscope_field(mark: str, body: list[str], inverted: bool = False) -> None:
    """The view at this mark: negative image centred, the positive image a little
    counterclockwise (reading +), and the clockwise side (reading −) drawn faintly.
    An inverted microscope shows the plate turned through 180°, so the field is drawn so:
    what lies counterclockwise on the plate appears on the other side of the eyepiece."""
    o, r, offset = (318.0, 112.0), 88.0, 50.0
    ccw = ccw_direction(mark)
    if inverted:
        ccw = (-ccw[0], -ccw[1])
    q = reading_name(mark)
    vertical = ccw[0] == 0

    def along(d: float) -> Point:
        return (o[0] + ccw[0] * d, o[1] - ccw[1] * d)

    body.append(_circle(o, r, class_="field"))
    body.append(_line(along(-(r - 4)), along(r - 4), class_="axis"))
    body.append(_line(o, along(offset - 12), class_="reading pos-ccw", marker_end="url(#arrow)"))
    body.append(_line(o, along(-(offset - 12)), class_="reading pos-cw", marker_end="url(#arrow)"))
    body.append(_circle(along(-offset), 9.0, class_="positive cw-ghost"))
    body.append(_circle(along(offset), 9.0, class_="positive pos-ccw"))
    body.append(_circle(o, 9.5, class_="negative"))
    _dot_label(body, along(offset), ("positive", f"{q} > 0"), "pos-ccw", vertical, True)
    _dot_label(body, along(-offset), ("clockwise", f"{q} < 0"), "cw-label", vertical, True)
    _dot_label(body, o, ("negative", mark), "", vertical, False)
    ahead, behind = towards(mark), clockwise_neighbour(mark)
    for sign, text, css in ((1, f"+ towards {ahead}", "strong"), (-1, f"− towards {behind}", "")):
        end = along(sign * (r + 10))
        if vertical:
            y = end[1] + (5 if end[1] > o[1] else 0)
            body.append(_text(end[0], y, text, class_=f"label {css}", text_anchor="middle"))
        else:
            # Beside a horizontal axis there is no room: say it under the circle, on the
            # side it belongs to, and mark the axis ends with the sign alone.
            sign_at = along(sign * (r - 12))
            body.append(
                _text(
                    sign_at[0],
                    sign_at[1] - 6,
                    "+" if sign > 0 else "−",
                    class_=f"label {css}",
                    text_anchor="middle",
                )
            )
            body.append(
                _text(
                    o[0] + (end[0] - o[0]) * 0.55,
                    o[1] + r + 18,
                    text,
                    class_=f"label {css}",
                    text_anchor="middle",
                )
            )


def mark_guide_svg(mark: str, inverted: bool = False) -> str:
    """Where to look and which way to read at negative ``mark``.

    Left: the frame with the four marks, this one ringed, and the counterclockwise sense.
    Right: the microscope field at this mark: the negative image at the centre, the
    positive image a little counterclockwise of it, the reading direction (+), and, drawn
    faintly, the clockwise side where a reading counts negative (the page shows that image
    instead when the technician says the image was found there). With ``inverted`` the
    field is drawn as an inverting microscope shows it, turned through 180° (Barth's own
    figure is drawn so); the frame on the left is the plate itself and does not turn.
    """
    body: list[str] = []
    _frame_overview(mark, body)
    _microscope_field(mark, body, inverted)
    q, ccw = reading_name(mark), ccw_direction(mark)
    direction = {(0.0, 1.0): "+y", (-1.0, 0.0): "−x", (0.0, -1.0): "−y", (1.0, 0.0): "+x"}[
        (ccw[0] + 0.0, ccw[1] + 0.0)
    ]
    seen = (
        " This microscope's image is inverted: in the eyepiece the field is turned through "
        "180°, so the positive image appears on the opposite side to the plate's sense."
        if inverted
        else ""
    )
    return _document(
        420,
        232,
        f"Reading {q} at negative {mark}",
        f"At negative {mark} the positive image should lie a little counterclockwise, "
        f"towards {towards(mark)} ({direction}). Read the distance from the centre of the "
        f"negative image to the positive image along that direction; an image found towards "
        f"{clockwise_neighbour(mark)} is on the clockwise side and its reading counts "
        f"negative.{seen}",
        body,
        f"guide guide-{mark}" + (" guide-inverted" if inverted else ""),
    )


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
        _tag(
            "rect",
            {
                "x": x(-tolerance_arcsec),
                "y": 20.0,
                "width": x(tolerance_arcsec) - x(-tolerance_arcsec),
                "height": 26.0,
                "class": "band",
            },
        ),
        _line((left, 46.0), (right, 46.0), class_="axis"),
        _line((x(0), 16.0), (x(0), 50.0), class_="zero"),
    ]
    if guard_band and tolerance_arcsec > expanded_arcsec:
        for v in (-(tolerance_arcsec - expanded_arcsec), tolerance_arcsec - expanded_arcsec):
            body.append(_line((x(v), 20.0), (x(v), 46.0), class_="guard"))
    for v in (-tolerance_arcsec, tolerance_arcsec):
        body.append(
            _text(x(v), 64.0, f"{v:+.0f}″".replace("-", "−"), class_="small", text_anchor="middle")
        )
    body.append(_text(x(0), 64.0, "0", class_="small", text_anchor="middle"))
    lo, hi = x(theta_arcsec - expanded_arcsec), x(theta_arcsec + expanded_arcsec)
    body.append(_line((lo, 33.0), (hi, 33.0), class_="interval"))
    body.append(_line((lo, 27.0), (lo, 39.0), class_="interval"))
    body.append(_line((hi, 27.0), (hi, 39.0), class_="interval"))
    body.append(_circle((x(theta_arcsec), 33.0), 5.0, class_="value"))
    body.append(
        _text(
            x(theta_arcsec),
            13.0,
            f"ϑ = {theta_arcsec:+.1f}″".replace("-", "−"),
            class_="small strong",
            text_anchor="middle",
        )
    )
    return _document(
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
        return _document(
            width,
            80,
            "No results yet",
            "No session of this camera has a stored result yet.",
            [_text(20, 40, "No results yet.", class_="label")],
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
            _tag(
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
    body.append(_line((left, y(0)), (right, y(0)), class_="zero"))
    body.append(_line((left, top), (left, bottom), class_="axis"))
    ticks = sorted({0.0, *(t for p in points for t in (p.tolerance_arcsec, -p.tolerance_arcsec))})
    for t in ticks:
        body.append(
            _text(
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
        body.append(_line((cx, lo), (cx, hi), class_="interval"))
        body.append(_line((cx - 5, lo), (cx + 5, lo), class_="interval"))
        body.append(_line((cx - 5, hi), (cx + 5, hi), class_="interval"))
        body.append(_circle((cx, y(p.theta_arcsec)), 5.0, class_=f"value {p.verdict}"))
        body.append(_text(cx, bottom + 18, p.label, class_="small", text_anchor="middle"))
        body.append(
            _text(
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
    return _document(width, height, "ϑ across past sessions", desc, body, "history")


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
        _line(_svg((-1.3, 0), o, r), _svg((1.3, 0), o, r), class_="axis", marker_end="url(#arrow)"),
        _line(_svg((0, -1.3), o, r), _svg((0, 1.3), o, r), class_="axis", marker_end="url(#arrow)"),
        _text(o[0] + 1.3 * r + 4, o[1] + 16, "+x", class_="small"),
        _text(o[0] - 8, o[1] - 1.3 * r + 8, "+y", class_="small", text_anchor="end"),
    ]
    for m in marks:
        p = _svg(FRAME_POSITION[m], o, r)
        body.append(_circle(p, 5.0, class_="mark here"))
        body.append(_text(p[0] + 9, p[1] - 9, _mark_label(m, numbers), class_="label strong"))
    desc = "; ".join(
        f"{_mark_label(m, numbers)} at x {_side(FRAME_POSITION[m][0])}, "
        f"y {_side(FRAME_POSITION[m][1])}"
        for m in marks
    )
    return _document(300, 260, "Expected layout of the marks", desc, body, "frame")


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
        return _svg((p[0] * scale, p[1] * scale), o, 1.0)

    def exaggerated(c: Point) -> Point:
        dx, dy = c[0] - principal_point_mm[0], c[1] - principal_point_mm[1]
        return at((principal_point_mm[0] + dx * factor, principal_point_mm[1] + dy * factor))

    body: list[str] = []
    for a, b in (("N", "S"), ("W", "E"), ("NW", "SE"), ("SW", "NE")):
        if a in marks_mm and b in marks_mm:
            cls = "line midside" if len(a) == 1 else "line corner"
            body.append(_line(at(marks_mm[a]), at(marks_mm[b]), class_=cls))
    for m, p in marks_mm.items():
        q = at(p)
        body.append(_circle(q, 4.0, class_="mark here"))
        body.append(_text(q[0] + 8, q[1] - 8, _mark_label(m, numbers), class_="label strong"))
    pp = at(principal_point_mm)
    body.append(_line((pp[0] - 7, pp[1]), (pp[0] + 7, pp[1]), class_="pp"))
    body.append(_line((pp[0], pp[1] - 7), (pp[0], pp[1] + 7), class_="pp"))
    for c, name in ((centre_mm, "centre"), (corner_centre_mm, "corner centre")):
        if c is None:
            continue
        q = exaggerated(c)
        body.append(_line(pp, q, class_="offset", marker_end="url(#arrow)"))
        body.append(_circle(q, 3.0, class_="centre"))
        body.append(_text(q[0] + 6, q[1] + 14, name, class_="small"))
    body.append(
        _text(8, 312, f"offsets from the principal point (+) drawn {times(factor)}", class_="small")
    )
    desc = "Measured marks, the lines between opposite marks, the fiducial centre"
    if centre_mm is not None:
        dx = (centre_mm[0] - principal_point_mm[0]) * 1000
        dy = (centre_mm[1] - principal_point_mm[1]) * 1000
        desc += f" {dx:+.1f} µm in x and {dy:+.1f} µm in y from the principal point"
    return _document(
        380, 320, "The fiducial centre", desc + f", drawn {times(factor)}.", body, "fiducial-result"
    ), factor
