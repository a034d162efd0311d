"""The pages' number filters: minus as U+2212, and no sign on a value shown as zero."""

from __future__ import annotations

import pytest

from app.cross import times
from app.display import number, plain


@pytest.mark.parametrize(
    ("value", "decimals", "shown"),
    [
        (-0.00001, 4, "0.0000"),
        (-0.0, 4, "0.0000"),
        (-0.00005, 4, "−0.0001"),
        (-1.5, 1, "−1.5"),
        (0.00004, 4, "0.0000"),
        (2.25, 1, "2.2"),
        (None, 2, "—"),
    ],
)
def test_number(value: float | None, decimals: int, shown: str) -> None:
    assert number(value, decimals) == shown


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        (5e-05, "0.000\u202f05"),
        (-5e-05, "−0.000\u202f05"),
        (0.0454, "0.0454"),
        (0.00012, "0.000\u202f12"),
        (1e-07, "0.000\u202f000\u202f1"),
        (12.0, "12.0"),
        (12345.6, "12\u202f345.6"),
        (-0.0, "0.0"),
        (7, "7"),
        (None, "—"),
        ("CAL-7", "CAL-7"),
        (True, "True"),
    ],
)
def test_plain_never_writes_an_exponent(value: object, shown: str) -> None:
    assert plain(value) == shown


@pytest.mark.parametrize(("factor", "shown"), [(5000, "×5000"), (20000, "×20\u202f000"), (1, "×1")])
def test_an_exaggeration_reads_the_same_everywhere(factor: float, shown: str) -> None:
    assert times(factor) == shown
