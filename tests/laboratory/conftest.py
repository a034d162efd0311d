"""A lab whose identity is not set (no environment defaults), to set it through the API."""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator

import pytest

from tests.api.conftest import Lab, lab, make_lab, sqlite_lab
from tests.conftest import DatabaseUnderTest, IssuingKey

__all__ = ["lab", "sqlite_lab"]

UNSET = {"lab_name": "", "lab_address": "", "public_base_url": "", "lab_country": "ZZ"}
COMPLETE = {
    "name": "Institut für Luftbildkalibrierung",
    "address": "Messweg 4, 80331 München",
    "country": "DE",
    "public_base_url": "https://kalibrierung.example.org",
    "accreditation_body": "DAkkS",
    "accreditation_number": "D-K-12345-01-00",
}


@pytest.fixture
def unset_lab(database: DatabaseUnderTest, issuing_key: IssuingKey) -> Iterator[Lab]:
    yield from make_lab(database, issuing_key, **UNSET)


@pytest.fixture
def unset_sqlite_lab(sqlite_database: DatabaseUnderTest, issuing_key: IssuingKey) -> Iterator[Lab]:
    yield from make_lab(sqlite_database, issuing_key, **UNSET)


def png(width: int, height: int) -> bytes:
    """A real PNG (grey, 8 bits), so that the PDF renderer has something to draw."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    rows = b"".join(b"\0" + bytes([(x * 7) % 256 for x in range(width)]) for _ in range(height))
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(rows))
        + chunk(b"IEND", b"")
    )
