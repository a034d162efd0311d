"""Due dates in calendar months, the interval that applies, and the bound on the window:
the arithmetic alone, no database."""

from __future__ import annotations

import datetime as dt

import pytest

from app.certificates.content.document import add_months
from app.errors import InvalidInput
from app.recalls.service import MAX_WITHIN_DAYS, IntervalSource, check_within_days, interval_of


@pytest.mark.parametrize(
    ("calibrated_on", "months", "due_on"),
    [
        (dt.date(2027, 1, 31), 1, dt.date(2027, 2, 28)),
        (dt.date(2028, 1, 31), 1, dt.date(2028, 2, 29)),  # a leap year
        (dt.date(2026, 8, 31), 6, dt.date(2027, 2, 28)),
        (dt.date(2026, 10, 31), 1, dt.date(2026, 11, 30)),
        (dt.date(2026, 12, 31), 12, dt.date(2027, 12, 31)),
        (dt.date(2026, 11, 30), 3, dt.date(2027, 2, 28)),
        (dt.date(2028, 2, 29), 12, dt.date(2029, 2, 28)),
        (dt.date(2026, 2, 28), 1, dt.date(2026, 3, 28)),  # not moved to the month's end
        (dt.date(2026, 12, 15), 1, dt.date(2027, 1, 15)),  # across the year
        (dt.date(2026, 5, 31), 120, dt.date(2036, 5, 31)),
    ],
)
def test_a_due_date_is_whole_calendar_months_the_31st_becoming_the_months_last_day(
    calibrated_on: dt.date, months: int, due_on: dt.date
) -> None:
    assert add_months(calibrated_on, months) == due_on


def test_the_cameras_own_interval_comes_first_then_the_certificates_then_the_specifications() -> (
    None
):
    assert interval_of(6, 12, 24) == (6, IntervalSource.CAMERA)
    assert interval_of(None, 12, 24) == (12, IntervalSource.CERTIFICATE)
    assert interval_of(None, None, 24) == (24, IntervalSource.SPECIFICATION)
    assert interval_of(None, None, None) is None


@pytest.mark.parametrize("days", [-1, MAX_WITHIN_DAYS + 1, 10**9])
def test_a_window_out_of_bounds_is_refused_naming_the_field_and_the_rule(days: int) -> None:
    with pytest.raises(InvalidInput) as refused:
        check_within_days(days)
    (error,) = refused.value.errors
    assert (error.field, error.rule) == ("within_days", "range")
    assert f"0 to {MAX_WITHIN_DAYS}" in error.message


@pytest.mark.parametrize("days", [0, 60, MAX_WITHIN_DAYS])
def test_a_window_in_bounds_is_taken(days: int) -> None:
    assert check_within_days(days) == days
