"""The DCC schemas shipped in ``app/certificates/xsd/`` (DCC 3.2.0, D-SI 2.1.0, XML
Signature), and the check that a generated DCC validates against them: one that does not
is never issued."""

from __future__ import annotations

import functools

import xmlschema

from app import resources
from app.certificates.formats.dcc.elements import DS_NS, SI_NS

XSD_DIR = resources.DCC_XSD_DIR
DCC_XSD = XSD_DIR / "dcc_3_2_0.xsd"
DSI_XSD = XSD_DIR / "dsi_2_1_0.xsd"
DS_XSD = XSD_DIR / "ds_0_1.xsd"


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
