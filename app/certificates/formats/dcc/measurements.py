"""The DCC's ``dcc:measurementResults``: the method, the instruments used, the conditions,
and the results — ϑ with its verdict, the first quadrant, each set, the diagonals, the
fiducial calibration's quantities, and the camera as found."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from app.certificates.content.document import (
    SIGN_CONVENTION,
    CertificateContent,
    InstrumentUsed,
    SetLine,
)
from app.certificates.content.fiducial import FiducialCalibration
from app.certificates.formats.dcc.elements import (
    CONFORMITY,
    child,
    dcc,
    identification,
    si_angle,
    si_real,
    text_element,
)
from app.reductions.angles import ARCSEC_PER_RAD, DEG_PER_RAD


def _equipment(parent: ET.Element, instrument: InstrumentUsed) -> None:
    equipment = child(parent, dcc("measuringEquipment"))
    text_element(equipment, "name", f"{instrument.role}: {instrument.name}")
    text_element(
        equipment,
        "description",
        f"Calibration certificate {instrument.certificate_number}, calibrated "
        f"{instrument.calibrated_on.isoformat()}, due {instrument.due_on.isoformat()}."
        + (f" {instrument.constant}." if instrument.constant else ""),
    )
    if instrument.manufacturer:
        manufacturer = child(equipment, dcc("manufacturer"))
        text_element(manufacturer, "name", instrument.manufacturer)
    idents = child(equipment, dcc("identifications"))
    identification(idents, "manufacturer", instrument.serial, "Serial number")
    identification(idents, "other", instrument.certificate_number, "Calibration certificate number")


def _conditions(parent: ET.Element, content: CertificateContent) -> None:
    readings = [
        ("Ambient temperature", content.temperature_c, "\\degreecelsius"),
        ("Relative humidity", content.humidity_pct, "\\percent"),
    ]
    present = [(name, value, unit) for name, value, unit in readings if value is not None]
    if not present:
        return
    conditions = child(parent, dcc("influenceConditions"))
    for name, value, unit in present:
        condition = child(conditions, dcc("influenceCondition"))
        text_element(condition, "name", name)
        data = child(condition, dcc("data"))
        quantity = child(data, dcc("quantity"))
        assert value is not None
        si_real(quantity, value, unit)


def _result(parent: ET.Element, ident: str, name: str, description: str | None) -> ET.Element:
    result = child(parent, dcc("result"), id=ident)
    text_element(result, "name", name)
    if description:
        text_element(result, "description", description)
    return child(result, dcc("data"))


def _set_quantity(parent: ET.Element, line: SetLine, k: float) -> None:
    quantity = child(parent, dcc("quantity"))
    kind = "control set" if line.is_control else "measuring set"
    text_element(
        quantity, "name", f"{line.label} ({kind}; positive {line.orientation} over negative N)"
    )
    si_angle(
        quantity,
        line.theta_rad,
        line.expanded_uncertainty_arcsec / ARCSEC_PER_RAD,
        k,
        f"theta {line.label}",
    )


def _results(parent: ET.Element, content: CertificateContent) -> None:
    r = content.results
    results = child(parent, dcc("results"))
    as_left = " (as left, after adjustment)" if content.as_found is not None else ""
    data = _result(
        results, "theta", f"ϑ, deviation of the fiducial cross from 90°{as_left}", SIGN_CONVENTION
    )
    quantity = child(data, dcc("quantity"), refType="camcal_theta")
    si_angle(quantity, r.theta_rad, r.expanded_uncertainty_rad, r.coverage_factor, "theta")
    meta = child(quantity, dcc("measurementMetaData"))
    conformity = child(meta, dcc("metaData"), refType="basic_conformity")
    text_element(conformity, "declaration", content.conformity.verdict_text)
    child(conformity, dcc("conformity"), CONFORMITY[content.conformity.verdict])

    data = _result(results, "first_quadrant", "First quadrant N–O–W, 90° − ϑ", r.first_quadrant_dms)
    quantity = child(data, dcc("quantity"))
    si_real(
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
        listing = child(data, dcc("list"))
        for line in lines:
            _set_quantity(listing, line, r.coverage_factor)
    if r.s_ac_mm is not None and r.s_bd_mm is not None:
        data = _result(results, "diagonals", "Diagonals of the fiducial marks", None)
        listing = child(data, dcc("list"))
        for label, value in (("s_ac = |N − S|", r.s_ac_mm), ("s_bd = |W − E|", r.s_bd_mm)):
            quantity = child(listing, dcc("quantity"))
            text_element(quantity, "name", label)
            si_real(quantity, value, "\\milli\\metre")
    if r.rotation_offset_arcmin is not None:
        data = _result(results, "rotation_offset", "Rotation offset ε of the plates", None)
        quantity = child(data, dcc("quantity"))
        si_real(quantity, r.rotation_offset_arcmin, "\\arcminute", label="epsilon")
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
    quantity = child(data, dcc("quantity"), refType="camcal_theta_as_found")
    si_angle(quantity, r.theta_rad, r.expanded_uncertainty_rad, r.coverage_factor, "theta as found")
    meta = child(quantity, dcc("measurementMetaData"))
    conformity = child(meta, dcc("metaData"), refType="basic_conformity")
    text_element(conformity, "declaration", f"As found: {found.conformity.verdict_text}")
    child(conformity, dcc("conformity"), CONFORMITY[found.conformity.verdict])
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
    listing = child(data, dcc("list"))
    for mark in f.marks:
        number = "" if mark.number is None else f" (maker's number {mark.number})"
        for axis, value, u in (
            ("x", mark.x_mm, mark.expanded_u_x_mm),
            ("y", mark.y_mm, mark.expanded_u_y_mm),
        ):
            quantity = child(listing, dcc("quantity"))
            text_element(quantity, "name", f"Mark {mark.name}{number}, {axis}")
            si_real(quantity, value, "\\milli\\metre", label=f"{axis} {mark.name}", expanded=u, k=k)
    data = _result(
        results, f"{prefix}fiducial_distances", f"Distances between opposite marks{said}", None
    )
    listing = child(data, dcc("list"))
    for d in f.distances:
        quantity = child(listing, dcc("quantity"))
        text_element(quantity, "name", d.name)
        si_real(quantity, d.distance_mm, "\\milli\\metre", expanded=d.expanded_u_mm, k=k)
    data = _result(
        results, f"{prefix}fiducial_pairs", f"ϑ of each pair of lines{said}", SIGN_CONVENTION
    )
    listing = child(data, dcc("list"))
    for p in f.pairs:
        quantity = child(listing, dcc("quantity"))
        text_element(quantity, "name", p.pair_text)
        si_angle(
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
    listing = child(data, dcc("list"))
    if centre.principal_point_stated:
        u = centre.principal_point_u_mm or 0.0
        for axis, value in zip(("x_p", "y_p"), centre.principal_point_mm, strict=True):
            quantity = child(listing, dcc("quantity"), refType="camcal_principal_point")
            text_element(quantity, "name", f"calibrated principal point, {axis}")
            si_real(quantity, value, "\\milli\\metre", label=axis, expanded=k * u, k=k)
    for label, value in zip(("dx", "dy"), centre.offset_um, strict=True):
        quantity = child(listing, dcc("quantity"))
        text_element(quantity, "name", label)
        si_real(quantity, value, "\\micro\\metre", label=label)
    quantity = child(listing, dcc("quantity"), refType="camcal_centre_offset")
    text_element(quantity, "name", "radial offset")
    si_real(
        quantity,
        f.centre.radial_um,
        "\\micro\\metre",
        label="radial",
        expanded=f.centre.expanded_u_um,
        k=k,
    )
    # Every criterion's verdict beside the radial offset: the DCC has no quantity of its own
    # for "the camera's fiducial calibration", and the verdicts belong together.
    meta = child(quantity, dcc("measurementMetaData"))
    for c in f.criteria:
        conformity = child(meta, dcc("metaData"), refType="basic_conformity")
        text_element(
            conformity,
            "declaration",
            f"{c.text}: {c.value_text}, limit {c.tolerance_text}: {c.verdict_text}",
        )
        child(conformity, dcc("conformity"), CONFORMITY[c.verdict])


def measurement_results(parent: ET.Element, content: CertificateContent) -> None:
    results = child(parent, dcc("measurementResults"))
    measurement = child(results, dcc("measurementResult"))
    text_element(measurement, "name", content.measurand)
    methods = child(measurement, dcc("usedMethods"))
    method = child(methods, dcc("usedMethod"), refType=f"camcal_{content.method}")
    text_element(method, "name", content.method_text)
    text_element(method, "description", content.procedure_text)
    equipments = child(measurement, dcc("measuringEquipments"))
    for instrument in content.instruments:
        _equipment(equipments, instrument)
    _conditions(measurement, content)
    _results(measurement, content)
