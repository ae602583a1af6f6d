"""Batch jobs: parameter sweeps (grid or seeded random samples) on a batch engine.

A job is validated completely before it is accepted, stored with its normalized request
(``spec``), and executed by a background task that is not tied to any request: it goes
on when the client disconnects, writes its progress and results to the store chunk by
chunk, and resumes the missing runs if the server restarts mid-job (the run points are
a deterministic function of the spec: the cartesian product, or numpy's generator with
the stored seed — :mod:`sims.sampling`, the one implementation a study in process uses
too).

:func:`plan_batch` validates a request completely and reports every mistake of it in one
:class:`~sims.ParamError` (parameters, plant, duration, grid or samples, ``n``, the run
cap and the metric names; an unknown name with the known ones and the closest of them).

The chunks run on an engine (:mod:`app.services.batch_engines`: the local batch pool, or
a Dask cluster). Several jobs run at once and take turns: each job asks for one chunk
slot at a time and slots are handed out in the order asked (:class:`TurnSlots`), so a
sweep submitted behind a long one starts at once and gets an equal share.
``DELETE /api/batch/{job}`` cancels a job: its chunks in flight are abandoned, its stored
results stay, and it is never resumed.
"""

from __future__ import annotations

import asyncio
import csv
import io
import logging
import math
import secrets
import uuid
from collections import deque
from typing import Any

from sims import ParamError, get_scenario, sampling
from sims.labels import METRIC_RENAMES, RUN_KEYS, batch_metric_name, run_metric_key
from sims.params import unknown_name
from sims.scenarios.base import Scenario

from ..schemas import BatchRequest, GridSpace
from . import worker
from .batch_engines import BatchEngine, LocalEngine
from .errors import SimulationTimeoutError, WorkerUnavailableError
from .runner import SimulationPool
from .store import Store
from .validation import check_run, error_entry, scenario_or_404

log = logging.getLogger(__name__)

MAX_CHUNK = 50
FINISHED = ("done", "failed", "cancelled")
#: the format of a job's spec: 2 (this one) names its metrics the batch way
#: (``max_abs_input``, :data:`sims.labels.METRIC_RENAMES`) and its rows carry notes and
#: design values; a spec without ``version`` (stored before) keeps the run keys
#: (``max_abs_u``) when it resumes, so all its rows read alike
SPEC_VERSION = 2


class TurnSlots:
    """At most ``size`` holders at once; waiting owners are served in turn.

    Each job holds at most one place in the queue (it asks for the next slot only once it
    has the previous one), and a freed slot goes to the owner (user) whose turn it is:
    owners take turns chunk by chunk, and the jobs of one owner take turns among
    themselves, so a user with two jobs gets no more than a user with one.
    """

    def __init__(self, size: int):
        self.size = max(1, int(size))
        self.free = self.size
        # owner -> their waiting futures (in the order asked); dict order = turn order
        self._waiting: dict[str, deque[asyncio.Future[None]]] = {}

    def _next_waiter(self) -> asyncio.Future[None] | None:
        """The first live waiter of the owner whose turn it is (that owner moves to the
        back of the turn order if they still wait)."""
        while self._waiting:
            owner = next(iter(self._waiting))
            queue = self._waiting.pop(owner)
            while queue:
                fut = queue.popleft()
                if not fut.done():
                    if queue:
                        self._waiting[owner] = queue  # back of the line
                    return fut
        return None

    async def acquire(self, owner: str = "") -> None:
        if self.free > 0 and not self._waiting:
            self.free -= 1
            return
        fut: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        self._waiting.setdefault(owner, deque()).append(fut)
        try:
            await fut
        except asyncio.CancelledError:
            if fut.done() and not fut.cancelled():
                self.release()  # handed a slot just as it was cancelled: pass it on
            else:
                queue = self._waiting.get(owner)
                if queue is not None and fut in queue:
                    queue.remove(fut)
                    if not queue:
                        del self._waiting[owner]
            raise

    def release(self) -> None:
        if self.free >= 0:  # (below zero after a shrink: this slot is not handed on)
            fut = self._next_waiter()
            if fut is not None:
                fut.set_result(None)
                return
        self.free += 1

    def resize(self, size: int) -> None:
        """Allow ``size`` holders from now on (an engine that gained or lost workers)."""
        size = max(1, int(size))
        self.free += size - self.size
        self.size = size
        while self.free > 0:
            fut = self._next_waiter()
            if fut is None:
                break
            self.free -= 1
            fut.set_result(None)


class QuotaError(Exception):
    """A job refused by its owner's quota (429)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class BatchService:
    """Accepts, runs, cancels and reports batch jobs.

    Parameters
    ----------
    engine : BatchEngine or SimulationPool
        Where the chunks run (:mod:`app.services.batch_engines`); a pool is wrapped in a
        :class:`~app.services.batch_engines.LocalEngine`.
    store : Store
        Where jobs and results persist.
    max_runs : int
        Most runs a job may request.
    chunk_timeout : float
        Time limit of one chunk of runs in a worker.
    probe : SimulationPool, optional
        Where a scenario's metric names are found out (one short run); default the
        engine's pool.
    owner_jobs, owner_runs : int
        Per owner (user): most unfinished jobs, and most runs of unfinished jobs in all.
    """

    def __init__(self, engine: BatchEngine | SimulationPool, store: Store,
                 max_runs: int = 5000, chunk_timeout: float = 120.0,
                 probe: SimulationPool | None = None, owner_jobs: int = 2,
                 owner_runs: int = 10_000):
        self.engine: BatchEngine = (LocalEngine(engine) if isinstance(engine, SimulationPool)
                                    else engine)
        self.probe = probe or getattr(self.engine, "pool", None)
        self.store = store
        self.max_runs = max_runs
        self.chunk_timeout = chunk_timeout
        self._tasks: dict[str, asyncio.Task[None]] = {}
        self._slots: TurnSlots | None = None
        self._metric_names: dict[str, list[str]] = {}
        self.owner_jobs = owner_jobs
        self.owner_runs = owner_runs
        self._accepting = asyncio.Lock()  # quota check and insert as one step

    # -- accepting -------------------------------------------------------------------
    async def submit(self, req: BatchRequest, owner: str = "") -> dict[str, Any]:
        """Validate ``req``, store the job and start it; ``{"job", "total", "status"}``.

        Parameters
        ----------
        req : BatchRequest
        owner : str
            Whose job it is (``user:<id>``, ``anon:<address>``): quotas and turns are
            per owner.

        Raises
        ------
        ScenarioNotFoundError
            Unknown scenario.
        ParamError
            Any invalid field (422), including too many runs.
        QuotaError
            The owner has :attr:`owner_jobs` unfinished jobs, or this one would take their
            unfinished runs beyond :attr:`owner_runs` (429).
        """
        scenario = scenario_or_404(req.scenario)
        names = await self._metric_names_of(scenario) if req.metrics is not None else None
        spec = plan_batch(req, scenario, self.max_runs, names)
        job_id = uuid.uuid4().hex
        total = len(points(spec))
        spec["owner"] = owner
        async with self._accepting:
            jobs, runs = await asyncio.to_thread(self.store.unfinished_of, owner)
            if jobs >= self.owner_jobs:
                raise QuotaError(f"you have {jobs} unfinished batch jobs (at most "
                                 f"{self.owner_jobs}); wait for one to finish or cancel it "
                                 "(DELETE /api/batch/{job})")
            if runs + total > self.owner_runs:
                raise QuotaError(f"{runs} runs of your unfinished jobs + {total} of this one "
                                 f"exceed your {self.owner_runs}; wait for a job to finish "
                                 "or cancel it")
            await asyncio.to_thread(self.store.create_job, job_id, scenario.id, spec, total,
                                    owner)
        self._start(job_id, spec)
        return {"job": job_id, "total": total, "status": "queued"}

    def plan(self, req: BatchRequest, scenario: Scenario,
             metric_names: list[str] | None = None) -> dict[str, Any]:
        """Validate a request against the scenario and return its normalized spec
        (:func:`plan_batch` with this service's run cap)."""
        return plan_batch(req, scenario, self.max_runs, metric_names)

    async def _metric_names_of(self, scenario: Scenario) -> list[str] | None:
        """The metrics a run of ``scenario`` reports (run keys; one short run on the probe
        pool, cached), or None when they cannot be found out now (no local pool, or it is
        busy): unknown metrics then come back as null."""
        names = self._metric_names.get(scenario.id)
        if names is None:
            if self.probe is None:
                return None
            try:
                names = await self.probe.call(worker.metric_names, scenario.id)
            except (SimulationTimeoutError, WorkerUnavailableError):
                return None
            self._metric_names[scenario.id] = names
        return names

    # -- running ---------------------------------------------------------------------
    def _start(self, job_id: str, spec: dict[str, Any]) -> None:
        task = asyncio.create_task(self._execute(job_id, spec), name=f"batch-{job_id}")
        self._tasks[job_id] = task
        task.add_done_callback(lambda t: self._tasks.pop(job_id, None))

    async def slots(self) -> TurnSlots:
        """The chunk slots shared by all jobs: twice the engine's capacity (one chunk
        computing and the next one travelling per process), as large as it is now."""
        size = 2 * await self.engine.capacity()
        if self._slots is None:
            self._slots = TurnSlots(size)
        elif self._slots.size != size:
            self._slots.resize(size)
        return self._slots

    async def resume_unfinished(self) -> int:
        """Restart jobs a previous server process left unfinished; returns how many."""
        jobs = await asyncio.to_thread(self.store.unfinished_jobs)
        for job in jobs:
            await asyncio.to_thread(self.store.set_status, job["job"], "queued")
            self._start(job["job"], job["spec"])
        return len(jobs)

    async def _execute(self, job_id: str, spec: dict[str, Any]) -> None:
        running: set[asyncio.Task[None]] = set()
        try:
            pts = points(spec)
            # a job stored before SPEC_VERSION 2 that asked for every metric: its new rows
            # keep the run keys its old ones have
            legacy = spec.get("version", 1) < SPEC_VERSION and spec.get("metrics") is None
            have = await asyncio.to_thread(self.store.done_indices, job_id)
            todo = [i for i in range(len(pts)) if i not in have]
            capacity = await self.engine.capacity()
            size = max(1, min(MAX_CHUNK, len(todo) // (capacity * 4) or 1))
            chunks = [todo[k:k + size] for k in range(0, len(todo), size)]
            failures: list[BaseException] = []
            started = False

            async def one(chunk: list[int]) -> None:
                try:
                    res = await self.engine.run_chunk(
                        spec["scenario"], [pts[i] for i in chunk], spec["params"],
                        spec["plant"], spec["duration"], spec["metrics"], self.chunk_timeout)
                    if legacy:
                        res = [_run_key_row(r) for r in res]
                    rows = [(i, pts[i], r["metrics"], r.get("error"), _notes_of(r),
                             r.get("design") or None)
                            for i, r in zip(chunk, res, strict=True)]
                    # a cancel while the rows are written in a thread waits for them: the
                    # count the cancel reports is then the job's final one
                    write = asyncio.ensure_future(
                        asyncio.to_thread(self.store.add_results, job_id, rows))
                    try:
                        await asyncio.shield(write)
                    except asyncio.CancelledError:
                        await asyncio.gather(write, return_exceptions=True)
                        raise
                except asyncio.CancelledError:
                    raise
                except Exception as exc:  # noqa: BLE001 - collected, the job then fails
                    failures.append(exc)

            slots = await self.slots()
            for chunk in chunks:
                # one place in the queue at a time: owners, then their jobs, take turns
                await slots.acquire(str(spec.get("owner", "")))
                if failures:
                    slots.release()
                    break
                if not started:
                    await asyncio.to_thread(self.store.set_status, job_id, "running")
                    started = True
                task = asyncio.create_task(one(chunk))
                running.add(task)
                task.add_done_callback(running.discard)
                # (a callback, not a finally: a task cancelled before it ran has none)
                task.add_done_callback(lambda _: slots.release())
            if running:
                await asyncio.gather(*running)
            if failures:
                raise failures[0]
            await asyncio.to_thread(self.store.set_status, job_id, "done")
        except asyncio.CancelledError:
            for t in running:
                t.cancel()
            await asyncio.gather(*running, return_exceptions=True)
            raise  # shutdown: left "running" (resumed at the next start); or cancelled
        except Exception as exc:  # noqa: BLE001 - a job failure is reported, not raised
            log.exception("batch job %s failed", job_id)
            await asyncio.to_thread(self.store.set_status, job_id, "failed",
                                    f"{type(exc).__name__}: {exc}")

    async def cancel(self, job_id: str) -> dict[str, Any] | None:
        """Cancel a job: no more chunks start, those in flight are abandoned, the results
        stored so far stay; it is never resumed. Its status, or None if unknown.

        A job that has finished already (``done``, ``failed``, ``cancelled``) is left as
        it is.
        """
        job = await asyncio.to_thread(self.store.get_job, job_id)
        if job is None:
            return None
        if job["status"] in FINISHED:
            return job
        # stored first: a restart between the two steps must not resume it
        await asyncio.to_thread(self.store.set_status, job_id, "cancelled")
        task = self._tasks.get(job_id)
        if task is not None:
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)
            # again: a "running" the task was writing in its thread may have landed last
            job = await asyncio.to_thread(self.store.get_job, job_id)
            if job is not None and job["status"] not in FINISHED:
                await asyncio.to_thread(self.store.set_status, job_id, "cancelled")
        return await asyncio.to_thread(self.store.get_job, job_id)

    async def stop(self) -> None:
        """Cancel running job tasks (their state stays resumable) and close the engine."""
        tasks = list(self._tasks.values())
        for t in tasks:
            t.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
        await self.engine.close()

    async def wait(self, job_id: str | None = None) -> None:
        """Wait for all (or one) job tasks of this process to finish (tests, scripts)."""
        tasks = [t for j, t in self._tasks.items() if job_id is None or j == job_id]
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
        job.update(describe_units(job["scenario"], spec.get("metrics"),
                                  legacy=spec.get("version", 1) < SPEC_VERSION))
        job["plan"] = {k: v for k, v in spec.items() if k != "owner"}
        return job

    async def jobs(self, owner: str | None, limit: int = 100) -> list[dict[str, Any]]:
        """The jobs of ``owner`` (None: everybody's), newest first, at most ``limit``."""
        return await asyncio.to_thread(self.store.list_jobs, owner, limit)

    async def csv(self, job_id: str) -> str | None:
        """The job's results as CSV text (:func:`results_csv`)."""
        job = await self.status(job_id)
        if job is None:
            return None
        return results_csv(job["spec"], job["results"])


def _too_many_keys(loc: list[Any], given: dict[str, Any], scenario: Scenario
                   ) -> dict[str, Any]:
    known = sorted(p.name for p in scenario.params)
    return error_entry(loc, f"{len(given)} keys", f"names {len(given)} parameters; this "
                       f"scenario has {len(known)}: {known}", {"known": known})


# ---------------------------------------------------------------------------- planning


def plan_batch(req: BatchRequest, scenario: Scenario, max_runs: int,
               metric_names: list[str] | None) -> dict[str, Any]:
    """Validate a batch request completely and return its normalized spec.

    Parameters
    ----------
    req : BatchRequest
    scenario : Scenario
    max_runs : int
        Most runs a job may have.
    metric_names : list of str or None
        The metrics a run of the scenario reports (its run keys,
        :func:`app.services.worker.metric_names`); the names of ``req.metrics`` are
        checked against them (their batch names, :data:`sims.labels.METRIC_RENAMES`, and
        the deprecated aliases). None: not checked (an unknown metric comes back null).

    Returns
    -------
    dict
        ``{"scenario", "params", "plant", "duration", "metrics", "mode", "grid" (values
        expanded) | "samples" (``{param: {"min", "max", "kind", "log"}}``), "n", "seed"
        (drawn when not given), "param_names", "version"}``:
        :func:`sims.sampling.points` of it are the job's runs.

    Raises
    ------
    ParamError
        Every mistake of the request at once, one entry each: fixed params, plant and
        duration; grid values and shorthands or sampling ranges (a log range needs
        min > 0); ``n``; more runs than ``max_runs``; unknown metrics. An unknown name
        (parameter, plant field, metric, shorthand) carries the known names and the closest
        one in ``allowed`` (``{"known": [...], "did_you_mean": "T_f"}``) and in its message.
    """
    errors: list[dict[str, Any]] = []
    try:
        check_run(scenario, req.params, req.plant, req.duration)
    except ParamError as exc:
        errors.extend(exc.errors)
    spec: dict[str, Any] = {"scenario": scenario.id, "params": req.params or {},
                            "plant": req.plant or {}, "duration": req.duration,
                            "metrics": req.metrics}
    if (req.grid is None) == (req.samples is None):
        errors.append(error_entry(["grid"], None, "give exactly one of 'grid' or 'samples'"))
    elif req.grid is not None:
        grid, total = _plan_grid(scenario, req.grid, max_runs, errors)
        spec.update(mode="grid", grid=grid, param_names=list(grid))
        if total > max_runs:
            errors.append(error_entry(["grid"], total, f"{total} runs requested; at most "
                                      f"{max_runs} are allowed per job", {"max": max_runs}))
    else:
        samples = _plan_samples(scenario, req, max_runs, errors)
        spec.update(mode="samples", samples=samples, n=req.n,
                    seed=req.seed if req.seed is not None else secrets.randbits(32),
                    param_names=list(samples))
    if req.metrics is not None and metric_names is not None:
        errors.extend(_metric_errors(scenario, req.metrics, metric_names))
    if errors:
        raise ParamError(errors)
    spec["version"] = SPEC_VERSION
    return spec


def _plan_grid(scenario: Scenario, grid: dict[str, Any], max_runs: int,
               errors: list[dict[str, Any]]) -> tuple[dict[str, list[Any]], int]:
    """The grid's values per parameter (shorthands expanded, coerced) and its run count."""
    out: dict[str, list[Any]] = {}
    if not grid:
        errors.append(error_entry(["grid"], grid, "must name at least one parameter"))
        return out, 0
    given = {k: v.model_dump(exclude_none=True) if isinstance(v, GridSpace) else v
             for k, v in grid.items()}
    if len(grid) > len(scenario.params):  # more keys than parameters: one error
        total = math.prod(len(v) for v in given.values() if isinstance(v, list))
        if total <= max_runs:  # (else the caller says that, before anything else)
            errors.append(_too_many_keys(["grid"], grid, scenario))
        return out, total
    expanded: dict[str, list[Any]] = {}
    shorthand: dict[str, str] = {}
    for key, raw in given.items():
        if isinstance(raw, dict):
            shorthand[key] = next((k for k in sampling.SHORTHANDS if k in raw), "")
        try:
            expanded[key] = sampling.grid_values(raw, max_n=max_runs, loc=["grid", key])
        except ParamError as exc:
            errors.extend(exc.errors)
    total = math.prod(len(v) for v in expanded.values())
    if total > max_runs:  # said before any value is looked at: a huge grid is cheap
        return out, total
    specs = {p.name: p for p in scenario.params}
    for key, values in expanded.items():
        spec = specs.get(key)
        if spec is None:
            msg, allowed = unknown_name("a parameter of this scenario", key, specs)
            errors.append(error_entry(["grid", key], given[key], msg, allowed))
            continue
        if not values:
            errors.append(error_entry(["grid", key], values, "must list at least one value"))
            continue
        coerced = []
        for i, raw in enumerate(values):
            try:
                coerced.append(spec.coerce(raw, f"grid.{key}"))
            except ParamError as exc:
                where = [shorthand[key], i] if key in shorthand else [i]
                errors.extend({**e, "loc": [*e["loc"], *where]} for e in exc.errors)
                if key in shorthand:  # one entry for a shorthand, not one per value
                    break
        out[key] = coerced
    return out, total


def _plan_samples(scenario: Scenario, req: BatchRequest, max_runs: int,
                  errors: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The sampling ranges per parameter (coerced, with ``kind`` and ``log``)."""
    specs = {p.name: p for p in scenario.params}
    out: dict[str, dict[str, Any]] = {}
    assert req.samples is not None
    if req.n is None:
        errors.append(error_entry(["n"], None, "is required with 'samples'", {"min": 1}))
    elif req.n < 1:
        errors.append(error_entry(["n"], req.n, "must be at least 1", {"min": 1}))
    elif req.n > max_runs:
        errors.append(error_entry(["n"], req.n, f"{req.n} runs requested; at most "
                                  f"{max_runs} are allowed per job", {"max": max_runs}))
    if not req.samples:
        errors.append(error_entry(["samples"], {}, "must name at least one parameter"))
    if len(req.samples) > len(scenario.params):
        errors.append(_too_many_keys(["samples"], req.samples, scenario))
        return out
    for key, rng in req.samples.items():
        spec = specs.get(key)
        if spec is None:
            msg, allowed = unknown_name("a parameter of this scenario", key, specs)
            errors.append(error_entry(["samples", key], rng.model_dump(), msg, allowed))
            continue
        if spec.kind not in ("float", "int"):
            errors.append(error_entry(["samples", key], rng.model_dump(),
                                      f"is a {spec.kind} parameter and cannot be sampled; "
                                      f"use 'grid'", spec.allowed()))
            continue
        bounds = {}
        for bound in ("min", "max"):
            raw = getattr(rng, bound)
            if rng.log and raw <= 0:
                errors.append(error_entry(
                    ["samples", key, bound], raw,
                    f"{raw!r} must be > 0 for log sampling ('log': true draws "
                    f"exp(uniform(log min, log max))); allowed: 0 < min ≤ max, within "
                    f"{spec.min} … {spec.max} {spec.unit}".rstrip(),
                    {**spec.allowed(), "exclusive_min": 0, "log": True}))
                continue
            try:
                bounds[bound] = spec.coerce(raw, f"samples.{key}")
            except ParamError as exc:
                errors.extend({**e, "loc": [*e["loc"], bound]} for e in exc.errors)
        if len(bounds) == 2 and bounds["min"] > bounds["max"]:
            errors.append(error_entry(["samples", key], rng.model_dump(),
                                      "min must not exceed max", spec.allowed()))
        out[key] = {**bounds, "kind": spec.kind, "log": rng.log}
    return out


def _metric_errors(scenario: Scenario, metrics: list[str], run_keys: list[str]
                   ) -> list[dict[str, Any]]:
    """One entry per name of ``metrics`` that no run of the scenario reports."""
    known = [batch_metric_name(k) for k in run_keys]
    accepted = set(known) | {alias for alias, name in METRIC_RENAMES.items() if name in known}
    out = []
    for m in metrics:
        if m in accepted:
            continue
        msg, allowed = unknown_name(f"a metric of {scenario.id}", m, known)
        out.append(error_entry(["metrics", m], m, msg, allowed))
    return out


def points(spec: dict[str, Any]) -> list[dict[str, Any]]:
    """The swept parameter values of every run of a job, in run order
    (:func:`sims.sampling.points`)."""
    return sampling.points(spec)


# ---------------------------------------------------------------------------- reporting


def describe_units(scenario_id: str, metrics: list[str] | None = None, legacy: bool = False
                   ) -> dict[str, dict[str, str]]:
    """``{"units": {metric: unit}, "design_units": {key: unit}}`` of a job's rows.

    Parameters
    ----------
    scenario_id : str
    metrics : list of str, optional
        The metrics the job asked for (and ``stable``); None: every metric a run of the
        scenario reports, by its batch name (``max_abs_input``).
    legacy : bool
        A job stored before :data:`SPEC_VERSION` 2: every metric by its run key.

    Returns
    -------
    dict
        The units of the scenario (``metric_info``; ``max_abs_input`` is its input
        signal's: m/s on fig5.14). ``design_units`` covers the scenario's single-number
        design keys (``design_info`` of kind ``scalar`` or ``int``); ``""``: no unit.
    """
    try:
        sc = get_scenario(scenario_id)
    except KeyError:
        return {"units": {}, "design_units": {}}
    info = sc.metric_info()
    if metrics is None:
        units = {(k if legacy else batch_metric_name(k)): v["unit"]
                 for k, v in info.items() if k != "steps"}
    else:
        units = {m: info.get(run_metric_key(m), {}).get("unit", "")
                 for m in [*metrics, "stable"]}
    design_units = {k: d["unit"] for k, d in sc.design_info().items()
                    if d["kind"] in ("scalar", "int")}
    return {"units": units, "design_units": design_units}


def _notes_of(row: dict[str, Any]) -> dict[str, Any] | None:
    """What a row stores in ``batch_results.notes`` (None: no note)."""
    if not row.get("metric_notes") and not row.get("metric_notes_i18n"):
        return None
    return {"metric_notes": row.get("metric_notes") or {},
            "metric_notes_i18n": row.get("metric_notes_i18n") or {}}


def _run_key_row(row: dict[str, Any]) -> dict[str, Any]:
    """A worker's row with its metric names back to the run keys (``max_abs_u``)."""
    def back(d: dict[str, Any] | None) -> dict[str, Any]:
        return {RUN_KEYS.get(k, k): v for k, v in (d or {}).items()}

    return {**row, "metrics": back(row.get("metrics")),
            "metric_notes": back(row.get("metric_notes")),
            "metric_notes_i18n": back(row.get("metric_notes_i18n"))}


def results_csv(spec: dict[str, Any], results: list[dict[str, Any]]) -> str:
    """CSV of batch results, one header line of plain names (units: ``GET
    /api/batch/{job}``'s ``units`` and ``design_units``).

    Columns: the swept parameters, the metrics (the requested ones in their order, then
    ``stable``), the design values as ``design.<key>`` (``design.K_P``: a design key may
    also be a parameter's name, e.g. ``T_f``), ``notes`` (``metric: note`` joined by
    ``"; "``, empty when none), then ``error`` if a run failed.
    """
    params = list(spec.get("param_names") or [])
    metrics: list[str] = list(spec.get("metrics") or [])
    design: list[str] = []
    for row in results:
        for k in row["metrics"]:
            if k not in metrics:
                metrics.append(k)
        for k in row.get("design") or {}:
            if k not in design:
                design.append(k)
    if "stable" in metrics:  # always present; keep it right after the requested ones
        metrics.remove("stable")
        metrics.append("stable")
    has_error = any(r.get("error") for r in results)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*params, *metrics, *(f"design.{k}" for k in design), "notes",
                *(["error"] if has_error else [])])
    for r in results:
        d = r.get("design") or {}
        notes = "; ".join(f"{k}: {v}" for k, v in (r.get("metric_notes") or {}).items())
        cells = ([r["params"].get(p) for p in params] + [r["metrics"].get(m) for m in metrics]
                 + [d.get(k) for k in design] + [notes])
        if has_error:
            cells.append(r.get("error"))
        w.writerow(["" if c is None else c for c in cells])
    return buf.getvalue()
