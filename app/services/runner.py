"""Process pools that run simulations off the event loop, with a time limit.

A :class:`SimulationPool` owns one ``ProcessPoolExecutor`` (``spawn`` start method, so
no threads or event loop are forked). Its workers compile the scenarios at startup (pool
initializer) in the background. A call that exceeds the time limit answers
:class:`~app.services.errors.SimulationTimeoutError` and the pool is replaced, terminating
its processes, so a hung worker never keeps a slot; calls that were in flight on the old
pool are retried once on the new one.
"""

from __future__ import annotations

import asyncio
import logging
import multiprocessing
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import orjson

from sims import ParamError

from . import worker
from .errors import ScenarioNotFoundError, SimulationTimeoutError, WorkerUnavailableError

log = logging.getLogger(__name__)


class SimulationPool:
    """A replaceable process pool with a per-call time limit.

    Parameters
    ----------
    workers : int
        Number of processes.
    timeout : float
        Default time limit of one call in seconds.
    warm : tuple of str or None
        Scenarios each worker compiles when it starts (None: all, ``()``: none).
    name : str
        For logs.
    warm_timeout : float
        How long a call waits for the warm-up before its own time limit starts.

    Notes
    -----
    Calls made while the workers are still compiling wait for the warm-up first; the
    time limit only counts from then on, so a cold start never answers 504. A
    replacement pool (after a timeout or crash) does not warm up again: its workers
    compile each scenario on first use instead, so it is usable at once.
    """

    def __init__(self, workers: int, timeout: float, warm: tuple[str, ...] | None = None,
                 name: str = "pool", warm_timeout: float = 300.0, nice: int = 0):
        self.workers = max(1, int(workers))
        self.nice = int(nice)
        self.timeout = float(timeout)
        self.warm_scenarios = warm
        self.name = name
        self.warm_timeout = float(warm_timeout)
        self._lock = threading.Lock()
        self._pool: ProcessPoolExecutor | None = None
        self._warm_futures: list[Future[int]] = []
        self.replacements = 0

    # -- lifecycle -------------------------------------------------------------------
    def start(self) -> None:
        """Create the pool and start its workers warming up; returns immediately."""
        with self._lock:
            if self._pool is None:
                self._pool = self._new_pool(self.warm_scenarios)

    def _new_pool(self, warm: tuple[str, ...] | None) -> ProcessPoolExecutor:
        pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=worker.init_worker,
            initargs=(warm, self.nice),
        )
        # one ping per worker makes the executor spawn every process now; each runs
        # the warming initializer before it answers
        self._warm_futures = [pool.submit(worker.ping) for _ in range(self.workers)]
        return pool

    @property
    def warm(self) -> bool:
        """Whether every worker of the current pool has finished warming up."""
        return bool(self._warm_futures) and all(f.done() for f in self._warm_futures)

    async def wait_warm(self, timeout: float | None = None) -> bool:
        """Wait until the workers are warm (True) or ``timeout`` passes (False)."""
        futures = [asyncio.wrap_future(f) for f in self._warm_futures if not f.done()]
        if not futures:
            return True
        # asyncio.wait (unlike wait_for) never cancels the pings on timeout
        for f in futures:  # a ping of a killed pool fails; that is expected, not an error
            f.add_done_callback(_consume)
        _, pending = await asyncio.wait(futures, timeout=timeout)
        return not pending

    def replace(self, broken: ProcessPoolExecutor | None) -> None:
        """Replace the pool ``broken`` (if still current) by a fresh one, killing its workers."""
        with self._lock:
            if broken is None or self._pool is not broken:
                return
            self._pool = self._new_pool(())
            self.replacements += 1
        log.warning("%s: replacing the worker pool (hung or crashed worker)", self.name)
        _kill(broken)

    def shutdown(self) -> None:
        """Stop the pool without waiting for running simulations."""
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            _kill(pool)

    # -- calls -----------------------------------------------------------------------
    async def call(self, fn: Callable[..., Any], *args: Any, timeout: float | None = None
                   ) -> Any:
        """Run ``fn(*args)`` in a worker and return its result.

        Raises
        ------
        SimulationTimeoutError
            If it takes longer than ``timeout`` (default: the pool's); the pool is
            replaced.
        WorkerUnavailableError
            If the pool broke twice in a row.
        """
        limit = self.timeout if timeout is None else timeout
        loop = asyncio.get_running_loop()
        if self._pool is not None and not self.warm:
            await self.wait_warm(self.warm_timeout)
        for attempt in range(2):
            if self._pool is None:
                self.start()
            pool = self._pool
            assert pool is not None
            try:
                fut = loop.run_in_executor(pool, fn, *args)
            except (BrokenProcessPool, RuntimeError) as exc:
                # "cannot schedule new futures after shutdown": another call replaced it
                self.replace(pool)
                if attempt == 1:
                    raise WorkerUnavailableError(f"simulation worker failed: {exc}") from exc
                continue
            try:
                return await asyncio.wait_for(fut, limit)
            except TimeoutError:
                self.replace(pool)
                raise SimulationTimeoutError(limit) from None
            except BrokenProcessPool as exc:
                self.replace(pool)
                if attempt == 1:
                    raise WorkerUnavailableError(f"simulation worker failed: {exc}") from exc
        raise WorkerUnavailableError("simulation worker failed")  # pragma: no cover

    async def run_json(self, scenario_id: str, params: dict[str, Any] | None = None,
                       plant: dict[str, Any] | None = None, duration: float | None = None,
                       max_points: int | None = 2000, with_reference: bool = False,
                       experiment: bool = False) -> bytes:
        """Run one scenario in a worker; the api.md run response as JSON bytes.

        The worker encodes it (:mod:`sims.encoding`), so the event loop only forwards
        bytes. ``experiment``: the scenario's experiment (:func:`sims.run`'s).

        Raises
        ------
        ParamError
            Invalid input (rebuilt from the worker's structured error).
        ScenarioNotFoundError
            Unknown scenario id.
        SimulationTimeoutError, WorkerUnavailableError
            See :meth:`call`.
        """
        body, _ = await self.run_encoded(scenario_id, params, plant, duration, max_points,
                                         with_reference, experiment=experiment)
        return body

    async def run_encoded(self, scenario_id: str, params: dict[str, Any] | None,
                          plant: dict[str, Any] | None, duration: float | None,
                          max_points: int | None, with_reference: bool, deflate: bool = False,
                          experiment: bool = False) -> tuple[bytes, bool]:
        """:meth:`run_json`, deflated in the worker where that pays (``WS /ws/tune``).

        Returns
        -------
        body : bytes
            The run response as JSON, or its zlib stream.
        deflated : bool
            Which of the two (:func:`app.services.worker.deflated`).

        Raises
        ------
        ParamError, ScenarioNotFoundError, SimulationTimeoutError, WorkerUnavailableError
            As :meth:`run_json`.
        """
        out = await self.call(worker.run_scenario, scenario_id, params, plant, duration,
                              max_points, with_reference, deflate, experiment)
        if out["ok"]:
            return out["json"], out["deflated"]
        if "not_found" in out:
            raise ScenarioNotFoundError(out["not_found"])
        raise ParamError(out["errors"])

    async def run(self, scenario_id: str, params: dict[str, Any] | None = None,
                  plant: dict[str, Any] | None = None, duration: float | None = None,
                  max_points: int | None = 2000, with_reference: bool = False,
                  experiment: bool = False) -> dict[str, Any]:
        """:meth:`run_json`, decoded (for the app's own use of a run, e.g. an overlay)."""
        return orjson.loads(await self.run_json(scenario_id, params, plant, duration,
                                                max_points, with_reference, experiment))


def _consume(fut: asyncio.Future[Any]) -> None:
    if not fut.cancelled():
        fut.exception()


def _kill(pool: ProcessPoolExecutor) -> None:
    processes = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=2)
        if proc.is_alive():  # pragma: no cover - terminate ignored
            proc.kill()
