"""Where the chunks of batch sweeps run: a local process pool, or a Dask cluster.

Both engines run the same function, :func:`app.services.worker.run_batch_chunk`, on a
list of parameter points and return its rows; the batch service
(:mod:`app.services.batch`) decides what to run, in which order, and stores the results.

* :class:`LocalEngine` — the app's own batch pool (:class:`~app.services.runner.SimulationPool`,
  lower priority than live tuning).
* :class:`DaskEngine` — a ``distributed`` scheduler (``--dask-scheduler tcp://host:port``).
  A chunk is one Dask task. The scheduler moves the tasks of a worker that dies to the
  others, so a job finishes as long as one worker is left; a worker needs only
  ``pip install control-lab`` (it imports :mod:`app.services.worker` and :mod:`sims`).
"""

from __future__ import annotations

import asyncio
import logging
from typing import Any, Protocol

from . import worker
from .errors import SimulationTimeoutError, WorkerUnavailableError
from .runner import SimulationPool

log = logging.getLogger(__name__)

Rows = list[dict[str, Any]]


class BatchEngine(Protocol):
    """What the batch service needs from an engine."""

    name: str

    async def capacity(self) -> int:
        """How many chunks may run at once (the engine's processes or threads)."""
        ...

    async def run_chunk(self, scenario_id: str, points: list[dict[str, Any]],
                        fixed: dict[str, Any] | None, plant: dict[str, Any] | None,
                        duration: float | None, metrics: list[str] | None,
                        timeout: float) -> Rows:
        """:func:`~app.services.worker.run_batch_chunk` somewhere, within ``timeout``."""
        ...

    async def close(self) -> None:
        """Release the engine (running chunks are abandoned; their job stays resumable)."""
        ...


class LocalEngine:
    """Chunks on a local :class:`~app.services.runner.SimulationPool`.

    Parameters
    ----------
    pool : SimulationPool
        The batch pool (separate from the interactive one).
    """

    name = "local"

    def __init__(self, pool: SimulationPool):
        self.pool = pool

    async def capacity(self) -> int:
        return self.pool.workers

    async def run_chunk(self, scenario_id: str, points: list[dict[str, Any]],
                        fixed: dict[str, Any] | None, plant: dict[str, Any] | None,
                        duration: float | None, metrics: list[str] | None,
                        timeout: float) -> Rows:
        rows: Rows = await self.pool.call(worker.run_batch_chunk, scenario_id, points, fixed,
                                          plant, duration, metrics, timeout=timeout)
        return rows

    async def close(self) -> None:
        self.pool.shutdown()


class DaskEngine:
    """Chunks as tasks of a Dask ``distributed`` cluster.

    Parameters
    ----------
    address : str
        The scheduler, e.g. ``tcp://10.0.0.5:8786``.
    connect_timeout : float
        How long :meth:`start` waits for the scheduler [s].

    Notes
    -----
    Tasks are submitted with ``pure=False`` (each chunk is its own task, never merged with
    an identical one of another job) and ``retries=1`` (a chunk that raised is tried once
    more; a chunk whose worker died is moved by the scheduler, which does not count as a
    retry). Chunk results travel back through the scheduler to this process, which writes
    them to the store as the local engine does.
    """

    name = "dask"

    def __init__(self, address: str, connect_timeout: float = 30.0):
        self.address = address
        self.connect_timeout = connect_timeout
        self.client: Any = None

    async def start(self) -> None:
        """Connect to the scheduler.

        Raises
        ------
        WorkerUnavailableError
            If it cannot be reached within ``connect_timeout``.
        """
        from distributed import Client

        try:
            self.client = await Client(self.address, asynchronous=True,
                                       timeout=self.connect_timeout)
        except (OSError, TimeoutError) as exc:
            raise WorkerUnavailableError(
                f"cannot reach the Dask scheduler at {self.address}: {exc}") from exc
        log.info("batch sweeps run on the Dask scheduler at %s", self.address)

    async def capacity(self) -> int:
        if self.client is None:
            return 1
        threads = await self.client.nthreads()  # of the workers connected now
        return max(1, sum(threads.values()))

    async def run_chunk(self, scenario_id: str, points: list[dict[str, Any]],
                        fixed: dict[str, Any] | None, plant: dict[str, Any] | None,
                        duration: float | None, metrics: list[str] | None,
                        timeout: float) -> Rows:
        if self.client is None:
            raise WorkerUnavailableError("the Dask client is not connected")
        future = self.client.submit(worker.run_batch_chunk, scenario_id, points, fixed, plant,
                                    duration, metrics, pure=False, retries=1)
        try:
            rows: Rows = await asyncio.wait_for(future, timeout)
        except TimeoutError:
            raise SimulationTimeoutError(timeout) from None
        finally:
            if not future.done():  # timed out, or the job was cancelled
                await future.cancel()
        return rows

    async def close(self) -> None:
        if self.client is not None:
            client, self.client = self.client, None
            await client.close()
