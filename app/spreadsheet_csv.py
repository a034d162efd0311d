"""CSV that is safe to open in a spreadsheet: every CSV camcal writes goes through here.

A spreadsheet runs a cell that starts with ``=``, ``+``, ``-`` or ``@`` (and, in some,
a tab or carriage return) as a formula: a serial ``=HYPERLINK(…)`` or a frame label
``+cmd|…`` would run on the reader's machine (CWE-1236). Such a text cell is written with
a leading ``'``, which spreadsheets show as text and drop; a cell that is a plain number
(``-12.3``, ``+4e-05``) stays a number, so no figure changes.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Iterable
from typing import Protocol

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
PLAIN_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


class _Writable(Protocol):
    def write(self, text: str, /) -> int: ...


def neutralised(cell: str) -> str:
    """``cell`` as a spreadsheet will read it as text, unless it is a plain number."""
    if cell.startswith(FORMULA_STARTS) and PLAIN_NUMBER.fullmatch(cell) is None:
        return "'" + cell
    return cell


class SpreadsheetWriter:
    """``csv.writer`` whose every cell is neutralised first."""

    def __init__(self, out: _Writable, *, lineterminator: str = "\r\n") -> None:
        self._writer = csv.writer(out, lineterminator=lineterminator)

    def writerow(self, cells: Iterable[str]) -> None:
        self._writer.writerow([neutralised(cell) for cell in cells])
