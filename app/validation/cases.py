"""The record of one validation case: what was expected, what the software obtained."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ValidationCase:
    """One reference case.

    ``error`` and ``limit`` are in ``unit``; the case passes when ``error <= limit``.
    ``expected`` and ``obtained`` are short human-readable renderings for the report.
    """

    suite: str
    name: str
    expected: str
    obtained: str
    error: float
    limit: float
    unit: str

    @property
    def passed(self) -> bool:
        return bool(self.error <= self.limit)
