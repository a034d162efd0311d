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
from app.horizon.flight_dialect import (
    DELIMITERS,
    decimal_comma,
    decimal_name,
    sniff_delimiter,
    time_column,
)
from app.reductions import horizon
from app.reductions.limits import MAX_ALTITUDE_FT, MAX_EXPOSURES, MAX_FILM_MM

FloatArray = NDArray[np.float64]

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
PROGRESS_EVERY = 1000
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
    return not row or all(not cell.strip() for cell in row) or row[0].lstrip().startswith("#")


def count_rows(content: bytes) -> int:
    """Roughly how many exposures a file holds, for a progress bar, without parsing it."""
    return max(content.count(b"\n") - 1, 0)


@dataclass
class _Layout:
    frame: int
    altitude: int
    altitude_unit: Literal["ft", "m"]
    optional: dict[str, int]
    points: list[PointColumns]
    widths: dict[str, int]
    extra: dict[str, int] = field(default_factory=dict)


def _layout(header: list[str], line: int, labels: Sequence[str], read_as: str) -> _Layout:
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
    return _Layout(
        frame=frame,
        altitude=altitude[0],
        altitude_unit=ALTITUDE_COLUMNS[header[altitude[0]]],
        optional=optional,
        points=points,
        widths=widths,
        extra=extra,
    )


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
    problems: list[Problem] = []
    total_problems = 0

    def problem(p: Problem) -> None:
        nonlocal total_problems
        total_problems += 1
        if len(problems) < MAX_PROBLEMS:
            problems.append(p)

    header: list[str] | None = None
    header_line = 0
    layout: _Layout | None = None
    frames: list[str] = []
    lines: list[int] = []
    first_line: dict[str, int] = {}
    numbers: dict[str, list[float]] = {"altitude": [], **{n: [] for n in OPTIONAL_COLUMNS}}
    coordinates: list[list[float]] = []
    extras: list[dict[str, str]] = []
    rows_read = 0
    try:
        for row in reader:
            line = reader.line_num
            if is_blank_or_comment(row):
                continue
            if layout is None:
                header = [cell.strip() for cell in row]
                header_line = line
                layout = _layout(header, line, labels, read_as)
                continue
            assert header is not None
            rows_read += 1
            if progress is not None and rows_read % PROGRESS_EVERY == 0:
                progress(rows_read)
            if len(row) != len(header):
                problem(
                    Problem(line, None, None, f"has {len(row)} fields, the header {len(header)}")
                )
                continue
            if len(frames) >= MAX_EXPOSURES:
                problem(Problem(line, None, None, f"a flight file holds {MAX_EXPOSURES} at most"))
                break
            errors_before = total_problems
            values = _row_values(row, header, layout, line, problem, decimal)
            frame = row[layout.frame].strip()
            if frame in first_line:
                problem(
                    Problem(
                        line,
                        layout.frame + 1,
                        FRAME,
                        f"frame {frame!r} already appears on line {first_line[frame]}",
                    )
                )
            elif frame:
                first_line[frame] = line
            if total_problems == errors_before:
                frames.append(frame)
                lines.append(line)
                for name, value in values[0].items():
                    numbers[name].append(value)
                coordinates.append(values[1])
                extras.append({name: row[c].strip() for name, c in layout.extra.items()})
    except csv.Error as exc:
        problem(Problem(reader.line_num, None, None, f"is not valid CSV: {exc}"))
    if layout is None and not problems:
        problem(Problem(None, None, None, "the file has no header row, and no exposures"))
    if layout is not None and not frames and not problems:
        problem(Problem(header_line + 1, None, None, "the file has a header but no exposures"))
    if problems:
        raise FlightFileError(problems, total_problems)
    assert layout is not None and header is not None
    n = len(frames)
    flat = np.asarray(coordinates, dtype=np.float64).reshape(n, len(layout.points), 2)
    points = {label: np.full((n, width, 2), np.nan) for label, width in layout.widths.items()}
    for k, pc in enumerate(layout.points):
        points[pc.label][:, pc.index, :] = flat[:, k, :]
    return FlightFile(
        altitude_unit=layout.altitude_unit,
        header=header,
        frames=frames,
        lines=lines,
        altitude=np.asarray(numbers["altitude"], dtype=np.float64),
        heading_deg=np.asarray(numbers["heading_deg"], dtype=np.float64),
        asp_kappa_deg=np.asarray(numbers["asp_kappa_deg"], dtype=np.float64),
        points_mm=points,
        point_columns=layout.points,
        altitude_u=np.asarray(numbers["altitude_u"], dtype=np.float64),
        extra_columns=list(layout.extra),
        extra=extras,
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
    layout: _Layout,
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
