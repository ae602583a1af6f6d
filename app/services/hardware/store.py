"""Recorded hardware runs: metadata and samples, appended while the run is going.

Own tables on the app's engine (``hardware_runs``, ``hardware_chunks``). Samples arrive in
chunks (at least once per second while running), so a crash of the server loses at most
the last second; a run left ``running`` by a crash is marked ``interrupted`` at startup.
Each chunk is a little-endian float64 array of rows ``k, t_device_us, y, u, r, flags``.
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
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, sessionmaker

COLUMNS = ("k", "t_device_us", "y", "u", "r", "flags")


class HwBase(DeclarativeBase):
    """Declarative base of the hardware tables (separate metadata, same engine)."""


def _now() -> datetime:
    return datetime.now(UTC)


class HardwareRun(HwBase):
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


class HardwareChunk(HwBase):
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
        HwBase.metadata.create_all(engine)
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
            s.add(HardwareRun(id=run_id, device=device, port=port, firmware=firmware,
                              virtual=virtual, scenario=scenario, dt=dt, meta=meta,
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
            run.status, run.end_reason, run.message = status, reason, message
            run.faults = faults
            run.ended_at = _now()
            if extra:
                run.meta = {**run.meta, **extra}

    def _row(self, r: HardwareRun) -> dict[str, Any]:
        return {"run": r.id, "device": r.device, "port": r.port, "firmware": r.firmware,
                "virtual": r.virtual, "scenario": r.scenario, "dt": r.dt, "status": r.status,
                "end_reason": r.end_reason, "message": r.message, "n_samples": r.n_samples,
                "faults": r.faults, "created_at": r.created_at.isoformat(),
                "ended_at": r.ended_at.isoformat() if r.ended_at else None, **r.meta}

    def list_runs(self, limit: int = 200) -> list[dict[str, Any]]:
        with self._session() as s:
            rows = s.scalars(select(HardwareRun).order_by(HardwareRun.created_at.desc())
                             .limit(limit))
            return [self._row(r) for r in rows]

    def get_run(self, run_id: str) -> dict[str, Any] | None:
        with self._session() as s:
            r = s.get(HardwareRun, run_id)
            return None if r is None else self._row(r)

    def samples(self, run_id: str) -> np.ndarray:
        """All samples of a run in order, shape (n, 6)."""
        with self._session() as s:
            chunks = list(s.scalars(select(HardwareChunk).where(HardwareChunk.run_id == run_id)
                                    .order_by(HardwareChunk.idx)))
        if not chunks:
            return np.zeros((0, len(COLUMNS)))
        return np.concatenate([np.frombuffer(c.data, "<f8").reshape(c.n, len(COLUMNS))
                               for c in chunks])
