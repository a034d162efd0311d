"""The fiducial calibration's records: a camera's numbering of its marks, a
specification's corner and centre limits, a comparator's own calibration (scale error and
squareness, each with its standard uncertainty); a comparator set's plate position, and
marks named by two letters (the corners NW, SW, SE, NE). New nullable columns and a wider
one: every record stored before keeps its meaning (no numbering, no such limits, no
comparator correction, position 0°).

Plain ADD / DROP COLUMN on both databases (SQLite ≥ 3.35 drops columns itself). SQLite
cannot widen a column in place: the reading table is rebuilt, and its append-only
triggers (migration 0001) are made again. A downgrade fails while corner marks are stored.

Revision ID: 0011_fiducial_calibration
Revises: 0010_horizon_revisions
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

# PostgreSQL keeps revision ids in alembic_version as varchar(32): the file name is longer.
revision: str = "0011_fiducial_calibration"
down_revision: str | None = "0010_horizon_revisions"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

COLUMNS: tuple[tuple[str, str, sa.types.TypeEngine[Any]], ...] = (
    ("camera_body", "fiducial_numbering", sa.JSON()),
    ("instrument", "scale_error_ppm", sa.Float()),
    ("instrument", "scale_error_u_ppm", sa.Float()),
    ("instrument", "squareness_arcsec", sa.Float()),
    ("instrument", "squareness_u_arcsec", sa.Float()),
    ("specification", "corner_tolerance_arcsec", sa.Float()),
    ("specification", "centre_tolerance_um", sa.Float()),
    ("reading_set", "position_deg", sa.Integer()),
)
READING_TRIGGERS = ("update", "delete")


def _mark_width(width: int) -> None:
    if op.get_bind().dialect.name == "postgresql":
        op.alter_column("reading", "mark", type_=sa.String(width), existing_nullable=False)
        return
    for verb in READING_TRIGGERS:
        op.execute(f"DROP TRIGGER IF EXISTS reading_no_{verb}")
    with op.batch_alter_table("reading", recreate="always") as batch_op:
        batch_op.alter_column("mark", type_=sa.String(width), existing_nullable=False)
    for verb in READING_TRIGGERS:
        op.execute(
            f"CREATE TRIGGER reading_no_{verb} BEFORE {verb.upper()} ON reading "
            "BEGIN SELECT RAISE(ABORT, 'rows of reading are append-only'); END"
        )


def upgrade() -> None:
    for table, column, kind in COLUMNS:
        op.add_column(table, sa.Column(column, kind, nullable=True))
    _mark_width(2)


def downgrade() -> None:
    _mark_width(1)
    for table, column, _ in reversed(COLUMNS):
        op.drop_column(table, column)
