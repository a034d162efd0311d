"""A camera's calibrated principal point (x_p, y_p in its fiducial frame, with its standard
uncertainty and where it came from), and a reading set's condition: "as_found" or
"as_left" when the camera was adjusted during the calibration. New nullable columns:
every record stored before keeps its meaning (no principal point stated, one condition).

Plain ADD / DROP COLUMN on both databases: the reading_set table keeps its append-only
triggers (migration 0001), which forbid updates and deletes of rows, not new columns.

Revision ID: 0013_principal_point_condition
Revises: 0012_verification_code
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

revision: str = "0013_principal_point_condition"
down_revision: str | None = "0012_verification_code"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

COLUMNS: tuple[tuple[str, str, sa.types.TypeEngine[Any]], ...] = (
    ("camera_body", "principal_point_x_mm", sa.Float()),
    ("camera_body", "principal_point_y_mm", sa.Float()),
    ("camera_body", "principal_point_u_mm", sa.Float()),
    ("camera_body", "principal_point_source", sa.String(length=200)),
    ("reading_set", "condition", sa.String(length=10)),
)


def upgrade() -> None:
    for table, column, kind in COLUMNS:
        op.add_column(table, sa.Column(column, kind, nullable=True))


def downgrade() -> None:
    for table, column, _ in reversed(COLUMNS):
        op.drop_column(table, column)
