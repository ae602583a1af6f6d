"""Control Lab from Python: runs and batch studies, on a server or in this process.

TCLab-style, one interface two ways: ``Lab("http://host:8000")`` talks to a running
dashboard over its REST API (docs/api.md), ``Lab()`` runs the same code in this process
without a server (the same validation, the same seeded points, the same rows: a study
made on the server can be reproduced here bit for bit).

Examples
--------
>>> from app.client import Lab
>>> lab = Lab()                                            # doctest: +SKIP
>>> job = lab.batch("fig5.14", grid={"T_f": {"logspace": [0.1, 2.0, 10]}},
...                 metrics=["overshoot_pct", "settling_time"])  # doctest: +SKIP
>>> df = job.wait().to_df()                                # doctest: +SKIP
>>> df.plot(x="T_f", y="overshoot_pct", logx=True)         # doctest: +SKIP
"""

from __future__ import annotations

import threading
import time
import uuid
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

#: statuses after which a job changes no more
FINISHED = ("done", "failed", "cancelled")
#: rows fetched per request while a remote job is polled
PAGE = 1000


class LabError(RuntimeError):
    """A request the server (or the in-process lab) refused: ``status`` is the HTTP status
    (422 for invalid input, 404 unknown, 429 quota), ``detail`` its body's ``detail``
    (for 422 a list of ``{"loc", "field", "msg", "allowed"}``, every mistake at once)."""

    def __init__(self, status: int, detail: Any):
        self.status = status
        self.detail = detail
        if isinstance(detail, list):
            text = "; ".join(str(e.get("msg", e)) if isinstance(e, dict) else str(e)
                             for e in detail)
        else:
            text = str(detail)
        super().__init__(f"{status}: {text}")


# ------------------------------------------------------------------------ backends


class _Remote:
    """The REST API of a running dashboard (httpx, cookie session + CSRF header)."""

    def __init__(self, url: str, timeout: float):
        import httpx

        self.http = httpx.Client(base_url=url.rstrip("/"), timeout=timeout)

    def _call(self, method: str, path: str, **kw: Any) -> Any:
        r = self.http.request(method, path, **kw)
        if r.status_code >= 400:
            try:
                detail = r.json().get("detail", r.text)
            except ValueError:
                detail = r.text
            raise LabError(r.status_code, detail)
        if "csrf_token" in self.http.cookies:
            self.http.headers["X-CSRF-Token"] = self.http.cookies["csrf_token"]
        return r.json()

    def login(self, student_id: str, password: str) -> dict[str, Any]:
        return self._call("POST", "/api/auth/login",
                          json={"student_id": student_id, "password": password})

    def register(self, course_code: str, student_id: str, password: str) -> dict[str, Any]:
        return self._call("POST", "/api/auth/register", json={
            "course_code": course_code, "student_id": student_id, "password": password})

    def run(self, scenario: str, body: dict[str, Any]) -> dict[str, Any]:
        return self._call("POST", f"/api/scenarios/{scenario}/run", json=body)

    def submit(self, body: dict[str, Any]) -> dict[str, Any]:
        return self._call("POST", "/api/batch", json=body)

    def status(self, job: str, offset: int, limit: int | None) -> dict[str, Any]:
        query: dict[str, Any] = {"offset": offset}
        if limit is not None:
            query["limit"] = limit
        return self._call("GET", f"/api/batch/{job}", params=query)

    def cancel(self, job: str) -> dict[str, Any]:
        return self._call("DELETE", f"/api/batch/{job}")

    def jobs(self) -> list[dict[str, Any]]:
        return self._call("GET", "/api/batch")

    def close(self) -> None:
        self.http.close()


@dataclass
class _LocalJob:
    spec: dict[str, Any]
    points: list[dict[str, Any]]
    status: str = "queued"
    rows: list[dict[str, Any]] = field(default_factory=list)
    error: str | None = None
    cancelled: threading.Event = field(default_factory=threading.Event)
    created_at: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%S"))


class _Local:
    """The server's own batch code in this process: the validation of
    :func:`app.services.batch.plan_batch`, the points of :func:`sims.sampling.points`,
    the rows of :func:`app.services.worker.run_batch_chunk`, one job at a time in a
    background thread."""

    def __init__(self, max_runs: int):
        self.max_runs = max_runs
        self._jobs: dict[str, _LocalJob] = {}
        self._lock = threading.Lock()

    def run(self, scenario: str, body: dict[str, Any]) -> dict[str, Any]:
        import sims
        from sims import encoding

        try:
            r = sims.run(scenario, body.get("params"), body.get("plant"),
                         body.get("duration"), body.get("max_points", 2000))
        except sims.ParamError as exc:
            raise LabError(422, exc.errors) from None
        except KeyError as exc:
            raise LabError(404, str(exc)) from None
        return encoding.clean(r.to_dict())

    def submit(self, body: dict[str, Any]) -> dict[str, Any]:
        from pydantic import ValidationError

        from sims import ParamError

        from .schemas import BatchRequest
        from .services import worker
        from .services.batch import plan_batch, points
        from .services.errors import ScenarioNotFoundError
        from .services.validation import scenario_or_404

        try:
            req = BatchRequest.model_validate(body)
        except ValidationError as exc:
            raise LabError(422, exc.errors(include_url=False)) from None
        try:
            scenario = scenario_or_404(req.scenario)
            names = worker.metric_names(scenario.id) if req.metrics is not None else None
            spec = plan_batch(req, scenario, self.max_runs, names)
        except ScenarioNotFoundError as exc:
            raise LabError(404, str(exc)) from None
        except ParamError as exc:
            raise LabError(422, exc.errors) from None
        job_id = uuid.uuid4().hex
        job = _LocalJob(spec, points(spec))
        with self._lock:
            self._jobs[job_id] = job
        threading.Thread(target=self._execute, args=(job,), name=f"lab-{job_id}",
                         daemon=True).start()
        out = {"job": job_id, "total": len(job.points), "status": "queued"}
        return out

    def _execute(self, job: _LocalJob) -> None:
        from .services import worker
        from .services.batch import MAX_CHUNK

        spec = job.spec
        job.status = "running"
        try:
            for k in range(0, len(job.points), MAX_CHUNK):
                if job.cancelled.is_set():
                    return
                chunk = job.points[k:k + MAX_CHUNK]
                res = worker.run_batch_chunk(spec["scenario"], chunk, spec["params"],
                                             spec["plant"], spec["duration"], spec["metrics"])
                job.rows.extend({"index": k + i, "params": p, **r}
                                for i, (p, r) in enumerate(zip(chunk, res, strict=True)))
            job.status = "done"
        except Exception as exc:  # noqa: BLE001 - reported as the job's failure
            job.status, job.error = "failed", f"{type(exc).__name__}: {exc}"

    def _job(self, job_id: str) -> _LocalJob:
        try:
            return self._jobs[job_id]
        except KeyError:
            raise LabError(404, f"unknown batch job {job_id!r}") from None

    def status(self, job_id: str, offset: int, limit: int | None) -> dict[str, Any]:
        job = self._job(job_id)
        rows = list(job.rows)
        end = len(rows) if limit is None else offset + limit
        out = {"job": job_id, "scenario": job.spec["scenario"], "status": job.status,
               "done": len(rows), "total": len(job.points), "error": job.error,
               "seed": job.spec.get("seed") if job.spec.get("mode") == "samples" else None,
               "created_at": job.created_at, "results": rows[offset:end]}
        out.update(_self_description(job.spec["scenario"], job.spec.get("metrics")))
        out["plan"] = {k: v for k, v in job.spec.items() if k != "owner"}
        return out

    def cancel(self, job_id: str) -> dict[str, Any]:
        job = self._job(job_id)
        if job.status not in FINISHED:
            job.cancelled.set()
            job.status = "cancelled"
        return self.status(job_id, 0, 0)

    def jobs(self) -> list[dict[str, Any]]:
        out = []
        for job_id in reversed(list(self._jobs)):
            s = self.status(job_id, 0, 0)
            out.append({k: s[k] for k in ("job", "scenario", "status", "done", "total",
                                          "created_at")})
        return out

    def close(self) -> None:
        for job in self._jobs.values():
            job.cancelled.set()


def _self_description(scenario_id: str, metrics: list[str] | None) -> dict[str, Any]:
    """``units`` / ``design_units`` of a scenario as ``GET /api/batch/{job}`` gives them."""
    from .services.batch import describe_units

    return describe_units(scenario_id, metrics)


# ------------------------------------------------------------------------ the lab


class Job:
    """A batch job: poll it, wait for it (with a progress bar), read it, cancel it.

    Attributes
    ----------
    id : str
    total : int
        Runs in the job.
    seed : int or None
        The seed of a sampled job (the server's choice when none was given): passing it
        back reproduces the same points, here or on the server.
    """

    def __init__(self, lab: Lab, accepted: dict[str, Any]):
        self.lab = lab
        self.id: str = accepted["job"]
        self.total: int = int(accepted["total"])
        self._rows: list[dict[str, Any]] = []
        self._last: dict[str, Any] = {"status": accepted.get("status", "queued"), "done": 0}
        self.seed: int | None = None

    def __repr__(self) -> str:
        return (f"Job({self.id!r}, {self._last.get('status')}, "
                f"{self._last.get('done', 0)}/{self.total})")

    def status(self) -> dict[str, Any]:
        """Refresh: ``{"status", "done", "total", "error", ...}``. While the job runs only
        the counts travel (runs finish out of order, so a page of rows is stable only once
        it has finished); a finished job's rows are fetched once, page by page."""
        backend = self.lab._backend
        s = backend.status(self.id, 0, 0)
        s.pop("results", None)
        if s.get("status") in FINISHED and len(self._rows) < int(s.get("done", 0)):
            rows: list[dict[str, Any]] = []
            while True:
                page = backend.status(self.id, len(rows), PAGE).get("results", [])
                rows.extend(page)
                if len(page) < PAGE:
                    break
            self._rows = rows
        self._last = s
        self.seed = s.get("seed")
        return s

    @property
    def done(self) -> bool:
        """Whether the job has finished (done, failed or cancelled)."""
        return self._last.get("status") in FINISHED

    def wait(self, timeout: float | None = None, progress: bool | None = None,
             poll: float = 0.5) -> Job:
        """Poll until the job finishes; a tqdm progress bar unless ``progress=False``
        (default: the lab's). Raises :class:`TimeoutError` after ``timeout`` seconds and
        :class:`LabError` if the job failed. Returns the job (``job.wait().to_df()``)."""
        show = self.lab.progress if progress is None else progress
        bar = None
        if show:
            from tqdm.auto import tqdm

            bar = tqdm(total=self.total, desc=f"batch {self.id[:8]}", unit="run")
        end = None if timeout is None else time.monotonic() + timeout
        try:
            while True:
                s = self.status()
                if bar is not None:
                    bar.update(int(s.get("done", 0)) - bar.n)
                if self.done:
                    break
                if end is not None and time.monotonic() > end:
                    raise TimeoutError(f"batch job {self.id} not finished after {timeout} s "
                                       f"({s.get('done', 0)}/{self.total} runs)")
                time.sleep(poll)
        finally:
            if bar is not None:
                bar.close()
        if self._last.get("status") == "failed":
            raise LabError(500, f"batch job {self.id} failed: {self._last.get('error')}")
        return self

    def cancel(self) -> dict[str, Any]:
        """Cancel: no further runs start; the rows so far stay (``status: cancelled``)."""
        self._last = self.lab._backend.cancel(self.id)
        self._last.pop("results", None)
        return self._last

    def rows(self) -> list[dict[str, Any]]:
        """The rows of the finished job, in run order: ``{"index", "params", "metrics",
        "error"?, ...}`` as ``GET /api/batch/{job}`` gives them (empty until it has
        finished: :meth:`wait`)."""
        return list(self._rows)

    def to_df(self) -> Any:
        """The rows as a pandas DataFrame: a column per swept parameter, per metric and per
        design value (``design.<key>``), then ``error`` and ``notes`` (why a metric is
        null). ``df.attrs["units"]`` has the unit of every column that has one."""
        import pandas as pd

        if not self._rows:
            self.status()
        records = []
        for row in self._rows:
            rec: dict[str, Any] = dict(row.get("params", {}))
            rec.update(row.get("metrics", {}))
            rec.update({f"design.{k}": v for k, v in (row.get("design") or {}).items()})
            rec["error"] = row.get("error")
            notes = row.get("metric_notes") or {}
            rec["notes"] = "; ".join(f"{k}: {v}" for k, v in notes.items()) or None
            records.append(rec)
        df = pd.DataFrame.from_records(records)
        units = dict(self._last.get("units") or {})
        units.update({f"design.{k}": u for k, u in (self._last.get("design_units") or {}
                                                     ).items()})
        df.attrs["units"] = {k: u for k, u in units.items() if u and k in df.columns}
        df.attrs["job"] = self.id
        return df


class Lab:
    """Control Lab's runs and batch studies from Python.

    Parameters
    ----------
    url : str, optional
        A running dashboard (``"http://127.0.0.1:8000"``); None runs everything in this
        process with the server's own code (no login, no quotas).
    student_id, password : str, optional
        Log in at once (batch on a server needs a login unless it allows anonymous batch).
    progress : bool
        Show a progress bar in :meth:`Job.wait` by default.
    timeout : float
        HTTP timeout of one request [s].
    max_runs : int
        In process: most runs a job may request (the server's default, 5000).

    Examples
    --------
    >>> lab = Lab()
    >>> round(lab.run("fig5.14", params={"T_f": 0.5})["metrics"]["overshoot_pct"], 3) >= 0
    True
    """

    def __init__(self, url: str | None = None, *, student_id: str | None = None,
                 password: str | None = None, progress: bool = True, timeout: float = 60.0,
                 max_runs: int = 5000):
        self.url = url
        self.progress = progress
        self._backend: _Remote | _Local = (_Remote(url, timeout) if url is not None
                                           else _Local(max_runs))
        if student_id is not None:
            self.login(student_id, password or "")

    def __enter__(self) -> Lab:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the HTTP client (or stop the in-process jobs)."""
        self._backend.close()

    def _remote(self) -> _Remote:
        if not isinstance(self._backend, _Remote):
            raise LabError(400, "an in-process lab has no accounts: Lab(url) logs in")
        return self._backend

    def login(self, student_id: str, password: str) -> dict[str, Any]:
        """Log in (the session cookie and the CSRF header of every later write)."""
        return self._remote().login(student_id, password)

    def register(self, course_code: str, student_id: str, password: str) -> dict[str, Any]:
        """Create a student account in a course and log in with it."""
        return self._remote().register(course_code, student_id, password)

    def run(self, scenario: str, params: dict[str, Any] | None = None,
            plant: dict[str, Any] | None = None, duration: float | None = None,
            max_points: int = 2000) -> dict[str, Any]:
        """One run, as ``POST /api/scenarios/{id}/run`` answers it (``t``, ``signals``,
        ``metrics``, ``metric_notes``, ``design``, ...)."""
        body: dict[str, Any] = {"max_points": max_points}
        for key, value in (("params", params), ("plant", plant), ("duration", duration)):
            if value is not None:
                body[key] = value
        return self._backend.run(scenario, body)

    def batch(self, scenario: str, *, grid: dict[str, Any] | None = None,
              samples: dict[str, dict[str, Any]] | None = None, n: int | None = None,
              seed: int | None = None, params: dict[str, Any] | None = None,
              plant: dict[str, Any] | None = None, duration: float | None = None,
              metrics: Iterable[str] | None = None) -> Job:
        """Submit a sweep (``POST /api/batch``): a ``grid`` (lists, or
        ``{"linspace"|"logspace": [a, b, n]}``) or ``n`` seeded ``samples``
        (``{"min", "max", "log"?}``), with fixed ``params``/``plant``/``duration``.
        Every mistake of the request comes back at once in one :class:`LabError`."""
        body: dict[str, Any] = {"scenario": scenario}
        for key, value in (("grid", grid), ("samples", samples), ("n", n), ("seed", seed),
                           ("params", params), ("plant", plant), ("duration", duration)):
            if value is not None:
                body[key] = value
        if metrics is not None:
            body["metrics"] = list(metrics)
        job = Job(self, self._backend.submit(body))
        if samples is not None:
            job.status()  # the seed the server chose
        return job

    def job(self, job_id: str) -> Job:
        """A job submitted earlier (by id)."""
        j = Job(self, {"job": job_id, "total": 0})
        s = j.status()
        j.total = int(s.get("total", 0))
        return j

    def jobs(self) -> list[dict[str, Any]]:
        """Your jobs, newest first (``GET /api/batch``)."""
        return self._backend.jobs()


__all__ = ["FINISHED", "Job", "Lab", "LabError"]
