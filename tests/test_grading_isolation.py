"""Issue 14 item 4: one student's hostile answer cannot stall anyone else's grading.

Grading runs in :class:`app.services.grading_worker.GradingPool`: a task over its time
limit has its worker killed and replaced (only that one), a worker killed from outside is
replaced and its task answered, one user's tasks compute one at a time, users take turns.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from itertools import count
from pathlib import Path
from typing import Any

import pytest
import sympy as sp
from fastapi import FastAPI
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.services import grading_worker
from app.services.grading_worker import GradingLimitError, GradingPool
from exercises import ExpressionAnswer, SymbolSpec
from exercises import bank as bank_mod

ROOT = Path(__file__).resolve().parents[1]
PASSWORD = "student pass 1"
# the app's per-part limit here (s): the attack is cut off, long enough that a loaded
# machine still serves the victim while the attack computes (what the test checks)
ATTACK_LIMIT = 4.0
# ex2.2 (matrices in T, L, k): every entry overflows the numeric check, so each goes to
# simplify — unbounded in-process, ~20 s per part with the old 2 s-per-entry runner
# a power whose expansion is slow, times a factor that overflows at every sample point
# (so the numeric check cannot decide and the symbolic one must run)
HOSTILE = "(L+T+k+1)^100*exp(exp(exp(L+5)))"
HOSTILE_MATRIX = f"[{HOSTILE} {HOSTILE}; {HOSTILE} {HOSTILE}]"

_ids = count(1)


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    settings = Settings(data_dir=tmp_path_factory.mktemp("isolation_data"), workers=1,
                        batch_workers=1, warm_scenarios=(), login_rate=1000,
                        submit_rate=1000, grade_workers=2, grade_timeout=ATTACK_LIMIT)
    application = create_app(settings)
    with TestClient(application):
        yield application


def student(app: FastAPI) -> TestClient:
    c = TestClient(app)
    r = c.post("/api/auth/register", json={"course_code": "DEMO", "password": PASSWORD,
                                           "student_id": f"iso{next(_ids):04d}"})
    assert r.status_code == 201, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


def user_id(c: TestClient) -> int:
    return int(c.get("/api/auth/me").json()["user"]["id"])


def ex33_answers(c: TestClient) -> dict[str, str]:
    """The student's own correct ex3.3 answers (numbers from their variant)."""
    variant = c.get("/api/exercises/ex3.3").json()["variant"]
    ex = bank_mod.get_exercise("ex3.3")
    return {p.id: repr(float(p.key(variant))) for p in ex.parts}


def until(cond: Callable[[], Any], seconds: float) -> Any:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        value = cond()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError("condition not reached")


def test_hostile_answer_does_not_stall_another_student(app: FastAPI) -> None:
    pool: GradingPool = app.state.exercises.pool
    attacker, victim = student(app), student(app)
    attacker_id = user_id(attacker)
    answers = ex33_answers(victim)
    # first use starts the workers (the forkserver imports the bank once per process)
    r = victim.post("/api/exercises/ex3.3/preview", json={"answers": answers})
    assert r.status_code == 200 and all(v["ok"] for v in r.json()["results"].values())
    until(lambda: len(pool.pids()) == pool.size, 30)
    before = set(pool.pids())

    attack: dict[str, Any] = {}

    def run_attack() -> None:
        attack["response"] = attacker.post("/api/exercises/ex2.2/submit",
                                           json={"answers": {"a": HOSTILE_MATRIX}})

    thread = threading.Thread(target=run_attack)
    thread.start()
    try:
        running = until(lambda: {p for p, u in pool.running().items() if u == attacker_id},
                        10)
        offender = running.pop()
        # the property is an order, not a time: the victim is answered while the attack's
        # task still computes (its worker not yet killed, its response not yet sent)
        r = victim.post("/api/exercises/ex3.3/submit", json={"answers": answers})
        served_during_attack = "response" not in attack and offender in pool.running()
        p = victim.post("/api/exercises/ex3.3/preview", json={"answers": answers})
        previewed_during_attack = "response" not in attack and offender in pool.running()
    finally:
        thread.join(30)
    assert r.status_code == 200, r.text
    assert {k: v["verdict"] for k, v in r.json()["results"].items()} == {
        k: "correct" for k in answers}
    assert served_during_attack
    assert p.status_code == 200 and previewed_during_attack

    res = attack["response"]
    assert res.status_code == 200, res.text
    a = res.json()["results"]["a"]
    assert a["verdict"] == "unverified" and a["correct"] is None and a["score"] == 0.0
    assert "could not be checked" in a["feedback"]["en"] and "確認できません" in a["feedback"]["ja"]
    stored = attacker.get("/api/exercises/ex2.2").json()["attempts"]
    assert [(x["answer"], x["verdict"]) for x in stored] == [(HOSTILE_MATRIX, "unverified")]

    # only the offending worker was replaced; the pool grades on
    after = set(until(lambda: len(pool.pids()) == pool.size and pool.pids(), 10))
    assert offender not in after and (before - {offender}) <= after
    # a fresh worker derives the exercise's key on its first grade (cached per process):
    # on a loaded machine that one may exceed this app's limit, a second may not
    verdicts = []
    for _ in range(3):
        r = attacker.post("/api/exercises/ex2.2/submit",
                          json={"answers": {"a": "[1 4*T/(L-2*T); 0 1]"}})
        verdicts.append(r.json()["results"]["a"]["verdict"])
        if verdicts[-1] == "correct":
            break
    assert verdicts[-1] == "correct", verdicts


@pytest.fixture
def pool() -> Iterator[GradingPool]:
    p = GradingPool(2, timeout=10.0)
    yield p
    p.close()


def ready(pool: GradingPool) -> list[int]:
    """Both workers started (two quick tasks of different users ran)."""
    for f in [pool.submit(u, os.getpid) for u in ("warm1", "warm2")]:
        f.result(60)
    return until(lambda: len(pool.pids()) == pool.size and pool.pids(), 10)


def test_killed_worker_is_replaced_and_its_task_answered(pool: GradingPool) -> None:
    def slow_pid(seconds: float) -> int:
        time.sleep(seconds)
        return os.getpid()

    before = ready(pool)
    fut = pool.submit("k", slow_pid, 0.5)
    victim = until(lambda: next(iter(pool.running()), None), 5)
    os.kill(victim, signal.SIGKILL)
    # run again on a fresh worker (not the student's fault), the other worker untouched
    ran_on = fut.result(10)
    assert ran_on != victim and ran_on in pool.pids()
    assert victim not in pool.pids() and (set(before) - {victim}) <= set(pool.pids())
    # a task whose worker dies twice is answered, not lost
    fut = pool.submit("k", slow_pid, 2.0)
    for _ in range(2):
        pid = until(lambda: next(iter(pool.running()), None), 5)
        os.kill(pid, signal.SIGKILL)
        until(lambda p=pid: p not in pool.running(), 5)
    with pytest.raises(GradingLimitError) as ei:
        fut.result(10)
    assert ei.value.reason == "crashed"
    r = grading_worker.limit_result(1.0, ei.value)
    assert (r.verdict, r.score, r.correct) == ("unverified", 0.0, None)
    assert pool.submit("k", os.getpid).result(10) in pool.pids()


def test_one_user_cannot_occupy_every_worker(pool: GradingPool) -> None:
    def span(seconds: float) -> tuple[float, float]:
        t0 = time.time()
        time.sleep(seconds)
        return t0, time.time()

    ready(pool)
    # the first is long enough that a loaded machine serves the other user meanwhile
    slow = [pool.submit("greedy", span, s) for s in (1.5, 0.3, 0.3)]
    fast = pool.submit("other", os.getpid)
    assert fast.result(5) in pool.pids()
    assert not any(f.done() for f in slow)  # served while the greedy user's first computes
    assert list(pool.running().values()).count("greedy") <= 1
    spans = sorted(f.result(10) for f in slow)
    # one after another, never two at once
    assert all(b[0] >= a[1] - 0.01 for a, b in zip(spans, spans[1:], strict=False))


def test_round_robin_and_a_full_queue() -> None:
    small = GradingPool(1, timeout=5.0, max_queued=3)
    try:
        small.submit("warm", os.getpid).result(60)
        order: list[str] = []
        # the others queue behind it (long enough for a loaded machine to queue them all)
        gate = small.submit("gate", time.sleep, 2.0)
        futs = [small.submit(u, str, f"{u}{i}") for u in ("a", "b") for i in range(3)]
        for f in futs:  # callbacks run in completion order (the dispatcher's thread)
            f.add_done_callback(lambda f: order.append(f.result()))
        with pytest.raises(GradingLimitError) as ei:  # a's fourth waiting task: refused
            small.submit("a", os.getpid).result(1)
        assert ei.value.reason == "busy"
        gate.result(10)
        for f in futs:
            f.result(10)
        # the users take turns instead of b waiting for all of a's tasks
        assert order == ["a0", "b0", "a1", "b1", "a2", "b2"]
    finally:
        small.close()


def test_symbolic_step_keeps_its_own_limit_in_the_worker(pool: GradingPool) -> None:
    """A simplify over ``symbolic_timeout`` is stopped in the worker (no second process):
    verdict ``unverified`` with ``symbolic == "timeout"``, and that worker is replaced."""
    from exercises import grade

    x = sp.Symbol("x")
    key = sp.exp(sp.exp(sp.exp(sp.exp(sp.exp(x + 1)))))
    nasty = "exp(exp(exp(exp(exp((x^2-1)^30/((x-1)^30 (x+1)^29))))))"
    ready(pool)
    kind = ExpressionAnswer(symbols=(SymbolSpec("x", domain="positive"),),
                            symbolic_timeout=0.05)
    replaced = pool.replaced
    r = pool.submit("s", grade, nasty, kind, key).result(10)
    assert (r.verdict, r.details) == ("unverified", {"symbolic": "timeout"})
    until(lambda: pool.replaced == replaced + 1, 5)
    easy = "exp(exp(exp(exp(exp((x^2-1)/(x-1))))))"
    kind = ExpressionAnswer(symbols=(SymbolSpec("x", domain="positive"),),
                            symbolic_timeout=20.0)
    assert pool.submit("s", grade, easy, kind, key).result(30).verdict == "correct"


# a server stand-in: a grading pool with a light preload, its workers' pids printed
SERVER = """
import os, sys, time
from app.services.grading_worker import GradingPool
def pid_after(seconds):
    time.sleep(seconds)
    return os.getpid()
pool = GradingPool(2, timeout=30.0, preload=("app.services.grading_worker",))
pool.submit("warm", os.getpid).result(60)
futs = [pool.submit(u, pid_after, 0.5) for u in "ab"]  # two users: both workers compute
print(" ".join(str(f.result(60)) for f in futs), flush=True)
sys.stdin.read()
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    return stat.exists() and stat.read_text().rpartition(")")[2].split()[0] != "Z"


def test_workers_end_with_a_killed_server() -> None:
    proc = subprocess.Popen([sys.executable, "-c", SERVER], cwd=ROOT, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert len(set(pids)) == 2 and all(_alive(p) for p in pids)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        until(lambda: not any(_alive(p) for p in pids), 15)
    finally:
        if proc.poll() is None:
            proc.kill()
