"""A lab whose identity is not set (no environment defaults), to set it through the API."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.api.conftest import Lab, lab, make_lab, sqlite_lab
from tests.conftest import DatabaseUnderTest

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
def unset_lab(database: DatabaseUnderTest) -> Iterator[Lab]:
    yield from make_lab(database, **UNSET)


@pytest.fixture
def unset_sqlite_lab(sqlite_database: DatabaseUnderTest) -> Iterator[Lab]:
    yield from make_lab(sqlite_database, **UNSET)
