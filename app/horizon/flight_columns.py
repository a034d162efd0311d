"""The fast path of reading a flight file: a block of rows checked and converted a whole
column at a time (the csv module's cells joined, one search over each column for a
character no number has, numpy's conversion), for the well-formed file. It only says yes
or no: a block with any problem at all gets None, and is read again cell by cell
(app.horizon.flight_csv), which finds and words every problem. So a block this accepts
must be one the cell-by-cell path accepts, with the same values: every rule here is one
of that path's, or stricter.

Measured on 10⁵ exposures × 2 cameras × 2 points: see CONVENTIONS.md, "Performance
exceptions". No database, no web framework.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.characters import text_problem
from app.horizon.flight_layout import (
    MAX_EXTRA_LENGTH,
    MAX_FRAME_LENGTH,
    OPTIONAL_COLUMNS,
    RANGES,
    Layout,
)
from app.reductions.limits import MAX_EXPOSURES, MAX_FILM_MM

FloatArray = NDArray[np.float64]

# A column's cells joined by newlines may hold only these: on them numpy's conversion
# accepts exactly the plain decimal numbers of the cell-by-cell path (its NUMBER), with
# the same values (tests/horizon/test_flight_columns.py); no "nan", "1_000", spaces.
NOT_NUMBER = re.compile(r"[^0-9+\-.eE\n]")
NEWLINE = "\n"  # not a character text_problem refuses: it can join the cells it checks


@dataclass
class Block:
    """Consecutive rows of a flight file, read: what the cell-by-cell path gives."""

    frames: list[str]
    lines: list[int]
    numbers: dict[str, FloatArray]
    # Per row, x and y of each of the layout's point columns in turn.
    coordinates: FloatArray
    extras: list[dict[str, str]]


def numbers(cells: Sequence[str], bounds: tuple[float, float], decimal: str) -> FloatArray | None:
    """The cells as numbers (NaN: empty), or None if any is not a plain number within
    ``bounds``."""
    text = NEWLINE.join(cells)
    if decimal == ",":
        if "." in text:
            return None
        text = text.replace(",", ".")
    if NOT_NUMBER.search(text) is not None:
        return None
    parts = [part or "nan" for part in text.split(NEWLINE)]
    if len(parts) != len(cells):  # a quoted cell held a newline
        return None
    try:
        values = np.array(parts, dtype=np.float64)
    except ValueError:
        return None
    given = values[~np.isnan(values)]
    low, high = bounds
    if given.size and (given.min() < low or given.max() > high):
        return None
    return values


def _texts_ok(cells: Sequence[str], most: int, identifier: bool) -> bool:
    return (
        max(map(len, cells), default=0) <= most
        and text_problem(NEWLINE.join(cells), identifier=identifier) is None
    )


def fast_block(
    block: Sequence[tuple[int, list[str]]],
    header: list[str],
    layout: Layout,
    decimal: str,
    first_line: Mapping[str, int],
    stored: int,
) -> Block | None:
    """``block`` (line, cells), read, if no row of it has any problem; else None.
    ``first_line``: the frames of the rows before, ``stored`` how many there are."""
    width = len(header)
    if stored + len(block) > MAX_EXPOSURES or any(len(row) != width for _, row in block):
        return None
    columns = list(zip(*(row for _, row in block), strict=True))
    frames = [cell.strip() for cell in columns[layout.frame]]
    if (
        not all(frames)
        or not _texts_ok(frames, MAX_FRAME_LENGTH, identifier=True)
        or len(set(frames)) != len(frames)
        or not first_line.keys().isdisjoint(frames)
    ):
        return None
    extra: dict[str, list[str]] = {}
    for name, column in layout.extra.items():
        extra[name] = [cell.strip() for cell in columns[column]]
        if not _texts_ok(extra[name], MAX_EXTRA_LENGTH, identifier=False):
            return None
    n = len(block)
    found: dict[str, FloatArray] = {}
    named = {"altitude": layout.altitude, **layout.optional}
    for key in ("altitude", *OPTIONAL_COLUMNS):
        if key not in named:
            found[key] = np.full(n, np.nan)
            continue
        values = numbers(columns[named[key]], RANGES[header[named[key]]], decimal)
        if values is None:
            return None
        found[key] = values
    film = (-MAX_FILM_MM, MAX_FILM_MM)
    coordinates = np.empty((n, 2 * len(layout.points)))
    given = np.zeros(n, dtype=np.int64)
    for k, pc in enumerate(layout.points):
        x = numbers(columns[pc.x], film, decimal)
        y = numbers(columns[pc.y], film, decimal)
        if x is None or y is None:
            return None
        empty = np.isnan(x)
        if (empty != np.isnan(y)).any():
            return None
        given += ~empty
        coordinates[:, 2 * k] = x
        coordinates[:, 2 * k + 1] = y
    if (given < 2).any():
        return None
    names = list(extra)
    return Block(
        frames=frames,
        lines=[line for line, _ in block],
        numbers=found,
        coordinates=coordinates,
        extras=[dict(zip(names, cells, strict=True)) for cells in zip(*extra.values(), strict=True)]
        if names
        else [{} for _ in range(n)],
    )
