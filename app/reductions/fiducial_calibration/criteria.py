"""Conformity: each criterion of the specification with its own verdict, and the overall one.

Each stated criterion is decided by :func:`app.reductions.conformity.decide` under the
specification's decision rule, with the value's expanded uncertainty. The camera conforms
only when every stated criterion does: the overall verdict is the worst of them, in the
order pass < conditional_pass < conditional_fail < fail. A criterion whose marks were not
measured (a corner limit for a camera without corners) is not judged, and says so.
"""

from __future__ import annotations

from app.reductions.conformity import DecisionRule, Verdict, decide
from app.reductions.fiducial import FiducialWarning
from app.reductions.fiducial_calibration.types import (
    CentreOffset,
    CriterionResult,
    FiducialLimits,
    PairResult,
)

SEVERITY = (Verdict.PASS, Verdict.CONDITIONAL_PASS, Verdict.CONDITIONAL_FAIL, Verdict.FAIL)


def _theta(
    name: str, pair: PairResult | None, limit: float | None, rule: DecisionRule
) -> CriterionResult | FiducialWarning | None:
    if limit is None:
        return None
    if pair is None:
        marks = "corner" if name == "corner_theta" else "midside"
        return FiducialWarning(
            "criterion_not_applicable",
            f"The specification limits ϑ of the {marks} pair to {limit:g}″, but no {marks} "
            "marks were measured: that criterion is not judged.",
        )
    return CriterionResult(
        name=name,
        value=pair.theta_arcsec,
        expanded_uncertainty=pair.expanded_uncertainty_arcsec,
        tolerance=limit,
        unit="arcsec",
        verdict=decide(pair.theta_arcsec, pair.expanded_uncertainty_arcsec, limit, rule),
    )


def judge(
    limits: FiducialLimits,
    rule: DecisionRule,
    midside: PairResult | None,
    corner: PairResult | None,
    offset: CentreOffset,
) -> tuple[tuple[CriterionResult, ...], tuple[FiducialWarning, ...]]:
    """The verdict of each stated criterion, and a warning for each that cannot be judged."""
    judged: list[CriterionResult] = []
    warnings: list[FiducialWarning] = []
    for outcome in (
        _theta("midside_theta", midside, limits.midside_theta_arcsec, rule),
        _theta("corner_theta", corner, limits.corner_theta_arcsec, rule),
    ):
        if isinstance(outcome, CriterionResult):
            judged.append(outcome)
        elif isinstance(outcome, FiducialWarning):
            warnings.append(outcome)
    if limits.centre_radial_um is not None:
        judged.append(
            CriterionResult(
                name="centre_offset_radial",
                value=offset.radial_um,
                expanded_uncertainty=offset.radial_expanded_u_um,
                tolerance=limits.centre_radial_um,
                unit="um",
                verdict=decide(
                    offset.radial_um, offset.radial_expanded_u_um, limits.centre_radial_um, rule
                ),
            )
        )
    return tuple(judged), tuple(warnings)


def overall(criteria: tuple[CriterionResult, ...]) -> Verdict | None:
    """The worst verdict of the criteria; None when the specification states none."""
    if not criteria:
        return None
    return max((c.verdict for c in criteria), key=SEVERITY.index)
