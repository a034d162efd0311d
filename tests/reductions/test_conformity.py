from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.reductions.conformity import DecisionRule, Verdict, decide, decide_many

SIMPLE, GUARD = DecisionRule.SIMPLE, DecisionRule.GUARD_BAND


@pytest.mark.parametrize(
    ("value", "rule", "verdict"),
    [
        (0.0, SIMPLE, Verdict.PASS),
        (60.0, SIMPLE, Verdict.PASS),
        (-60.0, SIMPLE, Verdict.PASS),
        (60.01, SIMPLE, Verdict.FAIL),
        (-75.0, SIMPLE, Verdict.FAIL),
        (50.0, GUARD, Verdict.PASS),
        (-50.0, GUARD, Verdict.PASS),
        (50.01, GUARD, Verdict.CONDITIONAL_PASS),
        (60.0, GUARD, Verdict.CONDITIONAL_PASS),
        (-60.01, GUARD, Verdict.CONDITIONAL_FAIL),
        (70.0, GUARD, Verdict.CONDITIONAL_FAIL),
        (70.01, GUARD, Verdict.FAIL),
    ],
)
def test_rules_at_their_boundaries(value: float, rule: DecisionRule, verdict: Verdict) -> None:
    assert decide(value, 10.0, 60.0, rule) is verdict


def test_uncertainty_larger_than_tolerance_never_passes_a_guard_band() -> None:
    assert decide(1.0, 80.0, 60.0, GUARD) is Verdict.CONDITIONAL_PASS
    assert decide(1.0, 80.0, 60.0, SIMPLE) is Verdict.PASS


@pytest.mark.parametrize(
    ("value", "u", "t"),
    [(float("nan"), 1.0, 60.0), (1.0, -1.0, 60.0), (1.0, 1.0, 0.0), (1.0, float("inf"), 60.0)],
)
def test_bad_numbers_are_refused(value: float, u: float, t: float) -> None:
    with pytest.raises(ValueError):
        decide(value, u, t, SIMPLE)
    with pytest.raises(ValueError):
        decide_many([value], [u], t, SIMPLE)


def test_strings_are_accepted_for_the_rule() -> None:
    assert decide(65.0, 10.0, 60.0, "guard_band") is Verdict.CONDITIONAL_FAIL  # type: ignore[arg-type]


@given(
    st.lists(st.floats(-200.0, 200.0), min_size=1, max_size=20),
    st.floats(0.0, 50.0),
    st.floats(1.0, 100.0),
    st.sampled_from(list(DecisionRule)),
)
def test_many_agrees_with_one(values: list[float], u: float, t: float, rule: DecisionRule) -> None:
    many = decide_many(np.array(values), u, t, rule)
    assert many.shape == (len(values),)
    assert list(many) == [decide(v, u, t, rule).value for v in values]


def test_many_broadcasts() -> None:
    verdicts = decide_many([[0.0], [65.0]], [1.0, 10.0], 60.0, GUARD)
    assert verdicts.tolist() == [["pass", "pass"], ["fail", "conditional_fail"]]
