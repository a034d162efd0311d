"""The one rule every CSV writer follows (app.spreadsheet_csv)."""

from __future__ import annotations

import io

import pytest

from app.spreadsheet_csv import SpreadsheetWriter, neutralised


@pytest.mark.parametrize(
    "cell",
    [
        "=1+1",
        '=HYPERLINK("http://x.test","y")',
        "+cmd|' /C calc'!A0",
        "@SUM(1)",
        "-1+2",
        "-",
        "\tx",
        "\rx",
        "-inf",
        "+nan",
    ],
)
def test_a_formula_becomes_text(cell: str) -> None:
    assert neutralised(cell) == "'" + cell


@pytest.mark.parametrize(
    "cell", ["-1.0", "-12.25", "+4e-05", "-1.5E+10", "-.5", "6.2", "", "F00001", "a=b", "'x"]
)
def test_numbers_and_plain_text_are_unchanged(cell: str) -> None:
    assert neutralised(cell) == cell


def test_the_writer_neutralises_every_cell() -> None:
    out = io.StringIO()
    SpreadsheetWriter(out, lineterminator="\n").writerow(["=1", "-2.5", "ok"])
    assert out.getvalue() == "'=1,-2.5,ok\n"
