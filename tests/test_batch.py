"""Batch jobs: grid and seeded samples, validation, CSV, persistence across restarts."""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Iterator
from dataclasses import replace
from typing import Any

import app_support
import pytest
from app_support import ANONYMOUS_BATCH
from async_support import run_async
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app

SHORT = 2.0


@pytest.fixture(scope="module")
def app_settings(session_app_settings: Settings, database_url: str | None,
                 tmp_path_factory: pytest.TempPathFactory) -> Settings:
    """SQLite: the session's app settings; PostgreSQL: the same on this module's database
    (and a data dir of its own, which must stay free of any SQLite file)."""
    if database_url is None:
        return session_app_settings
    return replace(session_app_settings, data_dir=tmp_path_factory.mktemp("batch_pg_data"),
                   database_url=database_url)


@pytest.fixture(scope="module")
def client(app_settings: Settings, request: pytest.FixtureRequest) -> Iterator[TestClient]:
    """SQLite: the session's app; PostgreSQL: an app of this module on its database."""
    if app_settings.database_url is None:
        yield request.getfixturevalue("session_client")
        return
    with TestClient(create_app(app_settings)) as c:
        yield c


def wait_done(client: TestClient, job: str, timeout: float = 60.0) -> dict[str, Any]:
    return app_support.wait_done(client, job, timeout)


def submit(client: TestClient, **body: Any) -> Any:
    return client.post("/api/batch", json={"scenario": "fig5.14", "duration": SHORT, **body})


def test_grid_job_and_csv(client: TestClient) -> None:
    resp = submit(client, grid={"T_f": [0.1, 0.2, 0.5], "T": [0.05, 0.1]},
                  metrics=["overshoot_pct", "max_abs_u"])
    assert resp.status_code == 202, resp.text
    job, total = resp.json()["job"], resp.json()["total"]
    assert total == 6
    body = wait_done(client, job)
    assert body["status"] == "done", body
    assert body["done"] == body["total"] == 6
    assert len(body["results"]) == 6
    assert body["results"][0]["params"] == {"T_f": 0.1, "T": 0.05}
    assert body["results"][-1]["params"] == {"T_f": 0.5, "T": 0.1}
    for r in body["results"]:
        assert set(r["metrics"]) == {"overshoot_pct", "max_abs_u", "stable"}
    resp = client.get(f"/api/batch/{job}/results.csv")
    assert resp.status_code == 200 and resp.headers["content-type"].startswith("text/csv")
    rows = list(csv.reader(io.StringIO(resp.text)))
    # the old columns first (max_abs_u: the deprecated alias, kept as asked for), then the
    # design values and the notes (issue 17)
    assert rows[0] == ["T_f", "T", "overshoot_pct", "max_abs_u", "stable", "design.F_1",
                       "design.T", "design.T_f", "design.K_a", "notes"]
    assert len(rows) == 7
    assert float(rows[4][0]) == 0.2 and float(rows[4][1]) == 0.1  # T varies fastest


def test_all_metrics_by_default(client: TestClient) -> None:
    resp = submit(client, grid={"T_f": [0.3]})
    body = wait_done(client, resp.json()["job"])
    metrics = body["results"][0]["metrics"]
    assert {"overshoot_pct", "settling_time", "stable"} <= set(metrics)


def test_samples_reproducible(client: TestClient) -> None:
    spec = {"samples": {"T_f": {"min": 0.1, "max": 1.0}}, "n": 5, "seed": 1,
            "metrics": ["overshoot_pct"]}
    a = wait_done(client, submit(client, **spec).json()["job"])
    b = wait_done(client, submit(client, **spec).json()["job"])
    assert a["status"] == b["status"] == "done" and a["total"] == 5
    assert a["results"] == b["results"]
    values = [r["params"]["T_f"] for r in a["results"]]
    assert all(0.1 <= v <= 1.0 for v in values) and len(set(values)) == 5
    c = wait_done(client, submit(client, **{**spec, "seed": 2}).json()["job"])
    assert [r["params"]["T_f"] for r in c["results"]] != values


def test_invalid_requests_422(client: TestClient) -> None:
    resp = submit(client, grid={"T_f": [0.1, -1.0]})
    assert resp.status_code == 422
    [entry] = resp.json()["detail"]
    assert entry["field"] == "T_f" and entry["value"] == -1.0
    assert entry["allowed"] == {"min": 0.01, "max": 10.0, "unit": "s"}
    for body, field in [
        ({"grid": {"nope": [1.0]}}, "nope"),
        ({"grid": {"T_f": "0.1"}}, "T_f"),
        ({"samples": {"T_f": {"min": 0.1, "max": 50.0}}, "n": 3}, "T_f"),
        ({"samples": {"saturate": {"min": 0, "max": 1}}, "n": 3}, "saturate"),
        ({"samples": {"T_f": {"min": 0.1, "max": 1.0}}}, "n"),
        ({"grid": {"T_f": [0.1]}, "params": {"T": -5}}, "T"),
        ({"grid": {"T_f": [0.1]}, "metrics": ["no_such_metric"]}, "no_such_metric"),
        ({"grid": {"T_f": [0.1] * 80, "T": [0.1] * 80}}, "grid"),  # 6400 runs > cap
        ({"samples": {"T_f": {"min": 0.1, "max": 1.0}}, "n": 100_000}, "n"),
        ({}, "grid"),
    ]:
        resp = submit(client, **body)
        assert resp.status_code == 422, (body, resp.text)
        assert field in {e["field"] for e in resp.json()["detail"]}, (body, resp.json())
    assert client.post("/api/batch", json={"scenario": "fig99.9",
                                           "grid": {"T_f": [1.0]}}).status_code == 404


def test_unknown_job_404(client: TestClient) -> None:
    assert client.get("/api/batch/nope").status_code == 404
    assert client.get("/api/batch/nope/results.csv").status_code == 404


def test_job_persists_across_app_instances(client: TestClient, app_settings: Settings) -> None:
    job = submit(client, grid={"T_f": [0.2, 0.4]}, metrics=["overshoot_pct"]).json()["job"]
    before = wait_done(client, job)
    assert before["status"] == "done"
    other = Settings(data_dir=app_settings.data_dir, workers=1, batch_workers=1,
                     warm_scenarios=(), database_url=app_settings.database_url,
                     **ANONYMOUS_BATCH)
    with TestClient(create_app(other)) as c2:
        after = c2.get(f"/api/batch/{job}").json()
        assert after["status"] == "done"
        assert after["results"] == before["results"]
        assert c2.get(f"/api/batch/{job}/results.csv").text == \
            client.get(f"/api/batch/{job}/results.csv").text
    # SQLite: the file is there; PostgreSQL: nothing fell back to a SQLite file
    assert (app_settings.data_dir / "control_lab.db").is_file() == \
        (app_settings.database_url is None)


def test_cancel_keeps_the_results_so_far_and_is_never_resumed(
        client: TestClient, app_settings: Settings) -> None:
    r = client.post("/api/batch", json={"scenario": "fig5.14", "n": 1500, "seed": 11,
                                        "samples": {"T_f": {"min": 0.1, "max": 2.0}},
                                        "metrics": ["overshoot_pct"]})
    job = r.json()["job"]
    deadline = time.monotonic() + 120
    while client.get(f"/api/batch/{job}").json()["done"] == 0:
        assert time.monotonic() < deadline
        time.sleep(0.05)
    resp = client.delete(f"/api/batch/{job}")
    assert resp.status_code == 200, resp.text
    cancelled = resp.json()
    assert cancelled["status"] == "cancelled" and 0 < cancelled["done"] < 1500
    assert len(cancelled["results"]) == cancelled["done"]
    time.sleep(1.0)  # nothing more runs
    assert client.get(f"/api/batch/{job}").json()["done"] == cancelled["done"]
    # cancelling again, or a finished job, changes nothing; unknown jobs are 404
    assert client.delete(f"/api/batch/{job}").json()["status"] == "cancelled"
    assert client.delete("/api/batch/nope").status_code == 404
    other = Settings(data_dir=app_settings.data_dir, workers=1, batch_workers=1,
                     warm_scenarios=(), database_url=app_settings.database_url,
                     **ANONYMOUS_BATCH)
    with TestClient(create_app(other)) as c2:  # a restart does not resume it
        time.sleep(0.5)
        again = c2.get(f"/api/batch/{job}").json()
        assert again["status"] == "cancelled" and again["done"] == cancelled["done"]


def test_jobs_take_turns(client: TestClient) -> None:
    # a long sweep, then a short one: the short one does not wait for the long one
    long = client.post("/api/batch", json={"scenario": "fig5.14", "n": 1200, "seed": 2,
                                           "samples": {"T_f": {"min": 0.1, "max": 2.0}},
                                           "metrics": ["overshoot_pct"]}).json()["job"]
    short = submit(client, grid={"T_f": [0.3, 0.6]}, metrics=["overshoot_pct"]).json()["job"]
    body = wait_done(client, short, timeout=120)
    assert body["status"] == "done"
    at_that_time = client.get(f"/api/batch/{long}").json()
    try:
        assert at_that_time["status"] == "running"
        assert at_that_time["done"] < at_that_time["total"]
    finally:
        client.delete(f"/api/batch/{long}")


def test_turn_slots_serve_in_the_order_asked() -> None:
    import asyncio

    from app.services.batch import TurnSlots

    async def main() -> list[str]:
        slots = TurnSlots(1)
        order: list[str] = []

        async def job(name: str, chunks: int) -> None:
            for k in range(chunks):
                await slots.acquire()
                order.append(f"{name}{k}")
                await asyncio.sleep(0)
                slots.release()

        await asyncio.gather(job("a", 3), job("b", 3))
        return order

    assert run_async(main()) == ["a0", "b0", "a1", "b1", "a2", "b2"]


def test_a_cancel_during_a_write_reports_the_final_count(app_settings: Settings) -> None:
    """A chunk whose rows are being written (in a thread) when the job is cancelled: the
    cancel waits for them, so the count it reports is the job's final one (it was 50, then
    100 half a second later, on a loaded machine)."""
    import threading

    writing, release = threading.Event(), threading.Event()
    with TestClient(create_app(replace(app_settings, warm_scenarios=()))) as c:
        store = c.app.state.batch.store
        add_results = store.add_results

        def slow_add(job_id: str, rows: list[Any]) -> None:
            writing.set()
            release.wait(5.0)  # the cancel arrives while this chunk is being stored
            add_results(job_id, rows)

        store.add_results = slow_add
        r = submit(c, n=40, seed=3, samples={"T_f": {"min": 0.1, "max": 2.0}},
                   metrics=["overshoot_pct"])
        job = r.json()["job"]
        assert writing.wait(60.0)
        threading.Timer(0.3, release.set).start()
        cancelled = c.delete(f"/api/batch/{job}").json()
        store.add_results = add_results
        assert cancelled["status"] == "cancelled" and cancelled["done"] > 0
        time.sleep(0.5)
        assert c.get(f"/api/batch/{job}").json()["done"] == cancelled["done"]
