"""Each horizon camera's own results found by the reduction camera they belong to: the
flight page sums them per camera (app.horizon.flights.per_camera_summary), which without
this index reads every camera result of every flight.

Revision ID: 0023_camera_result_by_camera
Revises: 0022_horizon_focal_u
"""

from __future__ import annotations

from collections.abc import Sequence

from alembic import op

revision: str = "0023_camera_result_by_camera"
down_revision: str | None = "0022_horizon_focal_u"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

INDEX = "ix_horizon_camera_result_reduction_camera_id"


def upgrade() -> None:
    # A plain CREATE INDEX on both databases (no table copy: the append-only triggers stay).
    op.create_index(INDEX, "horizon_camera_result", ["reduction_camera_id"])


def downgrade() -> None:
    op.drop_index(INDEX, table_name="horizon_camera_result")
