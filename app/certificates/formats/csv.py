"""The CSV form: one row per result — the certificate's result first, then each control
set and each measuring set it was reduced from; for a fiducial calibration then each mark
(``mark``), distance, pair of lines (``pair``), the centre offset and each criterion, with
``value``, ``unit``, ``expanded_uncertainty`` (k as ``coverage_factor``) and, for a
criterion, its ``tolerance`` in that unit. A camera adjusted during its calibration has
these rows as left (the statement of conformity's), then the same rows as found, each
kind prefixed ``as_found_``. Last, one ``instrument`` row per instrument used, with the
calibration the measurement relied on (certificate, dates, constant).

ϑ is given twice: ``theta_arcsec`` as the certificate prints it (0.1″), and ``theta_rad``
as stored, at full precision (Python's shortest round-trip repr), so a spreadsheet can
both show the reported value and recompute from the exact one.
"""

from __future__ import annotations

import io
from collections.abc import Callable

from app.certificates.content.document import AsFound, CertificateContent, SetLine
from app.certificates.content.fiducial import FiducialCalibration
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
    "mark_number",
    "x_mm",
    "y_mm",
    "value",
    "unit",
    "expanded_uncertainty",
    "tolerance",
    "instrument_serial",
    "instrument_certificate_number",
    "instrument_calibrated_on",
    "instrument_due_on",
    "instrument_constant",
    "approved_by",
    "approved_role",
    "approved_at",
    "signature_meaning",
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
    if content.authorisation is not None:
        common |= {
            "approved_by": content.authorisation.name,
            "approved_role": content.authorisation.role,
            "approved_at": content.authorisation.approved_at.isoformat(),
            "signature_meaning": content.authorisation.meaning,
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
    if content.fiducial is not None:
        _fiducial_rows(content.fiducial, results.coverage_factor, row)
    if content.as_found is not None:
        _as_found_rows(content.as_found, row, set_row)
    for used in content.instruments:
        # The calibration the measurement relied on, as the certificate prints it.
        row(
            {
                "row": "instrument",
                "label": f"{used.role}: {used.name}",
                "instrument_serial": used.serial,
                "instrument_certificate_number": used.certificate_number,
                "instrument_calibrated_on": used.calibrated_on.isoformat(),
                "instrument_due_on": used.due_on.isoformat(),
                "instrument_constant": used.constant or "",
            }
        )
    return out.getvalue().encode("utf-8")


def _as_found_rows(
    found: AsFound,
    row: Callable[[dict[str, str]], None],
    set_row: Callable[[str, SetLine], None],
) -> None:
    """The camera as found, after every as-left row: the same rows, each ``row`` kind
    prefixed ``as_found_`` (``as_found_result``, ``as_found_set``, ``as_found_mark``, …)."""
    results = found.results

    def prefixed(values: dict[str, str]) -> None:
        row({**values, "row": f"as_found_{values['row']}"})

    prefixed(
        {
            "row": "result",
            "label": "theta",
            "theta_arcsec": _one_decimal(results.theta_arcsec),
            "theta_rad": repr(results.theta_rad),
            "first_quadrant_dms": results.first_quadrant_dms,
            "expanded_uncertainty_arcsec": _one_decimal(results.expanded_uncertainty_arcsec),
            "tolerance_arcsec": _one_decimal(found.conformity.tolerance_arcsec),
            "decision_rule": found.conformity.decision_rule,
            "verdict": found.conformity.verdict,
        }
    )
    for line in results.controls:
        set_row("as_found_control", line)
    for line in results.sets:
        set_row("as_found_set", line)
    if found.fiducial is not None:
        _fiducial_rows(found.fiducial, results.coverage_factor, prefixed)


def _fiducial_rows(f: FiducialCalibration, k: float, row: Callable[[dict[str, str]], None]) -> None:
    for mark in f.marks:
        row(
            {
                "row": "mark",
                "label": mark.name,
                "mark_number": "" if mark.number is None else str(mark.number),
                "x_mm": repr(mark.x_mm),
                "y_mm": repr(mark.y_mm),
                "unit": "mm",
                "expanded_uncertainty": repr(max(mark.expanded_u_x_mm, mark.expanded_u_y_mm)),
            }
        )
    for d in f.distances:
        u = "" if d.expanded_u_mm is None else repr(d.expanded_u_mm)
        row(
            {
                "row": "distance",
                "label": d.name,
                "value": repr(d.distance_mm),
                "unit": "mm",
                "expanded_uncertainty": u,
            }
        )
    for p in f.pairs:
        row(
            {
                "row": "pair",
                "label": p.pair,
                "theta_arcsec": _one_decimal(p.theta_arcsec),
                "value": repr(p.theta_arcsec),
                "unit": "arcsec",
                "expanded_uncertainty": repr(p.expanded_uncertainty_arcsec),
            }
        )
    centre = f.centre
    # The point the offset is from: its source as the label ("not stated" for none, then
    # the origin), the standard uncertainty expanded with the certificate's k.
    row(
        {
            "row": "principal_point",
            "label": (centre.principal_point_source or "source not recorded")
            if centre.principal_point_stated
            else "not stated",
            "x_mm": repr(centre.principal_point_mm[0]),
            "y_mm": repr(centre.principal_point_mm[1]),
            "unit": "mm",
            "expanded_uncertainty": repr(k * (centre.principal_point_u_mm or 0.0))
            if centre.principal_point_stated
            else "",
        }
    )
    for axis, value in zip(("x", "y"), centre.offset_um, strict=True):
        row({"row": "centre_offset", "label": axis, "value": repr(value), "unit": "um"})
    row(
        {
            "row": "centre_offset",
            "label": "radial",
            "value": repr(f.centre.radial_um),
            "unit": "um",
            "expanded_uncertainty": repr(f.centre.expanded_u_um),
        }
    )
    for c in f.criteria:
        row(
            {
                "row": "criterion",
                "label": c.name,
                "value": repr(c.value),
                "unit": c.unit,
                "expanded_uncertainty": repr(c.expanded_uncertainty),
                "tolerance": repr(c.tolerance),
                "verdict": c.verdict,
            }
        )
