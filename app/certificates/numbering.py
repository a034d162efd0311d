"""Certificate numbers: ``CAMCAL-2026-0007`` for a first issue, ``CAMCAL-2026-0007-R1`` for
its first amendment."""

from __future__ import annotations

import re

from sqlalchemy import Insert
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from app.certificates.models import CertificateCounter

PREFIX = "CAMCAL"
NUMBER_PATTERN = re.compile(rf"^{PREFIX}-\d{{4}}-\d{{4,}}(-R[1-9]\d*)?$")


def base_number(year: int, sequence: int) -> str:
    return f"{PREFIX}-{year:04d}-{sequence:04d}"


def revision_number(base: str, revision: int) -> str:
    return base if revision == 0 else f"{base}-R{revision}"


def is_certificate_number(text: str) -> bool:
    return NUMBER_PATTERN.match(text) is not None


def next_sequence(db: Session, year: int) -> int:
    """Draw the next sequence number of ``year`` in one atomic statement.

    ``INSERT … ON CONFLICT DO UPDATE … RETURNING`` takes the row lock itself, so
    concurrent issuers on PostgreSQL queue on the counter row instead of reading the same
    maximum; SQLite's write transactions are serial anyway (BEGIN IMMEDIATE).
    """
    dialect = db.get_bind().dialect.name
    bump = {"last_sequence": CertificateCounter.last_sequence + 1}
    statement: Insert
    if dialect == "postgresql":
        pg = postgresql.insert(CertificateCounter).values(year=year, last_sequence=1)
        statement = pg.on_conflict_do_update(index_elements=["year"], set_=bump)
    else:
        lite = sqlite.insert(CertificateCounter).values(year=year, last_sequence=1)
        statement = lite.on_conflict_do_update(index_elements=["year"], set_=bump)
    sequence = db.execute(statement.returning(CertificateCounter.last_sequence)).scalar_one()
    return int(sequence)
