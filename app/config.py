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
    batch_chunk_timeout: float = 120.0
    batch_max_runs: int = 5000
    warm_scenarios: tuple[str, ...] | None = None
    database_url: str | None = None
    frontend_dir: Path = field(default_factory=lambda: REPO_ROOT / "frontend")
    cookie_secure: bool | None = None
    login_rate: int = 10
    submit_rate: int = 30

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
            "batch_max_runs": ("CONTROL_LAB_BATCH_MAX_RUNS", int),
            "database_url": ("CONTROL_LAB_DATABASE_URL", str),
            "frontend_dir": ("CONTROL_LAB_FRONTEND", Path),
            "login_rate": ("CONTROL_LAB_LOGIN_RATE", int),
            "submit_rate": ("CONTROL_LAB_SUBMIT_RATE", int),
        }
        for name, (var, conv) in simple.items():
            if env.get(var):
                values[name] = conv(env[var])
        if env.get("CONTROL_LAB_COOKIE_SECURE"):
            values["cookie_secure"] = env["CONTROL_LAB_COOKIE_SECURE"].lower() in (
                "1", "true", "yes", "on")
        if "CONTROL_LAB_WARM" in env:
            values["warm_scenarios"] = _parse_warm(env["CONTROL_LAB_WARM"])
        settings = cls(**values)
        return replace(settings, **{k: v for k, v in overrides.items() if v is not None})
