"""Calibration intervals for recalls: a camera's (the customer's contract) and a
specification's default.

Revision ID: 0015_recall_intervals
Revises: 0014_flight_reports
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0015_recall_intervals"
down_revision: str | None = "0014_flight_reports"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # Both optional: records made before keep their meaning (no interval, no recall).
    with op.batch_alter_table("camera_body") as table:
        table.add_column(sa.Column("calibration_interval_months", sa.Integer(), nullable=True))
    with op.batch_alter_table("specification") as table:
        table.add_column(sa.Column("default_interval_months", sa.Integer(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("specification") as table:
        table.drop_column("default_interval_months")
    with op.batch_alter_table("camera_body") as table:
        table.drop_column("calibration_interval_months")
