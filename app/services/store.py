"""Persistence of batch jobs and their results (SQLAlchemy; SQLite by default, PostgreSQL
by URL).

All methods are synchronous and short; async callers run them with
``asyncio.to_thread`` so the event loop never waits on the disk. Chunks of one job are
stored from several threads at once (:meth:`Store.add_results`).

The JSON columns are ``JSON`` (PostgreSQL ``json``), not ``JSONB``: ``json`` keeps the key
order of a dict, and the order of a result's metrics is the column order of the CSV.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    JSON,
    DateTime,
    ForeignKey,
    Integer,
    String,
    Text,
    UniqueConstraint,
    func,
    select,
    update,
)
from sqlalchemy.orm import Mapped, Session, mapped_column, sessionmaker

from ..db import Base, aware, make_engine


def _now() -> datetime:
    return datetime.now(UTC)


def _iso(dt: datetime) -> str:
    """ISO 8601 in UTC with its offset, whatever the database hands back: SQLite a naive
    datetime (which a browser would read as local time), PostgreSQL one in the time zone
    of the connection (e.g. +09:00)."""
    value = aware(dt)
    assert value is not None
    return value.isoformat()


class BatchJob(Base):
    """One batch job: its request (``spec``), status and progress."""

    __tablename__ = "batch_jobs"

    id: Mapped[str] = mapped_column(String(40), primary_key=True)
    scenario: Mapped[str] = mapped_column(String(64))
    spec: Mapped[dict[str, Any]] = mapped_column(JSON)
    status: Mapped[str] = mapped_column(String(16), default="queued")
    done: Mapped[int] = mapped_column(Integer, default=0)
    total: Mapped[int] = mapped_column(Integer)
    error: Mapped[str | None] = mapped_column(Text, nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=_now)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=_now)
    # whose job (``user:<id>``, ``anon:<address>``; "" for jobs of before 0005)
    owner: Mapped[str] = mapped_column(String(80), default="", index=True)


class BatchResult(Base):
    """One run of a batch job: the swept parameters, the metrics, the notes of the metrics
    (``{"metric_notes", "metric_notes_i18n"}``) and the scalar design values (both null
    in rows of before 0006, and in a row without any)."""

    __tablename__ = "batch_results"
    __table_args__ = (UniqueConstraint("job_id", "idx"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("batch_jobs.id"), index=True)
    idx: Mapped[int] = mapped_column(Integer)
    params: Mapped[dict[str, Any]] = mapped_column(JSON)
    metrics: Mapped[dict[str, Any]] = mapped_column(JSON)
    error: Mapped[str | None] = mapped_column(Text, nullable=True)
    notes: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    design: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)


#: a stored result: ``(idx, params, metrics, error)``, optionally followed by ``notes``
#: (``{"metric_notes", "metric_notes_i18n"}``) and ``design``
ResultRow = tuple[Any, ...]


class Store:
    """Repository over the job tables.

    Parameters
    ----------
    url : str
        SQLAlchemy database URL, e.g. ``sqlite:///data/control_lab.db``.
    """

    def __init__(self, url: str):
        # the app's engine settings: SQLite shared across threads with a busy timeout,
        # PostgreSQL with pre-ping (a restarted server must not fail the next request)
        self.engine = make_engine(url)
        # the schema is Alembic's; a store opened on its own creates only its own tables
        Base.metadata.create_all(self.engine, tables=[t.__table__ for t in _TABLES])
        self._session = sessionmaker(self.engine, expire_on_commit=False)

    def close(self) -> None:
        """Release the connection pool."""
        self.engine.dispose()

    def _s(self) -> Session:
        return self._session()

    def create_job(self, job_id: str, scenario: str, spec: dict[str, Any], total: int,
                   owner: str = "") -> None:
        """Insert a new ``queued`` job."""
        with self._s() as s, s.begin():
            s.add(BatchJob(id=job_id, scenario=scenario, spec=spec, total=total,
                           status="queued", done=0, owner=owner))

    def unfinished_of(self, owner: str) -> tuple[int, int]:
        """``(jobs, runs not yet done)`` of ``owner``'s queued or running jobs."""
        with self._s() as s:
            row = s.execute(select(func.count(), func.coalesce(
                func.sum(BatchJob.total - BatchJob.done), 0))
                .where(BatchJob.owner == owner,
                       BatchJob.status.in_(("queued", "running")))).one()
            return int(row[0]), int(row[1])

    def get_job(self, job_id: str) -> dict[str, Any] | None:
        """The job as a dict, or None if unknown."""
        with self._s() as s:
            job = s.get(BatchJob, job_id)
            if job is None:
                return None
            return {"job": job.id, "scenario": job.scenario, "spec": job.spec,
                    "status": job.status, "done": job.done, "total": job.total,
                    "error": job.error, "owner": job.owner or "",
                    "created_at": _iso(job.created_at),
                    "updated_at": _iso(job.updated_at)}

    def set_status(self, job_id: str, status: str, error: str | None = None) -> None:
        """Change a job's status (and error message)."""
        with self._s() as s, s.begin():
            s.execute(update(BatchJob).where(BatchJob.id == job_id)
                      .values(status=status, error=error, updated_at=_now()))

    def add_results(self, job_id: str, rows: list[ResultRow]) -> int:
        """Store ``(idx, params, metrics, error[, notes[, design]])`` rows (:data:`ResultRow`);
        returns the new ``done`` count."""
        with self._s() as s, s.begin():
            # Chunks of a job land concurrently. Without the row lock two transactions on
            # PostgreSQL (READ COMMITTED) each count their own rows but not the other's
            # uncommitted ones, and the later UPDATE wins: ``done`` ends short of ``total``.
            # The lock makes the second wait until the first commits, and its count then
            # sees both. (SQLite ignores FOR UPDATE: its writers are serialized anyway.)
            s.execute(select(BatchJob.id).where(BatchJob.id == job_id).with_for_update())
            s.add_all([BatchResult(job_id=job_id, idx=row[0], params=row[1], metrics=row[2],
                                   error=row[3], notes=row[4] if len(row) > 4 else None,
                                   design=row[5] if len(row) > 5 else None)
                       for row in rows])
            s.flush()
            done = s.scalar(select(func.count()).select_from(BatchResult)
                            .where(BatchResult.job_id == job_id)) or 0
            s.execute(update(BatchJob).where(BatchJob.id == job_id)
                      .values(done=done, updated_at=_now()))
            return int(done)

    def done_indices(self, job_id: str) -> set[int]:
        """Indices of the runs of a job already stored."""
        with self._s() as s:
            return set(s.scalars(select(BatchResult.idx).where(BatchResult.job_id == job_id)))

    def results(self, job_id: str, offset: int = 0, limit: int | None = None
                ) -> list[dict[str, Any]]:
        """Stored results in run order: ``{"index", "params", "metrics", "metric_notes",
        "metric_notes_i18n", "design", "error"?}`` (a row of before 0006: empty notes and
        design)."""
        with self._s() as s:
            q = (select(BatchResult).where(BatchResult.job_id == job_id)
                 .order_by(BatchResult.idx).offset(offset))
            if limit is not None:
                q = q.limit(limit)
            out = []
            for r in s.scalars(q):
                notes = r.notes or {}
                row: dict[str, Any] = {"index": r.idx, "params": r.params, "metrics": r.metrics,
                                       "metric_notes": notes.get("metric_notes") or {},
                                       "metric_notes_i18n": notes.get("metric_notes_i18n") or {},
                                       "design": r.design or {}}
                if r.error:
                    row["error"] = r.error
                out.append(row)
            return out

    def list_jobs(self, owner: str | None, limit: int = 100) -> list[dict[str, Any]]:
        """The jobs of ``owner`` (None: everybody's), newest first, at most ``limit``:
        ``{"job", "scenario", "status", "done", "total", "created_at", "updated_at"}``."""
        with self._s() as s:
            q = select(BatchJob.id, BatchJob.scenario, BatchJob.status, BatchJob.done,
                       BatchJob.total, BatchJob.created_at, BatchJob.updated_at)
            if owner is not None:
                q = q.where(BatchJob.owner == owner)
            q = q.order_by(BatchJob.created_at.desc(), BatchJob.id.desc()).limit(limit)
            return [{"job": r.id, "scenario": r.scenario, "status": r.status, "done": r.done,
                     "total": r.total, "created_at": _iso(r.created_at),
                     "updated_at": _iso(r.updated_at)} for r in s.execute(q)]

    def unfinished_jobs(self) -> list[dict[str, Any]]:
        """Jobs left ``queued`` or ``running`` (e.g. by a server restart)."""
        with self._s() as s:
            ids = list(s.scalars(select(BatchJob.id)
                                 .where(BatchJob.status.in_(("queued", "running")))
                                 .order_by(BatchJob.created_at)))
        return [j for j in (self.get_job(i) for i in ids) if j is not None]


_TABLES = (BatchJob, BatchResult)
