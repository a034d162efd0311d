"""What a certificate says, as one typed document (ISO/IEC 17025:2017 §7.8).

The content is assembled once, at issue, from the session's stored result and the records
it names, and is stored with the certificate. The PDF, the browser page, the CSV and the
DCC XML are all rendered from this one object, so the forms cannot disagree with each
other; the browser page shows what was issued, not today's records.

Numbers are kept as they were stored (radians, full precision) next to the text the
certificate prints (seconds of arc to 0.1″), so a machine-readable form can carry the
precise value and a person reads the rounded one.
"""

from __future__ import annotations

import datetime as dt
from typing import Literal

from pydantic import BaseModel

from app.certificates.content.fiducial import FiducialCalibration
from app.reductions.angles import format_arcsec
from app.reductions.fiducial_record import FiducialRecord, SetRecord

CONTENT_VERSION = 1
TITLE = "Calibration Certificate"
MEASURAND = "Perpendicularity of the fiducial axes (the 90° condition)"

METHOD_TEXT = {
    "superposition": "Method A — negative over positive plate (no right-angle master)",
    "right_angle_master": "Method B — against a right-angle master",
    "comparator": "Method C — comparator coordinates",
}
METHOD_PROCEDURE = {
    "superposition": "A flash plate exposed in the camera and a contact print of it are "
    "superimposed emulsion to emulsion, the print turned through slightly more than a "
    "right angle; the offsets of the four images are read with a measuring microscope. "
    "ϑ = (−q1 + q2 − q3 + q4) / (2 s) (W. Barth, “The Determination of the Angle between "
    "the Fiducial Axes”, Photogrammetric Engineering, eq. 17).",
    "right_angle_master": "The flash plate is read against a master cross of certified "
    "deviation; ϑ = (−q1 + q2 − q3 + q4) / s (Washer & Case, NBS; eq. 18), corrected "
    "for the master's certified deviation.",
    "comparator": "The four fiducial images of the flash plate are measured on a "
    "coordinate comparator; ϑ = 90° − atan2(u × v, u · v) with u = N − S, v = W − E, "
    "without small-angle approximation.",
}
DIAGONAL_NOTE = (
    "Corrected for the unequal diagonals s_ac and s_bd of the fiducial marks "
    "(product of rotation offset and diagonal difference)."
)
DECISION_RULE_TEXT = {
    "simple": "Simple acceptance (ILAC-G8:2019 §4.2.1, guard band w = 0): the item "
    "conforms when |ϑ| ≤ T. The expanded uncertainty is reported but not used.",
    "guard_band": "Guarded acceptance (ILAC-G8:2019 §4.2.2, guard band w = U): pass when "
    "|ϑ| ≤ T − U, fail when |ϑ| > T + U, otherwise conditional.",
}
VERDICT_TEXT = {
    "pass": "Pass — the item conforms to the specification",
    "fail": "Fail — the item does not conform to the specification",
    "conditional_pass": "Conditional pass — ϑ lies inside the tolerance, but within U of its limit",
    "conditional_fail": "Conditional fail — ϑ lies outside the tolerance, but within U of "
    "its limit",
}
ONLY_THIS_ITEM = "The results relate only to the item calibrated."
FULL_REPRODUCTION = (
    "This certificate shall not be reproduced except in full without the written "
    "approval of the issuing laboratory."
)
SIGN_CONVENTION = (
    "ϑ > 0: the first quadrant N–O–W is smaller than 90°; ϑ < 0: it is larger. "
    "Marks N, W, S, E counterclockwise, N on +x."
)
UNCERTAINTY_STATEMENT = (
    "The expanded uncertainty U is the combined standard uncertainty multiplied by the "
    "coverage factor k, evaluated per GUM (JCGM 100:2008); with a normal distribution "
    "k = 2 corresponds to a coverage probability of about 95 %."
)
TRACEABILITY_STATEMENT = (
    "The measurements are traceable to the SI through the calibrations of the "
    "laboratory's instruments listed above, each used within its calibration interval."
)


class Party(BaseModel):
    name: str
    address: str
    email: str | None = None
    country: str | None = None
    # The laboratory's accreditation ("DAkkS D-K-12345-01-00"), when it has one.
    accreditation: str | None = None


class Person(BaseModel):
    user_id: int
    name: str
    email: str


# What the authoriser's signature means (ISO/IEC 17025 §7.8.2.1 k): printed with it, and
# named by the PDF signature's reason (app.signing.pdf).
SIGNATURE_MEANING = "reviewed and approved for issue"


class Authorisation(BaseModel):
    """Who approved the certificate for issue, in which role, when, and what that means."""

    name: str
    role: str
    approved_at: dt.datetime
    meaning: str = SIGNATURE_MEANING


class Item(BaseModel):
    description: str
    make: str
    model: str
    serial: str
    lens_make: str | None
    lens_model: str | None
    lens_serial: str | None
    calibrated_focal_length_mm: float | None
    format_width_mm: float
    format_height_mm: float
    fiducial_layout: str
    fiducial_distance_mm: float


class InstrumentUsed(BaseModel):
    role: str
    name: str
    manufacturer: str | None
    serial: str
    certificate_number: str
    calibrated_on: dt.date
    due_on: dt.date
    constant: str | None = None


class SetLine(BaseModel):
    label: str
    orientation: str
    is_control: bool
    theta_rad: float
    theta_arcsec: float
    theta_text: str
    expanded_uncertainty_arcsec: float
    rotation_offset_arcmin: float | None


class BudgetLine(BaseModel):
    name: str
    kind: str
    standard_uncertainty_arcsec: float
    note: str
    # Certificates issued before the flag existed printed every line as a value.
    stated: bool = True


class Results(BaseModel):
    theta_rad: float
    theta_arcsec: float
    theta_text: str
    first_quadrant_dms: str
    expanded_uncertainty_rad: float
    expanded_uncertainty_arcsec: float
    expanded_uncertainty_text: str
    standard_uncertainty_arcsec: float
    coverage_factor: float
    controls: list[SetLine]
    sets: list[SetLine]
    s_ac_mm: float | None
    s_bd_mm: float | None
    diagonal_correction_applied: bool
    rotation_offset_arcmin: float | None
    budget: list[BudgetLine]
    remarks: list[str]


class Conformity(BaseModel):
    specification: str
    specification_description: str
    tolerance_arcsec: float
    tolerance_text: str
    decision_rule: Literal["simple", "guard_band"]
    decision_rule_text: str
    verdict: Literal["pass", "fail", "conditional_pass", "conditional_fail"]
    verdict_text: str


class Recalibration(BaseModel):
    interval_months: int
    due_on: dt.date


class Supersession(BaseModel):
    number: str
    issued_on: dt.date
    pdf_sha256: str
    reason: str
    # What changed from the superseded certificate (§7.8.8.2), in words: the corrected
    # readings and the old against the new result. Empty when only records changed.
    changes: list[str] = []


class Provenance(BaseModel):
    """Where the numbers came from: enough to reproduce the reduction exactly."""

    session_reference: str
    result_id: int
    result_sequence: int
    algorithm_version: str
    inputs_sha256: str
    software: str
    software_version: str


class AsFound(BaseModel):
    """The camera as found, before it was adjusted during the calibration: its own results,
    verdict and fiducial figures. The certificate's ``results`` and ``conformity`` are then
    the as-left ones, on which the statement of conformity is made."""

    results: Results
    conformity: Conformity
    fiducial: FiducialCalibration | None = None


class CertificateContent(BaseModel):
    content_version: int = CONTENT_VERSION
    title: str = TITLE
    measurand: str = MEASURAND
    number: str
    base_number: str
    revision: int
    lab: Party
    customer: Party
    item: Item
    method: str
    method_text: str
    procedure_text: str
    plates: list[str]
    received_on: dt.date | None
    calibrated_on: dt.date
    issued_on: dt.date
    issued_at: dt.datetime
    temperature_c: float | None
    humidity_pct: float | None
    instruments: list[InstrumentUsed]
    results: Results
    conformity: Conformity
    recalibration: Recalibration | None
    performed_by: Person
    authorized_by: Person
    # Absent on certificates issued before the approval recorded its role and meaning.
    authorisation: Authorisation | None = None
    supersedes: Supersession | None
    verify_url: str
    # The code printed beside the QR code (absent on certificates issued before codes).
    verification_code: str | None = None
    provenance: Provenance
    statements: list[str]
    # The laboratory's logo as it was at issue, a data: URI (PNG or checked SVG).
    lab_logo: str | None = None
    # The fiducial calibration's figures (comparator sessions); absent before it existed.
    fiducial: FiducialCalibration | None = None
    # A camera adjusted during the calibration (absent otherwise, and before it existed).
    as_found: AsFound | None = None

    @property
    def is_amendment(self) -> bool:
        return self.supersedes is not None


def arcsec_text(value: float) -> str:
    return format_arcsec(value, 1)


def unsigned_arcsec_text(value: float) -> str:
    return f"{abs(value):.1f}″"


def set_line(out: SetRecord) -> SetLine:
    return SetLine(
        label=out.label,
        orientation=out.orientation.value,
        is_control=out.is_control,
        theta_rad=out.theta_rad,
        theta_arcsec=out.theta_arcsec,
        theta_text=arcsec_text(out.theta_arcsec),
        expanded_uncertainty_arcsec=out.expanded_uncertainty_arcsec,
        rotation_offset_arcmin=out.rotation_offset_arcmin,
    )


def results_from(
    detail: FiducialRecord, *, theta_rad: float, expanded_uncertainty_rad: float
) -> Results:
    """The certificate's results section from the stored reduction. ``theta_rad`` and
    ``expanded_uncertainty_rad`` are the result row's own columns: the stored radians are
    the record, the detail supplies the rest."""
    remarks = [w.message for w in detail.warnings]
    if detail.diagonal_correction_applied:
        remarks.insert(0, DIAGONAL_NOTE)
    return Results(
        theta_rad=theta_rad,
        theta_arcsec=detail.theta_arcsec,
        theta_text=arcsec_text(detail.theta_arcsec),
        first_quadrant_dms=detail.first_quadrant_dms,
        expanded_uncertainty_rad=expanded_uncertainty_rad,
        expanded_uncertainty_arcsec=detail.expanded_uncertainty_arcsec,
        expanded_uncertainty_text=unsigned_arcsec_text(detail.expanded_uncertainty_arcsec),
        standard_uncertainty_arcsec=detail.standard_uncertainty_arcsec,
        coverage_factor=detail.coverage_factor,
        controls=[set_line(s) for s in detail.controls],
        sets=[set_line(s) for s in detail.sets],
        s_ac_mm=detail.s_ac_mm,
        s_bd_mm=detail.s_bd_mm,
        diagonal_correction_applied=detail.diagonal_correction_applied,
        rotation_offset_arcmin=detail.rotation_offset_arcmin,
        budget=[
            BudgetLine(
                name=b.name,
                kind=b.kind,
                standard_uncertainty_arcsec=b.standard_uncertainty_arcsec,
                note=b.note,
                stated=b.stated,
            )
            for b in detail.budget
        ],
        remarks=remarks,
    )


def conformity_from(detail: FiducialRecord, specification: str, description: str) -> Conformity:
    rule = detail.decision_rule.value
    verdict = detail.verdict.value
    return Conformity(
        specification=specification,
        specification_description=description,
        tolerance_arcsec=detail.tolerance_arcsec,
        tolerance_text=f"|ϑ| ≤ {detail.tolerance_arcsec:.1f}″",
        decision_rule=rule,
        decision_rule_text=DECISION_RULE_TEXT[rule],
        verdict=verdict,
        verdict_text=VERDICT_TEXT[verdict],
    )


def add_months(day: dt.date, months: int) -> dt.date:
    """``day`` plus whole calendar months; the 31st becomes the month's last day."""
    index = day.month - 1 + months
    year, month = day.year + index // 12, index % 12 + 1
    for last in (31, 30, 29, 28):
        try:
            return dt.date(year, month, min(day.day, last))
        except ValueError:
            continue
    raise AssertionError("unreachable: every month has at least 28 days")
