"""The measured fiducial cross, one drawing in two styles: the screen's (the result page
and the reviewer's, styled by the stylesheet's classes, its notes inside the drawing) and
the print's (the certificate, presentation attributes, the caption beside it as HTML).

The geometry is the plate's (``app.reductions.plate``): N–S is drawn along x with N on
the right, the W arm at ``90° − X·ϑ`` counterclockwise from N with X the stated
exaggeration, E opposite it, and the exact right angle dashed. SVG's y axis points down,
so every plate point goes through :meth:`CrossStyle.at` once, and nothing else flips signs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from app.reductions.number_text import whole
from app.reductions.plate import Point, cross_angles_deg, on_circle
from app.svg import arc_path, as_img, document, element, plate_point, tag, text

CROSS_DEVIATION_DEG = 12.0
"""How far the drawn W arm leaves the right angle: big enough to see, small enough to
still read as a cross."""


def nice_factor(raw: float) -> float:
    """The largest 1, 2 or 5 × 10ⁿ not above ``raw`` (at least 1): a readable scale."""
    if raw <= 1:
        return 1.0
    exponent = math.floor(math.log10(raw))
    for step in (5.0, 2.0, 1.0):
        candidate = step * 10.0**exponent
        if candidate <= raw:
            return candidate
    return 10.0**exponent


def exaggeration_for(theta_arcsec: float) -> float:
    """How many times the drawn cross enlarges ϑ, on the result page and the certificate
    alike: the largest 1-2-5 number that draws it no further than CROSS_DEVIATION_DEG
    from the right angle (so between 4.8° and 12°); 1 when ϑ is zero."""
    if abs(theta_arcsec) < 0.05:
        return 1.0
    return nice_factor(CROSS_DEVIATION_DEG * 3600.0 / abs(theta_arcsec))


def times(factor: float) -> str:
    """An exaggeration as printed everywhere: ``×5000``, ``×20 000`` (SI grouping)."""
    return f"×{whole(factor)}"


Attrs = dict[str, str | float]


@dataclass(frozen=True)
class CrossStyle:
    """Sizes in SVG units and the attributes of each part of the drawing."""

    centre: Point
    arm: float
    quadrant_radius: float
    mark_radius: float
    label_gap: float
    label_dy: float
    angle_label: tuple[float | None, float, float]
    """Where "90° − ϑ" stands: angle (None: halfway round the quadrant), radius, dy."""
    reference: Attrs
    axis: Attrs
    measured: Attrs
    quadrant: Attrs
    mark: Attrs
    label: Attrs
    angle_text: Attrs

    def at(self, p: Point, radius: float) -> Point:
        return plate_point(p, self.centre, radius)

    def polar(self, angle_deg: float, radius: float) -> Point:
        return self.at(on_circle(angle_deg), radius)


SCREEN = CrossStyle(
    centre=(170.0, 142.0),
    arm=116.0,
    quadrant_radius=46.0,
    mark_radius=4.0,
    label_gap=16.0,
    label_dy=5.0,
    angle_label=(None, 62.0, 0.0),
    reference={"class_": "reference"},
    axis={"class_": "arm"},
    measured={"class_": "arm measured"},
    quadrant={"class_": "quadrant"},
    mark={"class_": "mark"},
    label={"class_": "label strong", "text_anchor": "middle"},
    angle_text={"class_": "small strong"},
)

PRINT_SIZE = 240.0
PRINT_CENTRE = PRINT_SIZE / 2
_FONT = "DejaVu Sans, sans-serif"
_BLUE = "#0b5cad"
# Presentation attributes, not a <style> element: inline in the browser page, a style
# element would apply to the whole page.
PRINT = CrossStyle(
    centre=(PRINT_CENTRE, PRINT_CENTRE),
    arm=92.0,
    quadrant_radius=30.0,
    mark_radius=3.5,
    label_gap=14.0,
    # About a third of the font size: centres the glyphs vertically without relying on
    # dominant-baseline, which renderers treat differently.
    label_dy=4.5,
    angle_label=(40.0, 48.0, 3.5),
    reference={"stroke": "#888", "stroke_width": "1", "stroke_dasharray": "4 3"},
    axis={"stroke": "#111", "stroke_width": "1.6"},
    measured={"stroke": _BLUE, "stroke_width": "1.8"},
    quadrant={"fill": "none", "stroke": "#555", "stroke_width": "0.8"},
    mark={"fill": "#fff", "stroke": "#111", "stroke_width": "1.2"},
    label={
        "font_family": _FONT,
        "font_size": "13",
        "font_weight": "bold",
        "fill": "#111",
        "text_anchor": "middle",
    },
    angle_text={"font_family": _FONT, "font_size": "10", "fill": _BLUE, "text_anchor": "middle"},
)
_PRINT_ARC: Attrs = {"fill": "none", "stroke": _BLUE, "stroke_width": "1"}
_PRINT_VALUE: Attrs = {"font_family": _FONT, "font_size": "10", "fill": _BLUE}


def _line(style: CrossStyle, a: Point, b: Point, values: Attrs) -> str:
    # The style's attributes first: tests/certificates/test_forms.py finds the W arm so.
    return element("line", {**values, "x1": a[0], "y1": a[1], "x2": b[0], "y2": b[1]})


def _arc(style: CrossStyle, start_deg: float, end_deg: float, radius: float, values: Attrs) -> str:
    return element("path", {**values, "d": arc_path(style.centre, radius, start_deg, end_deg)})


def _mark(style: CrossStyle, at: Point, values: Attrs) -> str:
    return element("circle", {**values, "cx": at[0], "cy": at[1], "r": style.mark_radius})


def _cross(style: CrossStyle, shown_deg: float, extra: list[str]) -> list[str]:
    """The cross itself: the dashed right angle, N–S, the measured W–E arm, the first
    quadrant's arc, ``extra`` (drawn over the lines), the marks and their names."""
    angles = cross_angles_deg(shown_deg)
    arm = style.arm
    body = [
        _line(style, style.polar(90.0, arm), style.polar(270.0, arm), style.reference),
        _line(style, style.polar(180.0, arm), style.polar(0.0, arm), style.axis),
        _line(style, style.polar(angles["E"], arm), style.polar(angles["W"], arm), style.measured),
        _arc(style, 0.0, angles["W"], style.quadrant_radius, style.quadrant),
        *extra,
    ]
    for name in ("N", "W", "S", "E"):
        body.append(_mark(style, style.polar(angles[name], arm), style.mark))
        x, y = style.polar(angles[name], arm + style.label_gap)
        body.append(text(x, y + style.label_dy, name, **style.label))
    angle, radius, dy = style.angle_label
    x, y = style.polar(angles["W"] / 2 if angle is None else angle, radius)
    body.append(text(x, y + dy, "90° − ϑ", **style.angle_text))
    return body


def screen_cross_svg(theta_arcsec: float, first_quadrant: str) -> str:
    """The cross for the result page, its notes inside the drawing. ϑ > 0 closes the
    first quadrant N–O–W."""
    factor = exaggeration_for(theta_arcsec)
    shown_deg = theta_arcsec * factor / 3600.0
    body = _cross(SCREEN, shown_deg, [])
    if factor > 1:
        note = f"deviation drawn {times(factor)}: {shown_deg:+.1f}° on paper".replace("-", "−")
    else:
        note = "no deviation visible at any sensible scale"
    body.append(text(10, 304, f"first quadrant N–O–W = {first_quadrant}", class_="small"))
    body.append(text(10, 320, note, class_="small muted"))
    body.append(text(10, 336, "dashed: the exact right angle", class_="small muted"))
    sense = "smaller" if theta_arcsec > 0 else "larger" if theta_arcsec < 0 else "equal to"
    return document(
        340,
        344,
        "The measured fiducial cross",
        f"The first quadrant N–O–W is {first_quadrant}, {sense} than 90°"
        + (f"; the deviation is drawn {whole(factor)} times larger." if factor > 1 else "."),
        "cross",
        body,
    )


def caption(theta_arcsec: float) -> str:
    factor = exaggeration_for(theta_arcsec)
    if factor == 1.0:
        return "ϑ is zero: drawn true to scale"
    return f"deviation exaggerated {times(factor)}, not to scale"


def cross_label(theta_arcsec: float, theta_text: str) -> str:
    """What the printed drawing shows, for those who cannot see it."""
    return f"Measured fiducial cross: ϑ = {theta_text}, {caption(theta_arcsec)}"


def print_cross_svg(theta_arcsec: float, theta_text: str) -> str:
    """The cross for the certificate; its caption (:func:`caption`) goes beside it as HTML
    text. Short labels only: WeasyPrint lays out SVG text letter by letter, so a caption
    inside the SVG would cost more than the rest of the drawing."""
    factor = exaggeration_for(theta_arcsec)
    drawn = theta_arcsec * factor / 3600.0
    extra: list[str] = []
    if factor != 1.0:
        extra.append(_arc(PRINT, 90.0 - drawn, 90.0, 62.0, _PRINT_ARC))
        # On the side of the vertical away from the turned W arm, clear of both lines.
        leans_right = drawn > 0
        extra.append(
            text(
                PRINT_CENTRE + (-6.0 if leans_right else 6.0),
                PRINT_CENTRE - 66.0,
                f"ϑ = {theta_text}",
                **_PRINT_VALUE,
                text_anchor="end" if leans_right else "start",
            )
        )
    return tag(
        "svg",
        "".join(_cross(PRINT, drawn, extra)),
        xmlns="http://www.w3.org/2000/svg",
        class_="cc-cross",
        viewBox=f"0 0 {PRINT_SIZE:.0f} {PRINT_SIZE:.0f}",
        role="img",
        aria_label=cross_label(theta_arcsec, theta_text),
    )


def print_cross_img(theta_arcsec: float, theta_text: str) -> str:
    """The printed cross as an ``<img>`` (``app.svg.as_img``): inline, every element and
    attribute of the SVG would also go through the HTML tokenizer and the document's CSS
    cascade, about 4 % of a certificate's render time, for nothing."""
    return as_img(
        print_cross_svg(theta_arcsec, theta_text), cross_label(theta_arcsec, theta_text), "cc-cross"
    )
