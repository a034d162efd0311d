"""The small SVG toolkit of camcal's drawings (issue #12 asks for one): elements with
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
