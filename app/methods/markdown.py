"""The markdown of docs/methods/ as HTML: the small part of CommonMark those documents use.

Headings (``#``–``######``), paragraphs, ``-`` and ``1.`` lists with indented or lazy
continuation lines, pipe tables, indented and fenced code blocks; inline ``code``,
``**strong**``, ``*emphasis*`` and ``[links](target)``. Everything else is text, escaped.
camcal renders only its own documents, but escapes all the same: a document's ``<`` (as in
``pass < conditional_pass``) is text, never markup.

Why not a markdown library: none is among camcal's own dependencies, and the documents
need this much only; tests render every document and check what comes out.

Each heading gets an anchor made from its words without the section number ("## 2. The
quantity and its sign" → ``the-quantity-and-its-sign``), so a link into a section still
holds when sections are renumbered.
"""

from __future__ import annotations

import html
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass

HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
BULLET = re.compile(r"^([-*])\s+(.*)$")
ORDERED = re.compile(r"^(\d{1,9})\.\s+(.*)$")
FENCE = re.compile(r"^(```|~~~)\s*([\w+-]*)\s*$")
TABLE_RULE = re.compile(r"^\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$")
SECTION_NUMBER = re.compile(r"^\d+(\.\d+)*\.?\s+")

CODE_SPAN = re.compile(r"(`+)(.+?)\1", re.S)
LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")
STRONG = re.compile(r"\*\*(?=\S)(.+?)(?<=\S)\*\*", re.S)
EMPHASIS = re.compile(r"(?<![\w*])\*(?=[^\s*])(.+?)(?<=[^\s*])\*(?![\w*])", re.S)

LinkTarget = Callable[[str], str]
"""How a link's target in a document becomes an address on the page (a sibling
document's ``x.md`` becomes ``/methods/x``)."""


@dataclass(frozen=True)
class Heading:
    level: int
    text: str
    anchor: str


@dataclass(frozen=True)
class Rendered:
    title: str
    html: str
    headings: tuple[Heading, ...]

    @property
    def anchors(self) -> frozenset[str]:
        return frozenset(h.anchor for h in self.headings)


def slug(text: str) -> str:
    """The anchor of a heading: its words, lower case, joined by hyphens, without the
    section number or the markup."""
    plain = SECTION_NUMBER.sub("", text.replace("`", "").replace("*", ""))
    words = re.findall(r"[^\W_]+", plain.lower())
    return "-".join(words) or "section"


def _keep(target: str) -> str:
    return target


def inline(text: str, link_target: LinkTarget = _keep) -> str:
    """One paragraph's text as HTML: escaped, then the inline markup."""
    spans: list[str] = []

    def hold(fragment: str) -> str:
        # Code is set aside before the other markup, so that `*` in code stays a star.
        spans.append(fragment)
        return f"\x00{len(spans) - 1}\x00"

    text = CODE_SPAN.sub(lambda m: hold(f"<code>{html.escape(m.group(2).strip())}</code>"), text)
    text = html.escape(text, quote=False)
    text = LINK.sub(
        lambda m: hold(
            f'<a href="{html.escape(link_target(html.unescape(m.group(2))))}">'
            f"{_markup(m.group(1))}</a>"
        ),
        text,
    )
    text = _markup(text)
    return re.sub(r"\x00(\d+)\x00", lambda m: spans[int(m.group(1))], text)


def _markup(text: str) -> str:
    text = STRONG.sub(r"<strong>\1</strong>", text)
    return EMPHASIS.sub(r"<em>\1</em>", text)


def _cells(line: str) -> list[str]:
    line = line.strip()
    if line.startswith("|"):
        line = line[1:]
    if line.endswith("|"):
        line = line[:-1]
    # A `|` inside code is part of the code (`a | b`), not a column.
    cells, current, in_code = [], "", False
    for char in line:
        if char == "`":
            in_code = not in_code
        if char == "|" and not in_code:
            cells.append(current.strip())
            current = ""
        else:
            current += char
    cells.append(current.strip())
    return cells


def _item_start(line: str) -> tuple[str, str, int] | None:
    """(kind, text, indent of continuation lines) when ``line`` starts a list item."""
    bullet = BULLET.match(line)
    if bullet:
        return "ul", bullet.group(2), len(bullet.group(1)) + 1
    ordered = ORDERED.match(line)
    if ordered:
        return "ol", ordered.group(2), len(ordered.group(1)) + 2
    return None


def _starts_block(line: str) -> bool:
    return bool(
        HEADING.match(line) or FENCE.match(line) or line.startswith("|") or _item_start(line)
    )


class _Renderer:
    def __init__(self, source: str, link_target: LinkTarget) -> None:
        self.lines = source.replace("\r\n", "\n").split("\n")
        self.at = 0
        self.link_target = link_target
        self.headings: list[Heading] = []
        self.used: dict[str, int] = {}

    def inline(self, text: str) -> str:
        return inline(text, self.link_target)

    def blocks(self) -> Iterator[str]:
        while self.at < len(self.lines):
            line = self.lines[self.at]
            if not line.strip():
                self.at += 1
            elif heading := HEADING.match(line):
                self.at += 1
                yield self.heading(len(heading.group(1)), heading.group(2))
            elif fence := FENCE.match(line):
                yield self.fenced(fence.group(1), fence.group(2))
            elif line.startswith("    "):
                yield self.indented_code()
            elif (
                line.startswith("|")
                and self.at + 1 < len(self.lines)
                and (TABLE_RULE.match(self.lines[self.at + 1]))
            ):
                yield self.table()
            elif item := _item_start(line):
                yield self.list(item[0])
            else:
                yield self.paragraph()

    def heading(self, level: int, text: str) -> str:
        anchor = slug(text)
        seen = self.used.get(anchor, 0)
        self.used[anchor] = seen + 1
        if seen:
            anchor = f"{anchor}-{seen + 1}"
        self.headings.append(Heading(level, text.replace("`", ""), anchor))
        return (
            f'<h{level} id="{anchor}">{self.inline(text)} '
            f'<a class="anchor" href="#{anchor}" aria-label="Link to this section">#</a>'
            f"</h{level}>"
        )

    def fenced(self, marker: str, language: str) -> str:
        self.at += 1
        body = []
        while self.at < len(self.lines) and not self.lines[self.at].startswith(marker):
            body.append(self.lines[self.at])
            self.at += 1
        self.at += 1  # the closing fence
        kind = f' class="language-{html.escape(language)}"' if language else ""
        return f"<pre><code{kind}>{html.escape(chr(10).join(body))}</code></pre>"

    def indented_code(self) -> str:
        body = []
        while self.at < len(self.lines):
            line = self.lines[self.at]
            if line.startswith("    "):
                body.append(line[4:])
            elif not line.strip() and self._more_code_follows():
                body.append("")
            else:
                break
            self.at += 1
        return f"<pre><code>{html.escape(chr(10).join(body))}</code></pre>"

    def _more_code_follows(self) -> bool:
        ahead = self.at + 1
        while ahead < len(self.lines) and not self.lines[ahead].strip():
            ahead += 1
        return ahead < len(self.lines) and self.lines[ahead].startswith("    ")

    def table(self) -> str:
        head = _cells(self.lines[self.at])
        self.at += 2
        rows = []
        while self.at < len(self.lines) and self.lines[self.at].startswith("|"):
            rows.append(_cells(self.lines[self.at]))
            self.at += 1
        out = ["<table>", "<thead><tr>"]
        out += [f'<th scope="col">{self.inline(c)}</th>' for c in head]
        out.append("</tr></thead><tbody>")
        for row in rows:
            padded = (row + [""] * len(head))[: len(head)]
            out.append("<tr>" + "".join(f"<td>{self.inline(c)}</td>" for c in padded) + "</tr>")
        out.append("</tbody></table>")
        return "".join(out)

    def list(self, kind: str) -> str:
        items: list[str] = []
        first_number = None
        while self.at < len(self.lines):
            start = _item_start(self.lines[self.at])
            if start is None or start[0] != kind:
                break
            if first_number is None and kind == "ol":
                first_number = int(self.lines[self.at].split(".", 1)[0])
            text, indent = [start[1]], start[2]
            self.at += 1
            while self.at < len(self.lines):
                line = self.lines[self.at]
                if (
                    not line.strip()
                    or _item_start(line)
                    or (not line.startswith(" " * indent) and _starts_block(line))
                ):
                    break
                text.append(line.strip())
                self.at += 1
            items.append(f"<li>{self.inline(' '.join(text))}</li>")
            # A blank line between items keeps the list; anything else after one ends it.
            ahead = self.at
            while ahead < len(self.lines) and not self.lines[ahead].strip():
                ahead += 1
            follows = ahead < len(self.lines) and _item_start(self.lines[ahead])
            if follows and follows[0] == kind:
                self.at = ahead
        start_at = f' start="{first_number}"' if first_number not in (None, 1) else ""
        return f"<{kind}{start_at}>" + "".join(items) + f"</{kind}>"

    def paragraph(self) -> str:
        text: list[str] = []
        while self.at < len(self.lines):
            line = self.lines[self.at]
            if not line.strip() or (text and _starts_block(line)):
                break
            text.append(line.strip())
            self.at += 1
        return f"<p>{self.inline(' '.join(text))}</p>"


def render(source: str, link_target: LinkTarget = _keep) -> Rendered:
    """``source`` as HTML, with its headings; the title is the first level-1 heading."""
    renderer = _Renderer(source, link_target)
    body = "\n".join(renderer.blocks())
    title = next((h.text for h in renderer.headings if h.level == 1), "")
    return Rendered(title, body, tuple(renderer.headings))
