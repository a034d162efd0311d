"""The validation report of camcal's calculation software (ISO/IEC 17025:2017 §7.11.2).

``camcal validate`` prints ``format_report(run_validation())`` and exits non-zero unless
the report passed. A suite is a callable returning ValidationCases; a suite named ``X``
(its cases' ``suite`` field) validates the reduction module ``app.reductions.X`` and its
``ALGORITHM_VERSION``. Every reduction module that declares an ``ALGORITHM_VERSION`` must
have at least one case, or the report does not pass: software cannot be declared
validated for an algorithm nobody checked.
"""

from __future__ import annotations

import importlib
import pkgutil
import platform
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np

import app
import app.reductions
from app.validation import fiducial_calibration_cases, fiducial_cases, horizon_cases
from app.validation.cases import ValidationCase

Suite = Callable[[], list[ValidationCase]]

SUITES: list[Suite] = [fiducial_cases.run, fiducial_calibration_cases.run, horizon_cases.run]


@dataclass(frozen=True)
class ValidationReport:
    cases: tuple[ValidationCase, ...]
    software_version: str
    algorithm_versions: Mapping[str, str]
    python_version: str
    numpy_version: str
    platform: str
    generated_at: datetime
    unvalidated_algorithms: tuple[str, ...]

    @property
    def failed_cases(self) -> tuple[ValidationCase, ...]:
        return tuple(c for c in self.cases if not c.passed)

    @property
    def passed(self) -> bool:
        return bool(self.cases) and not self.failed_cases and not self.unvalidated_algorithms


def algorithm_versions() -> dict[str, str]:
    """``ALGORITHM_VERSION`` of every module of :mod:`app.reductions` that declares one."""
    versions: dict[str, str] = {}
    for module in pkgutil.iter_modules(app.reductions.__path__):
        loaded = importlib.import_module(f"{app.reductions.__name__}.{module.name}")
        version = getattr(loaded, "ALGORITHM_VERSION", None)
        if isinstance(version, str):
            versions[module.name] = version
    return dict(sorted(versions.items()))


def run_validation(suites: list[Suite] | None = None) -> ValidationReport:
    """Run every suite (default :data:`SUITES`) and record what was run, where and when."""
    cases: list[ValidationCase] = []
    for suite in SUITES if suites is None else suites:
        cases.extend(suite())
    versions = algorithm_versions()
    covered = {c.suite for c in cases}
    return ValidationReport(
        cases=tuple(cases),
        software_version=app.__version__,
        algorithm_versions=versions,
        python_version=platform.python_version(),
        numpy_version=np.__version__,
        platform=f"{platform.platform()} ({platform.machine()}), {sys.implementation.name}",
        generated_at=datetime.now(UTC).replace(microsecond=0),
        unvalidated_algorithms=tuple(name for name in versions if name not in covered),
    )


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _number(value: float) -> str:
    return f"{value:.3g}"


def format_report(report: ValidationReport) -> str:
    """The report as Markdown (plain text that reads well unrendered), to file as a record."""
    lines = [
        "# Validation of the calculation software: camcal",
        "",
        "## Purpose",
        "",
        "ISO/IEC 17025:2017 §7.11.2 requires laboratory software used for calculations to be "
        "validated before use and after every change. This report records one run of the "
        "reference cases built into camcal (`camcal validate`). Each case compares a "
        "result of the software with a reference that does not come from the software: "
        "the worked examples of the published methods, values computed by hand, and "
        "forward simulations of the plates, in which the true value is known because the "
        "plates were built with it. A case passes when its error does not exceed its limit.",
        "",
        "## Software identification",
        "",
        "| item | value |",
        "|---|---|",
        f"| camcal | {report.software_version} |",
    ]
    for name, version in report.algorithm_versions.items():
        lines.append(f"| algorithm `{name}` | {version} |")
    lines += [
        f"| Python | {report.python_version} |",
        f"| numpy | {report.numpy_version} |",
        f"| platform | {_cell(report.platform)} |",
        f"| run at (UTC) | {report.generated_at.isoformat().replace('+00:00', 'Z')} |",
        "",
        "## Cases",
    ]
    suites: dict[str, list[ValidationCase]] = {}
    for case in report.cases:
        suites.setdefault(case.suite, []).append(case)
    number = 0
    for suite, cases in suites.items():
        failed = sum(not c.passed for c in cases)
        version = report.algorithm_versions.get(suite, "no algorithm version")
        lines += [
            "",
            f"### {suite} ({version}): {len(cases)} cases, "
            + ("all passed" if not failed else f"{failed} FAILED"),
            "",
            "| # | case | expected | obtained | error | limit | unit | result |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for case in cases:
            number += 1
            lines.append(
                f"| {number} | {_cell(case.name)} | {_cell(case.expected)} | "
                f"{_cell(case.obtained)} | {_number(case.error)} | {_number(case.limit)} | "
                f"{case.unit} | {'PASS' if case.passed else 'FAIL'} |"
            )
    lines += ["", "## Conclusion", ""]
    if report.passed:
        lines.append(
            f"All {len(report.cases)} cases passed, and every algorithm listed above has "
            "reference cases. The calculation software in the identified version is fit "
            "for the reductions it performs, within the limits stated for each case."
        )
    else:
        passed = len(report.cases) - len(report.failed_cases)
        lines += [f"{passed} of {len(report.cases)} cases passed.", ""]
        for case in report.failed_cases:
            lines.append(
                f"- FAILED: {case.suite}: {case.name} (error {_number(case.error)} "
                f"{case.unit}, limit {_number(case.limit)} {case.unit})"
            )
        for name in report.unvalidated_algorithms:
            lines.append(
                f"- NOT VALIDATED: algorithm `{name}` "
                f"({report.algorithm_versions[name]}) has no reference cases."
            )
        lines += [
            "",
            "The software in the identified version is NOT validated: do not use it "
            "for calibration results until the failures are resolved.",
        ]
    lines += [
        "",
        "## Review",
        "",
        "Performed by: ______________________  Date: ____________",
        "",
        "Reviewed and approved by: ______________________  Date: ____________",
        "",
    ]
    return "\n".join(lines)
