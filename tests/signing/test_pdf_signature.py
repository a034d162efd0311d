"""The PDF's PAdES signature, checked with the customer's command (pdfsig) on real
certificate PDFs rendered by app.certificates, and the PDF/A-3b properties that signing
must leave intact (fonts embedded, XMP identification, output intent)."""

from __future__ import annotations

import datetime as dt
import io
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
from asn1crypto import cms
from pypdf import PdfReader
from pypdf.generic import ContentStream

from app.signing.credentials import certificate_pem
from app.signing.errors import SigningFailed, SigningKeyRefused
from app.signing.pdf import FIELD_NAME, PT_PER_MM, SIGNATURE_DESTINATION, Approval, sign_pdf
from app.signing.signer import LabSigner
from tests.signing.conftest import NOW
from tests.signing.forms import (
    SignedForms,
    hex_digit_changed,
    one_byte_changed,
    pdf_without_signature_place,
    run,
    sample_content,
    signature_value_offset,
    signed_forms,
    write,
)

PDFSIG = ["pdfsig"]
PDFAID = "{http://www.aiim.org/pdfa/ns/id/}"
RDF = "{http://www.w3.org/1999/02/22-rdf-syntax-ns#}"
PDF_NS = "{http://ns.adobe.com/pdf/1.3/}"
XMP_NS = "{http://ns.adobe.com/xap/1.0/}"


@pytest.fixture(scope="module")
def forms(signer: LabSigner) -> SignedForms:
    return signed_forms(signer)


def _signature_field(reader: PdfReader) -> Any:
    fields = reader.trailer["/Root"]["/AcroForm"]["/Fields"]
    [field] = [f.get_object() for f in fields]
    return field


def test_pdfsig_reports_a_valid_signature_over_the_whole_document(
    forms: SignedForms, tmp_path: Path
) -> None:
    done = run(PDFSIG, write(tmp_path, "certificate.pdf", forms.pdf))
    assert done.returncode == 0, done.stderr
    assert "Signature is Valid" in done.stdout
    assert "Total document signed" in done.stdout
    assert "Aerial Camera Calibration Lab signing key" in done.stdout
    assert "ETSI.CAdES.detached" in done.stdout


def _offset_in(pdf: bytes, where: str) -> int:
    if where == "the signed range":
        return len(pdf) // 3
    if where == "the signed DCC attachment":
        xml_file = pdf.index(b"/Subtype /text#2fxml")
        return pdf.index(b"stream\n", xml_file) + 200
    return signature_value_offset(pdf)


@pytest.mark.parametrize(
    "where", ["the signed range", "the signed DCC attachment", "the signature value"]
)
def test_pdfsig_refuses_the_pdf_after_a_one_byte_change(
    where: str, forms: SignedForms, tmp_path: Path
) -> None:
    at = _offset_in(forms.pdf, where)
    change = hex_digit_changed if where == "the signature value" else one_byte_changed
    tampered = change(forms.pdf, at)
    done = run(PDFSIG, write(tmp_path, "certificate.pdf", tampered))
    assert "Signature is Valid" not in done.stdout, done.stdout
    expected = "Signature is Invalid" if where == "the signature value" else "Digest Mismatch"
    assert expected in done.stdout, done.stdout


def test_every_font_is_embedded_after_signing(forms: SignedForms, tmp_path: Path) -> None:
    done = run(["pdffonts"], write(tmp_path, "certificate.pdf", forms.pdf))
    assert done.returncode == 0, done.stderr
    rows = done.stdout.splitlines()[2:]
    assert len(rows) >= 3, "the certificate's two fonts and the stamp's"
    for row in rows:
        # Columns: name type encoding emb sub uni object ID ("object ID" is two fields).
        assert row.split()[-5] == "yes", row
    assert any("DejaVuSans-Identity-H" in row for row in rows), "the stamp's font"


def _xmp(reader: PdfReader) -> ET.Element:
    data = reader.trailer["/Root"]["/Metadata"].get_object().get_data()
    return ET.fromstring(data[data.index(b"<x:xmpmeta") : data.index(b"</x:xmpmeta>") + 12])


def _xmp_value(xmp: ET.Element, name: str) -> str | None:
    for description in xmp.iter(f"{RDF}Description"):
        if name in description.attrib:
            return description.attrib[name]
        element = description.find(name)
        if element is not None:
            return element.text
    return None


def test_pdfa_identification_output_intent_and_attachments_survive(forms: SignedForms) -> None:
    before = PdfReader(io.BytesIO(forms.unsigned_pdf))
    after = PdfReader(io.BytesIO(forms.pdf))
    xmp = _xmp(after)
    assert _xmp_value(xmp, f"{PDFAID}part") == "3"
    assert _xmp_value(xmp, f"{PDFAID}conformance") == "B"
    intents = after.trailer["/Root"]["/OutputIntents"]
    assert [i["/S"] for i in intents] == ["/GTS_PDFA1"]
    assert intents[0]["/DestOutputProfile"].get_object().get_data() == (
        before.trailer["/Root"]["/OutputIntents"][0]["/DestOutputProfile"].get_object().get_data()
    )
    # A PDF/A-3 file is PDF 1.7: signing must not declare a later version.
    assert after.pdf_header == "%PDF-1.7"
    assert "/Version" not in after.trailer["/Root"]
    # What the information dictionary says, the XMP says too (ISO 19005-3, 6.6.2.3.1).
    info = after.trailer["/Info"]
    assert info["/Producer"] == _xmp_value(xmp, f"{PDF_NS}Producer")
    assert info["/Title"] == before.trailer["/Info"]["/Title"]
    modified = _xmp_value(xmp, f"{XMP_NS}ModifyDate")
    assert modified is not None and after.metadata is not None
    assert after.metadata.modification_date == dt.datetime.fromisoformat(modified)
    # The attachments are the forms as signed, byte for byte.
    number = forms.content.number
    assert after.attachments[f"{number}.xml"] == [forms.xml]
    assert after.attachments[f"{number}.csv"] == [forms.csv]


def test_the_signature_is_pades_b_b_with_the_approval_as_its_reason(forms: SignedForms) -> None:
    reader = PdfReader(io.BytesIO(forms.pdf))
    field = _signature_field(reader)
    assert field["/T"] == FIELD_NAME
    value = field["/V"].get_object()
    assert value["/SubFilter"] == "/ETSI.CAdES.detached"
    assert value["/Reason"] == (
        "Certificate CAMCAL-2026-0007 reviewed and approved for issue by Rita Reviewer (reviewer)"
    )
    signed_data = cms.ContentInfo.load(value["/Contents"].original_bytes)["content"]
    attributes = {a["type"].native for a in signed_data["signer_infos"][0]["signed_attrs"]}
    # B-B: the signing certificate is a signed attribute; the time is the dictionary's /M.
    assert "signing_certificate_v2" in attributes
    assert "signing_time" not in attributes
    assert "/M" in value
    # The last incremental update is the signature's: its byte range ends at the file's end.
    byte_range = list(value["/ByteRange"])
    assert byte_range[0] == 0 and byte_range[2] + byte_range[3] == len(forms.pdf)


def _stamp_lines(reader: PdfReader, widget: Any) -> list[str]:
    """The lines the field's appearance draws, as their /ActualText says."""
    stream = ContentStream(widget["/AP"]["/N"].get_object(), reader)
    return [
        str(operands[1]["/ActualText"])
        for operands, operator in stream.operations
        if operator == b"BDC" and "/ActualText" in operands[1]
    ]


def _widget(reader: PdfReader, page_index: int) -> Any:
    annotations = reader.pages[page_index].get("/Annots") or []
    widgets = [a.get_object() for a in annotations if a.get_object().get("/FT") == "/Sig"]
    assert len(widgets) == 1
    return widgets[0]


def test_the_visible_field_shows_name_role_and_time(forms: SignedForms) -> None:
    reader = PdfReader(io.BytesIO(forms.pdf))
    widget = _widget(reader, len(reader.pages) - 1)
    # Printable (PDF/A), neither hidden nor invisible, with its appearance.
    assert int(widget["/F"]) & 4 and not int(widget["/F"]) & (1 | 2 | 32)
    assert _stamp_lines(reader, widget) == [
        "Reviewed and approved for issue by",
        "Rita Reviewer, reviewer",
        "2026-03-14 09:30 UTC · digitally signed",
    ]
    # Drawn at its 7 pt, not shrunk to fit: every transformation only moves.
    stream = ContentStream(widget["/AP"]["/N"].get_object(), reader)
    scales = [(o[0], o[3]) for o, op in stream.operations if op == b"cm"]
    assert scales and all(scale == (1, 1) for scale in scales), scales


def test_the_field_goes_where_the_layout_marks_it(forms: SignedForms) -> None:
    # The certificate's authorisation block marks the place (id="cert-signature").
    reader = PdfReader(io.BytesIO(forms.unsigned_pdf))
    destination = reader.named_destinations[SIGNATURE_DESTINATION]
    page_index = reader.get_destination_page_number(destination)
    widget = _widget(PdfReader(io.BytesIO(forms.pdf)), page_index)
    left, _, _, top = (float(v) for v in widget["/Rect"])
    assert (left, top) == (
        pytest.approx(float(destination.left), abs=1),
        pytest.approx(float(destination.top), abs=1),
    )


def test_without_a_place_in_the_layout_the_field_goes_to_the_bottom_margin(
    signer: LabSigner, tmp_path: Path
) -> None:
    content = sample_content()
    pdf = pdf_without_signature_place(content)
    reader = PdfReader(io.BytesIO(pdf))
    assert SIGNATURE_DESTINATION not in reader.named_destinations
    signed = sign_pdf(
        pdf, signer, Approval(content.number, "Rita Reviewer", "reviewer", content.issued_at)
    )
    widget = _widget(PdfReader(io.BytesIO(signed)), len(reader.pages) - 1)
    left, _, _, top = (float(v) for v in widget["/Rect"])
    assert left == pytest.approx(15 * PT_PER_MM, abs=1)
    assert top < 17 * PT_PER_MM
    done = run(PDFSIG, write(tmp_path, "certificate.pdf", signed))
    assert "Signature is Valid" in done.stdout and "Total document signed" in done.stdout


def test_characters_the_font_lacks_become_question_marks(signer: LabSigner, tmp_path: Path) -> None:
    content = sample_content()
    approval = Approval(content.number, "Zoë Łukasiewicz 李", "reviewer (50%)", NOW)
    signed = sign_pdf(signed_forms(signer, content).unsigned_pdf, signer, approval)
    reader = PdfReader(io.BytesIO(signed))
    widget = _widget(reader, len(reader.pages) - 1)
    # The accented letters stay; the one DejaVu Sans lacks is drawn as "?".
    # ("%" is not taken for a pyHanko template parameter.)
    assert _stamp_lines(reader, widget)[1] == "Zoë Łukasiewicz ?, reviewer (50%)"
    fonts = subprocess.run(
        ["pdffonts", str(write(tmp_path, "c.pdf", signed))], capture_output=True, text=True
    )
    assert all(row.split()[-5] == "yes" for row in fonts.stdout.splitlines()[2:])


def test_a_file_that_is_not_a_pdf_is_not_signed(signer: LabSigner, forms: SignedForms) -> None:
    with pytest.raises(SigningFailed, match="cannot be read"):
        sign_pdf(b"%PDF-1.7 truncated", signer, forms.approval)


def test_an_expired_key_does_not_sign_the_pdf(signer: LabSigner, forms: SignedForms) -> None:
    with pytest.raises(SigningKeyRefused, match="expired"):
        sign_pdf(
            forms.unsigned_pdf, signer, forms.approval, at=signer.certificate.not_valid_after_utc
        )


def test_an_amendment_is_signed_like_a_first_issue(signer: LabSigner, tmp_path: Path) -> None:
    forms = signed_forms(signer, sample_content(amendment=True))
    done = run(PDFSIG, write(tmp_path, "amendment.pdf", forms.pdf))
    assert "Signature is Valid" in done.stdout and "Total document signed" in done.stdout
    assert forms.content.number.endswith("-R1")


def test_pdfsig_trusts_the_labs_certificate_once_it_is_in_an_nss_database(
    forms: SignedForms, signer: LabSigner, tmp_path: Path
) -> None:
    # docs/signatures.md: the customer adds the lab's published certificate to an NSS
    # database of their own, once; pdfsig then reports the certificate as trusted.
    lab = tmp_path / "lab-signing-key.pem"
    lab.write_text(certificate_pem(signer.certificate))
    nssdb = tmp_path / "camcal-trust"
    nssdb.mkdir()
    database = f"sql:{nssdb}"
    for command in (
        ["certutil", "-N", "-d", database, "--empty-password"],
        ["certutil", "-A", "-d", database, "-n", "lab signing key", "-t", "C,C,C", "-i", str(lab)],
    ):
        subprocess.run(command, check=True, capture_output=True, timeout=60)
    done = run([*PDFSIG, "-nssdir", database], write(tmp_path, "certificate.pdf", forms.pdf))
    assert "Signature is Valid" in done.stdout and "Total document signed" in done.stdout
    assert "Certificate is Trusted" in done.stdout, done.stdout
    untrusted = run(PDFSIG, write(tmp_path, "certificate.pdf", forms.pdf))
    assert "Certificate is Trusted" not in untrusted.stdout
