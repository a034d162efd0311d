"""The CSV form: one row per result — the certificate's result first, then each control
set and each measuring set it was reduced from.

ϑ is given twice: ``theta_arcsec`` as the certificate prints it (0.1″), and ``theta_rad``
as stored, at full precision (Python's shortest round-trip repr), so a spreadsheet can
both show the reported value and recompute from the exact one.
"""

from __future__ import annotations

import io

from app.certificates.content import CertificateContent, SetLine
from app.spreadsheet_csv import SpreadsheetWriter

COLUMNS = (
    "certificate_number",
    "revision",
    "row",
    "label",
    "orientation",
    "theta_arcsec",
    "theta_rad",
    "first_quadrant_dms",
    "expanded_uncertainty_arcsec",
    "coverage_factor",
    "tolerance_arcsec",
    "decision_rule",
    "verdict",
    "camera_serial",
    "calibrated_on",
    "issued_on",
    "algorithm_version",
    "inputs_sha256",
)


def _one_decimal(value: float) -> str:
    text = f"{value:.1f}"
    return "0.0" if float(text) == 0.0 else text


def render_csv(content: CertificateContent) -> bytes:
    out = io.StringIO()
    writer = SpreadsheetWriter(out, lineterminator="\r\n")
    writer.writerow(COLUMNS)
    results = content.results
    common = {
        "certificate_number": content.number,
        "revision": str(content.revision),
        "coverage_factor": f"{results.coverage_factor:g}",
        "camera_serial": content.item.serial,
        "calibrated_on": content.calibrated_on.isoformat(),
        "issued_on": content.issued_on.isoformat(),
        "algorithm_version": content.provenance.algorithm_version,
        "inputs_sha256": content.provenance.inputs_sha256,
    }

    def row(values: dict[str, str]) -> None:
        merged = {**common, **values}
        writer.writerow([merged.get(c, "") for c in COLUMNS])

    row(
        {
            "row": "result",
            "label": "theta",
            "theta_arcsec": _one_decimal(results.theta_arcsec),
            "theta_rad": repr(results.theta_rad),
            "first_quadrant_dms": results.first_quadrant_dms,
            "expanded_uncertainty_arcsec": _one_decimal(results.expanded_uncertainty_arcsec),
            "tolerance_arcsec": _one_decimal(content.conformity.tolerance_arcsec),
            "decision_rule": content.conformity.decision_rule,
            "verdict": content.conformity.verdict,
        }
    )

    def set_row(kind: str, line: SetLine) -> None:
        row(
            {
                "row": kind,
                "label": line.label,
                "orientation": line.orientation,
                "theta_arcsec": _one_decimal(line.theta_arcsec),
                "theta_rad": repr(line.theta_rad),
                "expanded_uncertainty_arcsec": _one_decimal(line.expanded_uncertainty_arcsec),
            }
        )

    for line in results.controls:
        set_row("control", line)
    for line in results.sets:
        set_row("set", line)
    return out.getvalue().encode("utf-8")
