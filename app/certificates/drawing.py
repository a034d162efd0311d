"""The measured fiducial cross as inline SVG, with the deviation exaggerated so it shows.

Plate coordinates as in spec/fiducial.md: N on +x, W on +y, S on −x, E on −y. The NS axis
is drawn as the reference; the WE axis is turned so that the first quadrant N–O–W is
``90° − X·ϑ`` with X the stated exaggeration (ϑ > 0 closes the first quadrant).
"""

from __future__ import annotations

import base64
import math
from html import escape

from app.sessions.pages.drawings import exaggeration_for, times

SIZE = 240.0
CENTRE = SIZE / 2
ARM = 92.0


def exaggeration(theta_arcsec: float) -> float:
    """How many times ϑ is enlarged: the result page's rule (a 1-2-5 number), so paper
    and screen say the same factor; 1 when ϑ is zero."""
    return exaggeration_for(theta_arcsec)


def _point(angle_deg: float, radius: float) -> tuple[float, float]:
    a = math.radians(angle_deg)
    return CENTRE + radius * math.cos(a), CENTRE - radius * math.sin(a)


def _f(v: float) -> str:
    return f"{v:.1f}"


# Presentation attributes, not a <style> element: inline in the browser page, a style
# element would apply to the whole page.
STYLE = {
    "ref": 'stroke="#888" stroke-width="1" stroke-dasharray="4 3"',
    "ax": 'stroke="#111" stroke-width="1.6"',
    "we": 'stroke="#0b5cad" stroke-width="1.8"',
    "arc": 'fill="none" stroke="#0b5cad" stroke-width="1"',
    "q": 'fill="none" stroke="#555" stroke-width="0.8"',
    "mk": 'fill="#fff" stroke="#111" stroke-width="1.2"',
    "lbl": 'font-family="DejaVu Sans, sans-serif" font-size="13" font-weight="bold" fill="#111"',
    "val": 'font-family="DejaVu Sans, sans-serif" font-size="10" fill="#0b5cad"',
}


def _line(a_deg: float, b_deg: float, radius: float, style: str) -> str:
    x1, y1 = _point(a_deg, radius)
    x2, y2 = _point(b_deg, radius)
    return f'<line {STYLE[style]} x1="{_f(x1)}" y1="{_f(y1)}" x2="{_f(x2)}" y2="{_f(y2)}"/>'


def _arc(start_deg: float, end_deg: float, radius: float, style: str) -> str:
    """A counterclockwise arc (in plate coordinates) from ``start_deg`` to ``end_deg``."""
    x1, y1 = _point(start_deg, radius)
    x2, y2 = _point(end_deg, radius)
    large = 1 if abs(end_deg - start_deg) > 180 else 0
    sweep = 0 if end_deg >= start_deg else 1
    return (
        f'<path {STYLE[style]} d="M{_f(x1)},{_f(y1)} A{_f(radius)},{_f(radius)} 0 '
        f'{large},{sweep} {_f(x2)},{_f(y2)}"/>'
    )


def _text(x: float, y: float, text: str, style: str, anchor: str = "middle") -> str:
    return (
        f'<text {STYLE[style]} x="{_f(x)}" y="{_f(y)}" text-anchor="{anchor}">{escape(text)}</text>'
    )


def _label(angle_deg: float, radius: float, text: str, style: str = "lbl") -> str:
    x, y = _point(angle_deg, radius)
    # About a third of the font size: centres the glyphs vertically without relying on
    # dominant-baseline, which renderers treat differently.
    return _text(x, y + (4.5 if style == "lbl" else 3.5), text, style)


def caption(theta_arcsec: float) -> str:
    factor = exaggeration(theta_arcsec)
    if factor == 1.0:
        return "ϑ is zero: drawn true to scale"
    return f"deviation exaggerated {times(factor)}, not to scale"


def cross_label(theta_arcsec: float, theta_text: str) -> str:
    """What the drawing shows, for those who cannot see it."""
    return f"Measured fiducial cross: ϑ = {theta_text}, {caption(theta_arcsec)}"


def cross_svg(theta_arcsec: float, theta_text: str) -> str:
    """The drawing; its caption (:func:`caption`) goes beside it as HTML text. Short labels
    only: WeasyPrint lays out SVG text letter by letter, so a caption inside the SVG
    would cost more than the rest of the drawing."""
    factor = exaggeration(theta_arcsec)
    drawn = theta_arcsec * factor / 3600.0
    w_angle = 90.0 - drawn
    e_angle = 270.0 - drawn
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" class="cc-cross" viewBox="0 0 {SIZE:.0f} '
        f'{SIZE:.0f}" role="img" aria-label="{escape(cross_label(theta_arcsec, theta_text))}">',
        _line(90.0, 270.0, ARM, "ref"),
        _line(0.0, 180.0, ARM, "ax"),
        _line(w_angle, e_angle, ARM, "we"),
        _arc(0.0, w_angle, 30.0, "q"),
    ]
    if factor != 1.0:
        parts.append(_arc(w_angle, 90.0, 62.0, "arc"))
        # On the side of the vertical away from the turned W arm, clear of both lines.
        leans_right = drawn > 0
        parts.append(
            _text(
                CENTRE + (-6.0 if leans_right else 6.0),
                CENTRE - 66.0,
                f"ϑ = {theta_text}",
                "val",
                "end" if leans_right else "start",
            )
        )
    for name, angle in (("N", 0.0), ("W", w_angle), ("S", 180.0), ("E", e_angle)):
        x, y = _point(angle, ARM)
        parts.append(f'<circle {STYLE["mk"]} cx="{_f(x)}" cy="{_f(y)}" r="3.5"/>')
        parts.append(_label(angle, ARM + 14, name))
    parts += [_label(40.0, 48.0, "90° − ϑ", "val"), "</svg>"]
    return "".join(parts)


def cross_img(theta_arcsec: float, theta_text: str) -> str:
    """The same drawing as an ``<img>`` of a ``data:`` URL, for the PDF. WeasyPrint draws
    it alike, but inline every element and attribute of the SVG also goes through the
    HTML tokenizer (character by character) and the document's CSS cascade: about 4 % of
    a certificate's render time, for nothing."""
    svg = base64.b64encode(cross_svg(theta_arcsec, theta_text).encode()).decode("ascii")
    return (
        f'<img class="cc-cross" src="data:image/svg+xml;base64,{svg}" '
        f'alt="{escape(cross_label(theta_arcsec, theta_text))}">'
    )
