"""Rosters, registration approval and password changes (issue 14, item 6).

- ``courses.registration``: who may register — ``roster`` (only the student ids an
  instructor listed), ``approval`` (anyone, pending until an instructor approves) or
  ``open`` (anyone). Existing courses become ``roster`` — before this revision anyone could
  register any id in them — except the demo course ``DEMO``, which stays ``open``. Their
  registered students keep their accounts; an instructor uploads a roster (or switches
  the course to ``approval``) before more students register.
- ``users.status``: ``active`` or ``pending`` (waiting for approval); existing users are
  active.
- ``users.password_expires_at``: set while the password is a temporary one from an
  instructor's reset (it must be changed at the next login, and expires).
- ``roster_entries``: the roster, one row per (course, student id), with an optional name.

Revision ID: 0004_identity
Revises: 0003_course_answers
Create Date: 2026-12-24
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004_identity"
down_revision: str | None = "0003_course_answers"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # ADD COLUMN with a constant default works in place on SQLite and PostgreSQL alike
    op.add_column("courses", sa.Column("registration", sa.String(16), nullable=False,
                                       server_default="roster"))
    op.execute("UPDATE courses SET registration = 'open' WHERE code = 'DEMO'")
    op.add_column("users", sa.Column("status", sa.String(16), nullable=False,
                                     server_default="active"))
    op.add_column("users", sa.Column("password_expires_at", sa.DateTime(timezone=True),
                                     nullable=True))
    op.create_table(
        "roster_entries",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("course_id", sa.Integer, sa.ForeignKey("courses.id", ondelete="CASCADE"),
                  nullable=False),
        sa.Column("student_id", sa.String(64), nullable=False),
        sa.Column("name", sa.String(128), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.UniqueConstraint("course_id", "student_id"),
    )
    op.create_index("ix_roster_entries_course_id", "roster_entries", ["course_id"])


def downgrade() -> None:
    op.drop_index("ix_roster_entries_course_id", table_name="roster_entries")
    op.drop_table("roster_entries")
    # plain DROP COLUMN (SQLite ≥ 3.35 has it): batch mode would copy the tables, and
    # dropping the old users/courses cascades to every enrolment and attempt
    op.drop_column("users", "password_expires_at")
    op.drop_column("users", "status")
    op.drop_column("courses", "registration")
