"""The DCC's ``dcc:administrativeData``: the software, the core data (number, dates, the
superseded certificate), the item, the laboratory, the people responsible, the customer,
and the statements (traceability, uncertainty, conformity, recalibration)."""

from __future__ import annotations

import datetime as dt
import xml.etree.ElementTree as ET
from collections.abc import Iterable

from app.certificates.content.document import (
    FULL_REPRODUCTION,
    ONLY_THIS_ITEM,
    TRACEABILITY_STATEMENT,
    UNCERTAINTY_STATEMENT,
    CertificateContent,
    Party,
    Person,
)
from app.certificates.formats.dcc.elements import (
    CONFORMITY,
    LANG,
    child,
    dcc,
    identification,
    si_real,
    text_element,
)

# ISO 3166-1 user-assigned code, for snapshots made before the lab's country was recorded.
UNSTATED_COUNTRY = "ZZ"


def _location(parent: ET.Element, address: str) -> None:
    location = child(parent, dcc("location"))
    text_element(location, "further", address.strip() or "not stated")


def _contact(parent: ET.Element, tag: str, party: Party) -> None:
    contact = child(parent, dcc(tag))
    text_element(contact, "name", party.name)
    if party.email:
        child(contact, dcc("eMail"), party.email)
    _location(contact, party.address)


def _software(parent: ET.Element, content: CertificateContent) -> None:
    software = child(parent, dcc("software"))
    text_element(software, "name", content.provenance.software)
    child(software, dcc("release"), content.provenance.software_version)
    child(software, dcc("type"), "application")
    text_element(
        software,
        "description",
        f"Reduction algorithm {content.provenance.algorithm_version}; inputs SHA-256 "
        f"{content.provenance.inputs_sha256}.",
    )


def _core_data(parent: ET.Element, content: CertificateContent) -> None:
    core = child(parent, dcc("coreData"))
    child(core, dcc("countryCodeISO3166_1"), content.lab.country or UNSTATED_COUNTRY)
    child(core, dcc("usedLangCodeISO639_1"), LANG)
    child(core, dcc("mandatoryLangCodeISO639_1"), LANG)
    child(core, dcc("uniqueIdentifier"), content.number)
    idents = child(core, dcc("identifications"))
    identification(
        idents, "calibrationLaboratory", content.provenance.session_reference, "Calibration session"
    )
    if content.received_on is not None:
        child(core, dcc("receiptDate"), content.received_on.isoformat())
    child(core, dcc("beginPerformanceDate"), content.calibrated_on.isoformat())
    child(core, dcc("endPerformanceDate"), content.calibrated_on.isoformat())
    child(core, dcc("performanceLocation"), "laboratory")
    child(core, dcc("issueDate"), content.issued_on.isoformat())
    if content.supersedes is not None:
        previous = child(core, dcc("previousReport"))
        text_element(previous, "referral", f"Certificate {content.supersedes.number}, superseded")
        child(previous, dcc("referralID"), content.supersedes.number)
        child(previous, dcc("procedure"), "SHA-256 of the superseded certificate's PDF")
        child(previous, dcc("value"), content.supersedes.pdf_sha256)
        what = " ".join(content.supersedes.changes)
        text_element(
            previous,
            "description",
            f"Reason for the amendment: {content.supersedes.reason}"
            + (f" What changed: {what}" if what else ""),
        )


def _items(parent: ET.Element, content: CertificateContent) -> None:
    item = content.item
    items = child(parent, dcc("items"))
    element = child(items, dcc("item"))
    text_element(element, "name", item.description)
    lens = " ".join(p for p in (item.lens_make, item.lens_model) if p) or "not stated"
    text_element(
        element,
        "description",
        f"Lens: {lens}"
        + (f", serial {item.lens_serial}" if item.lens_serial else "")
        + f". Format {item.format_width_mm:g} × {item.format_height_mm:g} mm; fiducial "
        f"marks: {item.fiducial_layout}.",
    )
    manufacturer = child(element, dcc("manufacturer"))
    text_element(manufacturer, "name", item.make)
    child(element, dcc("model"), item.model)
    idents = child(element, dcc("identifications"))
    identification(idents, "manufacturer", item.serial, "Camera body serial number")
    if item.lens_serial:
        identification(idents, "manufacturer", item.lens_serial, "Lens serial number")
    quantities = child(element, dcc("itemQuantities"))
    if item.calibrated_focal_length_mm is not None:
        quantity = child(quantities, dcc("itemQuantity"))
        text_element(quantity, "name", "Calibrated focal length")
        si_real(quantity, item.calibrated_focal_length_mm, "\\milli\\metre")
    quantity = child(quantities, dcc("itemQuantity"))
    text_element(quantity, "name", "Nominal distance between opposite fiducial marks")
    si_real(quantity, item.fiducial_distance_mm, "\\milli\\metre")


def _authorisation_role(content: CertificateContent) -> str:
    approval = content.authorisation
    if approval is None:
        return "Authorized the certificate"
    at = approval.approved_at.astimezone(dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    return f"Authorized the certificate: {approval.meaning}, as {approval.role}, at {at}"


def _resp_person(parent: ET.Element, person: Person, role: str, *, main: bool) -> None:
    resp = child(parent, dcc("respPerson"))
    contact = child(resp, dcc("person"))
    text_element(contact, "name", person.name)
    child(contact, dcc("eMail"), person.email)
    child(resp, dcc("role"), role)
    if main:
        child(resp, dcc("mainSigner"), "true")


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
    statement = child(parent, dcc("statement"), refType=ref_type)
    if name:
        text_element(statement, "name", name)
    if traceable is not None:
        child(statement, dcc("traceable"), "true" if traceable else "false")
    for norm in norms:
        child(statement, dcc("norm"), norm)
    text_element(statement, "declaration", declaration)
    if conformity is not None:
        child(statement, dcc("conformity"), conformity)
    return statement


def _statements(parent: ET.Element, content: CertificateContent) -> None:
    statements = child(parent, dcc("statements"))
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
        child(statement, dcc("date"), content.recalibration.due_on.isoformat())
        child(statement, dcc("period"), f"P{content.recalibration.interval_months}M")


def administrative_data(parent: ET.Element, content: CertificateContent) -> None:
    admin = child(parent, dcc("administrativeData"))
    software = child(admin, dcc("dccSoftware"))
    _software(software, content)
    _core_data(admin, content)
    _items(admin, content)
    lab = child(admin, dcc("calibrationLaboratory"))
    _contact(lab, "contact", content.lab)
    people = child(admin, dcc("respPersons"))
    _resp_person(people, content.performed_by, "Performed the calibration", main=False)
    _resp_person(people, content.authorized_by, _authorisation_role(content), main=True)
    _contact(admin, "customer", content.customer)
    _statements(admin, content)
