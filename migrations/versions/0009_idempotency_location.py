"""A keyed POST's stored answer keeps its Location, so that the replay of a form post
(303) or of a create (201, 202) points where the first answer did.

Revision ID: 0009_idempotency_location
Revises: 0008_laboratory
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0009_idempotency_location"
down_revision: str | None = "0008_laboratory"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("idempotency_record", schema=None) as batch_op:
        batch_op.add_column(sa.Column("location", sa.String(length=2000), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("idempotency_record", schema=None) as batch_op:
        batch_op.drop_column("location")
