"""Which characters text from outside may hold.

Certificates are XML (the DCC) and PDF: a character that XML 1.0 forbids (§2.2 ``Char``:
the C0 controls but tab, LF and CR; U+FFFE, U+FFFF; surrogates, which are never
characters on their own) could never be issued, and PostgreSQL refuses NUL outright. So
they are refused at the edge, naming the field, instead of breaking a later step.

Identifiers (serials, certificate numbers, plate ids, labels) are also compared and
printed: a bidirectional override or isolate (U+202A–U+202E, U+2066–U+2069) would make
one serial display as another, so they are refused there too. Free text (notes, names)
may hold them: right-to-left writing needs them.
"""

from __future__ import annotations

import re

XML_FORBIDDEN = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff\ud800-\udfff]")
BIDI_CONTROLS = re.compile("[\u202a-\u202e\u2066-\u2069]")

# Field names that make a text field an identifier (see module docstring).
IDENTIFIER_NAMES = frozenset({"id", "label", "serial", "number", "reference", "q"})
IDENTIFIER_SUFFIXES = ("_id", "_serial", "_number", "_label")


def is_identifier(field: str) -> bool:
    return field in IDENTIFIER_NAMES or field.endswith(IDENTIFIER_SUFFIXES)


def text_problem(value: str, *, identifier: bool = False) -> str | None:
    """What is wrong with ``value``, in words, or None when it may be stored."""
    found = XML_FORBIDDEN.search(value)
    if found is not None:
        return (
            f"must not contain the control character U+{ord(found.group()):04X} "
            f"(at position {found.start() + 1})"
        )
    if identifier:
        found = BIDI_CONTROLS.search(value)
        if found is not None:
            return (
                f"must not contain the bidirectional control U+{ord(found.group()):04X} "
                f"(at position {found.start() + 1}): it would make an identifier read as "
                "another"
            )
    return None


def clean_text(value: str) -> str:
    """``value``, or ValueError saying why it cannot be accepted (for Pydantic)."""
    problem = text_problem(value)
    if problem is not None:
        raise ValueError(problem)
    return value


def clean_identifier(value: str) -> str:
    problem = text_problem(value, identifier=True)
    if problem is not None:
        raise ValueError(problem)
    return value
