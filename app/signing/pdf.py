"""Signing the certificate's PDF/A-3b: PAdES baseline B-B (pyHanko), as the file's last
incremental update, with a visible field that shows who approved it and when.

Sign the PDF last: its attachments (the signed DCC, the CSV) must be final, since any
byte changed afterwards breaks the signature. What comes back is stored and hashed as it
is.

Where the field goes: the certificate's layout marks the place with an element whose id
is ``cert-signature``, sized :data:`FIELD_WIDTH_MM` × :data:`FIELD_HEIGHT_MM`; WeasyPrint
writes every id as a PDF named destination (page and top-left corner), and the signer
reads it back from the finished PDF. So the template alone decides where the field sits
and moves it with the layout, and the signer needs no knowledge of the page. A PDF
without that destination gets the field in the bottom margin of its last page, left
(:data:`FALLBACK_LEFT_MM`, :data:`FALLBACK_BOTTOM_MM`), where the certificate's A4 layout
(15 mm left, 17 mm bottom margins, page footer on the right) leaves room.

PDF/A-3b survives signing: the stamp's font is embedded (``app.signing.stamp_font``), the
widget is printable with an appearance stream, and the output intent and the XMP
identification stay. pyHanko rewrites the XMP with ``pdf:Producer`` = "pyHanko x.y" but
appends "; pyHanko x.y" to the document information's Producer; PDF/A requires the two to
agree, so the information dictionary's Producer is set to exactly what pyHanko writes in
the XMP before it signs.
"""

from __future__ import annotations

import datetime as dt
import io
from dataclasses import dataclass

from asn1crypto import x509 as asn1_x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import padding
from pyhanko.pdf_utils import generic
from pyhanko.pdf_utils.incremental_writer import IncrementalPdfFileWriter
from pyhanko.pdf_utils.layout import AxisAlignment, Margins, SimpleBoxLayoutRule
from pyhanko.pdf_utils.metadata.model import VENDOR
from pyhanko.pdf_utils.misc import PdfError
from pyhanko.pdf_utils.reader import PdfFileReader
from pyhanko.pdf_utils.text import TextBoxStyle
from pyhanko.sign import fields, signers
from pyhanko.stamp import TextStampStyle
from pyhanko_certvalidator.registry import SimpleCertificateStore

from app.signing.errors import SigningFailed
from app.signing.signer import LabSigner
from app.signing.stamp_font import StampFont, printable
from app.signing.threads import outside_running_loop

SIGNATURE_DESTINATION = "cert-signature"
FIELD_NAME = "LabSignature"
FIELD_WIDTH_MM = 70.0
FIELD_HEIGHT_MM = 13.0
FALLBACK_LEFT_MM = 15.0
FALLBACK_BOTTOM_MM = 2.5
STAMP_FONT_PT = 7
PT_PER_MM = 72 / 25.4
DIGEST = "sha256"
HASHES: dict[str, hashes.HashAlgorithm] = {
    "sha256": hashes.SHA256(),
    "sha384": hashes.SHA384(),
    "sha512": hashes.SHA512(),
}


@dataclass(frozen=True)
class Approval:
    """Who authorised the certificate for issue, in what role, and when."""

    certificate_number: str
    authoriser_name: str
    authoriser_role: str
    approved_at: dt.datetime

    @property
    def reason(self) -> str:
        return (
            f"Certificate {self.certificate_number} reviewed and approved for issue by "
            f"{self.authoriser_name} ({self.authoriser_role})"
        )

    @property
    def stamp_text(self) -> str:
        when = self.approved_at.astimezone(dt.UTC)
        return (
            f"Reviewed and approved for issue by\n{self.authoriser_name}, "
            f"{self.authoriser_role}\n{when:%Y-%m-%d %H:%M} UTC · digitally signed"
        )


@dataclass(frozen=True)
class FieldPlace:
    page_index: int
    # PDF points, (left, bottom, right, top); whole points, as pyHanko takes them.
    box: tuple[int, int, int, int]
    from_layout: bool


def _name_tree_lookup(node: generic.PdfObject, name: str) -> generic.PdfObject | None:
    """The value of ``name`` in a PDF name tree (ISO 32000-1 §7.9.6)."""
    node = node.get_object()
    if not isinstance(node, generic.DictionaryObject):
        return None
    names = node.get("/Names")
    if isinstance(names, generic.ArrayObject):
        for index in range(0, len(names) - 1, 2):
            if str(names[index]) == name:
                value: generic.PdfObject = names.raw_get(index + 1)
                return value
    for kid in node.get("/Kids", ()):
        found = _name_tree_lookup(kid, name)
        if found is not None:
            return found
    return None


def _page_refs(node: generic.PdfObject) -> list[tuple[int, int]]:
    result: list[tuple[int, int]] = []
    for kid in node.get_object().get("/Kids", ()):
        if kid.get_object().get("/Type") == "/Pages":
            result += _page_refs(kid)
        else:
            result.append((kid.idnum, kid.generation))
    return result


def field_place(reader: PdfFileReader) -> FieldPlace:
    """Where the visible field goes: at the layout's ``cert-signature`` destination if
    the PDF has one, else in the last page's bottom margin."""
    width, height = round(FIELD_WIDTH_MM * PT_PER_MM), round(FIELD_HEIGHT_MM * PT_PER_MM)
    pages = _page_refs(reader.root["/Pages"])
    dests = reader.root.get("/Names", generic.DictionaryObject()).get("/Dests")
    target = _name_tree_lookup(dests, SIGNATURE_DESTINATION) if dests is not None else None
    if target is not None:
        target = target.get_object()
        if isinstance(target, generic.DictionaryObject):
            target = target["/D"].get_object()
        page, kind = target.raw_get(0), target[1]
        if kind == "/XYZ" and (page.idnum, page.generation) in pages:
            left, top = round(float(target[2])), round(float(target[3]))
            box = (left, top - height, left + width, top)
            return FieldPlace(pages.index((page.idnum, page.generation)), box, True)
    left, bottom = round(FALLBACK_LEFT_MM * PT_PER_MM), round(FALLBACK_BOTTOM_MM * PT_PER_MM)
    return FieldPlace(len(pages) - 1, (left, bottom, left + width, bottom + height), False)


class KeyObjectSigner(signers.Signer):
    """A pyHanko signer over a key already in memory. pyHanko's own SimpleSigner parses
    the key again for every signature, which for RSA-3072 costs about a second."""

    def __init__(self, lab: LabSigner) -> None:
        der = serialization.Encoding.DER
        super().__init__(
            signing_cert=asn1_x509.Certificate.load(lab.certificate.public_bytes(der)),
            cert_registry=SimpleCertificateStore.from_certs(
                [asn1_x509.Certificate.load(c.public_bytes(der)) for c in lab.chain]
            ),
        )
        self.private_key = lab.private_key

    async def async_sign_raw(
        self, data: bytes, digest_algorithm: str, dry_run: bool = False
    ) -> bytes:
        mechanism = self.get_signature_mechanism_for_digest(digest_algorithm).signature_algo
        if mechanism != "rsassa_pkcs1v15":
            raise SigningFailed(f"The signature mechanism {mechanism} does not fit the lab's key.")
        return self.private_key.sign(data, padding.PKCS1v15(), HASHES[digest_algorithm])


def _producer_as_pyhanko_writes_it(writer: IncrementalPdfFileWriter) -> None:
    info_ref = writer.prev.trailer_view.get_value_as_reference("/Info", optional=True)
    if info_ref is None:
        return
    info = info_ref.get_object()
    assert isinstance(info, generic.DictionaryObject)
    info["/Producer"] = generic.TextStringObject(VENDOR)
    writer.mark_update(info_ref)


def sign_pdf(
    pdf: bytes, signer: LabSigner, approval: Approval, *, at: dt.datetime | None = None
) -> bytes:
    """The PDF signed with the lab's key: PAdES B-B (CAdES detached, SHA-256, the
    signing certificate as a signed attribute), covering the whole file, with the
    approval as the signature's reason and a visible field showing it.

    pyHanko runs an event loop of its own for this: call it from a worker thread (the
    approval's plain ``def`` route), never from the event loop."""
    signer.refuse_unless_valid_at(at or dt.datetime.now(dt.UTC))
    try:
        writer = IncrementalPdfFileWriter(io.BytesIO(pdf), strict=True)
    except (PdfError, ValueError, KeyError, TypeError) as exc:
        raise SigningFailed(f"The PDF to sign cannot be read ({exc}).") from exc
    place = field_place(writer.prev)
    _producer_as_pyhanko_writes_it(writer)
    text = printable(approval.stamp_text)
    style = TextStampStyle(
        stamp_text=text.replace("%", "%%"),
        text_box_style=TextBoxStyle(
            font=StampFont(text, STAMP_FONT_PT),
            font_size=STAMP_FONT_PT,
            leading=STAMP_FONT_PT + 2,
            # The text box's own margins (10 pt by default) would shrink three lines of
            # 7 pt to fit the field; the stamp's margins below are the only ones.
            box_layout_rule=SimpleBoxLayoutRule(
                x_align=AxisAlignment.ALIGN_MIN, y_align=AxisAlignment.ALIGN_MID
            ),
        ),
        inner_content_layout=SimpleBoxLayoutRule(
            x_align=AxisAlignment.ALIGN_MIN,
            y_align=AxisAlignment.ALIGN_MID,
            margins=Margins(left=6, right=6, top=3, bottom=3),
        ),
        border_width=1,
    )
    metadata = signers.PdfSignatureMetadata(
        field_name=FIELD_NAME,
        md_algorithm=DIGEST,
        subfilter=fields.SigSeedSubFilter.PADES,
        reason=approval.reason,
        name=signer.name,
    )
    pdf_signer = signers.PdfSigner(
        metadata,
        KeyObjectSigner(signer),
        stamp_style=style,
        new_field_spec=fields.SigFieldSpec(
            sig_field_name=FIELD_NAME, on_page=place.page_index, box=place.box
        ),
    )
    output = outside_running_loop(pdf_signer.sign_pdf, writer)
    signed: bytes = output.getvalue()
    return signed
