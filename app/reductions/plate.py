"""The plate's geometry, the one statement of the sign convention every drawing uses
(docs/methods/fiducial.md): plate coordinates x to the right, y up; the marks N, W, S, E
lie counterclockwise with N on +x, W on +y. A measured cross keeps N–S along x and turns
its W arm to ``90° − ϑ`` counterclockwise from N (E opposite), so ϑ > 0 closes the first
quadrant N–O–W. Pure: plain numbers in, plain numbers out.
"""

from __future__ import annotations

import math

from app.reductions.fiducial.types import MARKS

Point = tuple[float, float]

MARK_POSITION: dict[str, Point] = {
    "N": (1.0, 0.0),
    "W": (0.0, 1.0),
    "S": (-1.0, 0.0),
    "E": (0.0, -1.0),
}
"""Unit direction of each mark from the centre O of the frame (N on +x)."""


def ccw_direction(mark: str) -> Point:
    """The counterclockwise direction at ``mark``: its position turned by +90°.

    This reproduces the method's table: q1 at N along +y, q2 at W along −x, q3 at S along
    −y, q4 at E along +x.
    """
    x, y = MARK_POSITION[mark]
    return (-y, x)


def reading_name(mark: str) -> str:
    """``q1`` … ``q4``: the reading taken at negative ``mark``."""
    return f"q{MARKS.index(mark) + 1}"


def towards(mark: str) -> str:
    """The neighbouring mark the counterclockwise direction at ``mark`` points to."""
    return MARKS[(MARKS.index(mark) + 1) % 4]


def clockwise_neighbour(mark: str) -> str:
    return MARKS[(MARKS.index(mark) - 1) % 4]


def positive_over(orientation: str, mark: str) -> str:
    """Which positive mark lies over negative ``mark`` when positive ``orientation`` lies
    over negative N. A turn of the plate keeps the marks' cyclic order, so the label moves
    by the same number of places at every mark: with E over N (the counterclockwise
    quarter turn) positive N lies over W, W over S and S over E, as in Barth's Figure 3.
    """
    return MARKS[(MARKS.index(mark) + MARKS.index(orientation)) % 4]


def cross_angles_deg(deviation_deg: float) -> dict[str, float]:
    """Where each arm of a measured cross points, in degrees counterclockwise from +x,
    when its first quadrant N–O–W is ``90° − deviation_deg``: N and S stay on the x axis,
    W and E turn together (ϑ > 0 brings W towards N)."""
    return {"N": 0.0, "W": 90.0 - deviation_deg, "S": 180.0, "E": 270.0 - deviation_deg}


def on_circle(angle_deg: float, radius: float = 1.0) -> Point:
    """The plate point at ``angle_deg`` counterclockwise from +x, ``radius`` from O."""
    a = math.radians(angle_deg)
    return (radius * math.cos(a), radius * math.sin(a))
