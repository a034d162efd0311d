"""What a flight import states of the refraction coefficient's standard uncertainty,
kept on its job, so that the first result set's budget has it as a reduction again does.

Revision ID: 0025_import_refraction_u
Revises: 0024_staged_result_sets
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0025_import_refraction_u"
down_revision: str | None = "0024_staged_result_sets"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.add_column("horizon_import_job", sa.Column("refraction_k_u", sa.Float(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("horizon_import_job") as batch:
        batch.drop_column("refraction_k_u")
