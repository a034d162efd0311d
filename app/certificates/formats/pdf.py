"""The certificate as HTML (the browser page) and as PDF/A-3b (WeasyPrint), from one
template: ``certificates/document.html`` is the certificate; ``print.html`` wraps it for
paper, ``show.html`` for the screen.

The PDF embeds the DCC XML as an associated file (PDF/A-3 allows exactly this), so the
machine-readable form travels inside the human-readable one.

WeasyPrint subsets fonts through HarfBuzz; without the system's libharfbuzz-subset a page
takes several times longer, so the Dockerfile and CI must install it.

What does not change between certificates is prepared once per process (font
configuration, URL fetcher, parsed stylesheets); what does is kept cheap for WeasyPrint
to take in (no indentation between blocks, the drawing as an image, no <br>). None of it
changes the PDF: its pages draw the same, with the same text, fonts and attachments.
"""

from __future__ import annotations

import atexit
import datetime as dt
import functools
import gc
import re
import threading
import zlib
from dataclasses import dataclass
from typing import Any

import pydyf
import segno
from markupsafe import Markup
from weasyprint import CSS, HTML, Attachment, Document, URLFetcher
from weasyprint.text.fonts import FontConfiguration

from app.certificates.content.document import CertificateContent
from app.cross import caption, print_cross_img, print_cross_svg
from app.web import templates

PDF_VARIANT = "pdf/a-3b"
DOCUMENT_TEMPLATE = "certificates/document.html"
# In static/ so that the browser pages link it (the CSP forbids inline style); the
# template loader also searches static/ (app/web.py), so the PDF renders it by name.
DOCUMENT_STYLESHEET = "css/certificate.css"
PRINT_TEMPLATE = "certificates/print.html"
PRINT_STYLESHEET = "certificates/print.css"
# zlib's default: level 9 takes seven times as long on a page's content stream (about 8 ms
# on the first page) for 1.5 % fewer bytes.
COMPRESSION_LEVEL = 6


@dataclass(frozen=True)
class EmbeddedFile:
    name: str
    data: bytes
    description: str
    relationship: str


@dataclass(frozen=True)
class RenderedPdf:
    data: bytes
    page_count: int


def qr_svg(url: str) -> str:
    return str(segno.make(url, error="m").svg_inline(scale=1, border=2, omitsize=True))


def document_context(content: CertificateContent, *, for_print: bool = False) -> dict[str, Any]:
    """What document.html needs, for the PDF and the browser alike. The drawing is the
    same SVG in both; for print it comes as an image, which WeasyPrint takes in faster
    (:func:`~app.cross.print_cross_img`)."""
    results = content.results
    drawing = print_cross_img if for_print else print_cross_svg
    return {
        "c": content,
        "qr_svg": Markup(qr_svg(content.verify_url)),
        "cross_drawing": Markup(drawing(results.theta_arcsec, results.theta_text)),
        "cross_caption": caption(results.theta_arcsec),
    }


def render_print_html(content: CertificateContent, *, stylesheet_given: bool = False) -> str:
    """The paper form as HTML; with ``stylesheet_given`` without its stylesheet, which the
    caller then passes to WeasyPrint itself (:func:`_stylesheets`)."""
    template = templates.env.get_template(PRINT_TEMPLATE)
    return template.render(
        document_context(content, for_print=True), stylesheet_given=stylesheet_given
    )


# White space right before the start or end tag of a block (or table part) renders as
# nothing here: nothing in the certificate is `pre` or `pre-wrap`, and its `pre-line`
# address blocks hold no block. Yet WeasyPrint builds, styles and lays out an anonymous
# text box for every run of it: the template's indentation cost about 1 % of a render.
_SPACE_BEFORE_BLOCK = re.compile(r">\s+(?=</?(?:article|div|h[1-6]|li|p|table|td|th|tr|ul)\b)")


def _compact(html: str) -> str:
    return _SPACE_BEFORE_BLOCK.sub(">", html)


_fetchers = threading.local()


def _no_fetching() -> URLFetcher:
    # The certificate is self-contained: nothing may be fetched while it renders, least of
    # all from an address that came from a record. Building a fetcher (a urllib opener)
    # costs half a millisecond; one per thread is kept, as it is not thread-safe.
    fetcher: URLFetcher | None = getattr(_fetchers, "fetcher", None)
    if fetcher is None:
        fetcher = _fetchers.fetcher = URLFetcher(allowed_protocols=("data",))
    return fetcher


_font_configs: dict[int, FontConfiguration] = {}


def _font_config() -> FontConfiguration:
    # Building the font configuration is a fixed cost of every render (about a sixth of
    # a certificate's time). The template has no @font-face, so one configuration per
    # thread can be reused; Pango's font maps are not safe to share between threads.
    key = threading.get_ident()
    config = _font_configs.get(key)
    if config is None:
        config = _font_configs[key] = FontConfiguration()
    return config


@functools.cache
def _stylesheets() -> tuple[CSS, ...]:
    # Parsing certificate.css (tokens, selectors) cost about 6 ms a render, for a text that
    # does not change while the process runs (an edit takes effect at the next start). A
    # parsed sheet is only read while rendering, so threads can share it; with no
    # @font-face it holds nothing of Pango's. print.css adds hints for print.html's pages.
    return tuple(
        CSS(string=templates.env.get_template(name).render(), url_fetcher=_no_fetching())
        for name in (DOCUMENT_STYLESHEET, PRINT_STYLESHEET)
    )


_STREAM_START = b"\nstream\n"
_STREAM_END = b"\nendstream"


def _stream_bytes(stream: pydyf.Stream) -> bytes | None:
    """The stream's content as pydyf serialises it, uncompressed, through its public
    ``Stream.data`` (``<</Length n>>``, ``stream``, the content, ``endstream``): a copy
    without compression or extra entries is serialised and its content cut out. None if
    the framing is not the one PDF prescribes (a pydyf that wrote it otherwise)."""
    framed: bytes = pydyf.Stream(stream.stream).data
    head, start, rest = framed.partition(_STREAM_START)
    if not start or not head.startswith(b"<<") or not rest.endswith(_STREAM_END):
        return None
    return rest[: -len(_STREAM_END)]


def _compress_streams_once(document: Document, pdf: pydyf.PDF) -> None:
    """Compress every stream now, once, and store it compressed.

    pydyf serialises a stream each time its bytes are asked for, and the file identifier
    PDF/A requires is a hash of every object's bytes: so each stream used to be compressed
    twice, at zlib's slowest level. The bytes written are those pydyf would write (its own
    serialiser makes them, :func:`_stream_bytes`), with the stream compressed at
    :data:`COMPRESSION_LEVEL`. Only public names of pydyf are used: a stream it cannot
    serialise that way is left to its own (slower) compression, which still makes the file."""
    for pdf_object in pdf.objects:
        if not isinstance(pdf_object, pydyf.Stream) or not pdf_object.compress:
            continue
        raw = _stream_bytes(pdf_object)
        if raw is None:
            continue
        pdf_object.stream = [zlib.compress(raw, COMPRESSION_LEVEL)]
        pdf_object.extra = {**pdf_object.extra, "Filter": "/FlateDecode"}
        pdf_object.compress = False


@atexit.register
def _release_font_configs() -> None:
    # A configuration still alive when the interpreter tears down its modules crashes it
    # (Pango objects freed after their library): free them while everything still works.
    _font_configs.clear()
    gc.collect()


def render_pdf(content: CertificateContent, embedded: list[EmbeddedFile]) -> RenderedPdf:
    html = HTML(
        string=_compact(render_print_html(content, stylesheet_given=True)),
        url_fetcher=_no_fetching(),
    )
    document = html.render(
        font_config=_font_config(), stylesheets=list(_stylesheets()), pdf_variant=PDF_VARIANT
    )
    when = content.issued_at.astimezone(dt.UTC)
    attachments = [
        Attachment(
            string=item.data,
            name=item.name,
            description=item.description,
            created=when,
            modified=when,
            relationship=item.relationship,
        )
        for item in embedded
    ]
    data = document.write_pdf(
        pdf_variant=PDF_VARIANT, attachments=attachments, finisher=_compress_streams_once
    )
    assert isinstance(data, bytes)
    return RenderedPdf(data=data, page_count=len(document.pages))


@functools.cache
def _document_stylesheets(names: tuple[str, ...]) -> tuple[CSS, ...]:
    return tuple(
        CSS(string=templates.env.get_template(name).render(), url_fetcher=_no_fetching())
        for name in names
    )


def render_lab_document(html: str, stylesheets: tuple[str, ...]) -> RenderedPdf:
    """Another of the lab's documents (a flight report) as PDF/A-3b, through the
    certificate's machinery: the same fonts, nothing fetched, streams compressed once.
    ``stylesheets`` are template names, parsed once per process."""
    document = HTML(string=_compact(html), url_fetcher=_no_fetching()).render(
        font_config=_font_config(),
        stylesheets=list(_document_stylesheets(stylesheets)),
        pdf_variant=PDF_VARIANT,
    )
    data = document.write_pdf(pdf_variant=PDF_VARIANT, finisher=_compress_streams_once)
    assert isinstance(data, bytes)
    return RenderedPdf(data=data, page_count=len(document.pages))
