"""The second seeded specification was named "USGS, ±30″", but USGS (1955), like
MIL-C-1365A, asks 1′; 30″ is the older NBS practice (Gardner 1938), as its own description
said. The row is renamed and described as what it is — only if it is still exactly as
seeded (never edited: same values, ``updated_at`` equal to ``created_at``). A row an admin
changed is the lab's own statement and is left alone. The tolerance, 30″, is not changed,
so no stored result or verdict is.

Revision ID: 0019_nbs_specification
Revises: 0018_fiducial_distance_u
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0019_nbs_specification"
down_revision: str | None = "0018_fiducial_distance_u"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

AS_SEEDED = {
    "name": "USGS, ±30″",
    "description": "The stricter 30″ tolerance (as in the older NBS practice, "
    "Gardner 1938). Simple acceptance.",
}
CORRECTED = {
    "name": "NBS (Gardner 1938), ±30″",
    "description": "The older NBS practice (Gardner 1938): fiducial axes perpendicular "
    "within 30″, stricter than the 1′ of MIL-C-1365A and USGS (1955). Simple acceptance.",
}

SPECIFICATION = sa.table(
    "specification",
    sa.column("name", sa.String),
    sa.column("description", sa.Text),
    sa.column("tolerance_arcsec", sa.Float),
    sa.column("decision_rule", sa.String),
    sa.column("corner_tolerance_arcsec", sa.Float),
    sa.column("centre_tolerance_um", sa.Float),
    sa.column("created_at", sa.DateTime(timezone=True)),
    sa.column("updated_at", sa.DateTime(timezone=True)),
)


def _rename(old: dict[str, str], new: dict[str, str]) -> None:
    spec = SPECIFICATION.c
    untouched = (
        (spec.name == old["name"])
        & (spec.description == old["description"])
        & (spec.tolerance_arcsec == 30.0)
        & (spec.decision_rule == "simple")
        & spec.corner_tolerance_arcsec.is_(None)
        & spec.centre_tolerance_um.is_(None)
        & (spec.updated_at == spec.created_at)
    )
    taken = sa.select(SPECIFICATION.c.name).where(spec.name == new["name"]).exists()
    # The new name is unique: an admin's own row of that name keeps it, the seed stays.
    op.execute(SPECIFICATION.update().where(untouched & ~taken).values(**new))


def upgrade() -> None:
    _rename(AS_SEEDED, CORRECTED)


def downgrade() -> None:
    _rename(CORRECTED, AS_SEEDED)
