"""The method documents (docs/methods/*.md) as pages: found by name, rendered once.

The documents ship with camcal (app/resources.py) and change only with a release, so
each is read and rendered on first use and kept for the life of the process.
"""

from __future__ import annotations

import functools
import re

from app import resources
from app.errors import NotFound
from app.methods.markdown import Rendered, render

NAME = re.compile(r"^[a-z0-9][a-z0-9-]{0,60}$")
SIBLING = re.compile(r"^([a-z0-9][a-z0-9-]*)\.md(#[\w-]+)?$")


def names() -> list[str]:
    """Every method document, by name (the file name without ``.md``)."""
    return sorted(p.stem for p in resources.METHOD_DOCS_DIR.glob("*.md") if NAME.match(p.stem))


def _link_target(target: str) -> str:
    # A sibling document's file name becomes its page; anything else is left as written.
    sibling = SIBLING.match(target)
    if sibling:
        return f"/methods/{sibling.group(1)}{sibling.group(2) or ''}"
    return target


@functools.cache
def document(name: str) -> Rendered:
    """The document ``name`` rendered, or NotFound for a name that is none."""
    if name not in names():
        raise NotFound(f"There is no method document {name!r}.")
    source = (resources.METHOD_DOCS_DIR / f"{name}.md").read_text(encoding="utf-8")
    return render(source, _link_target)
