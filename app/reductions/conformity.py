"""Statements of conformity to a tolerance, with a stated decision rule.

ISO/IEC 17025:2017 §7.8.6 requires a laboratory that states conformity to a specification
to state the decision rule it applied. Two rules are offered, for a tolerance ``|v| ≤ T``
symmetric about zero and an expanded uncertainty ``U`` (coverage factor 2, about 95 %):

- ``simple``: simple acceptance (ILAC-G8:2019 §4.2.1, guard band w = 0): pass when
  ``|v| ≤ T``, fail otherwise. The measurement uncertainty is reported but not used.
- ``guard_band``: guarded acceptance with guard band ``w = U`` (ILAC-G8:2019 §4.2.2):
  pass when ``|v| ≤ T − U``; fail when ``|v| > T + U``; in between the result is
  conditional — ``conditional_pass`` when ``T − U < |v| ≤ T`` (the measured value is
  inside the tolerance but the interval ``v ± U`` reaches beyond it), ``conditional_fail``
  when ``T < |v| ≤ T + U``.

The functions are unit-free: value, uncertainty and tolerance only need the same unit.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray


class DecisionRule(StrEnum):
    SIMPLE = "simple"
    GUARD_BAND = "guard_band"


class Verdict(StrEnum):
    PASS = "pass"
    FAIL = "fail"
    CONDITIONAL_PASS = "conditional_pass"
    CONDITIONAL_FAIL = "conditional_fail"


def decide(
    value: float,
    expanded_uncertainty: float,
    tolerance: float,
    rule: DecisionRule,
) -> Verdict:
    """The verdict on one measured ``value`` against the tolerance ``|value| ≤ tolerance``.

    See the module docstring for the two rules. ``expanded_uncertainty`` must be ≥ 0 and
    ``tolerance`` > 0, all finite; otherwise ``ValueError``. Boundaries belong to the more
    favourable side: ``|v| = T`` passes under ``simple`` and is ``conditional_pass`` under
    ``guard_band``.
    """
    for name, number in (
        ("value", value),
        ("expanded_uncertainty", expanded_uncertainty),
        ("tolerance", tolerance),
    ):
        if not math.isfinite(number):
            raise ValueError(f"{name} must be a finite number, not {number!r}")
    if expanded_uncertainty < 0:
        raise ValueError("expanded_uncertainty must not be negative")
    if tolerance <= 0:
        raise ValueError("tolerance must be greater than zero")
    rule = DecisionRule(rule)
    size = abs(value)
    if rule is DecisionRule.SIMPLE:
        return Verdict.PASS if size <= tolerance else Verdict.FAIL
    if size <= tolerance - expanded_uncertainty:
        return Verdict.PASS
    if size > tolerance + expanded_uncertainty:
        return Verdict.FAIL
    return Verdict.CONDITIONAL_PASS if size <= tolerance else Verdict.CONDITIONAL_FAIL


def decide_many(
    values: ArrayLike,
    expanded: ArrayLike,
    tolerance: ArrayLike,
    rule: DecisionRule,
) -> NDArray[np.str_]:
    """:func:`decide` over arrays: ``values``, ``expanded`` and ``tolerance`` broadcast.

    Returns an array of the verdicts' string values (``"pass"``, ``"fail"``,
    ``"conditional_pass"``, ``"conditional_fail"``) in the broadcast shape. Raises
    ``ValueError`` on the same inputs as :func:`decide`.
    """
    v, u, t = np.broadcast_arrays(
        np.asarray(values, dtype=np.float64),
        np.asarray(expanded, dtype=np.float64),
        np.asarray(tolerance, dtype=np.float64),
    )
    if not (np.isfinite(v).all() and np.isfinite(u).all() and np.isfinite(t).all()):
        raise ValueError("values, expanded uncertainties and tolerances must be finite")
    if (u < 0).any():
        raise ValueError("expanded uncertainties must not be negative")
    if (t <= 0).any():
        raise ValueError("tolerances must be greater than zero")
    rule = DecisionRule(rule)
    size = np.abs(v)
    if rule is DecisionRule.SIMPLE:
        conditions = [size <= t]
        choices = [Verdict.PASS.value]
    else:
        conditions = [size <= t - u, size > t + u, size <= t]
        choices = [Verdict.PASS.value, Verdict.FAIL.value, Verdict.CONDITIONAL_PASS.value]
    default = Verdict.FAIL.value if rule is DecisionRule.SIMPLE else Verdict.CONDITIONAL_FAIL.value
    result: NDArray[np.str_] = np.select(conditions, choices, default=default).astype(np.str_)
    return result
