"""How a flight file is written: its delimiter, its decimal mark, and which of its
extra columns holds the time. A spreadsheet saves CSV with the conventions of its
locale: commas and decimal points in English, semicolons and decimal commas in much of
Europe, tabs when copied out."""

from __future__ import annotations

import csv
import re
from collections.abc import Sequence

# Delimiters a spreadsheet writes, and their names for messages.
DELIMITERS = {",": "comma", ";": "semicolon", "\t": "tab"}
TIME_NAMES = ("time", "time_utc", "utc", "gps_time", "timestamp", "datetime")


def decimal_name(decimal: str) -> str:
    return "commas" if decimal == "," else "points"


def sniff_delimiter(text: str) -> str:
    """The delimiter of the header row: of comma, semicolon and tab, the one that splits
    it into the most fields (comma if none splits it)."""
    for raw in text.splitlines():
        if raw.strip() and not raw.lstrip().startswith("#"):
            counts = {d: len(next(csv.reader([raw], delimiter=d))) for d in DELIMITERS}
            best = max(counts.values())
            return next(d for d, c in counts.items() if c == best) if best > 1 else ","
    return ","


def decimal_comma(text: str, delimiter: str) -> bool:
    """Whether a semicolon- or tab-separated file writes its decimals with commas (as a
    spreadsheet in a European locale does): some cell is digits, comma, digits and none
    is digits, point, digits."""
    if delimiter == ",":
        return False
    comma = re.search(
        rf"(?:^|{re.escape(delimiter)})\s*[+-]?\d+,\d+\s*(?:{re.escape(delimiter)}|$)", text, re.M
    )
    point = re.search(
        rf"(?:^|{re.escape(delimiter)})\s*[+-]?\d*\.\d+\s*(?:{re.escape(delimiter)}|$)", text, re.M
    )
    return comma is not None and point is None


def time_column(names: Sequence[str]) -> str | None:
    """The first extra column that holds times (``time``, ``utc``, ``time_…`` …): the
    flight's axis in time where the file has one."""
    return next((n for n in names if n.lower() in TIME_NAMES or n.lower().startswith("time")), None)
