"""Batch jobs: parameter sweeps (grid or seeded random samples) run in their own pool.

A job is validated completely before it is accepted, stored with its normalized request
(``spec``), and executed by a background task that is not tied to any request: it goes
on when the client disconnects, writes its progress and results to the store chunk by
chunk, and resumes the missing runs if the server restarts mid-job (the run points are
a deterministic function of the spec: the cartesian product, or numpy's generator with
the stored seed).
"""

from __future__ import annotations

import asyncio
import csv
import io
import itertools
import logging
import math
import secrets
import uuid
from typing import Any

import numpy as np

from sims import ParamError
from sims.params import validate
from sims.scenarios.base import Scenario

from ..schemas import BatchRequest
from . import worker
from .errors import SimulationTimeoutError, WorkerUnavailableError
from .runner import SimulationPool
from .store import Store
from .validation import check_run, error_entry, scenario_or_404

log = logging.getLogger(__name__)

MAX_CHUNK = 50


class BatchService:
    """Accepts, runs and reports batch jobs.

    Parameters
    ----------
    pool : SimulationPool
        The batch pool (separate from the interactive one).
    store : Store
        Where jobs and results persist.
    max_runs : int
        Most runs a job may request.
    chunk_timeout : float
        Time limit of one chunk of runs in a worker.
    """

    def __init__(self, pool: SimulationPool, store: Store, max_runs: int = 5000,
                 chunk_timeout: float = 120.0):
        self.pool = pool
        self.store = store
        self.max_runs = max_runs
        self.chunk_timeout = chunk_timeout
        self._tasks: set[asyncio.Task[None]] = set()
        self._one_job_at_a_time = asyncio.Semaphore(1)
        self._metric_names: dict[str, list[str]] = {}

    # -- accepting -------------------------------------------------------------------
    async def submit(self, req: BatchRequest) -> dict[str, Any]:
        """Validate ``req``, store the job and start it; ``{"job", "total", "status"}``.

        Raises
        ------
        ScenarioNotFoundError
            Unknown scenario.
        ParamError
            Any invalid field (422), including too many runs.
        """
        scenario = scenario_or_404(req.scenario)
        spec = self.plan(req, scenario)
        if req.metrics is not None:
            await self._check_metrics(scenario, req.metrics)
        job_id = uuid.uuid4().hex
        total = len(points(spec))
        await asyncio.to_thread(self.store.create_job, job_id, scenario.id, spec, total)
        self._start(job_id, spec)
        return {"job": job_id, "total": total, "status": "queued"}

    def plan(self, req: BatchRequest, scenario: Scenario) -> dict[str, Any]:
        """Validate a request against the scenario and return its normalized spec."""
        errors: list[dict[str, Any]] = []
        try:
            check_run(scenario, req.params, req.plant, req.duration)
        except ParamError as exc:
            errors.extend(exc.errors)
        spec: dict[str, Any] = {"scenario": scenario.id, "params": req.params or {},
                                "plant": req.plant or {}, "duration": req.duration,
                                "metrics": req.metrics}
        if (req.grid is None) == (req.samples is None):
            errors.append(error_entry(["grid"], None,
                                      "give exactly one of 'grid' or 'samples'"))
            raise ParamError(errors)
        if req.grid is not None:
            grid, total = self._plan_grid(scenario, req.grid, errors)
            spec.update(mode="grid", grid=grid, param_names=list(grid))
        else:
            assert req.samples is not None
            samples = self._plan_samples(scenario, req, errors)
            total = req.n or 0
            spec.update(mode="samples", samples=samples, n=req.n,
                        seed=req.seed if req.seed is not None else secrets.randbits(32),
                        param_names=list(samples))
        if total > self.max_runs:
            errors.append(error_entry(["grid" if req.grid is not None else "n"], total,
                                      f"{total} runs requested; at most {self.max_runs} "
                                      f"are allowed per job", {"max": self.max_runs}))
        if errors:
            raise ParamError(errors)
        return spec

    def _plan_grid(self, scenario: Scenario, grid: dict[str, list[Any]],
                   errors: list[dict[str, Any]]) -> tuple[dict[str, list[Any]], int]:
        out: dict[str, list[Any]] = {}
        if not grid:
            errors.append(error_entry(["grid"], grid, "must name at least one parameter"))
        for key, values in grid.items():
            if not values:
                errors.append(error_entry(["grid", key], values, "must list at least one value"))
                continue
            coerced = []
            for i, raw in enumerate(values):
                try:
                    coerced.append(validate(scenario.params, {key: raw}, "grid")[key])
                except ParamError as exc:
                    for e in exc.errors:
                        errors.append({**e, "loc": [*e["loc"], i]})
                    if any("is not a parameter" in e["msg"] for e in exc.errors):
                        break
            out[key] = coerced
        total = math.prod(len(v) for v in grid.values()) if grid else 0
        return out, total

    def _plan_samples(self, scenario: Scenario, req: BatchRequest,
                      errors: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
        specs = {p.name: p for p in scenario.params}
        out: dict[str, dict[str, Any]] = {}
        assert req.samples is not None
        if not req.samples:
            errors.append(error_entry(["samples"], {}, "must name at least one parameter"))
        if req.n is None:
            errors.append(error_entry(["n"], None, "is required with 'samples'", {"min": 1}))
        elif req.n < 1:
            errors.append(error_entry(["n"], req.n, "must be at least 1", {"min": 1}))
        for key, rng in req.samples.items():
            spec = specs.get(key)
            if spec is None:
                errors.append(error_entry(["samples", key], rng.model_dump(),
                                          f"is not a parameter of this scenario; known: "
                                          f"{sorted(specs)}", {"known": sorted(specs)}))
                continue
            if spec.kind not in ("float", "int"):
                errors.append(error_entry(["samples", key], rng.model_dump(),
                                          f"is a {spec.kind} parameter and cannot be sampled "
                                          f"uniformly; use 'grid'", spec.allowed()))
                continue
            bounds = {}
            for bound in ("min", "max"):
                raw = getattr(rng, bound)
                try:
                    bounds[bound] = spec.coerce(raw, f"samples.{key}")
                except ParamError as exc:
                    errors.extend({**e, "loc": [*e["loc"], bound]} for e in exc.errors)
            if len(bounds) == 2 and bounds["min"] > bounds["max"]:
                errors.append(error_entry(["samples", key], rng.model_dump(),
                                          "min must not exceed max", spec.allowed()))
            out[key] = {**bounds, "kind": spec.kind}
        return out

    async def _check_metrics(self, scenario: Scenario, metrics: list[str]) -> None:
        names = self._metric_names.get(scenario.id)
        if names is None:
            try:
                names = await self.pool.call(worker.metric_names, scenario.id)
            except (SimulationTimeoutError, WorkerUnavailableError):
                return  # cannot check now; unknown metrics come back as null
            self._metric_names[scenario.id] = names
        unknown = [m for m in metrics if m not in names]
        if unknown:
            raise ParamError([error_entry(["metrics", m], m, f"is not a metric of "
                                          f"{scenario.id}; known: {names}", {"known": names})
                              for m in unknown])

    # -- running ---------------------------------------------------------------------
    def _start(self, job_id: str, spec: dict[str, Any]) -> None:
        task = asyncio.create_task(self._execute(job_id, spec), name=f"batch-{job_id}")
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    async def resume_unfinished(self) -> int:
        """Restart jobs a previous server process left unfinished; returns how many."""
        jobs = await asyncio.to_thread(self.store.unfinished_jobs)
        for job in jobs:
            await asyncio.to_thread(self.store.set_status, job["job"], "queued")
            self._start(job["job"], job["spec"])
        return len(jobs)

    async def _execute(self, job_id: str, spec: dict[str, Any]) -> None:
        try:
            async with self._one_job_at_a_time:
                await asyncio.to_thread(self.store.set_status, job_id, "running")
                pts = points(spec)
                have = await asyncio.to_thread(self.store.done_indices, job_id)
                todo = [i for i in range(len(pts)) if i not in have]
                size = max(1, min(MAX_CHUNK, len(todo) // (self.pool.workers * 4) or 1))
                chunks = [todo[k:k + size] for k in range(0, len(todo), size)]
                in_flight = asyncio.Semaphore(self.pool.workers * 2)

                async def one(chunk: list[int]) -> None:
                    async with in_flight:
                        res = await self.pool.call(
                            worker.run_batch_chunk, spec["scenario"], [pts[i] for i in chunk],
                            spec["params"], spec["plant"], spec["duration"], spec["metrics"],
                            timeout=self.chunk_timeout)
                    rows = [(i, pts[i], r["metrics"], r.get("error"))
                            for i, r in zip(chunk, res, strict=True)]
                    await asyncio.to_thread(self.store.add_results, job_id, rows)

                await asyncio.gather(*(one(c) for c in chunks))
                await asyncio.to_thread(self.store.set_status, job_id, "done")
        except asyncio.CancelledError:
            raise  # server shutdown: left "running", resumed at the next start
        except Exception as exc:  # noqa: BLE001 - a job failure is reported, not raised
            log.exception("batch job %s failed", job_id)
            await asyncio.to_thread(self.store.set_status, job_id, "failed",
                                    f"{type(exc).__name__}: {exc}")

    async def stop(self) -> None:
        """Cancel running job tasks (their state stays resumable)."""
        tasks = list(self._tasks)
        for t in tasks:
            t.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)

    async def wait(self, job_id: str | None = None) -> None:
        """Wait for all (or one) job tasks of this process to finish (tests, scripts)."""
        tasks = [t for t in self._tasks if job_id is None or t.get_name() == f"batch-{job_id}"]
        await asyncio.gather(*tasks, return_exceptions=True)

    # -- reporting -------------------------------------------------------------------
    async def status(self, job_id: str, offset: int = 0, limit: int | None = None
                     ) -> dict[str, Any] | None:
        """The job's status, progress and results, or None if unknown."""
        job = await asyncio.to_thread(self.store.get_job, job_id)
        if job is None:
            return None
        job["results"] = await asyncio.to_thread(self.store.results, job_id, offset, limit)
        spec = job["spec"]
        if spec.get("mode") == "samples":
            job["seed"] = spec.get("seed")
        return job

    async def csv(self, job_id: str) -> str | None:
        """The job's results as CSV text (a column per parameter and per metric)."""
        job = await self.status(job_id)
        if job is None:
            return None
        return results_csv(job["spec"], job["results"])


def points(spec: dict[str, Any]) -> list[dict[str, Any]]:
    """The swept parameter values of every run of a job, in run order."""
    if spec["mode"] == "grid":
        keys = list(spec["grid"])
        return [dict(zip(keys, combo, strict=True))
                for combo in itertools.product(*(spec["grid"][k] for k in keys))]
    rng = np.random.default_rng(int(spec["seed"]))
    n = int(spec["n"])
    columns: dict[str, list[Any]] = {}
    for key, r in spec["samples"].items():
        if r["kind"] == "int":
            columns[key] = [int(v) for v in rng.integers(int(r["min"]), int(r["max"]), n,
                                                         endpoint=True)]
        else:
            columns[key] = [float(v) for v in rng.uniform(r["min"], r["max"], n)]
    return [{k: columns[k][i] for k in columns} for i in range(n)]


def results_csv(spec: dict[str, Any], results: list[dict[str, Any]]) -> str:
    """CSV of batch results: parameter columns, then metric columns (then ``error``)."""
    params = list(spec.get("param_names") or [])
    metrics: list[str] = list(spec.get("metrics") or [])
    for row in results:
        for k in row["metrics"]:
            if k not in metrics:
                metrics.append(k)
    if "stable" in metrics:  # always present; keep it right after the requested ones
        metrics.remove("stable")
        metrics.append("stable")
    has_error = any("error" in r for r in results)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*params, *metrics, *(["error"] if has_error else [])])
    for r in results:
        cells = [r["params"].get(p) for p in params] + [r["metrics"].get(m) for m in metrics]
        if has_error:
            cells.append(r.get("error"))
        w.writerow(["" if c is None else c for c in cells])
    return buf.getvalue()
