"""The pages' number filters: minus as U+2212, and no sign on a value shown as zero."""

from __future__ import annotations

import pytest

from app.display import number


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
