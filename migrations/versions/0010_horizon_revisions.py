"""Horizon cameras corrected with history: their revisions (append-only), retirement (a
retired camera's label may be used again), and which revision and why a reduction used.

Revision ID: 0010_horizon_revisions
Revises: 0009_idempotency_location
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0010_horizon_revisions"
down_revision: str | None = "0009_idempotency_location"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

REVISION_TABLE = "horizon_camera_revision"
ACTIVE_LABEL = "uq_horizon_camera_active_label"
# Every camera's state when revisions began is its revision 1.
BACKFILL = f"""
INSERT INTO {REVISION_TABLE} (
    horizon_camera_id, revision, label, serial, focal_length_mm,
    mount_azimuth_deg, mount_elevation_deg, mount_roll_deg,
    mount_azimuth_u_arcsec, mount_elevation_u_arcsec, mount_roll_u_arcsec,
    mount_determined_on, mount_calibration_id, notes, retired, reason, created_by_id,
    created_at
)
SELECT id, 1, label, serial, focal_length_mm,
    mount_azimuth_deg, mount_elevation_deg, mount_roll_deg,
    mount_azimuth_u_arcsec, mount_elevation_u_arcsec, mount_roll_u_arcsec,
    mount_determined_on, mount_calibration_id, notes, :false, 'as it stood when revisions began',
    NULL, updated_at
FROM horizon_camera
"""


def _append_only(table: str) -> None:
    # camcal_append_only() comes from 0001.
    if op.get_bind().dialect.name == "postgresql":
        op.execute(
            f"CREATE TRIGGER {table}_append_only BEFORE UPDATE OR DELETE ON {table} "
            "FOR EACH ROW EXECUTE FUNCTION camcal_append_only()"
        )
        return
    for verb in ("UPDATE", "DELETE"):
        op.execute(
            f"CREATE TRIGGER {table}_no_{verb.lower()} BEFORE {verb} ON {table} "
            f"BEGIN SELECT RAISE(ABORT, 'rows of {table} are append-only'); END"
        )


def _drop_append_only(table: str) -> None:
    if op.get_bind().dialect.name == "postgresql":
        op.execute(f"DROP TRIGGER IF EXISTS {table}_append_only ON {table}")
        return
    for verb in ("update", "delete"):
        op.execute(f"DROP TRIGGER IF EXISTS {table}_no_{verb}")


def upgrade() -> None:
    with op.batch_alter_table("horizon_camera", schema=None) as batch_op:
        batch_op.add_column(sa.Column("revision", sa.Integer(), server_default="1", nullable=False))
        batch_op.add_column(sa.Column("retired_at", sa.DateTime(timezone=True), nullable=True))
        batch_op.drop_constraint("uq_horizon_camera_camera_id_label", type_="unique")
        batch_op.create_index(
            ACTIVE_LABEL,
            ["camera_id", "label"],
            unique=True,
            sqlite_where=sa.text("retired_at IS NULL"),
            postgresql_where=sa.text("retired_at IS NULL"),
        )
    op.create_table(
        REVISION_TABLE,
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("horizon_camera_id", sa.Integer(), nullable=False),
        sa.Column("revision", sa.Integer(), nullable=False),
        sa.Column("label", sa.String(length=40), nullable=False),
        sa.Column("serial", sa.String(length=100), nullable=True),
        sa.Column("focal_length_mm", sa.Float(), nullable=False),
        sa.Column("mount_azimuth_deg", sa.Float(), nullable=False),
        sa.Column("mount_elevation_deg", sa.Float(), nullable=False),
        sa.Column("mount_roll_deg", sa.Float(), nullable=False),
        sa.Column("mount_azimuth_u_arcsec", sa.Float(), nullable=True),
        sa.Column("mount_elevation_u_arcsec", sa.Float(), nullable=True),
        sa.Column("mount_roll_u_arcsec", sa.Float(), nullable=True),
        sa.Column("mount_determined_on", sa.Date(), nullable=True),
        sa.Column("mount_calibration_id", sa.Integer(), nullable=True),
        sa.Column("notes", sa.Text(), nullable=False),
        sa.Column("retired", sa.Boolean(), nullable=False),
        sa.Column("reason", sa.Text(), nullable=False),
        sa.Column("created_by_id", sa.Integer(), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["created_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_camera_revision_created_by_id_user_account"),
        ),
        sa.ForeignKeyConstraint(
            ["horizon_camera_id"],
            ["horizon_camera.id"],
            name=op.f("fk_horizon_camera_revision_horizon_camera_id_horizon_camera"),
        ),
        sa.ForeignKeyConstraint(
            ["mount_calibration_id"],
            ["horizon_mount_calibration.id"],
            name=op.f("fk_horizon_camera_revision_mount_calibration_id_horizon_mount_calibration"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_camera_revision")),
        sa.UniqueConstraint(
            "horizon_camera_id",
            "revision",
            name=op.f("uq_horizon_camera_revision_horizon_camera_id_revision"),
        ),
    )
    op.get_bind().execute(sa.text(BACKFILL), {"false": False})
    _append_only(REVISION_TABLE)
    # Plain ADD COLUMN on both databases: the append-only triggers of these tables stay.
    op.add_column("horizon_reduction", sa.Column("reason", sa.Text(), nullable=True))
    op.add_column(
        "horizon_reduction_camera", sa.Column("camera_revision", sa.Integer(), nullable=True)
    )


def downgrade() -> None:
    # Not in batch mode: copying these tables would lose their append-only triggers.
    op.drop_column("horizon_reduction_camera", "camera_revision")
    op.drop_column("horizon_reduction", "reason")
    _drop_append_only(REVISION_TABLE)
    op.drop_table(REVISION_TABLE)
    with op.batch_alter_table("horizon_camera", schema=None) as batch_op:
        batch_op.drop_index(ACTIVE_LABEL)
        batch_op.create_unique_constraint(
            "uq_horizon_camera_camera_id_label", ["camera_id", "label"]
        )
        batch_op.drop_column("retired_at")
        batch_op.drop_column("revision")
