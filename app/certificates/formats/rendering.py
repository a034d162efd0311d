"""A certificate's three forms made together for an issue: the CSV, the DCC XML (refused
unless it validates) and the PDF/A-3, which carries the other two inside it.

An issued certificate is signed by the lab (``app.signing``) in this order: the DCC XML is
rendered and signed, exactly those bytes are attached to the PDF/A-3, and the PDF is
signed last; the signed bytes are what is stored and hashed (``service.issuing``).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

from app.certificates.content.document import CertificateContent
from app.certificates.formats.csv import render_csv
from app.certificates.formats.dcc.document import render_dcc
from app.certificates.formats.dcc.validation import DccInvalidError, validate
from app.certificates.formats.pdf import EmbeddedFile, render_pdf
from app.errors import DomainError
from app.signing.dcc import sign_dcc
from app.signing.pdf import Approval, sign_pdf
from app.signing.signer import LabSigner


class CertificateNotIssuableError(DomainError):
    status = 500
    slug = "certificate-not-issuable"
    title = "The certificate could not be produced"


@dataclass(frozen=True)
class Forms:
    pdf: bytes
    csv: bytes
    xml: bytes
    page_count: int


def sha256_hex(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def associated_files(number: str, csv: bytes, xml: bytes) -> list[EmbeddedFile]:
    """The machine-readable forms, as the PDF/A carries them."""
    return [
        EmbeddedFile(
            f"{number}.xml", xml, "Digital Calibration Certificate (PTB DCC 3.2.0)", "Alternative"
        ),
        EmbeddedFile(f"{number}.csv", csv, "Results, one row per result", "Data"),
    ]


def approval_of(content: CertificateContent, role: str) -> Approval:
    """The approval the PDF's signature names: the authoriser, in the role they acted in."""
    return Approval(
        certificate_number=content.number,
        authoriser_name=content.authorized_by.name,
        authoriser_role=role,
        approved_at=content.issued_at,
    )


@dataclass(frozen=True)
class Signing:
    """Who signs a certificate (the lab's key) and the approval its signature names."""

    signer: LabSigner
    approval: Approval


def render_forms(content: CertificateContent, signing: Signing | None = None) -> Forms:
    """The CSV, the DCC XML (refused unless it validates) and the PDF/A, which carries the
    other two inside it as associated files. With ``signing``, the DCC is signed before it
    is validated and attached, and the PDF is signed last, so each signature covers the
    final bytes (the issuing path always signs)."""
    csv = render_csv(content)
    xml = render_dcc(content)
    if signing is not None:
        xml = sign_dcc(xml, signing.signer, at=content.issued_at)
    try:
        validate(xml)
    except DccInvalidError as exc:
        raise CertificateNotIssuableError(
            f"The DCC XML of {content.number} does not validate against the DCC 3.2.0 "
            f"schema ({exc}); nothing was issued."
        ) from exc
    pdf = render_pdf(content, associated_files(content.number, csv, xml))
    if not pdf.data.startswith(b"%PDF-") or pdf.page_count < 1:
        raise CertificateNotIssuableError(f"The PDF of {content.number} came out empty.")
    data = pdf.data
    if signing is not None:
        data = sign_pdf(data, signing.signer, signing.approval, at=content.issued_at)
    return Forms(pdf=data, csv=csv, xml=xml, page_count=pdf.page_count)
