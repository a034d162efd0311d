"""The machine-readable form: a PTB Digital Calibration Certificate (DCC 3.2.0, D-SI 2.1.0),
validated against the schemas shipped in ``xsd/`` before it is issued.

docs/certificates.md maps each part of the certificate to its DCC element. Angles are
given as ``si:hybrid``: radians (the SI unit, first, as D-SI requires) and seconds of arc,
both at the stored full precision; the rounding to 0.1″ belongs to the printed form.
"""

from __future__ import annotations

import datetime as dt
import functools
import xml.etree.ElementTree as ET
from collections.abc import Iterable

import xmlschema

from app import resources
from app.certificates.content.document import (
    FULL_REPRODUCTION,
    ONLY_THIS_ITEM,
    SIGN_CONVENTION,
    TRACEABILITY_STATEMENT,
    UNCERTAINTY_STATEMENT,
    CertificateContent,
    InstrumentUsed,
    Party,
    Person,
    SetLine,
)
from app.certificates.content.fiducial import FiducialCalibration
from app.reductions.angles import ARCSEC_PER_RAD, DEG_PER_RAD

XSD_DIR = resources.DCC_XSD_DIR
DCC_XSD = XSD_DIR / "dcc_3_2_0.xsd"
DSI_XSD = XSD_DIR / "dsi_2_1_0.xsd"
DS_XSD = XSD_DIR / "ds_0_1.xsd"
DCC_NS = "https://ptb.de/dcc"
SI_NS = "https://ptb.de/si"
DS_NS = "http://www.w3.org/2000/09/xmldsig#"
SCHEMA_VERSION = "3.2.0"
LANG = "en"
# ISO 3166-1 user-assigned code, for snapshots made before the lab's country was recorded.
UNSTATED_COUNTRY = "ZZ"
COVERAGE_PROBABILITY = "0.95"

ET.register_namespace("dcc", DCC_NS)
ET.register_namespace("si", SI_NS)


class DccInvalidError(ValueError):
    """The generated XML does not validate: a bug or an unusual record, never issued."""


@functools.cache
def schema() -> xmlschema.XMLSchema:
    """The DCC schema, built once per process from the shipped files; no network."""
    return xmlschema.XMLSchema(
        str(DCC_XSD),
        locations=[(SI_NS, str(DSI_XSD)), (DS_NS, str(DS_XSD))],
        allow="local",
    )


def validate(xml: bytes) -> None:
    errors = list(schema().iter_errors(xml.decode("utf-8")))
    if errors:
        first = errors[0]
        raise DccInvalidError(
            f"{len(errors)} schema error(s); first at {first.path}: {first.reason}"
        )


def _d(tag: str) -> str:
    return f"{{{DCC_NS}}}{tag}"


def _s(tag: str) -> str:
    return f"{{{SI_NS}}}{tag}"


def _el(parent: ET.Element, tag: str, text: str | None = None, **attrib: str) -> ET.Element:
    element = ET.SubElement(parent, tag, attrib)
    if text is not None:
        element.text = text
    return element


def _text(parent: ET.Element, tag: str, *contents: str) -> ET.Element:
    """A dcc:textType or dcc:richContentType element holding English content."""
    element = _el(parent, _d(tag))
    for content in contents:
        _el(element, _d("content"), content, lang=LANG)
    return element


def _number(value: float) -> str:
    # repr is the shortest text that reads back as the same double, and matches
    # si:decimalType ("1e-05" and "6.2" alike).
    return repr(float(value))


def _positive(value: float) -> str:
    return _number(abs(value))


def _real(
    parent: ET.Element,
    value: float,
    unit: str,
    *,
    label: str | None = None,
    expanded: float | None = None,
    k: float = 2.0,
) -> ET.Element:
    real = _el(parent, _s("real"))
    if label:
        _el(real, _s("label"), label)
    _el(real, _s("value"), _number(value))
    _el(real, _s("unit"), unit)
    if expanded is not None:
        unc = _el(real, _s("expandedUnc"))
        _el(unc, _s("uncertainty"), _positive(expanded))
        _el(unc, _s("coverageFactor"), f"{k:g}")
        _el(unc, _s("coverageProbability"), COVERAGE_PROBABILITY)
        _el(unc, _s("distribution"), "normal")
    return real


def _angle(
    parent: ET.Element, theta_rad: float, expanded_rad: float | None, k: float, label: str
) -> None:
    hybrid = _el(parent, _s("hybrid"))
    _real(hybrid, theta_rad, "\\radian", label=label, expanded=expanded_rad, k=k)
    _real(
        hybrid,
        theta_rad * ARCSEC_PER_RAD,
        "\\arcsecond",
        label=label,
        expanded=None if expanded_rad is None else expanded_rad * ARCSEC_PER_RAD,
        k=k,
    )


def _location(parent: ET.Element, address: str) -> None:
    location = _el(parent, _d("location"))
    _text(location, "further", address.strip() or "not stated")


def _contact(parent: ET.Element, tag: str, party: Party) -> None:
    contact = _el(parent, _d(tag))
    _text(contact, "name", party.name)
    if party.email:
        _el(contact, _d("eMail"), party.email)
    _location(contact, party.address)


def _identification(parent: ET.Element, issuer: str, value: str, name: str) -> None:
    ident = _el(parent, _d("identification"))
    _el(ident, _d("issuer"), issuer)
    _el(ident, _d("value"), value)
    _text(ident, "name", name)


def _software(parent: ET.Element, content: CertificateContent) -> None:
    software = _el(parent, _d("software"))
    _text(software, "name", content.provenance.software)
    _el(software, _d("release"), content.provenance.software_version)
    _el(software, _d("type"), "application")
    _text(
        software,
        "description",
        f"Reduction algorithm {content.provenance.algorithm_version}; inputs SHA-256 "
        f"{content.provenance.inputs_sha256}.",
    )


def _core_data(parent: ET.Element, content: CertificateContent) -> None:
    core = _el(parent, _d("coreData"))
    _el(core, _d("countryCodeISO3166_1"), content.lab.country or UNSTATED_COUNTRY)
    _el(core, _d("usedLangCodeISO639_1"), LANG)
    _el(core, _d("mandatoryLangCodeISO639_1"), LANG)
    _el(core, _d("uniqueIdentifier"), content.number)
    idents = _el(core, _d("identifications"))
    _identification(
        idents, "calibrationLaboratory", content.provenance.session_reference, "Calibration session"
    )
    if content.received_on is not None:
        _el(core, _d("receiptDate"), content.received_on.isoformat())
    _el(core, _d("beginPerformanceDate"), content.calibrated_on.isoformat())
    _el(core, _d("endPerformanceDate"), content.calibrated_on.isoformat())
    _el(core, _d("performanceLocation"), "laboratory")
    _el(core, _d("issueDate"), content.issued_on.isoformat())
    if content.supersedes is not None:
        previous = _el(core, _d("previousReport"))
        _text(previous, "referral", f"Certificate {content.supersedes.number}, superseded")
        _el(previous, _d("referralID"), content.supersedes.number)
        _el(previous, _d("procedure"), "SHA-256 of the superseded certificate's PDF")
        _el(previous, _d("value"), content.supersedes.pdf_sha256)
        what = " ".join(content.supersedes.changes)
        _text(
            previous,
            "description",
            f"Reason for the amendment: {content.supersedes.reason}"
            + (f" What changed: {what}" if what else ""),
        )


def _items(parent: ET.Element, content: CertificateContent) -> None:
    item = content.item
    items = _el(parent, _d("items"))
    element = _el(items, _d("item"))
    _text(element, "name", item.description)
    lens = " ".join(p for p in (item.lens_make, item.lens_model) if p) or "not stated"
    _text(
        element,
        "description",
        f"Lens: {lens}"
        + (f", serial {item.lens_serial}" if item.lens_serial else "")
        + f". Format {item.format_width_mm:g} × {item.format_height_mm:g} mm; fiducial "
        f"marks: {item.fiducial_layout}.",
    )
    manufacturer = _el(element, _d("manufacturer"))
    _text(manufacturer, "name", item.make)
    _el(element, _d("model"), item.model)
    idents = _el(element, _d("identifications"))
    _identification(idents, "manufacturer", item.serial, "Camera body serial number")
    if item.lens_serial:
        _identification(idents, "manufacturer", item.lens_serial, "Lens serial number")
    quantities = _el(element, _d("itemQuantities"))
    if item.calibrated_focal_length_mm is not None:
        quantity = _el(quantities, _d("itemQuantity"))
        _text(quantity, "name", "Calibrated focal length")
        _real(quantity, item.calibrated_focal_length_mm, "\\milli\\metre")
    quantity = _el(quantities, _d("itemQuantity"))
    _text(quantity, "name", "Nominal distance between opposite fiducial marks")
    _real(quantity, item.fiducial_distance_mm, "\\milli\\metre")


def _authorisation_role(content: CertificateContent) -> str:
    approval = content.authorisation
    if approval is None:
        return "Authorized the certificate"
    at = approval.approved_at.astimezone(dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    return f"Authorized the certificate: {approval.meaning}, as {approval.role}, at {at}"


def _resp_person(parent: ET.Element, person: Person, role: str, *, main: bool) -> None:
    resp = _el(parent, _d("respPerson"))
    contact = _el(resp, _d("person"))
    _text(contact, "name", person.name)
    _el(contact, _d("eMail"), person.email)
    _el(resp, _d("role"), role)
    if main:
        _el(resp, _d("mainSigner"), "true")


def _statement(
    parent: ET.Element,
    declaration: str,
    *,
    ref_type: str,
    name: str | None = None,
    norms: Iterable[str] = (),
    traceable: bool | None = None,
    conformity: str | None = None,
) -> ET.Element:
    statement = _el(parent, _d("statement"), refType=ref_type)
    if name:
        _text(statement, "name", name)
    if traceable is not None:
        _el(statement, _d("traceable"), "true" if traceable else "false")
    for norm in norms:
        _el(statement, _d("norm"), norm)
    _text(statement, "declaration", declaration)
    if conformity is not None:
        _el(statement, _d("conformity"), conformity)
    return statement


CONFORMITY = {
    "pass": "pass",
    "fail": "fail",
    "conditional_pass": "conditionalPass",
    "conditional_fail": "conditionalFail",
}


def _statements(parent: ET.Element, content: CertificateContent) -> None:
    statements = _el(parent, _d("statements"))
    _statement(statements, ONLY_THIS_ITEM, ref_type="camcal_only_item_calibrated")
    _statement(statements, FULL_REPRODUCTION, ref_type="camcal_reproduction")
    _statement(statements, TRACEABILITY_STATEMENT, ref_type="camcal_traceability", traceable=True)
    _statement(statements, UNCERTAINTY_STATEMENT, ref_type="camcal_uncertainty")
    conformity = content.conformity
    _statement(
        statements,
        f"{conformity.specification}: {conformity.tolerance_text}. Decision rule: "
        f"{conformity.decision_rule_text} Verdict: {conformity.verdict_text}.",
        ref_type="basic_conformity",
        name="Statement of conformity",
        norms=[conformity.specification],
        conformity=CONFORMITY[conformity.verdict],
    )
    if content.recalibration is not None:
        statement = _statement(
            statements,
            f"Recalibration requested by the customer after "
            f"{content.recalibration.interval_months} months, by "
            f"{content.recalibration.due_on.isoformat()}.",
            ref_type="basic_recalibration",
            name="Recalibration",
        )
        _el(statement, _d("date"), content.recalibration.due_on.isoformat())
        _el(statement, _d("period"), f"P{content.recalibration.interval_months}M")


def _equipment(parent: ET.Element, instrument: InstrumentUsed) -> None:
    equipment = _el(parent, _d("measuringEquipment"))
    _text(equipment, "name", f"{instrument.role}: {instrument.name}")
    _text(
        equipment,
        "description",
        f"Calibration certificate {instrument.certificate_number}, calibrated "
        f"{instrument.calibrated_on.isoformat()}, due {instrument.due_on.isoformat()}."
        + (f" {instrument.constant}." if instrument.constant else ""),
    )
    if instrument.manufacturer:
        manufacturer = _el(equipment, _d("manufacturer"))
        _text(manufacturer, "name", instrument.manufacturer)
    idents = _el(equipment, _d("identifications"))
    _identification(idents, "manufacturer", instrument.serial, "Serial number")
    _identification(
        idents, "other", instrument.certificate_number, "Calibration certificate number"
    )


def _conditions(parent: ET.Element, content: CertificateContent) -> None:
    readings = [
        ("Ambient temperature", content.temperature_c, "\\degreecelsius"),
        ("Relative humidity", content.humidity_pct, "\\percent"),
    ]
    present = [(name, value, unit) for name, value, unit in readings if value is not None]
    if not present:
        return
    conditions = _el(parent, _d("influenceConditions"))
    for name, value, unit in present:
        condition = _el(conditions, _d("influenceCondition"))
        _text(condition, "name", name)
        data = _el(condition, _d("data"))
        quantity = _el(data, _d("quantity"))
        assert value is not None
        _real(quantity, value, unit)


def _result(parent: ET.Element, ident: str, name: str, description: str | None) -> ET.Element:
    result = _el(parent, _d("result"), id=ident)
    _text(result, "name", name)
    if description:
        _text(result, "description", description)
    return _el(result, _d("data"))


def _set_quantity(parent: ET.Element, line: SetLine, k: float) -> None:
    quantity = _el(parent, _d("quantity"))
    kind = "control set" if line.is_control else "measuring set"
    _text(quantity, "name", f"{line.label} ({kind}; positive {line.orientation} over negative N)")
    _angle(
        quantity,
        line.theta_rad,
        line.expanded_uncertainty_arcsec / ARCSEC_PER_RAD,
        k,
        f"theta {line.label}",
    )


def _results(parent: ET.Element, content: CertificateContent) -> None:
    r = content.results
    results = _el(parent, _d("results"))
    as_left = " (as left, after adjustment)" if content.as_found is not None else ""
    data = _result(
        results, "theta", f"ϑ, deviation of the fiducial cross from 90°{as_left}", SIGN_CONVENTION
    )
    quantity = _el(data, _d("quantity"), refType="camcal_theta")
    _angle(quantity, r.theta_rad, r.expanded_uncertainty_rad, r.coverage_factor, "theta")
    meta = _el(quantity, _d("measurementMetaData"))
    conformity = _el(meta, _d("metaData"), refType="basic_conformity")
    _text(conformity, "declaration", content.conformity.verdict_text)
    _el(conformity, _d("conformity"), CONFORMITY[content.conformity.verdict])

    data = _result(results, "first_quadrant", "First quadrant N–O–W, 90° − ϑ", r.first_quadrant_dms)
    quantity = _el(data, _d("quantity"))
    _real(
        quantity,
        90.0 - r.theta_rad * DEG_PER_RAD,
        "\\degree",
        label="first quadrant",
        expanded=r.expanded_uncertainty_rad * DEG_PER_RAD,
        k=r.coverage_factor,
    )
    for ident, title, lines in (
        ("control_sets", "Control sets (must reduce to zero)", r.controls),
        ("measuring_sets", "Measuring sets", r.sets),
    ):
        if not lines:
            continue
        data = _result(results, ident, title, None)
        listing = _el(data, _d("list"))
        for line in lines:
            _set_quantity(listing, line, r.coverage_factor)
    if r.s_ac_mm is not None and r.s_bd_mm is not None:
        data = _result(results, "diagonals", "Diagonals of the fiducial marks", None)
        listing = _el(data, _d("list"))
        for label, value in (("s_ac = |N − S|", r.s_ac_mm), ("s_bd = |W − E|", r.s_bd_mm)):
            quantity = _el(listing, _d("quantity"))
            _text(quantity, "name", label)
            _real(quantity, value, "\\milli\\metre")
    if r.rotation_offset_arcmin is not None:
        data = _result(results, "rotation_offset", "Rotation offset ε of the plates", None)
        quantity = _el(data, _d("quantity"))
        _real(quantity, r.rotation_offset_arcmin, "\\arcminute", label="epsilon")
    if content.fiducial is not None:
        _fiducial_results(results, content.fiducial, r.coverage_factor)
    _as_found_results(results, content)


def _as_found_results(results: ET.Element, content: CertificateContent) -> None:
    """The camera as found, before its adjustment: ϑ with its own verdict, and its
    fiducial figures, under ids of their own (``as_found_…``)."""
    found = content.as_found
    if found is None:
        return
    r = found.results
    data = _result(results, "as_found_theta", "ϑ as found (before adjustment)", SIGN_CONVENTION)
    quantity = _el(data, _d("quantity"), refType="camcal_theta_as_found")
    _angle(quantity, r.theta_rad, r.expanded_uncertainty_rad, r.coverage_factor, "theta as found")
    meta = _el(quantity, _d("measurementMetaData"))
    conformity = _el(meta, _d("metaData"), refType="basic_conformity")
    _text(conformity, "declaration", f"As found: {found.conformity.verdict_text}")
    _el(conformity, _d("conformity"), CONFORMITY[found.conformity.verdict])
    if found.fiducial is not None:
        _fiducial_results(results, found.fiducial, r.coverage_factor, as_found=True)


def _fiducial_results(
    results: ET.Element, f: FiducialCalibration, k: float, *, as_found: bool = False
) -> None:
    """The fiducial calibration's quantities: marks, distances, ϑ per pair, the centre."""
    prefix, said = ("as_found_", " (as found)") if as_found else ("", "")
    data = _result(
        results, f"{prefix}fiducial_marks", f"Coordinates of the fiducial marks{said}", None
    )
    listing = _el(data, _d("list"))
    for mark in f.marks:
        number = "" if mark.number is None else f" (maker's number {mark.number})"
        for axis, value, u in (
            ("x", mark.x_mm, mark.expanded_u_x_mm),
            ("y", mark.y_mm, mark.expanded_u_y_mm),
        ):
            quantity = _el(listing, _d("quantity"))
            _text(quantity, "name", f"Mark {mark.name}{number}, {axis}")
            _real(quantity, value, "\\milli\\metre", label=f"{axis} {mark.name}", expanded=u, k=k)
    data = _result(
        results, f"{prefix}fiducial_distances", f"Distances between opposite marks{said}", None
    )
    listing = _el(data, _d("list"))
    for d in f.distances:
        quantity = _el(listing, _d("quantity"))
        _text(quantity, "name", d.name)
        _real(quantity, d.distance_mm, "\\milli\\metre", expanded=d.expanded_u_mm, k=k)
    data = _result(
        results, f"{prefix}fiducial_pairs", f"ϑ of each pair of lines{said}", SIGN_CONVENTION
    )
    listing = _el(data, _d("list"))
    for p in f.pairs:
        quantity = _el(listing, _d("quantity"))
        _text(quantity, "name", p.pair_text)
        _angle(
            quantity,
            p.theta_arcsec / ARCSEC_PER_RAD,
            p.expanded_uncertainty_arcsec / ARCSEC_PER_RAD,
            k,
            f"theta {p.pair}",
        )
    centre = f.centre
    data = _result(
        results,
        f"{prefix}fiducial_centre",
        f"Offset of the fiducial centre from the principal point{said}",
        "The intersection of the lines joining opposite marks, minus the principal point; "
        f"{centre.principal_point_text}.",
    )
    listing = _el(data, _d("list"))
    if centre.principal_point_stated:
        u = centre.principal_point_u_mm or 0.0
        for axis, value in zip(("x_p", "y_p"), centre.principal_point_mm, strict=True):
            quantity = _el(listing, _d("quantity"), refType="camcal_principal_point")
            _text(quantity, "name", f"calibrated principal point, {axis}")
            _real(quantity, value, "\\milli\\metre", label=axis, expanded=k * u, k=k)
    for label, value in zip(("dx", "dy"), centre.offset_um, strict=True):
        quantity = _el(listing, _d("quantity"))
        _text(quantity, "name", label)
        _real(quantity, value, "\\micro\\metre", label=label)
    quantity = _el(listing, _d("quantity"), refType="camcal_centre_offset")
    _text(quantity, "name", "radial offset")
    _real(
        quantity,
        f.centre.radial_um,
        "\\micro\\metre",
        label="radial",
        expanded=f.centre.expanded_u_um,
        k=k,
    )
    # Every criterion's verdict beside the radial offset: the DCC has no quantity of its own
    # for "the camera's fiducial calibration", and the verdicts belong together.
    meta = _el(quantity, _d("measurementMetaData"))
    for c in f.criteria:
        conformity = _el(meta, _d("metaData"), refType="basic_conformity")
        _text(
            conformity,
            "declaration",
            f"{c.text}: {c.value_text}, limit {c.tolerance_text}: {c.verdict_text}",
        )
        _el(conformity, _d("conformity"), CONFORMITY[c.verdict])


def _measurement(parent: ET.Element, content: CertificateContent) -> None:
    results = _el(parent, _d("measurementResults"))
    measurement = _el(results, _d("measurementResult"))
    _text(measurement, "name", content.measurand)
    methods = _el(measurement, _d("usedMethods"))
    method = _el(methods, _d("usedMethod"), refType=f"camcal_{content.method}")
    _text(method, "name", content.method_text)
    _text(method, "description", content.procedure_text)
    equipments = _el(measurement, _d("measuringEquipments"))
    for instrument in content.instruments:
        _equipment(equipments, instrument)
    _conditions(measurement, content)
    _results(measurement, content)


def render_dcc(content: CertificateContent) -> bytes:
    root = ET.Element(_d("digitalCalibrationCertificate"), {"schemaVersion": SCHEMA_VERSION})
    admin = _el(root, _d("administrativeData"))
    software = _el(admin, _d("dccSoftware"))
    _software(software, content)
    _core_data(admin, content)
    _items(admin, content)
    lab = _el(admin, _d("calibrationLaboratory"))
    _contact(lab, "contact", content.lab)
    people = _el(admin, _d("respPersons"))
    _resp_person(people, content.performed_by, "Performed the calibration", main=False)
    _resp_person(people, content.authorized_by, _authorisation_role(content), main=True)
    _contact(admin, "customer", content.customer)
    _statements(admin, content)
    _measurement(root, content)
    ET.indent(root)
    data: bytes = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    return data + b"\n"
