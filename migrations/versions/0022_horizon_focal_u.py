"""A horizon camera's stated standard uncertainty of its focal length, kept in each of
its revisions, so that a stored flight's budget has a focal-length line.

Revision ID: 0022_horizon_focal_u
Revises: 0021_staged_flight_imports
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0022_horizon_focal_u"
down_revision: str | None = "0021_staged_flight_imports"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

TABLES = ("horizon_camera", "horizon_camera_revision")


def upgrade() -> None:
    # Plain ADD COLUMN on both databases: the revisions' append-only triggers stay.
    for table in TABLES:
        op.add_column(table, sa.Column("focal_length_u_mm", sa.Float(), nullable=True))


def downgrade() -> None:
    # Not in batch mode: copying the revisions would lose their append-only triggers.
    for table in reversed(TABLES):
        op.drop_column(table, "focal_length_u_mm")
