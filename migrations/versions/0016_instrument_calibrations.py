"""Instruments' calibration history: every calibration a record (append-only, with the
certificate as a file if the lab has one); sessions name the calibration in force on the
day they were performed; a microscope says whether its image is erect or inverted.

Each instrument's calibration as it stood becomes its first record, and every session
made before names it: that was the calibration those sessions used. Microscopes are
taken as erect, which the admin corrects on the instrument's page where it is not so.

Revision ID: 0016_instrument_calibrations
Revises: 0015_recall_intervals
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0016_instrument_calibrations"
down_revision: str | None = "0015_recall_intervals"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

CALIBRATION = "instrument_calibration"
FILE = "instrument_calibration_file"
CONSTANTS = (
    "division_mm",
    "division_u_mm",
    "reading_u_div",
    "coordinate_u_mm",
    "scale_error_ppm",
    "scale_error_u_ppm",
    "squareness_arcsec",
    "squareness_u_arcsec",
    "deviation_arcsec",
    "deviation_u_arcsec",
)
# Every instrument's calibration when history began is its first record.
BACKFILL = f"""
INSERT INTO {CALIBRATION} (
    instrument_id, certificate_number, issuer, calibrated_on, due_on, {", ".join(CONSTANTS)},
    reason, created_by_id, created_at
)
SELECT id, certificate_number, NULL, calibrated_on, due_on, {", ".join(CONSTANTS)},
    'as it stood when calibration history began', NULL, updated_at
FROM instrument
"""
# The first record is the only one each instrument has yet: sessions name it.
SESSIONS_USED = f"""
UPDATE calibration_session SET
    instrument_calibration_id = (
        SELECT c.id FROM {CALIBRATION} c WHERE c.instrument_id = calibration_session.instrument_id
    ),
    master_calibration_id = (
        SELECT c.id FROM {CALIBRATION} c WHERE c.instrument_id = calibration_session.master_id
    )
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
        CALIBRATION,
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("instrument_id", sa.Integer(), nullable=False),
        sa.Column("replaces_id", sa.Integer(), nullable=True),
        sa.Column("certificate_number", sa.String(length=100), nullable=False),
        sa.Column("issuer", sa.String(length=200), nullable=True),
        sa.Column("calibrated_on", sa.Date(), nullable=False),
        sa.Column("due_on", sa.Date(), nullable=False),
        *(sa.Column(name, sa.Float(), nullable=True) for name in CONSTANTS),
        sa.Column("reason", sa.Text(), nullable=False),
        sa.Column("created_by_id", sa.Integer(), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["created_by_id"],
            ["user_account.id"],
            name=op.f("fk_instrument_calibration_created_by_id_user_account"),
        ),
        sa.ForeignKeyConstraint(
            ["instrument_id"],
            ["instrument.id"],
            name=op.f("fk_instrument_calibration_instrument_id_instrument"),
        ),
        sa.ForeignKeyConstraint(
            ["replaces_id"],
            [f"{CALIBRATION}.id"],
            name=op.f("fk_instrument_calibration_replaces_id_instrument_calibration"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_instrument_calibration")),
    )
    op.create_index(
        "ix_instrument_calibration_instrument_on",
        CALIBRATION,
        ["instrument_id", "calibrated_on"],
        unique=False,
    )
    op.create_table(
        FILE,
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("calibration_id", sa.Integer(), nullable=False),
        sa.Column("file_name", sa.String(length=200), nullable=False),
        sa.Column("media_type", sa.String(length=100), nullable=False),
        sa.Column("size_bytes", sa.Integer(), nullable=False),
        sa.Column("sha256", sa.String(length=64), nullable=False),
        sa.Column("data", sa.LargeBinary(), nullable=False),
        sa.Column("uploaded_by_id", sa.Integer(), nullable=True),
        sa.Column("uploaded_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["calibration_id"],
            [f"{CALIBRATION}.id"],
            name=op.f("fk_instrument_calibration_file_calibration_id_instrument_calibration"),
        ),
        sa.ForeignKeyConstraint(
            ["uploaded_by_id"],
            ["user_account.id"],
            name=op.f("fk_instrument_calibration_file_uploaded_by_id_user_account"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_instrument_calibration_file")),
        sa.UniqueConstraint(
            "calibration_id", name=op.f("uq_instrument_calibration_file_calibration_id")
        ),
    )
    op.execute(BACKFILL)
    _append_only(CALIBRATION)
    _append_only(FILE)
    with op.batch_alter_table("instrument", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column(
                "image_orientation", sa.String(length=10), server_default="erect", nullable=False
            )
        )
    with op.batch_alter_table("calibration_session", schema=None) as batch_op:
        batch_op.add_column(sa.Column("instrument_calibration_id", sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column("master_calibration_id", sa.Integer(), nullable=True))
    op.execute(SESSIONS_USED)
    with op.batch_alter_table("calibration_session", schema=None) as batch_op:
        batch_op.alter_column(
            "instrument_calibration_id", existing_type=sa.Integer(), nullable=False
        )
        batch_op.create_foreign_key(
            batch_op.f("fk_calibration_session_instrument_calibration_id_instrument_calibration"),
            CALIBRATION,
            ["instrument_calibration_id"],
            ["id"],
        )
        batch_op.create_foreign_key(
            batch_op.f("fk_calibration_session_master_calibration_id_instrument_calibration"),
            CALIBRATION,
            ["master_calibration_id"],
            ["id"],
        )


def downgrade() -> None:
    with op.batch_alter_table("calibration_session", schema=None) as batch_op:
        batch_op.drop_constraint(
            batch_op.f("fk_calibration_session_master_calibration_id_instrument_calibration"),
            type_="foreignkey",
        )
        batch_op.drop_constraint(
            batch_op.f("fk_calibration_session_instrument_calibration_id_instrument_calibration"),
            type_="foreignkey",
        )
        batch_op.drop_column("master_calibration_id")
        batch_op.drop_column("instrument_calibration_id")
    with op.batch_alter_table("instrument", schema=None) as batch_op:
        batch_op.drop_column("image_orientation")
    _drop_append_only(FILE)
    _drop_append_only(CALIBRATION)
    op.drop_table(FILE)
    op.drop_index("ix_instrument_calibration_instrument_on", table_name=CALIBRATION)
    op.drop_table(CALIBRATION)
