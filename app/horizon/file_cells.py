"""The cells of a measurement file (flight or stand exposures): its text decoded, the rows
that are not data, and one number read with its range checked, or the problem with it."""

from __future__ import annotations

import math
import re

from app.horizon.flight_file import FlightFileError, Problem

# Plain decimal numbers only: float() would also take "1_000", "nan" and "infinity".
NUMBER = re.compile(r"^[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?$")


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
