"""Real certificate forms, made through app.certificates' public functions and signed in
the order the issuing path signs them: the DCC, then the PDF that carries it.

This is the one place these tests call app.certificates, so a move of its modules
touches one import block here.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

from asn1crypto import cms
from weasyprint import HTML

from app.certificates.content.document import CertificateContent
from app.certificates.formats.csv import render_csv
from app.certificates.formats.dcc.document import render_dcc
from app.certificates.formats.dcc.elements import DCC_NS
from app.certificates.formats.dcc.validation import validate as validate_dcc
from app.certificates.formats.pdf import PDF_VARIANT, render_pdf, render_print_html
from app.certificates.formats.rendering import associated_files
from app.signing.dcc import sign_dcc
from app.signing.pdf import SIGNATURE_DESTINATION, Approval, sign_pdf
from app.signing.signer import LabSigner
from tests.certificates.conftest import dcc_schema
from tests.certificates.sample import sample_content

__all__ = ["DCC_NS", "dcc_schema", "render_dcc", "sample_content", "validate_dcc"]


@dataclass(frozen=True)
class SignedForms:
    content: CertificateContent
    unsigned_xml: bytes
    xml: bytes
    csv: bytes
    unsigned_pdf: bytes
    pdf: bytes
    approval: Approval


def approval_of(content: CertificateContent, role: str = "reviewer") -> Approval:
    return Approval(
        certificate_number=content.number,
        authoriser_name=content.authorized_by.name,
        authoriser_role=role,
        approved_at=content.issued_at,
    )


def signed_forms(
    signer: LabSigner, content: CertificateContent | None = None, *, role: str = "reviewer"
) -> SignedForms:
    """Sign the DCC, check it against the schemas, attach exactly those bytes to the
    PDF/A, render it, sign it last."""
    content = content or sample_content()
    csv = render_csv(content)
    unsigned_xml = render_dcc(content)
    xml = sign_dcc(unsigned_xml, signer)
    validate_dcc(xml)
    unsigned_pdf = render_pdf(content, associated_files(content.number, csv, xml)).data
    approval = approval_of(content, role)
    return SignedForms(
        content=content,
        unsigned_xml=unsigned_xml,
        xml=xml,
        csv=csv,
        unsigned_pdf=unsigned_pdf,
        pdf=sign_pdf(unsigned_pdf, signer, approval),
        approval=approval,
    )


def pdf_without_signature_place(content: CertificateContent) -> bytes:
    """The certificate's paper form without the element that marks the signature's place
    (``id="cert-signature"`` in its authorisation block), rendered to PDF/A-3b by
    WeasyPrint as the certificate is: what a layout without that place gives the signer."""
    html = render_print_html(content)
    unmarked, count = re.subn(rf'<div id="{SIGNATURE_DESTINATION}"[^>]*></div>', "", html)
    assert count == 1, "the certificate's layout marks the signature's place once"
    data = HTML(string=unmarked).write_pdf(pdf_variant=PDF_VARIANT)
    assert isinstance(data, bytes)
    return data


def run(command: list[str], path: Path) -> subprocess.CompletedProcess[str]:
    """One of the customer's commands, on a file, as they run it."""
    return subprocess.run([*command, str(path)], capture_output=True, text=True, timeout=120)


def write(tmp_path: Path, name: str, data: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def one_byte_changed(data: bytes, at: int) -> bytes:
    """The same bytes with the one at ``at`` changed (to another printable byte, so the
    file still parses where it did)."""
    changed = b"A" if data[at : at + 1] != b"A" else b"B"
    return data[:at] + changed + data[at + 1 :]


def hex_digit_changed(data: bytes, at: int) -> bytes:
    """The same bytes with the hex digit at ``at`` changed to another hex digit."""
    changed = b"0" if data[at : at + 1] != b"0" else b"1"
    return data[:at] + changed + data[at + 1 :]


def signature_value_offset(pdf: bytes) -> int:
    """Where, in the hex of /Contents, a digit of the RSA signature value is."""
    contents = pdf.index(b"/Contents <") + len(b"/Contents <")
    der = bytes.fromhex(pdf[contents : pdf.index(b">", contents)].decode("ascii"))
    signer_info = cms.ContentInfo.load(der)["content"]["signer_infos"][0]
    return contents + 2 * (der.index(signer_info["signature"].native) + 100)
