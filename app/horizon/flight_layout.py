"""The columns of a flight file: which the header names, what each must hold, and the
problems found, each with its line and column. No database, no web framework.

The format is described for users in docs/horizon-import.md; keep the two together.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from app.reductions import horizon
from app.reductions.limits import MAX_ALTITUDE_FT

FRAME = "frame"
ALTITUDE_COLUMNS: dict[str, Literal["ft", "m"]] = {"altitude_ft": "ft", "altitude_m": "m"}
ALTITUDE_U_COLUMNS: dict[str, Literal["ft", "m"]] = {"altitude_u_ft": "ft", "altitude_u_m": "m"}
OPTIONAL_COLUMNS = ("heading_deg", "asp_kappa_deg", "altitude_u")
# Any other column is the exposure's metadata (time, strip, photo number …), kept as text.
EXTRA_COLUMN = re.compile(r"^[A-Za-z][A-Za-z0-9 _()/#.:-]{0,39}$")
# Names that are the service's own, misspelt: refused rather than kept as metadata.
RESERVED = re.compile(r"^(altitude|heading|asp_)|(_mm|mm|_deg|_ft|_arcsec)$", re.IGNORECASE)
MAX_EXTRA_LENGTH = 100
POINT_COLUMN = re.compile(r"^(?P<label>[A-Za-z0-9_-]+)\.(?P<axis>[xy])(?P<k>[1-9][0-9]?)_mm$")
# Plain decimal numbers only: float() would also take "1_000", "nan" and "infinity".
NUMBER = re.compile(r"^[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?$")
MAX_PROBLEMS = 50
MAX_FRAME_LENGTH = 40
RANGES = {
    "altitude_ft": (0.0, MAX_ALTITUDE_FT),
    "altitude_m": (0.0, MAX_ALTITUDE_FT * horizon.METRES_PER_FOOT),
    "heading_deg": (-360.0, 720.0),
    "asp_kappa_deg": (-360.0, 360.0),
    "altitude_u_ft": (0.0, MAX_ALTITUDE_FT),
    "altitude_u_m": (0.0, MAX_ALTITUDE_FT * horizon.METRES_PER_FOOT),
}


@dataclass(frozen=True)
class Problem:
    """Where a file is wrong: line and column from 1 (None: the whole file, or row)."""

    line: int | None
    column: int | None
    column_name: str | None
    message: str

    def as_dict(self) -> dict[str, object]:
        return {
            "line": self.line,
            "column": self.column,
            "column_name": self.column_name,
            "message": self.message,
        }


class FlightFileError(ValueError):
    def __init__(self, problems: Sequence[Problem], total: int | None = None) -> None:
        self.problems = tuple(problems[:MAX_PROBLEMS])
        self.total = max(total or len(problems), len(self.problems))
        first = self.problems[0] if self.problems else Problem(None, None, None, "invalid file")
        super().__init__(_describe(first))


def _describe(problem: Problem) -> str:
    where = []
    if problem.line is not None:
        where.append(f"line {problem.line}")
    if problem.column is not None:
        where.append(f"column {problem.column} ({problem.column_name})")
    return (", ".join(where) + ": " if where else "") + problem.message


@dataclass(frozen=True)
class PointColumns:
    label: str
    index: int
    x: int
    y: int


@dataclass
class Layout:
    frame: int
    altitude: int
    altitude_unit: Literal["ft", "m"]
    optional: dict[str, int]
    points: list[PointColumns]
    widths: dict[str, int]
    extra: dict[str, int] = field(default_factory=dict)


def header_layout(header: list[str], line: int, labels: Sequence[str], read_as: str) -> Layout:
    problems: list[Problem] = []

    def at(column: int, message: str) -> None:
        problems.append(Problem(line, column + 1, header[column] or None, message))

    seen: dict[str, int] = {}
    axes: dict[tuple[str, int], dict[str, int]] = {}
    altitude: list[int] = []
    optional: dict[str, int] = {}
    extra: dict[str, int] = {}
    altitude_u: list[int] = []
    frame = -1
    for column, name in enumerate(header):
        if name in seen:
            at(column, f"repeats column {seen[name] + 1}")
            continue
        seen[name] = column
        point = POINT_COLUMN.match(name)
        if name == FRAME:
            frame = column
        elif name in ALTITUDE_COLUMNS:
            altitude.append(column)
        elif name in OPTIONAL_COLUMNS:
            optional[name] = column
        elif name in ALTITUDE_U_COLUMNS:
            altitude_u.append(column)
        elif point is not None:
            label = point["label"]
            if label not in labels:
                known = ", ".join(labels) or "none registered"
                at(column, f"there is no horizon camera labelled {label!r} (known: {known})")
                continue
            axes.setdefault((label, int(point["k"]) - 1), {})[point["axis"]] = column
        elif not name:
            at(column, "has no name")
        elif EXTRA_COLUMN.match(name) and not RESERVED.search(name):
            extra[name] = column
        else:
            at(
                column,
                "is not a column of a flight file (frame, altitude_ft or altitude_m, "
                "altitude_u_ft or altitude_u_m, heading_deg, asp_kappa_deg, "
                "<camera>.x<k>_mm, <camera>.y<k>_mm; any other column is kept as the "
                "exposure's metadata if its name is up to 40 letters, digits, spaces and "
                f"_()/#.:- and does not look like one of these); the file was read as {read_as}",
            )
    if frame < 0:
        problems.append(Problem(line, None, None, "the header has no 'frame' column"))
    if len(altitude) != 1:
        problems.append(
            Problem(
                line,
                altitude[1] + 1 if len(altitude) > 1 else None,
                header[altitude[1]] if len(altitude) > 1 else None,
                "give exactly one altitude column: altitude_ft or altitude_m (cells may be empty)",
            )
        )
    points: list[PointColumns] = []
    widths: dict[str, int] = {}
    for (label, index), pair in sorted(axes.items()):
        for axis, other in (("x", "y"), ("y", "x")):
            if axis in pair and other not in pair:
                at(pair[axis], f"has no partner column {label}.{other}{index + 1}_mm")
        if "x" in pair and "y" in pair:
            points.append(PointColumns(label, index, pair["x"], pair["y"]))
            widths[label] = max(widths.get(label, 0), index + 1)
    for label, width in widths.items():
        have = {p.index for p in points if p.label == label}
        for missing in sorted(set(range(width)) - have):
            problems.append(
                Problem(
                    line,
                    None,
                    None,
                    f"camera {label!r} has point columns up to {width} but none for point "
                    f"{missing + 1} ({label}.x{missing + 1}_mm, {label}.y{missing + 1}_mm)",
                )
            )
    if altitude and altitude_u:
        unit = ALTITUDE_COLUMNS[header[altitude[0]]]
        for column in altitude_u:
            if ALTITUDE_U_COLUMNS[header[column]] != unit:
                at(column, f"must be in the altitude's unit: altitude_u_{unit}")
        if len(altitude_u) > 1:
            at(altitude_u[1], "give one altitude uncertainty column")
        else:
            optional["altitude_u"] = altitude_u[0]
    if not points and not problems:
        problems.append(
            Problem(
                line,
                None,
                None,
                "the header has no point columns (<camera>.x1_mm, …); the file was read "
                f"as {read_as}",
            )
        )
    if problems:
        raise FlightFileError(problems)
    return Layout(
        frame=frame,
        altitude=altitude[0],
        altitude_unit=ALTITUDE_COLUMNS[header[altitude[0]]],
        optional=optional,
        points=points,
        widths=widths,
        extra=extra,
    )
