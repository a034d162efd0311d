"""The fiducial calibration's records: a camera's numbering of its marks, a
specification's corner and centre limits, a comparator's own calibration (scale error and
squareness, each with its standard uncertainty). New nullable columns only: every record
stored before keeps its meaning (no numbering, no such limits, no comparator correction).

Plain ADD / DROP COLUMN on both databases (SQLite ≥ 3.35 drops columns itself), so that no
table is rebuilt and no trigger is lost.

Revision ID: 0005_fiducial_calibration
Revises: 0004_signing_keys
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

# PostgreSQL keeps revision ids in alembic_version as varchar(32): the file name is longer.
revision: str = "0005_fiducial_calibration"
down_revision: str | None = "0004_signing_keys"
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
)


def upgrade() -> None:
    for table, column, kind in COLUMNS:
        op.add_column(table, sa.Column(column, kind, nullable=True))


def downgrade() -> None:
    for table, column, _ in reversed(COLUMNS):
        op.drop_column(table, column)
