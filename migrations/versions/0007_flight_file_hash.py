"""Find a flight by the SHA-256 of its file, per camera body: an import refuses a file
already imported for that camera (the hash itself has been stored with every flight
since 0003, as source_sha256, so no row lacks it).

Revision ID: 0007_flight_file_hash
Revises: 0006_customer_contacts
"""

from __future__ import annotations

from collections.abc import Sequence

from alembic import op

revision: str = "0007_flight_file_hash"
down_revision: str | None = "0006_customer_contacts"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

INDEX = "ix_horizon_flight_camera_source_sha256"


def upgrade() -> None:
    op.create_index(INDEX, "horizon_flight", ["camera_id", "source_sha256"])


def downgrade() -> None:
    op.drop_index(INDEX, table_name="horizon_flight")
