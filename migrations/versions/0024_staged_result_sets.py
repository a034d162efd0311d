"""Staged result sets: a stored flight reduced again is written as an unpublished result
set in many short transactions (invisible to every reader) and published in one, by a
job that reports its progress like an import's; until published the set's rows may be
deleted, so that a failed or abandoned re-reduction leaves nothing. Published sets stay
append-only.

Revision ID: 0024_staged_result_sets
Revises: 0023_camera_result_by_camera
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0024_staged_result_sets"
down_revision: str | None = "0023_camera_result_by_camera"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# As in 0021: each table of a flight and the SQL naming the flight of the row (OLD).
FLIGHT_OF = {
    "horizon_flight": "OLD.id",
    "horizon_exposure": "OLD.flight_id",
    "horizon_point": "(SELECT flight_id FROM horizon_exposure WHERE id = OLD.exposure_id)",
    "horizon_reduction": "OLD.flight_id",
    "horizon_reduction_camera": (
        "(SELECT flight_id FROM horizon_reduction WHERE id = OLD.reduction_id)"
    ),
    "horizon_result": "(SELECT flight_id FROM horizon_reduction WHERE id = OLD.reduction_id)",
    "horizon_camera_result": (
        "(SELECT r.flight_id FROM horizon_result s JOIN horizon_reduction r "
        "ON r.id = s.reduction_id WHERE s.id = OLD.result_id)"
    ),
    "horizon_result_warning": (
        "(SELECT r.flight_id FROM horizon_result s JOIN horizon_reduction r "
        "ON r.id = s.reduction_id WHERE s.id = OLD.result_id)"
    ),
}
FLIGHT_STAGED = "(SELECT NOT published FROM horizon_flight WHERE id = {flight})"
# The rows of a result set, and the SQL saying whether their set is still unpublished.
SET_STAGED = {
    "horizon_reduction": "(NOT OLD.published)",
    "horizon_reduction_camera": (
        "(SELECT NOT published FROM horizon_reduction WHERE id = OLD.reduction_id)"
    ),
    "horizon_result": "(SELECT NOT published FROM horizon_reduction WHERE id = OLD.reduction_id)",
    "horizon_camera_result": (
        "(SELECT NOT r.published FROM horizon_result s JOIN horizon_reduction r "
        "ON r.id = s.reduction_id WHERE s.id = OLD.result_id)"
    ),
    "horizon_result_warning": (
        "(SELECT NOT r.published FROM horizon_result s JOIN horizon_reduction r "
        "ON r.id = s.reduction_id WHERE s.id = OLD.result_id)"
    ),
}
# Rows that may be updated while staged: the flight (publishing it) and the set (its
# number and publishing it).
UPDATABLE = {"horizon_flight": "(NOT OLD.published)", "horizon_reduction": "(NOT OLD.published)"}

PG_FUNCTION = """
CREATE OR REPLACE FUNCTION camcal_horizon_staged_only() RETURNS trigger AS $$
DECLARE staged boolean;
BEGIN
  IF TG_OP = 'UPDATE' THEN
    {updates}
  ELSIF TG_OP = 'DELETE' THEN
    {deletes}
  END IF;
  IF staged IS TRUE AND TG_OP = 'UPDATE' THEN
    RETURN NEW;
  ELSIF staged IS TRUE THEN
    RETURN OLD;
  END IF;
  RAISE EXCEPTION 'rows of % are append-only', TG_TABLE_NAME;
END $$ LANGUAGE plpgsql
"""


def _deletable(table: str) -> str:
    flight = FLIGHT_STAGED.format(flight=FLIGHT_OF[table])
    if table not in SET_STAGED:
        return flight
    return f"(({flight}) IS TRUE OR ({SET_STAGED[table]}) IS TRUE)"


def _pg_branches(conditions: dict[str, str]) -> str:
    # One statement per table: PL/pgSQL plans each only when it first runs, so OLD's
    # fields are only looked up on the table that has them.
    parts = []
    for k, (table, condition) in enumerate(conditions.items()):
        keyword = "IF" if k == 0 else "ELSIF"
        parts.append(f"{keyword} TG_TABLE_NAME = '{table}' THEN staged := {condition};")
    return "\n    ".join(parts) + "\n    END IF;"


def _sqlite_triggers() -> None:
    for table in FLIGHT_OF:
        for verb in ("UPDATE", "DELETE"):
            op.execute(f"DROP TRIGGER IF EXISTS {table}_no_{verb.lower()}")
            allowed = _deletable(table) if verb == "DELETE" else UPDATABLE.get(table)
            # IS NOT 1: a row whose flight or set is missing counts as published.
            when = f"WHEN ({allowed}) IS NOT 1 " if allowed else ""
            op.execute(
                f"CREATE TRIGGER {table}_no_{verb.lower()} BEFORE {verb} ON {table} {when}"
                f"BEGIN SELECT RAISE(ABORT, 'rows of {table} are append-only'); END"
            )


def upgrade() -> None:
    # Plain ADD COLUMN on both databases: batch mode would copy the table and lose its
    # triggers. Every set before this was written whole: published.
    op.add_column(
        "horizon_reduction",
        sa.Column("published", sa.Boolean(), server_default=sa.true(), nullable=False),
    )
    op.create_table(
        "horizon_reduction_job",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("flight_id", sa.Integer(), nullable=False),
        sa.Column("requested_by_id", sa.Integer(), nullable=False),
        sa.Column("reason", sa.Text(), nullable=False),
        sa.Column("point_u_mm", sa.Float(), nullable=True),
        sa.Column("estimate_dip", sa.Boolean(), nullable=True),
        sa.Column("refraction_k_u", sa.Float(), nullable=True),
        sa.Column("status", sa.String(length=20), nullable=False),
        sa.Column("phase", sa.String(length=20), nullable=False),
        sa.Column("rows_total", sa.Integer(), nullable=True),
        sa.Column("rows_done", sa.Integer(), nullable=False),
        sa.Column("errors", sa.JSON(), nullable=True),
        sa.Column("error_count", sa.Integer(), nullable=False),
        sa.Column("reduction_id", sa.Integer(), nullable=True),
        sa.Column("staged_reduction_id", sa.Integer(), nullable=True),
        sa.Column("worker", sa.String(length=100), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("started_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("heartbeat_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("lease_expires_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("finished_at", sa.DateTime(timezone=True), nullable=True),
        sa.ForeignKeyConstraint(
            ["flight_id"],
            ["horizon_flight.id"],
            name=op.f("fk_horizon_reduction_job_flight_id_horizon_flight"),
        ),
        sa.ForeignKeyConstraint(
            ["reduction_id"],
            ["horizon_reduction.id"],
            name=op.f("fk_horizon_reduction_job_reduction_id_horizon_reduction"),
        ),
        sa.ForeignKeyConstraint(
            ["requested_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_reduction_job_requested_by_id_user_account"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_reduction_job")),
    )
    op.create_index(
        "ix_horizon_reduction_job_flight_id", "horizon_reduction_job", ["flight_id"], unique=False
    )
    op.create_index(
        "ix_horizon_reduction_job_status_lease",
        "horizon_reduction_job",
        ["status", "lease_expires_at"],
        unique=False,
    )
    if op.get_bind().dialect.name == "postgresql":
        op.execute(
            PG_FUNCTION.format(
                updates=_pg_branches(UPDATABLE),
                deletes=_pg_branches({t: _deletable(t) for t in FLIGHT_OF}),
            )
        )
    else:
        _sqlite_triggers()


def _restore_0021() -> None:
    """The triggers and function of 0021, as they were."""
    import importlib.util  # only the downgrade needs it
    from pathlib import Path

    path = Path(__file__).with_name("0021_staged_flight_imports.py")
    spec = importlib.util.spec_from_file_location("staged_flight_imports", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if op.get_bind().dialect.name == "postgresql":
        op.execute(
            module.PG_FUNCTION.replace("CREATE FUNCTION", "CREATE OR REPLACE FUNCTION").format(
                branches=module._pg_branches()
            )
        )
    else:
        module._sqlite_triggers(staged_only=True)


def downgrade() -> None:
    # Unpublished sets cannot be told from published ones once the column is gone.
    op.execute("DELETE FROM horizon_reduction_job")
    _restore_0021()
    op.drop_index("ix_horizon_reduction_job_status_lease", table_name="horizon_reduction_job")
    op.drop_index("ix_horizon_reduction_job_flight_id", table_name="horizon_reduction_job")
    op.drop_table("horizon_reduction_job")
    op.drop_column("horizon_reduction", "published")
