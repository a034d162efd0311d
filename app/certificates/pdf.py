"""The certificate as HTML (the browser page) and as PDF/A-3b (WeasyPrint), from one
template: ``certificates/document.html`` is the certificate; ``print.html`` wraps it for
paper, ``show.html`` for the screen.

The PDF embeds the DCC XML as an associated file (PDF/A-3 allows exactly this), so the
machine-readable form travels inside the human-readable one.

WeasyPrint subsets fonts through HarfBuzz; without the system's libharfbuzz-subset a page
takes several times longer, so the Dockerfile and CI must install it.
"""

from __future__ import annotations

import atexit
import datetime as dt
import gc
import threading
from dataclasses import dataclass
from typing import Any

import segno
from markupsafe import Markup
from weasyprint import HTML, Attachment, URLFetcher
from weasyprint.text.fonts import FontConfiguration

from app.certificates.content import CertificateContent
from app.certificates.drawing import caption, cross_svg
from app.web import templates

PDF_VARIANT = "pdf/a-3b"
DOCUMENT_TEMPLATE = "certificates/document.html"
PRINT_TEMPLATE = "certificates/print.html"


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


def document_context(content: CertificateContent) -> dict[str, Any]:
    """What document.html needs, for the PDF and the browser alike."""
    results = content.results
    return {
        "c": content,
        "qr_svg": Markup(qr_svg(content.verify_url)),
        "cross_svg": Markup(cross_svg(results.theta_arcsec, results.theta_text)),
        "cross_caption": caption(results.theta_arcsec),
    }


def render_print_html(content: CertificateContent) -> str:
    template = templates.env.get_template(PRINT_TEMPLATE)
    return template.render(document_context(content))


def _no_fetching() -> URLFetcher:
    # The certificate is self-contained: nothing may be fetched while it renders, least of
    # all from an address that came from a record.
    return URLFetcher(allowed_protocols=("data",))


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


@atexit.register
def _release_font_configs() -> None:
    # A configuration still alive when the interpreter tears down its modules crashes it
    # (Pango objects freed after their library): free them while everything still works.
    _font_configs.clear()
    gc.collect()


def render_pdf(content: CertificateContent, embedded: list[EmbeddedFile]) -> RenderedPdf:
    html = HTML(string=render_print_html(content), url_fetcher=_no_fetching())
    document = html.render(font_config=_font_config(), pdf_variant=PDF_VARIANT)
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
    data = document.write_pdf(pdf_variant=PDF_VARIANT, attachments=attachments)
    assert isinstance(data, bytes)
    return RenderedPdf(data=data, page_count=len(document.pages))
