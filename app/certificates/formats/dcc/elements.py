"""The building blocks of the DCC's XML: the two namespaces, qualified names, elements
with text or English content, ``si:real`` with its expanded uncertainty, an angle as
``si:hybrid`` (radians first, as D-SI requires, then seconds of arc), an identification,
and the DCC's words for a verdict."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from app.reductions.angles import ARCSEC_PER_RAD

DCC_NS = "https://ptb.de/dcc"
SI_NS = "https://ptb.de/si"
DS_NS = "http://www.w3.org/2000/09/xmldsig#"
LANG = "en"
COVERAGE_PROBABILITY = "0.95"

ET.register_namespace("dcc", DCC_NS)
ET.register_namespace("si", SI_NS)


def dcc(tag: str) -> str:
    """The qualified name of a DCC element."""
    return f"{{{DCC_NS}}}{tag}"


def si(tag: str) -> str:
    """The qualified name of a D-SI element."""
    return f"{{{SI_NS}}}{tag}"


def child(parent: ET.Element, tag: str, text: str | None = None, **attrib: str) -> ET.Element:
    element = ET.SubElement(parent, tag, attrib)
    if text is not None:
        element.text = text
    return element


def text_element(parent: ET.Element, tag: str, *contents: str) -> ET.Element:
    """A dcc:textType or dcc:richContentType element holding English content."""
    element = child(parent, dcc(tag))
    for content in contents:
        child(element, dcc("content"), content, lang=LANG)
    return element


def decimal(value: float) -> str:
    # repr is the shortest text that reads back as the same double, and matches
    # si:decimalType ("1e-05" and "6.2" alike).
    return repr(float(value))


def positive_decimal(value: float) -> str:
    return decimal(abs(value))


def si_real(
    parent: ET.Element,
    value: float,
    unit: str,
    *,
    label: str | None = None,
    expanded: float | None = None,
    k: float = 2.0,
) -> ET.Element:
    real = child(parent, si("real"))
    if label:
        child(real, si("label"), label)
    child(real, si("value"), decimal(value))
    child(real, si("unit"), unit)
    if expanded is not None:
        unc = child(real, si("expandedUnc"))
        child(unc, si("uncertainty"), positive_decimal(expanded))
        child(unc, si("coverageFactor"), f"{k:g}")
        child(unc, si("coverageProbability"), COVERAGE_PROBABILITY)
        child(unc, si("distribution"), "normal")
    return real


def si_angle(
    parent: ET.Element, theta_rad: float, expanded_rad: float | None, k: float, label: str
) -> None:
    hybrid = child(parent, si("hybrid"))
    si_real(hybrid, theta_rad, "\\radian", label=label, expanded=expanded_rad, k=k)
    si_real(
        hybrid,
        theta_rad * ARCSEC_PER_RAD,
        "\\arcsecond",
        label=label,
        expanded=None if expanded_rad is None else expanded_rad * ARCSEC_PER_RAD,
        k=k,
    )


def identification(parent: ET.Element, issuer: str, value: str, name: str) -> None:
    ident = child(parent, dcc("identification"))
    child(ident, dcc("issuer"), issuer)
    child(ident, dcc("value"), value)
    text_element(ident, "name", name)


CONFORMITY = {
    "pass": "pass",
    "fail": "fail",
    "conditional_pass": "conditionalPass",
    "conditional_fail": "conditionalFail",
}
