"""The one small SVG toolkit of camcal's drawings (screen and print alike): elements with
escaped attributes, the accessible document around them, round axis ticks, and the same
drawing as an ``<img>`` for the PDFs. Pure functions: strings in, strings out.

Presentation attributes, never a ``<style>`` element: a drawing inlined in a page would
carry its rules to the whole page (and the CSP forbids inline styles).
"""

from __future__ import annotations

import base64
import math
from collections.abc import Iterable
from html import escape

MINUS = "\u2212"

Point = tuple[float, float]


def num(value: float) -> str:
    """A coordinate to a tenth of a pixel: enough on any screen, and short."""
    return f"{value:.1f}"


def attrs(values: dict[str, str | float]) -> str:
    out = []
    for key, value in values.items():
        text = num(value) if isinstance(value, float) else str(value)
        out.append(f' {key.rstrip("_").replace("_", "-")}="{escape(text)}"')
    return "".join(out)


def tag(name: str, body: str | None = None, **values: str | float) -> str:
    """``<name …/>``, or with ``body`` (already SVG) ``<name …>body</name>``."""
    if body is None:
        return f"<{name}{attrs(values)}/>"
    return f"<{name}{attrs(values)}>{body}</{name}>"


def text(x: float, y: float, content: str, **values: str | float) -> str:
    return tag("text", escape(content), x=x, y=y, **values)


def element(name: str, values: dict[str, str | float], body: str | None = None) -> str:
    """:func:`tag` with its attributes as a dictionary (names as :func:`attrs` takes them)."""
    if body is None:
        return f"<{name}{attrs(values)}/>"
    return f"<{name}{attrs(values)}>{body}</{name}>"


def plate_point(p: Point, origin: Point, scale: float) -> Point:
    """A point in plate coordinates (y up) at ``origin`` in SVG coordinates (y down): the
    one place the sign of y flips."""
    return (origin[0] + p[0] * scale, origin[1] - p[1] * scale)


def line(a: Point, b: Point, **values: str | float) -> str:
    return element("line", {"x1": a[0], "y1": a[1], "x2": b[0], "y2": b[1], **values})


def circle(c: Point, r: float, **values: str | float) -> str:
    return element("circle", {"cx": c[0], "cy": c[1], "r": r, **values})


def arc_path(centre: Point, radius: float, start_deg: float, end_deg: float) -> str:
    """An arc in plate angles (counterclockwise positive) about ``centre`` in SVG
    coordinates, as a path's ``d``."""
    a0, a1 = math.radians(start_deg), math.radians(end_deg)
    x0, y0 = centre[0] + radius * math.cos(a0), centre[1] - radius * math.sin(a0)
    x1, y1 = centre[0] + radius * math.cos(a1), centre[1] - radius * math.sin(a1)
    large = 1 if abs(end_deg - start_deg) > 180 else 0
    sweep = 0 if end_deg > start_deg else 1  # SVG sweep 0 = counterclockwise on screen
    return (
        f"M{num(x0)},{num(y0)} A{num(radius)},{num(radius)} 0 {large} {sweep} {num(x1)},{num(y1)}"
    )


def arrow_document(
    width: int, height: int, title: str, desc: str, body: Iterable[str], css: str
) -> str:
    """An accessible inline SVG sized by the stylesheet, with an arrowhead marker that the
    body names as ``url(#arrow)`` (made unique per drawing, as ids are per page)."""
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


def document(
    width: int, height: int, title: str, description: str, ident: str, body: Iterable[str]
) -> str:
    """An SVG named for screen readers by its title and description."""
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width} {height}" '
        f'width="{width}" height="{height}" class="drawing {escape(ident)}" role="img" '
        f'aria-labelledby="{escape(ident)}-t {escape(ident)}-d">'
        f'<title id="{escape(ident)}-t">{escape(title)}</title>'
        f'<desc id="{escape(ident)}-d">{escape(description)}</desc>' + "".join(body) + "</svg>"
    )


def nice_ticks(low: float, high: float, count: int = 5) -> list[float]:
    """Round tick values covering [low, high] (1, 2 or 5 times a power of ten apart)."""
    if not (math.isfinite(low) and math.isfinite(high)) or high <= low:
        return [low]
    raw = (high - low) / max(count - 1, 1)
    power = 10 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
    first, last = math.floor(low / step), math.ceil(high / step)
    return [round(k * step, 12) for k in range(first, last + 1)]


def tick_label(value: float) -> str:
    return f"{value:g}".replace("-", MINUS)


def as_img(svg: str, alt: str, css_class: str) -> str:
    """The drawing as an ``<img>`` of a ``data:`` URL: WeasyPrint takes it in faster than
    inline SVG, which goes through the HTML tokenizer and the document's cascade."""
    data = base64.b64encode(svg.encode()).decode("ascii")
    return (
        f'<img class="{escape(css_class)}" src="data:image/svg+xml;base64,{data}" '
        f'alt="{escape(alt)}">'
    )
