"""Reading a flight file: CSV in, arrays for the reduction out, or every problem found
with its line and column. No database, no web framework.

The format is described for users in docs/horizon-import.md; keep the two together.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from app.characters import text_problem
from app.horizon.flight_columns import Block, fast_block
from app.horizon.flight_dialect import (
    DELIMITERS,
    decimal_comma,
    decimal_name,
    sniff_delimiter,
    time_column,
)
from app.horizon.flight_layout import (
    FRAME,
    MAX_EXTRA_LENGTH,
    MAX_FRAME_LENGTH,
    MAX_PROBLEMS,
    NUMBER,
    OPTIONAL_COLUMNS,
    RANGES,
    FlightFileError,
    Layout,
    PointColumns,
    Problem,
    header_layout,
)
from app.reductions import horizon
from app.reductions.limits import MAX_EXPOSURES, MAX_FILM_MM

# The file's columns and problems are app.horizon.flight_layout's, named here too.
__all__ = [
    "FRAME",
    "MAX_PROBLEMS",
    "FlightFile",
    "FlightFileError",
    "PointColumns",
    "Problem",
    "count_rows",
    "decode_text",
    "is_blank_or_comment",
    "number_cell",
    "parse_flight",
]

FloatArray = NDArray[np.float64]
PROGRESS_EVERY = 1000
# Rows read a block at a time: the fast path's (app.horizon.flight_columns) unit.
BLOCK_ROWS = 1000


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


def decode_text(content: bytes) -> str:
    try:
        text = content.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = content.count(b"\n", 0, exc.start) + 1
        raise FlightFileError(
            [Problem(line, None, None, "is not UTF-8 text: save the file as UTF-8 CSV")]
        ) from exc
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise FlightFileError([Problem(line, None, None, "contains a NUL character")])
    return text


def is_blank_or_comment(row: list[str]) -> bool:
    return not row or not "".join(row).strip() or row[0].lstrip().startswith("#")


def count_rows(content: bytes) -> int:
    """Roughly how many exposures a file holds, for a progress bar, without parsing it."""
    return max(content.count(b"\n") - 1, 0)


class _Rows:
    """The exposures read so far, a block at a time, and the problems found."""

    def __init__(self, header: list[str], layout: Layout, decimal: str) -> None:
        self.header, self.layout, self.decimal = header, layout, decimal
        self.frames: list[str] = []
        self.lines: list[int] = []
        self.first_line: dict[str, int] = {}
        self.numbers: dict[str, list[FloatArray]] = {k: [] for k in ("altitude", *OPTIONAL_COLUMNS)}
        self.coordinates: list[FloatArray] = []
        self.extras: list[dict[str, str]] = []
        self.problems: list[Problem] = []
        self.total = 0

    def problem(self, p: Problem) -> None:
        self.total += 1
        if len(self.problems) < MAX_PROBLEMS:
            self.problems.append(p)

    def add(self, block: Sequence[tuple[int, list[str]]]) -> bool:
        """Read ``block``, whole columns at once if it is well formed, else row by row
        for its every problem; False once the file holds too many exposures."""
        fast = fast_block(
            block, self.header, self.layout, self.decimal, self.first_line, len(self.frames)
        )
        if fast is None:
            return self._add_rows(block)
        self.first_line.update(zip(fast.frames, fast.lines, strict=True))
        self._keep(fast)
        return True

    def _keep(self, block: Block) -> None:
        self.frames += block.frames
        self.lines += block.lines
        for name, values in block.numbers.items():
            self.numbers[name].append(values)
        self.coordinates.append(block.coordinates)
        self.extras += block.extras

    def _add_rows(self, block: Sequence[tuple[int, list[str]]]) -> bool:
        header, layout = self.header, self.layout
        kept = Block([], [], {}, np.zeros(0), [])
        numbers: dict[str, list[float]] = {k: [] for k in self.numbers}
        coordinates: list[list[float]] = []
        going = True
        for line, row in block:
            if len(row) != len(header):
                self.problem(
                    Problem(line, None, None, f"has {len(row)} fields, the header {len(header)}")
                )
                continue
            if len(self.frames) + len(kept.frames) >= MAX_EXPOSURES:
                self.problem(
                    Problem(line, None, None, f"a flight file holds {MAX_EXPOSURES} at most")
                )
                going = False
                break
            errors_before = self.total
            values = _row_values(row, header, layout, line, self.problem, self.decimal)
            frame = row[layout.frame].strip()
            if frame in self.first_line:
                self.problem(
                    Problem(
                        line,
                        layout.frame + 1,
                        FRAME,
                        f"frame {frame!r} already appears on line {self.first_line[frame]}",
                    )
                )
            elif frame:
                self.first_line[frame] = line
            if self.total == errors_before:
                kept.frames.append(frame)
                kept.lines.append(line)
                for name, value in values[0].items():
                    numbers[name].append(value)
                coordinates.append(values[1])
                kept.extras.append({name: row[c].strip() for name, c in layout.extra.items()})
        kept.numbers = {k: np.asarray(v, dtype=np.float64) for k, v in numbers.items()}
        kept.coordinates = np.asarray(coordinates, dtype=np.float64).reshape(
            len(kept.frames), 2 * len(layout.points)
        )
        self._keep(kept)
        return going

    def column(self, name: str) -> FloatArray:
        return np.concatenate(self.numbers[name]) if self.numbers[name] else np.zeros(0)


def parse_flight(
    content: bytes,
    labels: Sequence[str],
    progress: Callable[[int], None] | None = None,
) -> FlightFile:
    """The flight in ``content`` (CSV, UTF-8), its point columns naming cameras among
    ``labels``. Raises :class:`FlightFileError` listing every problem (first 50), each
    with line and column; ``progress(rows_read)`` is called every thousand rows."""
    text = decode_text(content)
    delimiter = sniff_delimiter(text)
    decimal = "," if decimal_comma(text, delimiter) else "."
    read_as = f"{DELIMITERS[delimiter]}-separated, decimal {decimal_name(decimal)}"
    reader = csv.reader(io.StringIO(text, newline=""), strict=True, delimiter=delimiter)
    header: list[str] | None = None
    header_line = 0
    read: _Rows | None = None
    block: list[tuple[int, list[str]]] = []
    rows_read = 0
    try:
        for row in reader:
            line = reader.line_num
            if is_blank_or_comment(row):
                continue
            if read is None:
                header = [cell.strip() for cell in row]
                header_line = line
                read = _Rows(header, header_layout(header, line, labels, read_as), decimal)
                continue
            rows_read += 1
            if progress is not None and rows_read % PROGRESS_EVERY == 0:
                progress(rows_read)
            block.append((line, row))
            if len(block) >= BLOCK_ROWS:
                going = read.add(block)
                block = []
                if not going:
                    break
    except csv.Error as exc:
        # The rows before the one that is not CSV are read first, for their problems.
        error = Problem(reader.line_num, None, None, f"is not valid CSV: {exc}")
        going = read is None or not block or read.add(block)
        block = []
        if read is None:
            raise FlightFileError([error]) from exc
        if going:
            read.problem(error)
    if read is not None and block:
        read.add(block)
    if read is None:
        raise FlightFileError(
            [Problem(None, None, None, "the file has no header row, and no exposures")]
        )
    if not read.frames and not read.problems:
        read.problem(Problem(header_line + 1, None, None, "the file has a header but no exposures"))
    if read.problems:
        raise FlightFileError(read.problems, read.total)
    assert header is not None
    layout = read.layout
    n = len(read.frames)
    flat = np.concatenate(read.coordinates).reshape(n, len(layout.points), 2)
    points = {label: np.full((n, width, 2), np.nan) for label, width in layout.widths.items()}
    for k, pc in enumerate(layout.points):
        points[pc.label][:, pc.index, :] = flat[:, k, :]
    return FlightFile(
        altitude_unit=layout.altitude_unit,
        header=header,
        frames=read.frames,
        lines=read.lines,
        altitude=read.column("altitude"),
        heading_deg=read.column("heading_deg"),
        asp_kappa_deg=read.column("asp_kappa_deg"),
        points_mm=points,
        point_columns=layout.points,
        altitude_u=read.column("altitude_u"),
        extra_columns=list(layout.extra),
        extra=read.extras,
        time_column=time_column(list(layout.extra)),
        delimiter=delimiter,
        decimal_mark=decimal,
    )


def number_cell(
    cell: str,
    line: int,
    column: int,
    name: str,
    bounds: tuple[float, float],
    decimal: str = ".",
) -> float | Problem:
    text = cell.strip()
    if not text:
        return math.nan
    plain = text
    if decimal == ",":
        plain = text.replace(",", ".") if "." not in text else "?"
    if not NUMBER.match(plain):
        if decimal == "," and "." in text:
            hint = "; this file writes decimals with commas, and this one has a point"
        elif "," in text:
            hint = "; use a point for decimals (or a semicolon-separated file for commas)"
        else:
            hint = ""
        return Problem(line, column + 1, name, f"{text!r} is not a number{hint}")
    value = float(plain)
    low, high = bounds
    if not low <= value <= high:
        return Problem(line, column + 1, name, f"{text} is outside {low:g} … {high:g}")
    return value


def _row_values(
    row: list[str],
    header: list[str],
    layout: Layout,
    line: int,
    problem: Callable[[Problem], None],
    decimal: str = ".",
) -> tuple[dict[str, float], list[float]]:
    frame = row[layout.frame].strip()
    if not frame:
        problem(Problem(line, layout.frame + 1, FRAME, "the frame id is empty"))
    elif len(frame) > MAX_FRAME_LENGTH:
        problem(Problem(line, layout.frame + 1, FRAME, f"at most {MAX_FRAME_LENGTH} characters"))
    elif (refused := text_problem(frame, identifier=True)) is not None:
        problem(Problem(line, layout.frame + 1, FRAME, f"the frame id {refused}"))
    values: dict[str, float] = {}
    for name, column in layout.extra.items():
        cell = row[column].strip()
        if len(cell) > MAX_EXTRA_LENGTH:
            problem(Problem(line, column + 1, name, f"at most {MAX_EXTRA_LENGTH} characters"))
        elif (refused := text_problem(cell)) is not None:
            problem(Problem(line, column + 1, name, f"the text {refused}"))
    altitude_name = header[layout.altitude]
    named = [("altitude", layout.altitude, altitude_name)] + [
        (name, layout.optional[name], header[layout.optional[name]])
        if name in layout.optional
        else (name, -1, name)
        for name in OPTIONAL_COLUMNS
    ]
    for key, column, name in named:
        if column < 0:
            values[key] = math.nan
            continue
        parsed = number_cell(row[column], line, column, name, RANGES[name], decimal)
        if isinstance(parsed, Problem):
            problem(parsed)
            parsed = math.nan
        values[key] = parsed
    coordinates: list[float] = []
    bounds = (-MAX_FILM_MM, MAX_FILM_MM)
    given = 0
    unreadable = False
    for pc in layout.points:
        x = number_cell(row[pc.x], line, pc.x, header[pc.x], bounds, decimal)
        y = number_cell(row[pc.y], line, pc.y, header[pc.y], bounds, decimal)
        for parsed in (x, y):
            if isinstance(parsed, Problem):
                problem(parsed)
        if isinstance(x, Problem) or isinstance(y, Problem):
            coordinates += [math.nan, math.nan]
            unreadable = True
            continue
        if math.isnan(x) != math.isnan(y):
            empty, column = (pc.x, pc.y) if math.isnan(x) else (pc.y, pc.x)
            problem(
                Problem(
                    line,
                    empty + 1,
                    header[empty],
                    f"is empty but {header[column]} is not: give both coordinates of a "
                    "point, or neither",
                )
            )
            unreadable = True
        coordinates += [x, y]
        if not math.isnan(x) and not math.isnan(y):
            given += 1
    # The reduction's own check, here so that a file's every problem is found in one pass.
    if not unreadable and given < 2:
        problem(Problem(line, None, None, f"needs at least 2 horizon points in all, has {given}"))
    return values, coordinates
