"""Batch sweeps on a real Dask cluster: ``distributed.LocalCluster`` with worker processes.

The app is started with ``dask_scheduler`` set to the cluster's scheduler (what
``python -m app --dask-scheduler tcp://host:port`` does); every chunk of a job is then a
Dask task run by a worker process, never by the app's own pools.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from typing import Any

import pytest
from app_support import ANONYMOUS_BATCH
from async_support import run_async
from distributed import Client, LocalCluster
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.services import worker
from app.services.batch_engines import DaskEngine
from app.services.errors import WorkerUnavailableError

FULL = None  # the lecture's duration (50 s of fig5.14: long enough to kill a worker mid-job)


@pytest.fixture(scope="module")
def cluster() -> Iterator[LocalCluster]:
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=40) as c:
        yield c


@pytest.fixture(scope="module")
def dask_client(cluster: LocalCluster) -> Iterator[Client]:
    """A client of the test's own, to look at and kill the cluster's workers."""
    with Client(cluster) as c:
        yield c


def dask_settings(data_dir: Any, cluster: LocalCluster) -> Settings:
    return Settings(data_dir=data_dir, workers=1, batch_workers=1, warm_scenarios=(),
                    dask_scheduler=cluster.scheduler_address, batch_chunk_timeout=300.0,
                    **ANONYMOUS_BATCH)


def wait_for(client: TestClient, job: str, until: Any, timeout: float = 240.0
             ) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    body: dict[str, Any] = {}
    while time.monotonic() < deadline:
        body = client.get(f"/api/batch/{job}").json()
        if until(body):
            return body
        time.sleep(0.05)
    raise AssertionError(f"job {job}: condition not reached: {body}")


def finished(body: dict[str, Any]) -> bool:
    return body["status"] in ("done", "failed", "cancelled")


def expected(points: list[dict[str, Any]], duration: float | None) -> list[dict[str, Any]]:
    """The same runs in this process."""
    rows = worker.run_batch_chunk("fig5.14", points, None, None, duration,
                                  ["overshoot_pct", "settling_time"])
    return [r["metrics"] for r in rows]


def test_a_job_runs_as_dask_tasks(tmp_path: Any, cluster: LocalCluster,
                                  dask_client: Client) -> None:
    grid = {"T_f": [0.1, 0.2, 0.3, 0.5, 0.8, 1.2], "T": [0.05, 0.1]}
    with TestClient(create_app(dask_settings(tmp_path, cluster))) as c:
        assert c.app.state.batch.engine.name == "dask"
        r = c.post("/api/batch", json={"scenario": "fig5.14", "grid": grid, "duration": 5.0,
                                       "metrics": ["overshoot_pct", "settling_time"]})
        assert r.status_code == 202, r.text
        body = wait_for(c, r.json()["job"], finished)
    assert body["status"] == "done" and body["done"] == body["total"] == 12
    got = [row["metrics"] for row in body["results"]]
    assert got == expected([row["params"] for row in body["results"]], 5.0)
    # the chunks were tasks of the cluster, not runs of the app's (unstarted) batch pool
    prefixes = dask_client.run_on_scheduler(
        lambda dask_scheduler: list(dask_scheduler.task_prefixes))
    assert "run_batch_chunk" in prefixes


def test_a_killed_worker_does_not_lose_the_job(tmp_path: Any, cluster: LocalCluster,
                                              dask_client: Client) -> None:
    with TestClient(create_app(dask_settings(tmp_path, cluster))) as c:
        r = c.post("/api/batch", json={"scenario": "fig5.14", "n": 600, "seed": 3,
                                       "samples": {"T_f": {"min": 0.1, "max": 2.0}},
                                       "metrics": ["overshoot_pct", "settling_time"]})
        job = r.json()["job"]
        mid = wait_for(c, job, lambda b: b["done"] > 0 or finished(b))
        assert mid["status"] == "running" and 0 < mid["done"] < mid["total"]
        pids = dask_client.run(os.getpid)
        victim = sorted(pids.values())[0]
        os.kill(victim, signal.SIGKILL)  # its nanny starts a new one; its tasks move
        body = wait_for(c, job, finished)
    assert body["status"] == "done", body.get("error")
    assert body["done"] == body["total"] == 600
    indexes = sorted(range(600), key=lambda i: body["results"][i]["params"]["T_f"])[::97]
    sample = [body["results"][i] for i in indexes]
    assert [row["metrics"] for row in sample] == expected([row["params"] for row in sample],
                                                          FULL)
    assert victim not in dask_client.run(os.getpid).values()


def test_a_job_resumes_on_the_cluster_after_an_app_restart(tmp_path: Any,
                                                           cluster: LocalCluster) -> None:
    settings = dask_settings(tmp_path, cluster)
    with TestClient(create_app(settings)) as c:
        r = c.post("/api/batch", json={"scenario": "fig5.14", "n": 400, "seed": 5,
                                       "samples": {"T_f": {"min": 0.1, "max": 2.0}},
                                       "metrics": ["overshoot_pct"]})
        job = r.json()["job"]
        wait_for(c, job, lambda b: b["done"] > 0 or finished(b))
    # the app stopped mid-job (its lifespan ended): the next one finishes it
    with TestClient(create_app(settings)) as c2:
        before = c2.get(f"/api/batch/{job}").json()
        body = wait_for(c2, job, finished)
    assert before["done"] < 400, "stopped mid-job"
    assert body["status"] == "done" and body["done"] == 400
    assert len({row["params"]["T_f"] for row in body["results"]}) == 400


def test_a_cancelled_job_leaves_no_tasks_on_the_cluster(tmp_path: Any, cluster: LocalCluster,
                                                        dask_client: Client) -> None:
    with TestClient(create_app(dask_settings(tmp_path, cluster))) as c:
        r = c.post("/api/batch", json={"scenario": "fig5.14", "n": 1500, "seed": 8,
                                       "samples": {"T_f": {"min": 0.1, "max": 2.0}},
                                       "metrics": ["overshoot_pct"]})
        job = r.json()["job"]
        wait_for(c, job, lambda b: b["done"] > 0 or finished(b))
        cancelled = c.delete(f"/api/batch/{job}").json()
        assert cancelled["status"] == "cancelled" and 0 < cancelled["done"] < 1500
        deadline = time.monotonic() + 30
        while dask_client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks)):
            assert time.monotonic() < deadline, "the job's tasks were released"
            time.sleep(0.1)
        time.sleep(0.5)
        assert c.get(f"/api/batch/{job}").json()["done"] == cancelled["done"]


def test_an_unreachable_scheduler_is_named_in_the_error() -> None:
    engine = DaskEngine("tcp://127.0.0.1:9", connect_timeout=2.0)
    with pytest.raises(WorkerUnavailableError, match="tcp://127.0.0.1:9"):
        run_async(engine.start())


def test_warm_caches_the_kernels_for_a_worker_machine(capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    from app import cli
    from sims import _numba_cache

    assert cli.main(["warm", "fig5.14"]) == 0
    assert str(_numba_cache.cache_dir()) in capsys.readouterr().out
    assert any(_numba_cache.cache_dir().rglob("*.nbi"))  # numba's index files
    assert cli.main(["warm", "fig99.9"]) == 1
    assert "fig99.9" in capsys.readouterr().err
