"""Initial schema: users, courses, enrolments, sessions, attempts, manual grades, policies.

Also creates the batch tables of :mod:`app.services.store` when they are missing (a fresh
install); an existing database keeps its batch tables untouched.

Revision ID: 0001_initial
Revises:
Create Date: 2024-06-01
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import context, op

revision: str = "0001_initial"
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _ts(name: str, nullable: bool = False) -> sa.Column:
    return sa.Column(name, sa.DateTime(timezone=True), nullable=nullable)


def upgrade() -> None:
    op.create_table(
        "users",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("username", sa.String(64), nullable=False),
        sa.Column("display_name", sa.String(128), nullable=False),
        sa.Column("role", sa.String(16), nullable=False),
        sa.Column("password_hash", sa.String(255), nullable=False),
        _ts("created_at"),
    )
    op.create_index("ix_users_username", "users", ["username"], unique=True)
    op.create_table(
        "courses",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("code", sa.String(32), nullable=False),
        sa.Column("title", sa.String(200), nullable=False),
        _ts("created_at"),
    )
    op.create_index("ix_courses_code", "courses", ["code"], unique=True)
    op.create_table(
        "enrolments",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("user_id", sa.Integer, sa.ForeignKey("users.id", ondelete="CASCADE"),
                  nullable=False),
        sa.Column("course_id", sa.Integer, sa.ForeignKey("courses.id", ondelete="CASCADE"),
                  nullable=False),
        sa.Column("role", sa.String(16), nullable=False),
        _ts("created_at"),
        sa.UniqueConstraint("user_id", "course_id"),
    )
    op.create_index("ix_enrolments_user_id", "enrolments", ["user_id"])
    op.create_index("ix_enrolments_course_id", "enrolments", ["course_id"])
    op.create_table(
        "sessions",
        sa.Column("id", sa.String(64), primary_key=True),
        sa.Column("user_id", sa.Integer, sa.ForeignKey("users.id", ondelete="CASCADE"),
                  nullable=False),
        sa.Column("csrf_token", sa.String(64), nullable=False),
        _ts("created_at"),
        _ts("expires_at"),
    )
    op.create_index("ix_sessions_user_id", "sessions", ["user_id"])
    op.create_table(
        "attempts",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("user_id", sa.Integer, sa.ForeignKey("users.id", ondelete="CASCADE"),
                  nullable=False),
        sa.Column("course_id", sa.Integer, sa.ForeignKey("courses.id", ondelete="SET NULL"),
                  nullable=True),
        sa.Column("submission", sa.String(32), nullable=False),
        sa.Column("exercise_id", sa.String(32), nullable=False),
        sa.Column("part_id", sa.String(32), nullable=False),
        sa.Column("raw_input", sa.Text, nullable=False),
        sa.Column("canonical", sa.Text, nullable=False),
        sa.Column("tex", sa.Text, nullable=False),
        sa.Column("verdict", sa.String(16), nullable=False),
        sa.Column("score", sa.Float, nullable=True),
        sa.Column("max_score", sa.Float, nullable=False),
        sa.Column("feedback_en", sa.Text, nullable=False),
        sa.Column("feedback_ja", sa.Text, nullable=False),
        sa.Column("variant_seed", sa.String(24), nullable=False),
        sa.Column("variant", sa.JSON, nullable=False),
        sa.Column("history", sa.JSON, nullable=False),
        _ts("created_at"),
        _ts("graded_at", nullable=True),
        _ts("regraded_at", nullable=True),
    )
    op.create_index("ix_attempts_user_id", "attempts", ["user_id"])
    op.create_index("ix_attempts_submission", "attempts", ["submission"])
    op.create_index("ix_attempts_exercise_id", "attempts", ["exercise_id"])
    op.create_index("ix_attempts_created_at", "attempts", ["created_at"])
    op.create_table(
        "manual_grades",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("attempt_id", sa.Integer, sa.ForeignKey("attempts.id", ondelete="CASCADE"),
                  nullable=False),
        sa.Column("grader_id", sa.Integer, sa.ForeignKey("users.id", ondelete="SET NULL"),
                  nullable=True),
        sa.Column("score", sa.Float, nullable=False),
        sa.Column("feedback_en", sa.Text, nullable=False),
        sa.Column("feedback_ja", sa.Text, nullable=False),
        _ts("created_at"),
    )
    op.create_index("ix_manual_grades_attempt_id", "manual_grades", ["attempt_id"])
    op.create_table(
        "exercise_policies",
        sa.Column("exercise_id", sa.String(32), primary_key=True),
        sa.Column("show_after_attempts", sa.Integer, nullable=True),
        _ts("due_at", nullable=True),
        sa.Column("updated_by", sa.Integer, sa.ForeignKey("users.id", ondelete="SET NULL"),
                  nullable=True),
        _ts("updated_at"),
    )

    if context.is_offline_mode():  # `alembic upgrade head --sql`: assume a fresh database
        existing: set[str] = set()
    else:
        existing = set(sa.inspect(op.get_bind()).get_table_names())
    if "batch_jobs" not in existing:
        op.create_table(
            "batch_jobs",
            sa.Column("id", sa.String(40), primary_key=True),
            sa.Column("scenario", sa.String(64), nullable=False),
            sa.Column("spec", sa.JSON, nullable=False),
            sa.Column("status", sa.String(16), nullable=False),
            sa.Column("done", sa.Integer, nullable=False),
            sa.Column("total", sa.Integer, nullable=False),
            sa.Column("error", sa.Text, nullable=True),
            _ts("created_at"),
            _ts("updated_at"),
        )
    if "batch_results" not in existing:
        op.create_table(
            "batch_results",
            sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
            sa.Column("job_id", sa.String(40), sa.ForeignKey("batch_jobs.id"), nullable=False),
            sa.Column("idx", sa.Integer, nullable=False),
            sa.Column("params", sa.JSON, nullable=False),
            sa.Column("metrics", sa.JSON, nullable=False),
            sa.Column("error", sa.Text, nullable=True),
            sa.UniqueConstraint("job_id", "idx"),
        )
        op.create_index("ix_batch_results_job_id", "batch_results", ["job_id"])


def downgrade() -> None:
    for table in ("exercise_policies", "manual_grades", "attempts", "sessions", "enrolments",
                  "courses", "users"):
        op.drop_table(table)
