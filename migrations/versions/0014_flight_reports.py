"""Flight reports reviewed by a second person, and mount calibrations that become current
only when a second person accepts them.

A report names the result set it reports and the tilt tolerance it judges it by; it is a
draft until a reviewer who took no part in the flight approves it. An acceptance is an
append-only row of its own (calibrations are append-only). The calibrations made before
acceptance existed were made current at once: each gets an acceptance by nobody.

Revision ID: 0014_flight_reports
Revises: 0013_principal_point_condition
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0014_flight_reports"
down_revision: str | None = "0013_principal_point_condition"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

ACCEPTANCE_TABLE = "horizon_mount_acceptance"
REPORT_TABLE = "horizon_flight_report"
BACKFILL = f"""
INSERT INTO {ACCEPTANCE_TABLE} (calibration_id, accepted_by_id, comment, created_at)
SELECT id, NULL, 'made current before acceptance by a second person existed', created_at
FROM horizon_mount_calibration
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
    op.create_table(
        ACCEPTANCE_TABLE,
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("calibration_id", sa.Integer(), nullable=False),
        sa.Column("accepted_by_id", sa.Integer(), nullable=True),
        sa.Column("comment", sa.Text(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["calibration_id"],
            ["horizon_mount_calibration.id"],
            name=op.f("fk_horizon_mount_acceptance_calibration_id_horizon_mount_calibration"),
        ),
        sa.ForeignKeyConstraint(
            ["accepted_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_mount_acceptance_accepted_by_id_user_account"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_mount_acceptance")),
        sa.UniqueConstraint(
            "calibration_id", name=op.f("uq_horizon_mount_acceptance_calibration_id")
        ),
    )
    op.execute(BACKFILL)
    _append_only(ACCEPTANCE_TABLE)
    op.create_table(
        REPORT_TABLE,
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("flight_id", sa.Integer(), nullable=False),
        sa.Column("sequence", sa.Integer(), nullable=False),
        sa.Column("reduction_id", sa.Integer(), nullable=False),
        sa.Column("tilt_tolerance_deg", sa.Float(), nullable=False),
        sa.Column("status", sa.String(length=20), nullable=False),
        sa.Column("notes", sa.Text(), nullable=False),
        sa.Column("created_by_id", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("approved_by_id", sa.Integer(), nullable=True),
        sa.Column("approved_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("approval_comment", sa.Text(), nullable=True),
        sa.ForeignKeyConstraint(
            ["flight_id"],
            ["horizon_flight.id"],
            name=op.f("fk_horizon_flight_report_flight_id_horizon_flight"),
        ),
        sa.ForeignKeyConstraint(
            ["reduction_id"],
            ["horizon_reduction.id"],
            name=op.f("fk_horizon_flight_report_reduction_id_horizon_reduction"),
        ),
        sa.ForeignKeyConstraint(
            ["created_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_flight_report_created_by_id_user_account"),
        ),
        sa.ForeignKeyConstraint(
            ["approved_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_flight_report_approved_by_id_user_account"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_flight_report")),
        sa.UniqueConstraint(
            "flight_id", "sequence", name=op.f("uq_horizon_flight_report_flight_id_sequence")
        ),
    )
    op.create_index(op.f("ix_horizon_flight_report_status"), REPORT_TABLE, ["status"], unique=False)


def downgrade() -> None:
    op.drop_index(op.f("ix_horizon_flight_report_status"), table_name=REPORT_TABLE)
    op.drop_table(REPORT_TABLE)
    _drop_append_only(ACCEPTANCE_TABLE)
    op.drop_table(ACCEPTANCE_TABLE)
