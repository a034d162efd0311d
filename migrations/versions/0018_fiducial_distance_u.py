"""A camera's standard uncertainty of the distance between opposite fiducial marks: the
reductions take it (``s_u_mm``), and without it the budget's distance line could only be
a zero that nobody stated.

Revision ID: 0018_fiducial_distance_u
Revises: 0017_session_correction
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0018_fiducial_distance_u"
down_revision: str | None = "0017_session_correction"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # Cameras registered before have none stated: their budgets say "not stated".
    with op.batch_alter_table("camera_body") as table:
        table.add_column(sa.Column("fiducial_distance_u_mm", sa.Float(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("camera_body") as table:
        table.drop_column("fiducial_distance_u_mm")
