"""Accounts and exercise tables (SQLAlchemy 2.x) and the database handle of the app.

SQLite by default (``<data dir>/control_lab.db``), PostgreSQL through
``CONTROL_LAB_DATABASE_URL``. The schema is owned by Alembic (``app/migrations``):
:meth:`Database.migrate` runs ``alembic upgrade head`` programmatically, and the app does
so at startup. The batch tables of :mod:`app.services.store` and the hardware recording
tables of :mod:`app.services.hardware.store` live in the same database; the migrations
create them too when they are missing (``0001_initial``, ``0002_hardware``).

All methods are synchronous and short; async callers use ``asyncio.to_thread``.
"""

from __future__ import annotations

import fcntl
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    PrimaryKeyConstraint,
    String,
    Text,
    UniqueConstraint,
    create_engine,
    event,
    false,
    text,
    true,
)
from sqlalchemy.engine import Connection, Engine, make_url
from sqlalchemy.orm import DeclarativeBase, Mapped, Session, mapped_column, sessionmaker

MIGRATIONS_DIR = Path(__file__).resolve().parent / "migrations"
# key of the PostgreSQL advisory lock held while migrating (any constant; "CLAB" in ASCII)
MIGRATION_LOCK_KEY = 0x434C4142

ROLES = ("student", "instructor")
USER_STATUSES = ("active", "pending")
REGISTRATION_MODES = ("roster", "approval", "open")
# when students see model answers (issue 14): "closed" once the exercise has closed for
# them (attempts used up or past due; no submission after that), "practice" after N
# submissions or the due date with later attempts stored unscored, "open" the same but
# scored (the behaviour before issue 14). See app.services.exercises.Policy.
ANSWER_MODES = ("closed", "practice", "open")


def utcnow() -> datetime:
    """Now, timezone-aware UTC."""
    return datetime.now(UTC)


def aware(dt: datetime | None) -> datetime | None:
    """``dt`` as an aware UTC datetime (SQLite hands back naive ones)."""
    if dt is None:
        return None
    return dt.replace(tzinfo=UTC) if dt.tzinfo is None else dt.astimezone(UTC)


class Base(DeclarativeBase):
    """Declarative base of the accounts/exercise tables (Alembic's target metadata)."""


class User(Base):
    """A student or an instructor. ``username`` is the normalized login (student id)."""

    __tablename__ = "users"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    username: Mapped[str] = mapped_column(String(64), unique=True, index=True)
    display_name: Mapped[str] = mapped_column(String(128), default="")
    role: Mapped[str] = mapped_column(String(16), default="student")
    password_hash: Mapped[str] = mapped_column(String(255))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    # identity (issue 14, item 6): "pending" until an instructor approves the registration
    # (USER_STATUSES); a password set by an instructor's reset is temporary: it must be
    # changed at the next login and is refused after password_expires_at
    status: Mapped[str] = mapped_column(String(16), default="active", server_default="active")
    password_expires_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True),
                                                                 nullable=True)


class Course(Base):
    """A course students join with its ``code`` (upper case)."""

    __tablename__ = "courses"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    code: Mapped[str] = mapped_column(String(32), unique=True, index=True)
    title: Mapped[str] = mapped_column(String(200), default="")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    # who may register (REGISTRATION_MODES): ids on the roster, anyone pending approval, or
    # anyone (the demo course of a fresh install)
    registration: Mapped[str] = mapped_column(String(16), default="roster",
                                              server_default="roster")
    # the course's model-answer rule, for exercises without a policy row of their own
    # (issue 14): ANSWER_MODES, and the submissions count (None: not by count)
    answer_mode: Mapped[str] = mapped_column(String(16), default="closed",
                                             server_default="closed")
    answer_attempts: Mapped[int | None] = mapped_column(Integer, nullable=True, default=3,
                                                        server_default=text("3"))


class Enrolment(Base):
    """A user in a course (``role`` as in the course)."""

    __tablename__ = "enrolments"
    __table_args__ = (UniqueConstraint("user_id", "course_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    course_id: Mapped[int] = mapped_column(ForeignKey("courses.id", ondelete="CASCADE"),
                                           index=True)
    role: Mapped[str] = mapped_column(String(16), default="student")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class RosterEntry(Base):
    """A student id an instructor listed for a course (registration mode ``"roster"``)."""

    __tablename__ = "roster_entries"
    __table_args__ = (UniqueConstraint("course_id", "student_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    course_id: Mapped[int] = mapped_column(ForeignKey("courses.id", ondelete="CASCADE"),
                                           index=True)
    student_id: Mapped[str] = mapped_column(String(64))
    name: Mapped[str] = mapped_column(String(128), default="")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class UserSession(Base):
    """A login session. ``id`` is the SHA-256 of the cookie token (the token is never stored)."""

    __tablename__ = "sessions"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    csrf_token: Mapped[str] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    expires_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class Attempt(Base):
    """One submitted answer to one part, stored before it is graded.

    ``verdict`` is ``"received"`` while grading runs, then the grader's verdict, ``"error"``
    if grading raised, or ``"graded"`` after a manual grade. ``history`` keeps every earlier
    verdict/score (regrades and manual grades append to it).

    ``after_answers``: made after the student had been sent the exercise's model answers;
    ``counted`` False: such an attempt under a rule that does not score them (its verdict
    and feedback are kept, its score stays None; only a manual grade gives it one).
    """

    __tablename__ = "attempts"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    course_id: Mapped[int | None] = mapped_column(ForeignKey("courses.id", ondelete="SET NULL"),
                                                  nullable=True)
    submission: Mapped[str] = mapped_column(String(32), index=True)
    exercise_id: Mapped[str] = mapped_column(String(32), index=True)
    part_id: Mapped[str] = mapped_column(String(32))
    raw_input: Mapped[str] = mapped_column(Text)
    canonical: Mapped[str] = mapped_column(Text, default="")
    tex: Mapped[str] = mapped_column(Text, default="")
    verdict: Mapped[str] = mapped_column(String(16), default="received")
    score: Mapped[float | None] = mapped_column(Float, nullable=True)
    max_score: Mapped[float] = mapped_column(Float, default=1.0)
    feedback_en: Mapped[str] = mapped_column(Text, default="")
    feedback_ja: Mapped[str] = mapped_column(Text, default="")
    variant_seed: Mapped[str] = mapped_column(String(24), default="")
    variant: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    history: Mapped[list[dict[str, Any]]] = mapped_column(JSON, default=list)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow,
                                                 index=True)
    graded_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    regraded_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    after_answers: Mapped[bool] = mapped_column(Boolean, default=False,
                                                server_default=false())
    counted: Mapped[bool] = mapped_column(Boolean, default=True, server_default=true())


class ManualGrade(Base):
    """An instructor's grade of one attempt (free-text parts, or an override)."""

    __tablename__ = "manual_grades"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    attempt_id: Mapped[int] = mapped_column(ForeignKey("attempts.id", ondelete="CASCADE"),
                                            index=True)
    grader_id: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"),
                                                  nullable=True)
    score: Mapped[float] = mapped_column(Float)
    feedback_en: Mapped[str] = mapped_column(Text, default="")
    feedback_ja: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class ExercisePolicy(Base):
    """The model-answer rule of one exercise in one course (no row: the course's rule).

    ``show_after_attempts`` None means "not by count"; ``due_at`` None means "no due date";
    ``mode`` None means the course's :attr:`Course.answer_mode`. The model answers are
    shown once either condition is met; in mode ``"closed"`` the exercise then takes no
    more submissions (``show_after_attempts`` is the number of attempts allowed).
    """

    __tablename__ = "exercise_policies"
    __table_args__ = (PrimaryKeyConstraint("course_id", "exercise_id",
                                           name="exercise_policies_course_pkey"),)

    course_id: Mapped[int] = mapped_column(ForeignKey("courses.id", ondelete="CASCADE"))
    exercise_id: Mapped[str] = mapped_column(String(32))
    mode: Mapped[str | None] = mapped_column(String(16), nullable=True)
    show_after_attempts: Mapped[int | None] = mapped_column(Integer, nullable=True)
    due_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)
    updated_by: Mapped[int | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"),
                                                   nullable=True)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class ModelAnswerView(Base):
    """When a student was first sent all the model answers of an exercise (issue 14).

    Written by the server as it sends them; an attempt made afterwards is marked
    ``after_answers``.
    """

    __tablename__ = "model_answer_views"
    __table_args__ = (UniqueConstraint("user_id", "exercise_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"))
    exercise_id: Mapped[str] = mapped_column(String(32))
    first_seen_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


def make_engine(url: str) -> Engine:
    """Engine for ``url``; SQLite gets thread sharing, a busy timeout and foreign keys."""
    if url.startswith("sqlite"):
        engine = create_engine(url, connect_args={"check_same_thread": False, "timeout": 30})

        @event.listens_for(engine, "connect")
        def _pragmas(dbapi_conn: Any, _: Any) -> None:  # pragma: no cover - trivial
            cur = dbapi_conn.cursor()
            cur.execute("PRAGMA foreign_keys=ON")
            cur.close()

        return engine
    return create_engine(url, pool_pre_ping=True)


def lock_for_migration(conn: Connection) -> None:
    """On PostgreSQL, wait for the migration lock; it lasts until ``conn``'s transaction
    ends. Elsewhere nothing (SQLite: see :meth:`Database._sqlite_file_lock`)."""
    if conn.dialect.name == "postgresql":
        conn.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": MIGRATION_LOCK_KEY})


def alembic_config(url: str) -> Any:
    """An Alembic ``Config`` for ``url`` without reading ``alembic.ini``."""
    from alembic.config import Config

    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS_DIR))
    cfg.attributes["url"] = url
    return cfg


class Database:
    """Engine and session factory of the accounts/exercise tables.

    Parameters
    ----------
    url : str
        SQLAlchemy URL.
    """

    def __init__(self, url: str):
        self.url = url
        self.engine = make_engine(url)
        self._session = sessionmaker(self.engine, expire_on_commit=False)

    def migrate(self) -> None:
        """``alembic upgrade head`` on this database."""
        from alembic import command

        # Two processes migrating a fresh database at once (a second server, the CLI) would
        # both CREATE TABLE and one would fail: each backend gets a lock that makes the
        # second wait, which then finds the database at head. Taken here, before Alembic
        # starts, because Alembic's context is global to the process: two threads must not
        # be inside it at once either. (env.py takes the PostgreSQL lock again, for the
        # `alembic` command; the same transaction holding it twice is fine.)
        cfg = alembic_config(self.url)
        with self._sqlite_file_lock(), self.engine.begin() as conn:
            lock_for_migration(conn)
            cfg.attributes["connection"] = conn
            command.upgrade(cfg, "head")

    @contextmanager
    def _sqlite_file_lock(self) -> Iterator[None]:
        """An exclusive lock on ``<database>.migrate-lock`` for a SQLite file, else nothing.

        pysqlite runs each CREATE TABLE outside a transaction, so SQLite's own locks do not
        serialize two migrations. The lock file is separate on purpose: a second descriptor
        on the database file itself, once closed, would drop SQLite's POSIX locks of this
        process.
        """
        url = make_url(self.url)
        database = url.database or ""
        if url.get_backend_name() != "sqlite" or database in ("", ":memory:") \
                or database.startswith("file:"):
            yield
            return
        with open(f"{database}.migrate-lock", "a") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    @contextmanager
    def session(self) -> Iterator[Session]:
        """A session in a transaction: committed on success, rolled back on error."""
        with self._session() as s, s.begin():
            yield s

    def close(self) -> None:
        """Release the connection pool."""
        self.engine.dispose()
