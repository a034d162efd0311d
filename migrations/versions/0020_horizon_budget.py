"""Horizon uncertainty budgets and real flight files: each result's budget lines, each
camera's consistency with the others, the uncertainties a reduction used (mounts, focal
lengths, refraction), and each exposure's height uncertainty and extra columns.

Revision ID: 0020_horizon_budget
Revises: 0019_nbs_specification
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0020_horizon_budget"
down_revision: str | None = "0019_nbs_specification"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

SOURCES = ("film", "mount", "focal_length", "height", "refraction")


def _columns() -> dict[str, list[sa.Column]]:  # type: ignore[type-arg]
    return {
        "horizon_result": [
            sa.Column(f"{angle}_u_{source}_arcsec", sa.Float(), nullable=True)
            for source in SOURCES
            for angle in ("roll", "pitch")
        ],
        "horizon_camera_result": [sa.Column("consistency_chi2", sa.Float(), nullable=True)],
        "horizon_reduction": [
            sa.Column("refraction_k_u", sa.Float(), nullable=True),
            sa.Column("coverage_factor", sa.Float(), nullable=True),
            sa.Column("not_stated", sa.JSON(), nullable=True),
        ],
        "horizon_reduction_camera": [
            sa.Column("azimuth_u_arcsec", sa.Float(), nullable=True),
            sa.Column("elevation_u_arcsec", sa.Float(), nullable=True),
            sa.Column("roll_u_arcsec", sa.Float(), nullable=True),
            sa.Column("focal_length_u_mm", sa.Float(), nullable=True),
        ],
        "horizon_exposure": [
            sa.Column("altitude_u", sa.Float(), nullable=True),
            sa.Column("extra", sa.JSON(), nullable=True),
        ],
        "horizon_flight": [sa.Column("extra_columns", sa.JSON(), nullable=True)],
    }


def upgrade() -> None:
    # Plain ADD COLUMN on both databases: the append-only triggers of these tables stay.
    for table, columns in _columns().items():
        for column in columns:
            op.add_column(table, column)


def downgrade() -> None:
    # Not in batch mode: copying these tables would lose their append-only triggers.
    for table, columns in reversed(list(_columns().items())):
        for column in reversed(columns):
            op.drop_column(table, column.name)
