"""Shared fixtures of the app tests: one app instance per session on a temporary data dir,
and the database backends (SQLite, PostgreSQL) of the database-backed test modules."""

from __future__ import annotations

import os
import re
import time
from collections.abc import Iterator
from itertools import count
from pathlib import Path

import pytest
from app_support import ANONYMOUS_BATCH

# browser tests: real server + Debian Chromium (fixtures live in browser_support.py)
from browser_support import browser, page, server  # noqa: E402, F401
from fastapi.testclient import TestClient
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url
from sqlalchemy.exc import OperationalError, ProgrammingError
from sqlalchemy.pool import NullPool

from app import edge
from app.config import Settings
from app.main import create_app

# Starlette's TestClient sends `Host: testserver`; a served app never answers to it
edge.EXTRA_ALLOWED_HOSTS.add("testserver")

# the scenarios the app tests run; workers compile only these at startup
TEST_SCENARIOS = ("fig5.14", "fig5.3")

# PostgreSQL server of the tests (`.ci/postgres` starts one and prints this URL). The role
# needs CREATEDB: every test module gets a database of its own, dropped afterwards.
TEST_DATABASE_ENV = "CONTROL_LAB_TEST_DATABASE_URL"
# the per-module databases: clt_<pid>_<n>_<module>; the pid tells a stale one (killed run)
_DB_PREFIX = "clt_"
_DB_NAME = re.compile(r"^clt_(\d+)_\d+_")

BACKENDS = [pytest.param("sqlite", id="sqlite"),
            pytest.param("postgres", id="postgres", marks=pytest.mark.postgres)]


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", f"postgres: runs on the PostgreSQL server of ${TEST_DATABASE_ENV} "
        "(skipped without it, failed without it when CI=true)")


#: the longest files (the every-scenario browser sweeps, minutes each) run first: with
#: ``make test``'s whole-file workers (``--dist loadfile``, which hands files out in this
#: order) the short ones then fill the gaps instead of one sweep running alone at the end
LONGEST_FIRST = ("test_browser_scenario_layout.py", "test_browser_scenario_ja.py",
                 "test_sims_texts.py", "test_browser_all.py")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        name = item.path.name
        return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)  # stable: every file keeps its own order, the rest theirs


@pytest.fixture(scope="session")
def session_app_settings(tmp_path_factory: pytest.TempPathFactory) -> Settings:
    """Settings of the session's app: temporary data dir (SQLite), small pools.

    Batch is anonymous here (as on a single-user install) and its per-owner job quota
    generous: every test of the session is the same anonymous client. Logins, quotas and
    ownership of batch jobs are tested on apps of their own (tests/test_batch_access.py).
    """
    data: Path = tmp_path_factory.mktemp("control_lab_data")
    return Settings(data_dir=data, workers=2, batch_workers=1, run_timeout=60.0,
                    warm_scenarios=TEST_SCENARIOS, **ANONYMOUS_BATCH)


@pytest.fixture(scope="session")
def session_client(session_app_settings: Settings) -> Iterator[TestClient]:
    """A TestClient whose lifespan (pools, store) spans the whole session."""
    with TestClient(create_app(session_app_settings)) as c:
        yield c


# `app_settings`/`client` are what the tests ask for; a module may override them (test_batch
# does, per backend) and still reach the session's app by the names above: a session
# fixture asking for `app_settings` itself would get the module's override instead.
@pytest.fixture(scope="session")
def app_settings(session_app_settings: Settings) -> Settings:
    """Settings of the session's app."""
    return session_app_settings


@pytest.fixture(scope="session")
def client(session_client: TestClient) -> TestClient:
    """The session's app."""
    return session_client


class PostgresServer:
    """Creates and drops databases on the server of ``$CONTROL_LAB_TEST_DATABASE_URL``.

    The database named in the URL is only where the ``CREATE DATABASE`` statements run;
    no test writes to it.
    """

    def __init__(self, url: str):
        self.url = make_url(url)
        if self.url.get_backend_name() != "postgresql":
            raise ValueError(f"{TEST_DATABASE_ENV} is not a postgresql URL: {url}")
        # CREATE/DROP DATABASE refuse to run inside a transaction block
        self.engine = create_engine(self.url, isolation_level="AUTOCOMMIT", poolclass=NullPool)
        self._n = count(1)

    def _exec(self, sql: str) -> list[str]:
        with self.engine.connect() as conn:
            result = conn.execute(text(sql))
            return [row[0] for row in result] if result.returns_rows else []

    def create(self, label: str) -> str:
        """A new empty database; returns its URL (password included: the app connects)."""
        label = re.sub(r"[^a-z0-9]+", "_", label.lower())
        name = f"{_DB_PREFIX}{os.getpid()}_{next(self._n)}_{label}"[:63]
        self._exec(f'CREATE DATABASE "{name}"')
        return self.url.set(database=name).render_as_string(hide_password=False)

    def drop(self, url: str) -> None:
        """Drop the database of ``url``, closing what is still connected to it."""
        name = make_url(url).database
        force = " WITH (FORCE)"
        for attempt in range(4):
            try:
                self._exec(f'DROP DATABASE IF EXISTS "{name}"{force}')
                return
            except ProgrammingError:
                # FORCE may not end an autovacuum worker (its role is no role: "must be a
                # member of the role whose process is being terminated"); a plain DROP
                # cancels autovacuum itself, and the app's connections are closed by now
                if attempt == 3:
                    raise
                force = ""
            except OperationalError:
                # a connection opening while FORCE ends the others ("being accessed by
                # other users"): teardown, not the product; try again shortly
                if attempt == 3:
                    raise
                time.sleep(0.5)

    def drop_stale(self) -> None:
        """Drop per-module databases of test runs that were killed before their teardown."""
        names = self._exec(f"SELECT datname FROM pg_database WHERE datname LIKE '{_DB_PREFIX}%'")
        for name in names:
            m = _DB_NAME.match(name)
            if m and not _alive(int(m.group(1))):
                self.drop(self.url.set(database=name).render_as_string(hide_password=False))

    def close(self) -> None:
        self.engine.dispose()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@pytest.fixture(scope="session")
def postgres_server() -> Iterator[PostgresServer]:
    """The test PostgreSQL server; skipped without ``$CONTROL_LAB_TEST_DATABASE_URL``,
    except in CI, where .ci/run starts one: there a missing server must fail, not skip."""
    url = os.environ.get(TEST_DATABASE_ENV, "").strip()
    if not url:
        reason = f"${TEST_DATABASE_ENV} is not set (start a server with .ci/postgres)"
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but {reason}", pytrace=False)
        pytest.skip(reason)
    pg = PostgresServer(url)
    pg.drop_stale()
    yield pg
    pg.close()


@pytest.fixture(scope="module", params=BACKENDS)
def database_url(request: pytest.FixtureRequest) -> Iterator[str | None]:
    """The database of this module's app: None for SQLite in its data dir (the default),
    else the URL of a fresh PostgreSQL database, dropped when the module is done.

    Module-scoped and parametrized: every test of a module that uses it runs once per
    backend, the SQLite ones first.
    """
    if request.param == "sqlite":
        yield None
        return
    pg: PostgresServer = request.getfixturevalue("postgres_server")
    url = pg.create(request.module.__name__.rpartition(".")[2].removeprefix("test_"))
    try:
        yield url
    finally:
        pg.drop(url)


@pytest.fixture(autouse=True)
def _database_env(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> None:
    """``python -m app.cli`` reads ``CONTROL_LAB_DATABASE_URL``: a developer's own never
    reaches a test, and a test on the PostgreSQL backend has its module's database there,
    so that ``cli.main([...])`` works on the database the test's app serves."""
    monkeypatch.delenv("CONTROL_LAB_DATABASE_URL", raising=False)
    if "database_url" in request.fixturenames:
        url = request.getfixturevalue("database_url")
        if url:
            monkeypatch.setenv("CONTROL_LAB_DATABASE_URL", url)
