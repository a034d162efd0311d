"""The font of the visible signature: DejaVu Sans, embedded, so the signed PDF stays
PDF/A-3b (pyHanko's default stamp uses Courier without embedding it, which PDF/A forbids).

pyHanko writes an embedded font's glyph widths (``/W``) and kerning in the font's own
units, which is right only for fonts of 1000 units to the em; DejaVu has 2048, so its
glyphs would be drawn twice as far apart as they are wide, and the widths would contradict
the font program (another PDF/A rule). So for each stamp the font is cut down to the
stamp's characters (HarfBuzz's subsetter, a few milliseconds) and rescaled to 1000 units
(fontTools), and that small font is what pyHanko embeds. Scaling the whole font instead
takes about ten seconds.
"""

from __future__ import annotations

import functools
import io
import logging
from pathlib import Path

import uharfbuzz
from fontTools.ttLib import TTFont
from fontTools.ttLib.scaleUpem import scale_upem
from pyhanko.pdf_utils.font.api import FontEngineFactory
from pyhanko.pdf_utils.font.opentype import GlyphAccumulator
from pyhanko.pdf_utils.writer import BasePdfFileWriter

from app.signing.errors import SigningFailed

# Debian's fonts-dejavu-core (installed by the Dockerfile and by CI).
DEJAVU_SANS = Path("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")
UNITS_PER_EM = 1000
REPLACEMENT = "?"
# Kerning and glyph substitution are not worth rescaling for three lines of a stamp
# (rescaling them is most of the cost); drawing the glyphs needs none of these tables.
DROPPED_TABLES = ("GSUB", "GPOS", "GDEF", "MATH", "kern", "FFTM")

# fontTools reports tables it leaves out of a subset as warnings: nothing to act on here.
logging.getLogger("fontTools.subset").setLevel(logging.ERROR)


@functools.cache
def _font_file() -> bytes:
    try:
        return DEJAVU_SANS.read_bytes()
    except OSError as exc:
        raise SigningFailed(
            f"The signature stamp's font {DEJAVU_SANS} cannot be read ({exc.strerror}); "
            "install Debian's fonts-dejavu-core."
        ) from exc


@functools.cache
def _covered() -> frozenset[int]:
    return frozenset(uharfbuzz.Face(_font_file()).unicodes)


def printable(text: str) -> str:
    """The text with every character the font cannot draw replaced by ``?``: PDF/A
    forbids drawing the font's .notdef glyph, which is what a missing character becomes."""
    covered = _covered()
    return "".join(c if c == "\n" or ord(c) in covered else REPLACEMENT for c in text)


def font_for(text: str) -> bytes:
    """DejaVu Sans holding exactly the glyphs of ``text``, at 1000 units to the em."""
    wanted = uharfbuzz.SubsetInput()
    for character in set(text) - {"\n"}:
        wanted.unicode_set.add(ord(character))
    for tag in DROPPED_TABLES:
        wanted.drop_table_tag_set.add(int.from_bytes(tag.encode("ascii"), "big"))
    wanted.flags = uharfbuzz.SubsetFlags.NO_HINTING | uharfbuzz.SubsetFlags.GLYPH_NAMES
    subset = uharfbuzz.subset(uharfbuzz.Face(_font_file()), wanted)
    if subset is None:
        raise SigningFailed("HarfBuzz could not cut the signature stamp's font to its text.")
    font = TTFont(io.BytesIO(subset.blob.data))
    scale_upem(font, UNITS_PER_EM)
    out = io.BytesIO()
    font.save(out)
    return out.getvalue()


class StampFont(FontEngineFactory):
    """pyHanko's glyph accumulator over :func:`font_for`'s font, at the stamp's size
    (the accumulator's size must equal the text box's, or lines drift sideways)."""

    def __init__(self, text: str, size_pt: int) -> None:
        self.font_data = font_for(text)
        self.size_pt = size_pt

    def create_font_engine(
        self, writer: BasePdfFileWriter, obj_stream: object = None
    ) -> GlyphAccumulator:
        return GlyphAccumulator(
            writer=writer,
            font_handle=io.BytesIO(self.font_data),
            font_size=self.size_pt,
            obj_stream=obj_stream,
        )
