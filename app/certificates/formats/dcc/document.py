"""The machine-readable form: a PTB Digital Calibration Certificate (DCC 3.2.0, D-SI 2.1.0),
the whole document from its administrative data and its measurement results; it is
validated against the shipped schemas (``validation``) before it is issued.

docs/certificates.md maps each part of the certificate to its DCC element. Angles are
given as ``si:hybrid``: radians (the SI unit, first, as D-SI requires) and seconds of arc,
both at the stored full precision; the rounding to 0.1″ belongs to the printed form.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from app.certificates.content.document import CertificateContent
from app.certificates.formats.dcc.administrative import administrative_data
from app.certificates.formats.dcc.elements import dcc
from app.certificates.formats.dcc.measurements import measurement_results

SCHEMA_VERSION = "3.2.0"


def render_dcc(content: CertificateContent) -> bytes:
    root = ET.Element(dcc("digitalCalibrationCertificate"), {"schemaVersion": SCHEMA_VERSION})
    administrative_data(root, content)
    measurement_results(root, content)
    ET.indent(root)
    data: bytes = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    return data + b"\n"
