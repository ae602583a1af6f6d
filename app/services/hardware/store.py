"""Recorded hardware runs: metadata and samples, appended while the run is going.

Own tables on the app's engine (``hardware_runs``, ``hardware_chunks``). Samples arrive in
chunks (at least once per second while running), so a crash of the server loses at most
the last second; a run left ``running`` by a crash is marked ``interrupted`` at startup.
Each chunk is a little-endian float64 array of rows ``k, t_device_us, y, u, r, flags``,
followed by ``y1 … y{n_y−1}`` when the run measured several signals (protocol v3; a
chunk's width is its byte length over its row count).

The schema is Alembic's (``0002_hardware``); ``create_all`` here only serves a store opened
on a database the app never migrated (scripts, tests).
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

import numpy as np
from sqlalchemy import (
    JSON,
    DateTime,
    Float,
    Integer,
    LargeBinary,
    String,
    Text,
    select,
    update,
)
from sqlalchemy.engine import Engine
from sqlalchemy.orm import Mapped, mapped_column, sessionmaker

from ...db import Base, aware

COLUMNS = ("k", "t_device_us", "y", "u", "r", "flags")


def _now() -> datetime:
    return datetime.now(UTC)


def _iso(dt: datetime | None) -> str | None:
    """ISO 8601 in UTC: SQLite hands back naive datetimes, PostgreSQL ones in the
    connection's time zone."""
    value = aware(dt)
    return value.isoformat() if value is not None else None


def _fit(value: str, column: Any) -> str:
    """``value`` cut to the column's length: PostgreSQL refuses a longer string (SQLite
    would keep it), and a device's firmware name may be up to 255 bytes long."""
    length = column.type.length
    return value[:length] if length is not None else value


class HardwareRun(Base):
    """One run on a device."""

    __tablename__ = "hardware_runs"

    id: Mapped[str] = mapped_column(String(40), primary_key=True)
    device: Mapped[str] = mapped_column(String(40))
    port: Mapped[str] = mapped_column(String(200))
    firmware: Mapped[str] = mapped_column(String(80))
    virtual: Mapped[bool] = mapped_column(default=False)
    scenario: Mapped[str] = mapped_column(String(64))
    meta: Mapped[dict[str, Any]] = mapped_column(JSON)
    dt: Mapped[float] = mapped_column(Float)
    status: Mapped[str] = mapped_column(String(16), default="running")
    end_reason: Mapped[str | None] = mapped_column(String(40), nullable=True)
    message: Mapped[str | None] = mapped_column(Text, nullable=True)
    n_samples: Mapped[int] = mapped_column(Integer, default=0)
    faults: Mapped[list[Any]] = mapped_column(JSON, default=list)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=_now)
    ended_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), nullable=True)


class HardwareChunk(Base):
    """Consecutive samples of a run."""

    __tablename__ = "hardware_chunks"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    run_id: Mapped[str] = mapped_column(String(40), index=True)
    idx: Mapped[int] = mapped_column(Integer)
    k0: Mapped[int] = mapped_column(Integer)
    n: Mapped[int] = mapped_column(Integer)
    data: Mapped[bytes] = mapped_column(LargeBinary)


class HardwareStore:
    """Synchronous repository (callers in the event loop use ``asyncio.to_thread``)."""

    def __init__(self, engine: Engine):
        self.engine = engine
        # the schema is Alembic's; a store opened on its own creates only its own tables
        Base.metadata.create_all(engine, tables=[HardwareRun.__table__,
                                                 HardwareChunk.__table__])
        self._session = sessionmaker(engine, expire_on_commit=False)

    def mark_interrupted(self) -> int:
        """Runs a previous server left ``running``: ``interrupted`` (their data is kept)."""
        with self._session() as s, s.begin():
            res = s.execute(update(HardwareRun).where(HardwareRun.status == "running")
                            .values(status="interrupted", end_reason="server_restart",
                                    ended_at=_now()))
            return int(res.rowcount or 0)

    def create_run(self, run_id: str, device: str, port: str, firmware: str, virtual: bool,
                   scenario: str, dt: float, meta: dict[str, Any]) -> None:
        with self._session() as s, s.begin():
            s.add(HardwareRun(id=run_id, device=_fit(device, HardwareRun.device),
                              port=_fit(port, HardwareRun.port),
                              firmware=_fit(firmware, HardwareRun.firmware), virtual=virtual,
                              scenario=_fit(scenario, HardwareRun.scenario), dt=dt, meta=meta,
                              status="running", n_samples=0, faults=[]))

    def append(self, run_id: str, idx: int, rows: np.ndarray) -> None:
        """Store one chunk (rows of :data:`COLUMNS`) and bump the run's sample count."""
        rows = np.ascontiguousarray(rows, dtype="<f8")
        with self._session() as s, s.begin():
            s.add(HardwareChunk(run_id=run_id, idx=idx, k0=int(rows[0, 0]), n=len(rows),
                                data=rows.tobytes()))
            s.execute(update(HardwareRun).where(HardwareRun.id == run_id)
                      .values(n_samples=HardwareRun.n_samples + len(rows)))

    def finish(self, run_id: str, status: str, reason: str | None, message: str | None,
               faults: list[Any], extra: dict[str, Any] | None = None) -> None:
        with self._session() as s, s.begin():
            run = s.get(HardwareRun, run_id)
            if run is None:
                return
            run.status, run.message = status, message
            run.end_reason = None if reason is None else _fit(reason, HardwareRun.end_reason)
            run.faults = faults
            run.ended_at = _now()
            if extra:
                run.meta = {**run.meta, **extra}

    def _row(self, r: HardwareRun) -> dict[str, Any]:
        return {"run": r.id, "device": r.device, "port": r.port, "firmware": r.firmware,
                "virtual": r.virtual, "scenario": r.scenario, "dt": r.dt, "status": r.status,
                "end_reason": r.end_reason, "message": r.message, "n_samples": r.n_samples,
                "faults": r.faults, "created_at": _iso(r.created_at),
                "ended_at": _iso(r.ended_at), **r.meta}

    def list_runs(self, limit: int = 200) -> list[dict[str, Any]]:
        with self._session() as s:
            # id breaks ties so that both backends list runs of the same instant alike
            rows = s.scalars(select(HardwareRun).order_by(HardwareRun.created_at.desc(),
                                                          HardwareRun.id).limit(limit))
            return [self._row(r) for r in rows]

    def get_run(self, run_id: str) -> dict[str, Any] | None:
        with self._session() as s:
            r = s.get(HardwareRun, run_id)
            return None if r is None else self._row(r)

    def samples(self, run_id: str) -> np.ndarray:
        """All samples of a run in order, shape (n, 5 + n_y): :data:`COLUMNS`, then the
        further measured signals."""
        with self._session() as s:
            chunks = list(s.scalars(select(HardwareChunk).where(HardwareChunk.run_id == run_id)
                                    .order_by(HardwareChunk.idx)))
        if not chunks:
            return np.zeros((0, len(COLUMNS)))
        return np.concatenate([np.frombuffer(c.data, "<f8").reshape(c.n, -1)
                               for c in chunks])
