"""Customers' contact person, phone and country, and deactivation.

Revision ID: 0006_customer_contacts
Revises: 0005_password_links
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0006_customer_contacts"
down_revision: str | None = "0005_password_links"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("customer") as table:
        table.add_column(
            sa.Column("contact_name", sa.String(length=200), nullable=False, server_default="")
        )
        table.add_column(
            sa.Column("contact_phone", sa.String(length=50), nullable=False, server_default="")
        )
        table.add_column(
            sa.Column("country", sa.String(length=2), nullable=False, server_default="")
        )
        table.add_column(
            sa.Column("active", sa.Boolean(), nullable=False, server_default=sa.true())
        )


def downgrade() -> None:
    with op.batch_alter_table("customer") as table:
        for column in ("active", "country", "contact_phone", "contact_name"):
            table.drop_column(column)
