"""The validation suite and its report (what `camcal validate` prints)."""

from __future__ import annotations

import dataclasses

import pytest

from app.reductions import fiducial
from app.validation import fiducial_cases, report
from app.validation.cases import ValidationCase


@pytest.fixture(scope="module")
def validated() -> report.ValidationReport:
    return report.run_validation([fiducial_cases.run])


def test_fiducial_cases_all_pass_and_are_reproducible(validated: report.ValidationReport) -> None:
    cases = list(validated.cases)
    failed = [(c.name, c.error, c.limit) for c in cases if not c.passed]
    assert failed == []
    assert len({(c.name, c.unit) for c in cases}) == len(cases)
    assert {c.suite for c in cases} == {"fiducial"}
    again = fiducial_cases.run()
    assert [c.error for c in again] == [c.error for c in cases]
    assert [c.error for c in fiducial_cases.run(seed=1)] != [c.error for c in cases]


def test_worked_examples_are_in_the_suite() -> None:
    names = " ".join(c.name for c in fiducial_cases.worked_examples())
    assert "set 1 (control" in names and "set 2" in names
    obtained = {c.name: c.obtained for c in fiducial_cases.worked_examples()}
    assert obtained["worked example, set 2: first quadrant N–O–W"] == "89° 59′ 53.8″"


def test_suites_hold_the_fiducial_suite() -> None:
    assert fiducial_cases.run in report.SUITES


def test_report_identifies_the_software(validated: report.ValidationReport) -> None:
    result = validated
    assert result.algorithm_versions["fiducial"] == fiducial.ALGORITHM_VERSION
    assert result.software_version
    assert result.numpy_version and result.python_version and result.platform
    assert result.generated_at.tzinfo is not None
    assert "fiducial" not in result.unvalidated_algorithms
    text = report.format_report(result)
    for heading in ("## Purpose", "## Software identification", "## Cases", "## Conclusion"):
        assert heading in text
    assert "17025" in text and fiducial.ALGORITHM_VERSION in text
    assert text.count("| PASS |") == len(result.cases)


def test_report_passes_only_when_every_case_passes_and_every_algorithm_is_covered(
    validated: report.ValidationReport,
) -> None:
    covered = dataclasses.replace(
        validated,
        algorithm_versions={"fiducial": fiducial.ALGORITHM_VERSION},
        unvalidated_algorithms=(),
    )
    assert covered.passed
    assert "All " in report.format_report(covered) and "NOT VALIDATED" not in report.format_report(
        covered
    )
    bad = ValidationCase("fiducial", "a | deliberately failing case", "0", "1", 1.0, 0.5, "arcsec")
    failing = dataclasses.replace(covered, cases=(*covered.cases, bad))
    assert not failing.passed
    text = report.format_report(failing)
    assert "| FAIL |" in text and "FAILED: fiducial: a | deliberately failing case" in text
    assert "a \\| deliberately failing case" in text
    uncovered = dataclasses.replace(
        covered,
        algorithm_versions={"fiducial": "fiducial-1.0.0", "other": "other-0.1"},
        unvalidated_algorithms=("other",),
    )
    assert not uncovered.passed
    assert "NOT VALIDATED: algorithm `other`" in report.format_report(uncovered)
    assert not report.run_validation([]).passed
