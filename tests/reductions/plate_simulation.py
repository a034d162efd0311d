"""Forward model of the fiducial plates, one plate at a time, in plain arithmetic.

A second implementation, written step by step as the technician works, beside the
vectorised one in app.validation.fiducial_cases that ``camcal validate`` ships; the tests
check that the two agree and then reduce what this one reads. Nothing here uses the
reduction's formulas; only :func:`as_reading_set` knows its input types.

Coordinates are those of the microscope stage, in mm. Unless ``frame_rad`` says
otherwise its x axis bisects the fiducial cross: N–S points at +ϑ/2, W–E at 90° − ϑ/2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from app.reductions.fiducial import Orientation, Reading, ReadingSet, ReadingUnit

Point = tuple[float, float]
ORDER = ("N", "W", "S", "E")
QUARTER_TURNS = {"N": 0, "E": 1, "S": 2, "W": -1}
ARCSEC = math.pi / (180.0 * 3600.0)


def rotate(point: Point, angle_rad: float, centre: Point = (0.0, 0.0)) -> Point:
    x, y = point[0] - centre[0], point[1] - centre[1]
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return (centre[0] + c * x - s * y, centre[1] + s * x + c * y)


def mirror(point: Point) -> Point:
    """Reflection in the plate's y axis: how a contact print sees the negative."""
    return (-point[0], point[1])


@dataclass(frozen=True)
class Plate:
    """A calibration negative: its four marks on a cross whose first quadrant is 90° − ϑ."""

    theta_rad: float
    s_ac_mm: float
    s_bd_mm: float
    n_fraction: float = 0.5
    w_fraction: float = 0.5
    origin_mm: Point = (0.0, 0.0)
    frame_rad: float = 0.0

    def marks(self) -> dict[str, Point]:
        ns = self.frame_rad + self.theta_rad / 2.0
        we = self.frame_rad + math.pi / 2.0 - self.theta_rad / 2.0
        ox, oy = self.origin_mm

        def at(angle: float, distance: float) -> Point:
            return (ox + distance * math.cos(angle), oy + distance * math.sin(angle))

        return {
            "N": at(ns, self.n_fraction * self.s_ac_mm),
            "W": at(we, self.w_fraction * self.s_bd_mm),
            "S": at(ns + math.pi, (1.0 - self.n_fraction) * self.s_ac_mm),
            "E": at(we + math.pi, (1.0 - self.w_fraction) * self.s_bd_mm),
        }


def read(negative: dict[str, Point], covering: dict[str, Point]) -> tuple[float, ...]:
    """q1..q4 exactly as the method's table: +y at N, −x at W, −y at S, +x at E."""
    return (
        covering["N"][1] - negative["N"][1],
        -(covering["W"][0] - negative["W"][0]),
        -(covering["S"][1] - negative["S"][1]),
        covering["E"][0] - negative["E"][0],
    )


def read_tangentially(negative: dict[str, Point], covering: dict[str, Point]) -> tuple[float, ...]:
    """q1..q4 along each mark's own counterclockwise tangent (square to its diagonal)."""
    ax, ay = negative["N"][0] - negative["S"][0], negative["N"][1] - negative["S"][1]
    bx, by = negative["W"][0] - negative["E"][0], negative["W"][1] - negative["E"][1]
    tn = (-ay / math.hypot(ax, ay), ax / math.hypot(ax, ay))
    tw = (-by / math.hypot(bx, by), bx / math.hypot(bx, by))
    out = []
    for mark, (tx, ty), sign in (("N", tn, 1), ("W", tw, 1), ("S", tn, -1), ("E", tw, -1)):
        dx = covering[mark][0] - negative[mark][0]
        dy = covering[mark][1] - negative[mark][1]
        out.append(sign * (dx * tx + dy * ty))
    return tuple(out)


def positive_over_negative(
    plate: Plate,
    orientation: str,
    offset_rad: float,
    centre_mm: Point,
    shift_mm: Point,
) -> dict[str, Point]:
    """Where each positive image lies, keyed by the negative mark it covers.

    The print is the negative's mirror image; turned over onto the negative, emulsion to
    emulsion, it is mirrored back and its images coincide. It is then turned
    counterclockwise by a quarter-turn multiple (positive ``orientation`` over negative N)
    plus ``offset_rad`` about ``centre_mm``, and shifted by ``shift_mm``.
    """
    turns = QUARTER_TURNS[orientation]
    angle = turns * math.pi / 2.0 + offset_rad
    covering: dict[str, Point] = {}
    marks = plate.marks()
    for j, name in enumerate(ORDER):
        printed = mirror(marks[name])
        laid = mirror(printed)
        turned = rotate(laid, angle, centre_mm)
        covering[ORDER[(j + turns) % 4]] = (turned[0] + shift_mm[0], turned[1] + shift_mm[1])
    return covering


def superposition_readings(
    plate: Plate,
    orientation: str,
    offset_rad: float,
    centre_mm: Point = (0.0, 0.0),
    shift_mm: Point = (0.0, 0.0),
    *,
    tangential: bool = False,
) -> tuple[float, ...]:
    covering = positive_over_negative(plate, orientation, offset_rad, centre_mm, shift_mm)
    reader = read_tangentially if tangential else read
    return reader(plate.marks(), covering)


def master_readings(
    plate: Plate,
    deviation_rad: float,
    rotation_rad: float,
    centre_mm: Point = (0.0, 0.0),
    *,
    kind: str = "lines",
    radius_mm: float = 113.0,
) -> tuple[float, ...]:
    """Readings against a master whose quadrant over N–O–W is 90° − ϑ_m.

    ``kind="lines"``: a cross of two straight lines through ``centre_mm``, read from each
    mark along the stage direction to the line. ``kind="marks"``: four point marks at
    ``radius_mm`` from the centre, read like the positive's images.
    """
    ns = rotation_rad + deviation_rad / 2.0
    we = rotation_rad + math.pi / 2.0 - deviation_rad / 2.0
    negative = plate.marks()
    cx, cy = centre_mm
    if kind == "marks":
        covering = {
            "N": rotate((cx + radius_mm, cy), ns, centre_mm),
            "W": rotate((cx + radius_mm, cy), we, centre_mm),
            "S": rotate((cx + radius_mm, cy), ns + math.pi, centre_mm),
            "E": rotate((cx + radius_mm, cy), we + math.pi, centre_mm),
        }
        return read(negative, covering)
    covering = {}
    for mark in ("N", "S"):
        x = negative[mark][0]
        covering[mark] = (x, cy + (x - cx) * math.tan(ns))
    for mark in ("W", "E"):
        y = negative[mark][1]
        covering[mark] = (cx + (y - cy) / math.tan(we), y)
    return read(negative, covering)


def comparator_coordinates(plate: Plate) -> tuple[Point, Point, Point, Point]:
    marks = plate.marks()
    return (marks["N"], marks["W"], marks["S"], marks["E"])


def plates(
    max_theta_arcsec: float = 120.0,
    max_difference_mm: float = 1.0,
) -> st.SearchStrategy[Plate]:
    """Negatives of 150–230 mm with |ϑ| ≤ 2′ and diagonals differing by up to 1 mm."""
    return st.builds(
        lambda theta, s, difference, fn, fw, ox, oy: Plate(
            theta * ARCSEC, s + difference / 2.0, s - difference / 2.0, fn, fw, (ox, oy)
        ),
        st.floats(-max_theta_arcsec, max_theta_arcsec),
        st.floats(150.0, 230.0),
        st.floats(-max_difference_mm, max_difference_mm),
        st.floats(0.45, 0.55),
        st.floats(0.45, 0.55),
        st.floats(-2.0, 2.0),
        st.floats(-2.0, 2.0),
    )


points = st.tuples(st.floats(-30.0, 30.0), st.floats(-30.0, 30.0))
shifts = st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
offsets_rad = st.floats(-1.0, 1.0).map(math.radians)


def as_reading_set(
    orientation: str,
    values: Sequence[float] | NDArray[np.float64],
    unit: str = "mm",
    label: str = "",
) -> ReadingSet:
    """Four simulated readings as the reduction's input."""
    r = [Reading(value=float(v)) for v in values]
    return ReadingSet(Orientation(orientation), ReadingUnit(unit), (r[0], r[1], r[2], r[3]), label)
