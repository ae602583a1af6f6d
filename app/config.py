"""Settings of the service, from flags, environment variables or code.

Environment variables (all optional):

``CONTROL_LAB_HOST``, ``CONTROL_LAB_PORT``, ``CONTROL_LAB_DATA``
    Where to listen and where to keep the database (default ``./data``).
``CONTROL_LAB_WORKERS``, ``CONTROL_LAB_BATCH_WORKERS``
    Processes of the interactive pool (default: one per usable core, at least 2) and of
    the batch pool (default: half the cores, at least 1).
``CONTROL_LAB_BATCH_NICE``
    ``nice`` increment of the batch workers (default 10).
``CONTROL_LAB_TUNE_CACHE_MB``
    Megabytes of live-tuning results kept for repeated requests (default 64, 0: none).
``CONTROL_LAB_DASK_SCHEDULER``
    ``tcp://host:port`` of a Dask ``distributed`` scheduler: batch sweeps run on its
    workers instead of the local batch pool (default: unset, local).
``CONTROL_LAB_RUN_TIMEOUT``
    Time limit of one simulation in seconds (default 30).
``CONTROL_LAB_GRADE_WORKERS``, ``CONTROL_LAB_GRADE_TIMEOUT``
    Processes grading and previewing exercise answers (default 2) and the hard time limit
    of one part of an answer in seconds (default 10): beyond it the part's worker is
    killed and the part graded ``unverified`` ("could not be checked").
``CONTROL_LAB_BATCH_MAX_RUNS``
    Most runs one batch job may ask for (default 5000).
``CONTROL_LAB_WARM``
    ``all`` (default), ``none`` or a comma-separated list of scenario ids to compile in
    every worker at startup.
``CONTROL_LAB_DATABASE_URL``
    SQLAlchemy URL; default ``sqlite:///<data dir>/control_lab.db``.
``CONTROL_LAB_FRONTEND``
    Directory of the static frontend (default: the repository's ``frontend/``).
``CONTROL_LAB_COOKIE_SECURE``
    ``1``/``0``: mark session cookies ``Secure`` always/never (default: when the request
    came over https, including ``X-Forwarded-Proto: https``).
``CONTROL_LAB_LOGIN_RATE``, ``CONTROL_LAB_SUBMIT_RATE``
    Logins per minute per user and IP (default 10) and submissions per minute per user
    (default 30).
``CONTROL_LAB_FORWARDED_ALLOW_IPS``
    Comma-separated addresses or networks (``127.0.0.1``, ``10.0.0.0/8``) of the reverse
    proxies whose ``X-Forwarded-For``/``-Proto`` headers are believed (uvicorn's
    ``--forwarded-allow-ips``): rate limits then count the address the proxy gives.
    Default: none — the headers are ignored and the connection's address counts (any
    local process could otherwise send a different ``X-Forwarded-For`` per request).
``CONTROL_LAB_ALLOWED_HOSTS``
    Comma-separated ``Host`` names the server answers to (``*``: any; ``.example.org``:
    any subdomain); localhost is always allowed. Default: the bind address (for
    ``0.0.0.0`` also the machine's own name and addresses).
``CONTROL_LAB_RUN_RATE``
    Scenario runs (``POST /api/scenarios/{id}/run``) per minute per client address
    (default 240).
``CONTROL_LAB_WS_PER_CLIENT``, ``CONTROL_LAB_WS_TOTAL``
    Open websockets per client address (default 16) and in all (default 1000).
``CONTROL_LAB_TUNE_PER_CLIENT``
    Live-tuning runs computing at once for one client address, over all its websockets
    (default 4).
``CONTROL_LAB_ANONYMOUS_BATCH``
    ``1``: batch jobs without a login (a single-user install); default ``0``.
``CONTROL_LAB_BATCH_USER_JOBS``, ``CONTROL_LAB_BATCH_USER_RUNS``
    Unfinished batch jobs one user may have (default 2) and runs they may have queued or
    running in all (default 10000).
``CONTROL_LAB_HARDWARE_LEASE_IDLE``
    Seconds a hardware lease survives without a control request and without a run going
    (default 300; 0: never expires); then the device is stopped and disconnected.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parent.parent


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity, else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def default_workers() -> int:
    """Interactive workers by default: one per usable core, at least 2 (one run computing
    while the next one's message is read)."""
    return max(2, usable_cores())


def _parse_warm(raw: str) -> tuple[str, ...] | None:
    raw = raw.strip()
    if raw.lower() in ("", "all"):
        return None
    if raw.lower() == "none":
        return ()
    return tuple(s.strip() for s in raw.split(",") if s.strip())


@dataclass(frozen=True)
class Settings:
    """Everything configurable about one app instance.

    Attributes
    ----------
    host, port : str, int
        Where ``python -m app`` listens.
    data_dir : Path
        Directory holding the SQLite database (created at startup).
    workers : int or None
        Processes of the interactive simulation pool (REST runs, live tuning); None: one
        per core this process may use (at least 2, :func:`default_workers`).
    batch_workers : int or None
        Processes of the separate batch pool; None: half the cores (at least 1). Its
        workers run at a lower priority (``batch_nice``), so a sweep never starves live
        tuning.
    dask_scheduler : str or None
        Address of a Dask scheduler (``tcp://host:port``) whose workers run the batch
        sweeps; None runs them on the local batch pool.
    batch_nice : int
        ``nice`` increment of the batch workers (0: the same priority as live tuning).
    tune_cache_mb : int
        Megabytes of encoded live-tuning results one process keeps for requests that
        come again (:mod:`app.services.tune_cache`); 0 keeps none.
    run_timeout : float
        Time limit of one simulation in seconds; beyond it the request answers 504.
    grade_workers : int
        Worker processes grading and previewing answers (one user's parts compute one at
        a time, users take turns: :class:`app.services.grading_worker.GradingPool`).
    grade_timeout : float
        Hard time limit of grading one part in seconds; beyond it the worker is killed and
        the part graded ``unverified``.
    batch_chunk_timeout : float
        Time limit of one chunk of batch runs in seconds.
    batch_max_runs : int
        Most runs one batch job may request.
    warm_scenarios : tuple of str or None
        Scenarios each worker compiles at startup; None means all, ``()`` none.
    database_url : str or None
        SQLAlchemy URL; None means SQLite in ``data_dir``.
    frontend_dir : Path
        Static files mounted at ``/`` (skipped if missing).
    cookie_secure : bool or None
        ``Secure`` flag of the session cookies; None: when the request is https.
    login_rate, submit_rate : int
        Token-bucket sizes per minute (login per user and IP, submit per user).
    forwarded_allow_ips : str or None
        Proxies (comma-separated addresses/networks) whose forwarded headers uvicorn
        believes; None: no proxy headers at all.
    allowed_hosts : tuple of str or None
        ``Host`` names served (:mod:`app.edge`); None: :func:`app.edge.default_allowed_hosts`
        of ``host``.
    run_rate : int
        Scenario runs per minute per client address.
    ws_per_client, ws_total : int
        Most open websockets of one client address, and in all.
    tune_per_client : int
        Most live-tuning runs computing at once for one client address.
    anonymous_batch : bool
        Batch jobs without a login (off by default; on for a single-user install).
    batch_user_jobs, batch_user_runs : int
        Per user: unfinished batch jobs, and runs of unfinished jobs in all.
    hardware_lease_idle : float
        Seconds of inactivity (no control request, no run going) after which a hardware
        lease ends: the device is stopped and disconnected (docs/hardware-api.md).
    """

    host: str = "127.0.0.1"
    port: int = 8000
    data_dir: Path = field(default_factory=lambda: Path("data"))
    workers: int | None = None
    batch_workers: int | None = None
    batch_nice: int = 10
    dask_scheduler: str | None = None
    tune_cache_mb: int = 64
    run_timeout: float = 30.0
    grade_workers: int = 2
    grade_timeout: float = 10.0
    batch_chunk_timeout: float = 120.0
    batch_max_runs: int = 5000
    warm_scenarios: tuple[str, ...] | None = None
    database_url: str | None = None
    frontend_dir: Path = field(default_factory=lambda: REPO_ROOT / "frontend")
    cookie_secure: bool | None = None
    login_rate: int = 10
    submit_rate: int = 30
    forwarded_allow_ips: str | None = None
    allowed_hosts: tuple[str, ...] | None = None
    run_rate: int = 240
    ws_per_client: int = 16
    ws_total: int = 1000
    tune_per_client: int = 4
    anonymous_batch: bool = False
    batch_user_jobs: int = 2
    batch_user_runs: int = 10_000
    hardware_lease_idle: float = 300.0

    @property
    def interactive_workers(self) -> int:
        """``workers``, or one per usable core (at least 2)."""
        return self.workers if self.workers is not None else default_workers()

    @property
    def batch_pool_workers(self) -> int:
        """``batch_workers``, or half the usable cores (at least 1)."""
        return (self.batch_workers if self.batch_workers is not None
                else max(1, usable_cores() // 2))

    @property
    def served_hosts(self) -> tuple[str, ...]:
        """``allowed_hosts`` or the bind address, and always the loopback names (a page of
        another site never carries them: its requests name that site)."""
        from .edge import LOOPBACK_HOSTS, default_allowed_hosts

        if self.allowed_hosts:
            return tuple(dict.fromkeys((*self.allowed_hosts, *LOOPBACK_HOSTS)))
        return default_allowed_hosts(self.host)

    @property
    def db_url(self) -> str:
        """The SQLAlchemy URL actually used."""
        if self.database_url:
            return self.database_url
        return f"sqlite:///{(Path(self.data_dir) / 'control_lab.db').resolve()}"

    @classmethod
    def from_env(cls, env: dict[str, str] | None = None, **overrides: Any) -> Settings:
        """Settings from ``CONTROL_LAB_*`` variables, then explicit ``overrides``.

        Parameters
        ----------
        env : dict, optional
            Environment to read (default ``os.environ``).
        **overrides
            Field values that win over the environment (None values are ignored).
        """
        env = dict(os.environ if env is None else env)
        values: dict[str, Any] = {}
        simple = {
            "host": ("CONTROL_LAB_HOST", str),
            "port": ("CONTROL_LAB_PORT", int),
            "data_dir": ("CONTROL_LAB_DATA", Path),
            "workers": ("CONTROL_LAB_WORKERS", int),
            "batch_workers": ("CONTROL_LAB_BATCH_WORKERS", int),
            "batch_nice": ("CONTROL_LAB_BATCH_NICE", int),
            "dask_scheduler": ("CONTROL_LAB_DASK_SCHEDULER", str),
            "tune_cache_mb": ("CONTROL_LAB_TUNE_CACHE_MB", int),
            "run_timeout": ("CONTROL_LAB_RUN_TIMEOUT", float),
            "grade_workers": ("CONTROL_LAB_GRADE_WORKERS", int),
            "grade_timeout": ("CONTROL_LAB_GRADE_TIMEOUT", float),
            "batch_max_runs": ("CONTROL_LAB_BATCH_MAX_RUNS", int),
            "database_url": ("CONTROL_LAB_DATABASE_URL", str),
            "frontend_dir": ("CONTROL_LAB_FRONTEND", Path),
            "login_rate": ("CONTROL_LAB_LOGIN_RATE", int),
            "submit_rate": ("CONTROL_LAB_SUBMIT_RATE", int),
            "forwarded_allow_ips": ("CONTROL_LAB_FORWARDED_ALLOW_IPS", str),
            "run_rate": ("CONTROL_LAB_RUN_RATE", int),
            "ws_per_client": ("CONTROL_LAB_WS_PER_CLIENT", int),
            "ws_total": ("CONTROL_LAB_WS_TOTAL", int),
            "tune_per_client": ("CONTROL_LAB_TUNE_PER_CLIENT", int),
            "batch_user_jobs": ("CONTROL_LAB_BATCH_USER_JOBS", int),
            "batch_user_runs": ("CONTROL_LAB_BATCH_USER_RUNS", int),
            "hardware_lease_idle": ("CONTROL_LAB_HARDWARE_LEASE_IDLE", float),
        }
        for name, (var, conv) in simple.items():
            if env.get(var):
                values[name] = conv(env[var])
        if env.get("CONTROL_LAB_COOKIE_SECURE"):
            values["cookie_secure"] = env["CONTROL_LAB_COOKIE_SECURE"].lower() in (
                "1", "true", "yes", "on")
        if env.get("CONTROL_LAB_ANONYMOUS_BATCH"):
            values["anonymous_batch"] = env["CONTROL_LAB_ANONYMOUS_BATCH"].lower() in (
                "1", "true", "yes", "on")
        if env.get("CONTROL_LAB_ALLOWED_HOSTS"):
            values["allowed_hosts"] = tuple(
                h.strip() for h in env["CONTROL_LAB_ALLOWED_HOSTS"].split(",") if h.strip())
        if "CONTROL_LAB_WARM" in env:
            values["warm_scenarios"] = _parse_warm(env["CONTROL_LAB_WARM"])
        settings = cls(**values)
        return replace(settings, **{k: v for k, v in overrides.items() if v is not None})
