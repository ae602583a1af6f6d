"""Model answers and policies per course (issue 14, items 5 and 7).

- ``courses`` gets the course's model-answer rule: ``answer_mode`` (``closed`` — answers
  once the exercise has closed for the student, then no more submissions; ``practice``;
  ``open``) and ``answer_attempts`` (3). Existing courses get ``closed``/3: the secure
  default applies to a running installation too; an instructor who wants the old
  behaviour sets the course to ``open`` (``PUT /api/course-policy``).
- ``exercise_policies`` is keyed by (course, exercise) instead of the exercise alone, with
  a nullable ``mode`` (None: the course's). An existing row was a rule for every student,
  so it is copied to **every course** (each course keeps the rule its students had); its
  ``mode`` is None (the course's). With no course at all there was nobody it applied to.
- ``attempts`` gets ``after_answers`` (made after the student had been sent the model
  answers) and ``counted`` (False: not scored); existing attempts are False/True (nothing
  was recorded before, and nothing already scored is taken away).
- ``model_answer_views``: when a student was first sent an exercise's model answers.

The new policy table is built under a temporary name and renamed (plain SQL, no rows read
into Python), so it runs online and in ``--sql`` mode, on SQLite and PostgreSQL. Its
constraints are named, so that the temporary name does not stay in them on PostgreSQL.

Downgrade: one rule per exercise again, the lowest course id's (normally ``DEMO``'s); the
columns and the view table are dropped (the marks on the attempts are lost).

Revision ID: 0003_course_answers
Revises: 0002_hardware
Create Date: 2026-12-24
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0003_course_answers"
down_revision: str | None = "0002_hardware"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_NEW = "exercise_policies_v3"
_OLD = "exercise_policies_v2"


def _ts(name: str, nullable: bool = False) -> sa.Column:
    return sa.Column(name, sa.DateTime(timezone=True), nullable=nullable)


def upgrade() -> None:
    # plain ALTER TABLE, never a batch "move and copy": on SQLite with foreign keys on,
    # dropping the old copy of courses or attempts would cascade into enrolments and
    # manual grades. (SQLite >= 3.35 drops columns itself.)
    op.add_column("courses", sa.Column("answer_mode", sa.String(16), nullable=False,
                                       server_default="closed"))
    op.add_column("courses", sa.Column("answer_attempts", sa.Integer, nullable=True,
                                       server_default=sa.text("3")))
    op.add_column("attempts", sa.Column("after_answers", sa.Boolean, nullable=False,
                                        server_default=sa.false()))
    op.add_column("attempts", sa.Column("counted", sa.Boolean, nullable=False,
                                        server_default=sa.true()))

    op.create_table(
        _NEW,
        sa.Column("course_id", sa.Integer, nullable=False),
        sa.Column("exercise_id", sa.String(32), nullable=False),
        sa.Column("mode", sa.String(16), nullable=True),
        sa.Column("show_after_attempts", sa.Integer, nullable=True),
        _ts("due_at", nullable=True),
        sa.Column("updated_by", sa.Integer, nullable=True),
        _ts("updated_at"),
        sa.PrimaryKeyConstraint("course_id", "exercise_id",
                                name="exercise_policies_course_pkey"),
        sa.ForeignKeyConstraint(["course_id"], ["courses.id"], ondelete="CASCADE",
                                name="exercise_policies_course_id_fkey"),
        sa.ForeignKeyConstraint(["updated_by"], ["users.id"], ondelete="SET NULL",
                                name="exercise_policies_by_fkey"),
    )
    # every old (global) rule, once per course
    op.execute(
        f"INSERT INTO {_NEW} (course_id, exercise_id, mode, show_after_attempts, due_at, "
        "updated_by, updated_at) "
        "SELECT c.id, p.exercise_id, NULL, p.show_after_attempts, p.due_at, p.updated_by, "
        "p.updated_at FROM exercise_policies p CROSS JOIN courses c")
    op.drop_table("exercise_policies")
    op.rename_table(_NEW, "exercise_policies")

    op.create_table(
        "model_answer_views",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("user_id", sa.Integer, sa.ForeignKey("users.id", ondelete="CASCADE"),
                  nullable=False),
        sa.Column("exercise_id", sa.String(32), nullable=False),
        _ts("first_seen_at"),
        sa.UniqueConstraint("user_id", "exercise_id"),
    )


def downgrade() -> None:
    op.drop_table("model_answer_views")

    op.create_table(
        _OLD,
        sa.Column("exercise_id", sa.String(32), nullable=False),
        sa.Column("show_after_attempts", sa.Integer, nullable=True),
        _ts("due_at", nullable=True),
        sa.Column("updated_by", sa.Integer, nullable=True),
        _ts("updated_at"),
        sa.PrimaryKeyConstraint("exercise_id", name="exercise_policies_pkey"),
        sa.ForeignKeyConstraint(["updated_by"], ["users.id"], ondelete="SET NULL",
                                name="exercise_policies_updated_by_fkey"),
    )
    op.execute(
        f"INSERT INTO {_OLD} (exercise_id, show_after_attempts, due_at, updated_by, "
        "updated_at) "
        "SELECT p.exercise_id, p.show_after_attempts, p.due_at, p.updated_by, p.updated_at "
        "FROM exercise_policies p WHERE p.course_id = (SELECT MIN(q.course_id) FROM "
        "exercise_policies q WHERE q.exercise_id = p.exercise_id)")
    op.drop_table("exercise_policies")
    op.rename_table(_OLD, "exercise_policies")

    for table, column in (("attempts", "counted"), ("attempts", "after_answers"),
                          ("courses", "answer_attempts"), ("courses", "answer_mode")):
        op.drop_column(table, column)
