"""The certificate PDF's streams are compressed once, by camcal, through pydyf's public
API only: each content stream is flate-compressed and reads back to the same content as
pydyf's own compression gives."""

from __future__ import annotations

import io

from pypdf import PdfReader
from weasyprint import HTML

from app.certificates.formats.pdf import PDF_VARIANT, _compress_streams_once

PAGE = "<h1>Kalibrierschein 1.5</h1><p>ϑ = −8.3″ <b>pass</b></p>"


def _streams(data: bytes) -> list[tuple[object, bytes]]:
    reader = PdfReader(io.BytesIO(data))
    streams = [page["/Contents"].get_object() for page in reader.pages]
    return [(stream.get("/Filter"), stream.get_data()) for stream in streams]


def test_streams_compressed_once_read_back_as_pydyf_writes_them() -> None:
    document = HTML(string=PAGE).render(pdf_variant=PDF_VARIANT)
    ours = document.write_pdf(pdf_variant=PDF_VARIANT, finisher=_compress_streams_once)
    theirs = document.write_pdf(pdf_variant=PDF_VARIANT)
    assert isinstance(ours, bytes) and isinstance(theirs, bytes)
    assert _streams(ours) == _streams(theirs)
    assert all(filter_ == "/FlateDecode" for filter_, _ in _streams(ours))
    assert b"Kalibrierschein" not in ours, "the text is in compressed streams"
