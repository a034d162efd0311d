"""What a flight file is read into, and where a file is wrong: the exposures as arrays
for the reduction, and each problem with its line and column. No parsing here (see
flight_csv), no database, no web framework."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from app.horizon.flight_dialect import DELIMITERS, decimal_name
from app.reductions import horizon

FloatArray = NDArray[np.float64]

# A file's problems are reported together, up to this many (and how many there were).
MAX_PROBLEMS = 50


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
class FlightFile:
    """The exposures of a flight file, as arrays over exposures (NaN: not given)."""

    altitude_unit: Literal["ft", "m"]
    header: list[str]
    frames: list[str]
    lines: list[int]
    altitude: FloatArray
    heading_deg: FloatArray
    asp_kappa_deg: FloatArray
    points_mm: dict[str, FloatArray]
    point_columns: list[PointColumns] = field(default_factory=list)
    # The flying height's standard uncertainty (altitude unit; NaN: not stated).
    altitude_u: FloatArray = field(default_factory=lambda: np.zeros(0))
    # The other columns, kept per exposure as text ({name: cell}), and their names.
    extra_columns: list[str] = field(default_factory=list)
    extra: list[dict[str, str]] = field(default_factory=list)
    time_column: str | None = None
    delimiter: str = ","
    decimal_mark: str = "."

    def __len__(self) -> int:
        return len(self.frames)

    def batch(self) -> horizon.ExposureBatch:
        scale = horizon.METRES_PER_FOOT if self.altitude_unit == "ft" else 1.0
        altitude_u = self.altitude_u if len(self.altitude_u) == len(self) else None
        return horizon.ExposureBatch(
            ids=tuple(self.frames),
            altitude_m=self.altitude * scale,
            heading_deg=self.heading_deg,
            asp_kappa_deg=self.asp_kappa_deg,
            points_mm=self.points_mm,
            altitude_u_m=None if altitude_u is None else altitude_u * scale,
        )

    def read_as(self) -> str:
        """How the file was read, in words."""
        return f"{DELIMITERS[self.delimiter]}-separated, decimal {decimal_name(self.decimal_mark)}"

    def locate(self, field_path: str, message: str) -> Problem:
        """The line and column of a field the reduction names (``exposures[3]…``)."""
        match = re.match(r"^exposures\[(\d+)\]\.(\w+)(?:\.([^\[]+)\[(\d+)\])?", field_path)
        if match is None or int(match[1]) >= len(self.lines):
            return Problem(None, None, None, f"{field_path}: {message}")
        line = self.lines[int(match[1])]
        name = match[2]
        if name == "points_mm" and match[3] is not None:
            for pc in self.point_columns:
                if pc.label == match[3] and pc.index == int(match[4]):
                    return Problem(line, pc.x + 1, self.header[pc.x], message)
        if name == "altitude_m":
            name = f"altitude_{self.altitude_unit}"
        if name == "points_mm":
            return Problem(line, None, None, message)
        if name in self.header:
            column = self.header.index(name)
            return Problem(line, column + 1, name, message)
        return Problem(line, None, None, message)
