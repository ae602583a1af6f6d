"""Batch rows carry the notes of their metrics and their design values (issue 17).

- ``batch_results.notes``: ``{"metric_notes": {metric: English note},
  "metric_notes_i18n": {metric: {"id", "ja", "en", "params"?}}}`` — why a metric is null
  (a settling time that did not settle), as a single run says it.
- ``batch_results.design``: the run's design values that are one number or boolean
  (``K_P``, ``T_I``, ``F_1``, ``K_a``, ...).

Both nullable: rows of before this revision have neither (read back as empty).

Revision ID: 0006_batch_notes_design
Revises: 0005_batch_owner
Create Date: 2026-12-25
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import context, op

revision: str = "0006_batch_notes_design"
down_revision: str | None = "0005_batch_owner"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_COLUMNS = ("notes", "design")


def upgrade() -> None:
    present: set[str] = set()
    if not context.is_offline_mode():
        # a store that created the table on its own has the columns already
        present = {c["name"] for c in sa.inspect(op.get_bind()).get_columns("batch_results")}
    for name in _COLUMNS:
        if name not in present:
            op.add_column("batch_results", sa.Column(name, sa.JSON, nullable=True))


def downgrade() -> None:
    # plain DROP COLUMN (as 0005): batch mode would copy the table
    for name in reversed(_COLUMNS):
        op.drop_column("batch_results", name)
