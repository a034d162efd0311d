"""Reading a mount calibration's exposures from a CSV file (the browser's form), with
every problem placed by line and column. No database, no web framework.

One row per exposure of known vertical: ``frame``, ``altitude_ft`` or ``altitude_m``,
then ``roll_deg`` and ``pitch_deg`` or ``vertical_x``, ``vertical_y``, ``vertical_z``,
then the horizon camera's points ``x1_mm``, ``y1_mm``, ``x2_mm``, ``y2_mm``, …
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from typing import Any

from app.horizon.flight_csv import (
    FlightFileError,
    Problem,
    decode_text,
    is_blank_or_comment,
    number_cell,
)
from app.reductions.limits import MAX_FILM_MM

SCALARS = ("altitude_ft", "altitude_m", "roll_deg", "pitch_deg")
VERTICAL = ("vertical_x", "vertical_y", "vertical_z")
POINT = re.compile(r"^(?P<axis>[xy])(?P<k>[1-9][0-9]?)_mm$")
BOUNDS = {
    "altitude_ft": (0.0, 100_000.0),
    "altitude_m": (0.0, 30_480.0),
    "roll_deg": (-90.0, 90.0),
    "pitch_deg": (-90.0, 90.0),
}


@dataclass
class StandFile:
    """The exposures in MountExposureIn's shape, and where each field came from."""

    exposures: list[dict[str, Any]]
    lines: list[int]
    columns: dict[str, int]

    def locate(self, field_path: str, message: str) -> Problem:
        """Where ``exposures[i].field[j]`` (a path as the API names fields) is in the file."""
        match = re.match(r"^exposures\[(\d+)\](?:\.(\w+))?(?:\[(\d+)\])?", field_path)
        if match is None or int(match[1]) >= len(self.lines):
            return Problem(None, None, None, message)
        name = match[2] or ""
        if name == "points_mm" and match[3] is not None:
            name = f"x{int(match[3]) + 1}_mm"
        elif name == "vertical":
            name = "vertical_x"
        column = self.columns.get(name)
        return Problem(
            self.lines[int(match[1])], None if column is None else column + 1, name or None, message
        )


def parse_stand(content: bytes) -> StandFile:
    reader = csv.reader(io.StringIO(decode_text(content), newline=""), strict=True)
    problems: list[Problem] = []
    header: list[str] | None = None
    columns: dict[str, int] = {}
    points: list[tuple[int, int]] = []
    exposures: list[dict[str, Any]] = []
    lines: list[int] = []
    try:
        for row in reader:
            line = reader.line_num
            if is_blank_or_comment(row):
                continue
            if header is None:
                header = [cell.strip() for cell in row]
                columns, points = _layout(header, line)
                continue
            if len(row) != len(header):
                problems.append(
                    Problem(line, None, None, f"has {len(row)} fields, the header {len(header)}")
                )
                continue
            exposure = _exposure(row, header, columns, points, line, problems)
            exposures.append(exposure)
            lines.append(line)
    except csv.Error as exc:
        problems.append(Problem(reader.line_num, None, None, f"is not valid CSV: {exc}"))
    if header is None and not problems:
        problems.append(Problem(None, None, None, "the file has no header row"))
    if problems:
        raise FlightFileError(problems)
    return StandFile(exposures, lines, columns)


def _layout(header: list[str], line: int) -> tuple[dict[str, int], list[tuple[int, int]]]:
    columns: dict[str, int] = {}
    problems: list[Problem] = []
    pairs: dict[int, dict[str, int]] = {}
    for column, name in enumerate(header):
        point = POINT.match(name)
        if name in columns:
            problems.append(Problem(line, column + 1, name, f"repeats column {columns[name] + 1}"))
        elif name in ("frame", *SCALARS, *VERTICAL):
            columns[name] = column
        elif point is not None:
            columns[name] = column
            pairs.setdefault(int(point["k"]) - 1, {})[point["axis"]] = column
        else:
            problems.append(
                Problem(
                    line,
                    column + 1,
                    name or None,
                    "is not a column of a mount calibration file (frame, altitude_ft or "
                    "altitude_m, roll_deg and pitch_deg or vertical_x/y/z, x<k>_mm, y<k>_mm)",
                )
            )
    if "frame" not in columns:
        problems.append(Problem(line, None, None, "the header has no 'frame' column"))
    points = []
    for k in range(len(pairs)):
        pair = pairs.get(k, {})
        if "x" not in pair or "y" not in pair:
            problems.append(
                Problem(
                    line, None, None, f"give both x{k + 1}_mm and y{k + 1}_mm, numbered 1, 2, …"
                )
            )
        else:
            points.append((pair["x"], pair["y"]))
    if problems:
        raise FlightFileError(problems)
    return columns, points


def _exposure(
    row: list[str],
    header: list[str],
    columns: dict[str, int],
    points: list[tuple[int, int]],
    line: int,
    problems: list[Problem],
) -> dict[str, Any]:
    def number(column: int, bounds: tuple[float, float]) -> float | None:
        parsed = number_cell(row[column], line, column, header[column], bounds)
        if isinstance(parsed, Problem):
            problems.append(parsed)
            return None
        return None if math.isnan(parsed) else parsed

    exposure: dict[str, Any] = {"id": row[columns["frame"]].strip()}
    for name in SCALARS:
        if name in columns:
            exposure[name] = number(columns[name], BOUNDS[name])
    vertical = [number(columns[n], (-1e6, 1e6)) for n in VERTICAL if n in columns]
    if any(v is not None for v in vertical):
        exposure["vertical"] = vertical
    film = (-MAX_FILM_MM, MAX_FILM_MM)
    coordinates = [(number(x, film), number(y, film)) for x, y in points]
    exposure["points_mm"] = [list(p) for p in coordinates if p != (None, None)]
    return {k: v for k, v in exposure.items() if v is not None}
