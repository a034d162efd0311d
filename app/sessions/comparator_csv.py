"""Comparator coordinates from a CSV file as comparators export them, every problem placed
by line and column. No database, no web framework.

A header row names the columns: ``mark``, ``x``, ``y`` (mm), and optionally ``position``
(0, 90, 180 or 270: how far the plate was turned). A mark is the maker's number (1–8,
through the camera's numbering) or its name (N, W, S, E, NW, SW, SE, NE). Without a
``position`` column the whole file is one plate position, the one the uploader names.
Commas, semicolons or tabs separate the cells; a ``#`` line is a comment.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from app.cameras.fiducial_numbering import MARK_NAMES
from app.reductions.limits import MAX_COMPARATOR_MM

MAX_BYTES = 256 * 1024
MAX_PROBLEMS = 50
COLUMNS = ("mark", "x", "y")
POSITION = "position"
POSITIONS = (0, 90, 180, 270)
NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


@dataclass(frozen=True)
class Problem:
    """Where the file is wrong: line and column from 1 (None: the whole file or line)."""

    line: int | None
    column: int | None
    column_name: str | None
    rule: str
    message: str

    @property
    def field(self) -> str:
        """The problem's place as an API field path: ``file[line].column``."""
        if self.line is None:
            return "file"
        return f"file[{self.line}]" + (f".{self.column_name}" if self.column_name else "")

    def __str__(self) -> str:
        where = []
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.column is not None:
            where.append(f"column {self.column} ({self.column_name})")
        return (", ".join(where) + ": " if where else "") + self.message


class ComparatorFileError(ValueError):
    def __init__(self, problems: Sequence[Problem]) -> None:
        self.problems = tuple(problems[:MAX_PROBLEMS])
        super().__init__(str(self.problems[0]) if self.problems else "invalid file")


@dataclass(frozen=True)
class PlatePosition:
    """One plate position's coordinates, by mark name, and the lines they came from."""

    position_deg: int
    coordinates_mm: dict[str, tuple[float, float]]
    lines: dict[str, int]


def _decode(content: bytes) -> str:
    if len(content) > MAX_BYTES:
        raise ComparatorFileError(
            [Problem(None, None, None, "max_size", f"at most {MAX_BYTES // 1024} kB")]
        )
    try:
        text = content.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = content.count(b"\n", 0, exc.start) + 1
        raise ComparatorFileError(
            [Problem(line, None, None, "utf8", "is not UTF-8 text: save the file as UTF-8 CSV")]
        ) from exc
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise ComparatorFileError([Problem(line, None, None, "nul", "contains a NUL character")])
    return text


def _dialect(text: str) -> str:
    first = next((line for line in text.splitlines() if line.strip()), "")
    return max((";", "\t", ","), key=first.count) if first else ","


def _mark(cell: str, line: int, column: int, numbering: Mapping[int, str]) -> str | Problem:
    text = cell.strip().upper()
    if text in MARK_NAMES:
        return text
    if text.isdigit():
        number = int(text)
        if number in numbering:
            return numbering[number]
        if not numbering:
            message = (
                f"mark {number}: the camera record does not number its marks; give the "
                "names (N, W, S, E, NW, SW, SE, NE) or number the marks on the camera first"
            )
        else:
            message = f"the camera has no mark {number}: its numbers are " + ", ".join(
                str(n) for n in sorted(numbering)
            )
        return Problem(line, column, "mark", "mark", message)
    return Problem(
        line,
        column,
        "mark",
        "mark",
        f"{cell.strip()!r} is not a mark: give its number or one of {', '.join(MARK_NAMES)}",
    )


def _number(cell: str, line: int, column: int, name: str) -> float | Problem:
    text = cell.strip()
    if not text:
        return Problem(line, column, name, "required", "is empty")
    if not NUMBER.match(text):
        hint = "; use a point for decimals" if "," in text else ""
        return Problem(line, column, name, "number", f"{text!r} is not a number{hint}")
    value = float(text)
    if not math.isfinite(value) or abs(value) >= MAX_COMPARATOR_MM:
        return Problem(
            line,
            column,
            name,
            "range",
            f"{text} mm is beyond a comparator's ±{MAX_COMPARATOR_MM:g} mm",
        )
    return value


def _position(cell: str, line: int, column: int) -> int | Problem:
    text = cell.strip().rstrip("°")
    if text.isdigit() and int(text) in POSITIONS:
        return int(text)
    return Problem(
        line, column, POSITION, "position", f"{cell.strip()!r}: the position is 0, 90, 180 or 270"
    )


def _header(row: list[str], line: int) -> dict[str, int]:
    names = [cell.strip().lower() for cell in row]
    columns = {name: i for i, name in enumerate(names) if name}
    missing = [c for c in COLUMNS if c not in columns]
    if missing:
        raise ComparatorFileError(
            [
                Problem(
                    line,
                    None,
                    None,
                    "header",
                    f"the header row needs the columns mark, x and y (and may have position); "
                    f"{', '.join(missing)} {'is' if len(missing) == 1 else 'are'} missing",
                )
            ]
        )
    return columns


def parse_comparator_csv(
    content: bytes, numbering: Mapping[int, str], position_deg: int = 0
) -> list[PlatePosition]:
    """The plate positions of the file, in the order they first appear.

    ``numbering`` maps the camera's mark numbers to names; ``position_deg`` is the position
    of a file without a ``position`` column. Raises :class:`ComparatorFileError` with every
    problem found (up to 50), so that nothing of a bad file is stored.
    """
    text = _decode(content)
    reader = csv.reader(io.StringIO(text), delimiter=_dialect(text))
    problems: list[Problem] = []
    columns: dict[str, int] | None = None
    found: dict[int, PlatePosition] = {}
    for line, row in enumerate(reader, start=1):
        if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
            continue
        if columns is None:
            columns = _header(row, line)
            continue
        cells = {name: row[i] if i < len(row) else "" for name, i in columns.items()}
        mark = _mark(cells["mark"], line, columns["mark"] + 1, numbering)
        x = _number(cells["x"], line, columns["x"] + 1, "x")
        y = _number(cells["y"], line, columns["y"] + 1, "y")
        position: int | Problem = position_deg
        if POSITION in columns:
            position = _position(cells[POSITION], line, columns[POSITION] + 1)
        row_problems = [v for v in (mark, x, y, position) if isinstance(v, Problem)]
        if row_problems:
            problems += row_problems
            continue
        assert isinstance(mark, str) and isinstance(x, float) and isinstance(y, float)
        assert isinstance(position, int)
        plate = found.setdefault(position, PlatePosition(position, {}, {}))
        if mark in plate.coordinates_mm:
            problems.append(
                Problem(
                    line,
                    columns["mark"] + 1,
                    "mark",
                    "duplicate",
                    f"{mark} was given already on line {plate.lines[mark]}"
                    + (f" for position {position}°" if POSITION in columns else ""),
                )
            )
            continue
        plate.coordinates_mm[mark] = (x, y)
        plate.lines[mark] = line
    if columns is None:
        problems.append(Problem(None, None, None, "empty", "the file holds no header and no marks"))
    elif not found and not problems:
        problems.append(Problem(None, None, None, "empty", "the file holds no marks"))
    if problems:
        raise ComparatorFileError(problems)
    return list(found.values())
