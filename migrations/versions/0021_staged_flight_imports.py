"""Staged flight imports: a flight is written in many short transactions, unpublished
(invisible to every reader), and published in one; until then its rows may be deleted,
so that a failed or abandoned import leaves nothing. Published rows stay append-only.

Revision ID: 0021_staged_flight_imports
Revises: 0020_horizon_budget
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0021_staged_flight_imports"
down_revision: str | None = "0020_horizon_budget"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

# Each table of a flight, and the SQL (from the row being deleted, OLD) that names the
# flight it belongs to. Only rows of a flight not yet published may be deleted.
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
STAGED = "(SELECT NOT published FROM horizon_flight WHERE id = {flight})"

PG_FUNCTION = """
CREATE FUNCTION camcal_horizon_staged_only() RETURNS trigger AS $$
DECLARE staged boolean;
BEGIN
  IF TG_OP = 'UPDATE' AND TG_TABLE_NAME = 'horizon_flight' THEN
    staged := NOT OLD.published;
  ELSIF TG_OP = 'DELETE' THEN
    {branches}
  END IF;
  IF staged IS TRUE AND TG_OP = 'UPDATE' THEN
    RETURN NEW;
  ELSIF staged IS TRUE THEN
    RETURN OLD;
  END IF;
  RAISE EXCEPTION 'rows of % are append-only', TG_TABLE_NAME;
END $$ LANGUAGE plpgsql
"""


def _pg_branches() -> str:
    # One statement per table: PL/pgSQL plans each only when it first runs, so OLD's
    # fields are only looked up on the table that has them.
    parts = []
    for k, (table, flight) in enumerate(FLIGHT_OF.items()):
        keyword = "IF" if k == 0 else "ELSIF"
        parts.append(
            f"{keyword} TG_TABLE_NAME = '{table}' THEN staged := {STAGED.format(flight=flight)};"
        )
    return "\n    ".join(parts) + "\n    END IF;"


def _sqlite_triggers(staged_only: bool) -> None:
    for table, flight in FLIGHT_OF.items():
        op.execute(f"DROP TRIGGER IF EXISTS {table}_no_update")
        op.execute(f"DROP TRIGGER IF EXISTS {table}_no_delete")
        for verb in ("UPDATE", "DELETE"):
            when = ""
            if staged_only and (verb == "DELETE" or table == "horizon_flight"):
                # IS NOT 1: a row whose flight is missing counts as published.
                when = f"WHEN {STAGED.format(flight=flight)} IS NOT 1 "
            op.execute(
                f"CREATE TRIGGER {table}_no_{verb.lower()} BEFORE {verb} ON {table} {when}"
                f"BEGIN SELECT RAISE(ABORT, 'rows of {table} are append-only'); END"
            )


def _pg_triggers(function: str) -> None:
    for table in FLIGHT_OF:
        op.execute(f"DROP TRIGGER IF EXISTS {table}_append_only ON {table}")
        op.execute(
            f"CREATE TRIGGER {table}_append_only BEFORE UPDATE OR DELETE ON {table} "
            f"FOR EACH ROW EXECUTE FUNCTION {function}()"
        )


def upgrade() -> None:
    # Plain ADD COLUMN on both databases: batch mode would copy the tables and lose their
    # triggers. Every flight before this was written whole: published.
    op.add_column(
        "horizon_flight",
        sa.Column("published", sa.Boolean(), server_default=sa.true(), nullable=False),
    )
    # No foreign key: the staged flight it names is deleted when the import fails.
    op.add_column("horizon_import_job", sa.Column("staged_flight_id", sa.Integer(), nullable=True))
    if op.get_bind().dialect.name == "postgresql":
        op.execute(PG_FUNCTION.format(branches=_pg_branches()))
        _pg_triggers("camcal_horizon_staged_only")
    else:
        _sqlite_triggers(staged_only=True)


def downgrade() -> None:
    if op.get_bind().dialect.name == "postgresql":
        _pg_triggers("camcal_append_only")
        op.execute("DROP FUNCTION IF EXISTS camcal_horizon_staged_only()")
    else:
        _sqlite_triggers(staged_only=False)
    op.drop_column("horizon_import_job", "staged_flight_id")
    op.drop_column("horizon_flight", "published")
