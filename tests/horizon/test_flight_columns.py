"""The fast path of the flight file parser (whole columns at once) against the cell-by-cell
path: it takes a well-formed file, gives the same values, and leaves every file with a
problem, or any cell it is not sure of, to the cell-by-cell path."""

from __future__ import annotations

import random
from typing import Any

import numpy as np
import pytest

from app.horizon import flight_csv
from app.horizon.flight_columns import numbers
from app.horizon.flight_csv import FlightFile, FlightFileError, Problem, number_cell, parse_flight
from tests.horizon.conftest import FORWARD_AFT, as_spreadsheet
from tests.horizon.conftest import flight_csv as write_flight
from tests.reductions.horizon_simulation import simulate_flight

LABELS = ["forward", "aft"]
BOUNDS = (-1000.0, 1000.0)


def _good(n: int = 40) -> str:
    flight = simulate_flight(np.random.default_rng(3), n, FORWARD_AFT, points=(2, 3))
    return write_flight(flight, FORWARD_AFT)


def _with_extra(content: str) -> str:
    lines = content.splitlines()
    out = []
    for k, line in enumerate(lines):
        if line.startswith("#"):
            out.append(line)
        elif line.startswith("frame"):
            out.append(line + ",strip,time_utc")
        else:
            out.append(line + f",S{k % 3}, 12:00:{k % 60:02d} ")
    return "\n".join(out) + "\n"


def _parse(content: str, monkeypatch: pytest.MonkeyPatch, *, fast: bool) -> tuple[FlightFile, int]:
    """The file parsed, and how many blocks went the cell-by-cell way."""
    slow = 0
    rows = flight_csv._Rows._add_rows

    def counted(self: Any, block: Any) -> bool:
        nonlocal slow
        slow += 1
        return rows(self, block)

    with monkeypatch.context() as patch:
        patch.setattr(flight_csv._Rows, "_add_rows", counted)
        if not fast:
            patch.setattr(flight_csv, "fast_block", lambda *_args: None)
        return parse_flight(content.encode(), LABELS), slow


def _same(a: FlightFile, b: FlightFile) -> None:
    assert a.frames == b.frames and a.lines == b.lines and a.extra == b.extra
    assert a.header == b.header and a.extra_columns == b.extra_columns
    for name in ("altitude", "heading_deg", "asp_kappa_deg", "altitude_u"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.points_mm.keys() == b.points_mm.keys()
    for label in a.points_mm:
        np.testing.assert_array_equal(a.points_mm[label], b.points_mm[label])


@pytest.mark.parametrize(
    "content",
    [
        pytest.param(_good(), id="comma"),
        pytest.param(_good(2500), id="three-blocks"),
        pytest.param(as_spreadsheet(_good(), ";", True), id="semicolon-decimal-comma"),
        pytest.param(as_spreadsheet(_good(), "\t", False), id="tab"),
        pytest.param(_with_extra(_good()), id="extra-columns"),
    ],
)
def test_a_well_formed_file_reads_fast_and_as_cell_by_cell(
    content: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    fast, slow_blocks = _parse(content, monkeypatch, fast=True)
    assert slow_blocks == 0
    slow, _ = _parse(content, monkeypatch, fast=False)
    _same(fast, slow)


def _outcome(content: str, monkeypatch: pytest.MonkeyPatch, *, fast: bool) -> Any:
    try:
        return _parse(content, monkeypatch, fast=fast)[0]
    except FlightFileError as exc:
        return exc.problems, exc.total


@pytest.mark.parametrize(
    "cell", [" 25.0", "nan", "inf", "1_000", "1e400", "0x10", "\u0663", "25,0"]
)
def test_a_cell_the_fast_path_is_not_sure_of_reads_as_cell_by_cell(
    cell: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    lines = _good().splitlines()
    fields = lines[5].split(",")
    fields[2] = cell  # forward.x1_mm
    lines[5] = ",".join(fields)
    content = "\n".join(lines) + "\n"
    fast = _outcome(content, monkeypatch, fast=True)
    slow = _outcome(content, monkeypatch, fast=False)
    if isinstance(slow, FlightFile):
        _same(fast, slow)
    else:
        assert fast == slow


def test_a_number_with_spaces_is_read_cell_by_cell(monkeypatch: pytest.MonkeyPatch) -> None:
    lines = _good().splitlines()
    fields = lines[5].split(",")
    fields[2] = f" {fields[2]} "
    lines[5] = ",".join(fields)
    content = "\n".join(lines) + "\n"
    fast, slow_blocks = _parse(content, monkeypatch, fast=True)
    assert slow_blocks == 1
    _same(fast, _parse(_good(), monkeypatch, fast=False)[0])


def test_numpy_reads_the_fast_paths_cells_as_the_cell_by_cell_path_does() -> None:
    rng = random.Random(7)
    cells = ["", "0", "-0", "+.5", "5.", "1e5", "1E-3", ".", "e5", "1e", "--1", "1..2", "+"]
    for _ in range(20000):
        cells.append("".join(rng.choice("0123456789+-.eE") for _ in range(rng.randint(1, 7))))
    for cell in cells:
        expected = number_cell(cell, 1, 0, "x", BOUNDS)
        got = numbers([cell], BOUNDS, ".")
        if isinstance(expected, Problem):
            assert got is None, cell
        else:
            assert got is not None, cell
            np.testing.assert_array_equal(got, [expected])


@pytest.mark.parametrize(
    ("row", "why"),
    [
        ("F00002,6900,-25,1,25,1,-25,1,25,1", "repeats a frame"),
        (",6900,-25,1,25,1,-25,1,25,1", "empty frame"),
        ("F\x0199,6900,-25,1,25,1,-25,1,25,1", "control character"),
        ("F00099,6900,-25,1,25,1,-25,1,25", "one field short"),
        ("F00099,-5,-25,1,25,1,-25,1,25,1", "altitude out of range"),
        ("F00099,6900,-25,,25,1,-25,1,25,1", "half a point"),
        ("F00099,6900,-25,1,,,,,,", "one point"),
        ("F00099,6900,-2500,1,25,1,-25,1,25,1", "off the film"),
    ],
)
def test_a_row_with_a_problem_is_reported_as_cell_by_cell(
    row: str, why: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    header = "frame,altitude_ft," + ",".join(
        f"{c}.{a}{k}_mm" for c in LABELS for k in (1, 2) for a in "xy"
    )
    rows = [f"F{i:05d},6900,-25,1,25,1,-25,1,25,1" for i in range(1, 9)]
    content = "\n".join([header, *rows[:4], row, *rows[4:]]) + "\n"
    with pytest.raises(FlightFileError) as fast_error:
        _parse(content, monkeypatch, fast=True)
    with pytest.raises(FlightFileError) as slow_error:
        _parse(content, monkeypatch, fast=False)
    assert fast_error.value.problems == slow_error.value.problems, why
    assert [p.line for p in fast_error.value.problems] == [6], why
