"""Batch jobs have an owner (issue 14, item 2): quotas and turns are per user.

Jobs of before this revision get the owner "" (nobody's: readable by id, as they were).

Revision ID: 0005_batch_owner
Revises: 0004_identity
Create Date: 2026-12-24
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import context, op

revision: str = "0005_batch_owner"
down_revision: str | None = "0004_identity"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    if not context.is_offline_mode():
        columns = {c["name"] for c in sa.inspect(op.get_bind()).get_columns("batch_jobs")}
        if "owner" in columns:  # a store created the table on its own, already with it
            return
    op.add_column("batch_jobs", sa.Column("owner", sa.String(80), nullable=False,
                                          server_default=""))
    op.create_index("ix_batch_jobs_owner", "batch_jobs", ["owner"])


def downgrade() -> None:
    # plain DROP COLUMN: batch mode would copy batch_jobs, whose results refer to it
    op.drop_index("ix_batch_jobs_owner", table_name="batch_jobs")
    op.drop_column("batch_jobs", "owner")
