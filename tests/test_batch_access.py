"""Batch behind a login (issue 14, item 2): anonymous jobs refused by default, quotas per
user, jobs readable and cancellable by their owner (and instructors) only, and users
taking turns in the chunk queue."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path

import pytest
from async_support import run_async
from fastapi import FastAPI
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.services.accounts import create_instructor
from app.services.batch import TurnSlots

PASSWORD = "batch access pass 7"
LONG_JOB = {"scenario": "fig5.14", "n": 2000, "seed": 3,
            "samples": {"T_f": {"min": 0.1, "max": 2.0}}, "metrics": ["overshoot_pct"]}


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    data: Path = tmp_path_factory.mktemp("batch_access")
    settings = Settings(data_dir=data, workers=1, batch_workers=1, warm_scenarios=(),
                        login_rate=1000, batch_user_jobs=2, batch_user_runs=4500)
    application = create_app(settings)
    with TestClient(application):
        create_instructor(application.state.db, "batchprof", PASSWORD)
        yield application


def logged_in(app: FastAPI, *, student_id: str | None = None,
              username: str | None = None) -> TestClient:
    c = TestClient(app)
    if student_id is not None:
        r = c.post("/api/auth/register", json={"course_code": "DEMO",
                                               "student_id": student_id,
                                               "password": PASSWORD})
        assert r.status_code == 201, r.text
    else:
        r = c.post("/api/auth/login", json={"username": username, "password": PASSWORD})
        assert r.status_code == 200, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


def test_anonymous_batch_is_refused_by_default(app: FastAPI) -> None:
    c = TestClient(app)
    r = c.post("/api/batch", json={"scenario": "fig5.14", "grid": {"T_f": [0.3]}})
    assert r.status_code == 401
    assert "CONTROL_LAB_ANONYMOUS_BATCH" in r.json()["detail"]
    assert c.get("/api/batch/0123").status_code == 401
    assert c.delete("/api/batch/0123").status_code == 401


def test_a_write_without_the_csrf_token_is_refused(app: FastAPI) -> None:
    c = logged_in(app, student_id="b24001")
    del c.headers["X-CSRF-Token"]
    r = c.post("/api/batch", json={"scenario": "fig5.14", "grid": {"T_f": [0.3]}})
    assert r.status_code == 403 and "CSRF" in r.json()["detail"]


def test_quotas_and_ownership(app: FastAPI) -> None:
    owner = logged_in(app, student_id="b24002")
    other = logged_in(app, student_id="b24003")
    prof = logged_in(app, username="batchprof")
    first = owner.post("/api/batch", json=LONG_JOB)
    assert first.status_code == 202, first.text
    job = first.json()["job"]
    # 2000 + 3000 runs would exceed the 4500 of one user
    r = owner.post("/api/batch", json={**LONG_JOB, "n": 3000})
    assert r.status_code == 429 and "4500" in r.json()["detail"], r.text
    second = owner.post("/api/batch", json=LONG_JOB)
    assert second.status_code == 202
    # a third unfinished job: refused, naming the limit; another user is not affected
    r = owner.post("/api/batch", json={**LONG_JOB, "n": 10})
    assert r.status_code == 429 and "at most 2" in r.json()["detail"]
    assert r.headers["Retry-After"]
    mine = other.post("/api/batch", json={**LONG_JOB, "n": 10})
    assert mine.status_code == 202
    # only the owner and instructors read or cancel a job
    assert other.get(f"/api/batch/{job}").status_code == 403
    assert other.get(f"/api/batch/{job}/results.csv").status_code == 403
    assert other.delete(f"/api/batch/{job}").status_code == 403
    assert owner.get(f"/api/batch/{job}").status_code == 200
    assert prof.get(f"/api/batch/{job}").status_code == 200
    # cancelling frees the quota
    for j in (job, second.json()["job"]):
        assert owner.delete(f"/api/batch/{j}").json()["status"] == "cancelled"
    assert owner.post("/api/batch", json={**LONG_JOB, "n": 10}).status_code == 202


def test_users_take_turns_not_jobs() -> None:
    async def scenario() -> list[str]:
        slots = TurnSlots(1)
        await slots.acquire("holder")
        order: list[str] = []

        async def job(owner: str, name: str) -> None:
            await slots.acquire(owner)
            order.append(name)

        # user A asks with two jobs before user B's one job
        tasks = [asyncio.create_task(job("A", "A1")), asyncio.create_task(job("A", "A2")),
                 asyncio.create_task(job("B", "B1"))]
        await asyncio.sleep(0)
        for _ in tasks:
            slots.release()
            await asyncio.sleep(0)
        await asyncio.gather(*tasks)
        return order

    assert run_async(scenario()) == ["A1", "B1", "A2"]


def test_the_listing_shows_your_own_jobs(app: FastAPI) -> None:
    """``GET /api/batch`` (issue 17): your jobs, newest first; an instructor sees all."""
    alice = logged_in(app, student_id="b24011")
    bob = logged_in(app, student_id="b24012")
    prof = logged_in(app, username="batchprof")
    small = {"scenario": "fig5.14", "duration": 1.0, "grid": {"T_f": [0.3]}}
    first = alice.post("/api/batch", json=small).json()["job"]
    second = alice.post("/api/batch", json=small).json()["job"]
    theirs = bob.post("/api/batch", json=small).json()["job"]
    mine = [j["job"] for j in alice.get("/api/batch").json()]
    assert mine == [second, first]
    assert [j["job"] for j in bob.get("/api/batch").json()] == [theirs]
    everyone = [j["job"] for j in prof.get("/api/batch", params={"limit": 100}).json()]
    assert {first, second, theirs} <= set(everyone)
    assert everyone.index(theirs) < everyone.index(second) < everyone.index(first)
    assert [j["job"] for j in alice.get("/api/batch", params={"limit": 1}).json()] == [second]
    assert TestClient(app).get("/api/batch").status_code == 401
    for j in (first, second, theirs):
        prof.delete(f"/api/batch/{j}")
