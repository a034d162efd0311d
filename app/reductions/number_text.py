"""Numbers as people read them on pages and certificates: never in exponent notation
(``5e-05``), and long runs of digits grouped in threes from the decimal point, as the SI
Brochure (9th ed., §5.4.4) writes them: ``0.000 05``, ``12 345.6``. A group of four digits
is not split (``0.0454``, ``5000``). The space is U+202F, narrow and no-break, so a
number never breaks across lines.
"""

from __future__ import annotations

import math
from decimal import Decimal

GROUP_SPACE = "\u202f"
MINUS = "\u2212"


def _group(digits: str, *, from_left: bool) -> str:
    if len(digits) <= 4:
        return digits
    if from_left:
        groups = [digits[i : i + 3] for i in range(0, len(digits), 3)]
    else:
        head = len(digits) % 3 or 3
        groups = [digits[:head]] + [digits[i : i + 3] for i in range(head, len(digits), 3)]
    return GROUP_SPACE.join(groups)


def grouped(text: str) -> str:
    """A fixed-point decimal string (``-0.00005``) with its digits grouped, U+2212 for
    minus."""
    sign = MINUS if text.startswith("-") else ""
    whole, _, fraction = text.lstrip("+-").partition(".")
    out = _group(whole, from_left=False)
    if fraction:
        out += "." + _group(fraction, from_left=True)
    return sign + out


def plain(value: float | int | None) -> str:
    """The value as it was given, in fixed point and grouped: the shortest decimal that
    reads back as the same float, as Python would print it but never in exponent
    notation (``5e-05`` → ``0.000 05``, ``0.0454`` → ``0.0454``, ``12.0`` → ``12.0``).
    None and non-finite values are "—"."""
    if value is None or not math.isfinite(value):
        return "—"
    if isinstance(value, int):
        return grouped(str(value))
    return grouped(fixed_point(value))


def fixed_point(value: float) -> str:
    """The shortest decimal that reads back as the same float, in fixed point and not
    grouped (``5e-05`` → ``0.00005``): what a form field is filled with, so that it is
    taken back as it is."""
    text = format(Decimal(repr(float(value))), "f")
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def whole(value: float) -> str:
    """A whole number, rounded and grouped: ``5000``, ``20 000``."""
    return grouped(f"{round(value):d}")
