"""The maker's numbers of a camera's fiducial marks, and the names camcal gives them.

Reports number the marks 1–8, and each maker numbers them differently; camcal names them
N, W, S, E (midside: +x, +y, −x, −y) and NW, SW, SE, NE (the corners between them), as
fiducial-calibration.md does. A camera record maps its numbers to these names once, so
that the entry screens, a comparator's CSV and the certificate can show both.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

MarkName = Literal["N", "W", "S", "E", "NW", "SW", "SE", "NE"]
MIDSIDE_MARKS: tuple[MarkName, ...] = ("N", "W", "S", "E")
CORNER_MARKS: tuple[MarkName, ...] = ("NW", "SW", "SE", "NE")
MARK_NAMES: tuple[MarkName, ...] = MIDSIDE_MARKS + CORNER_MARKS
NUMBERS = tuple(range(1, 9))

MARKS_OF_LAYOUT: Mapping[str, tuple[MarkName, ...]] = {
    "side": MIDSIDE_MARKS,
    "corner": CORNER_MARKS,
    "side_and_corner": MARK_NAMES,
}
"""The marks a camera of each fiducial layout has (the values of ``FiducialLayout``)."""


def numbering_problem(layout: str, numbering: Mapping[int, str]) -> str | None:
    """Why ``numbering`` (maker's number → name) does not fit a camera of ``layout``, or None.

    Each of the layout's marks has exactly one number, and no number names a mark the
    layout does not have.
    """
    marks = MARKS_OF_LAYOUT[layout]
    foreign = sorted({name for name in numbering.values() if name not in marks})
    if foreign:
        return (
            f"a camera with marks at the {layout.replace('_', ' and ')} has no mark "
            f"{', '.join(foreign)}: its marks are {', '.join(marks)}"
        )
    names = list(numbering.values())
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        return f"mark {twice[0]} has more than one number"
    missing = [m for m in marks if m not in names]
    if missing:
        verb = "has" if len(missing) == 1 else "have"
        return f"give every mark its number: {', '.join(missing)} {verb} none"
    return None


def number_of(numbering: Mapping[int, str] | Mapping[str, str] | None) -> dict[str, int]:
    """Name → maker's number (empty without a numbering). Stored JSON has string keys."""
    if not numbering:
        return {}
    return {name: int(number) for number, name in numbering.items()}


def name_of(numbering: Mapping[int, str] | Mapping[str, str] | None) -> dict[int, str]:
    """Maker's number → name (empty without a numbering)."""
    return {number: name for name, number in number_of(numbering).items()}
