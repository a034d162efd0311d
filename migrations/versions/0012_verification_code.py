"""Certificates' verification codes: printed on the certificate and in its QR link, so that
the public verify page shows what a certificate certifies only to whoever holds it.

Revision ID: 0012_verification_code
Revises: 0011_fiducial_calibration
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0012_verification_code"
down_revision: str | None = "0011_fiducial_calibration"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # Certificates issued before have none: their verify page shows details only to a
    # file that matches them.
    with op.batch_alter_table("certificate") as table:
        table.add_column(sa.Column("verification_code", sa.String(length=16), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("certificate") as table:
        table.drop_column("verification_code")
