"""The denial-of-service attacks of issue 14 (item 3) against a running server, each while a
probe measures how long ``GET /api/health`` takes.

Used by ``bench/bench_attacks.py`` (records the latencies) and ``tests/test_attacks.py``
(checks each attack is refused and the server stays live). Every attack returns what the
server answered, so the caller can check it was refused the intended way.

Example
-------
>>> with serve() as base:                                # doctest: +SKIP
...     report = asyncio.run(measure(base, big_grid))
"""

from __future__ import annotations

import asyncio
import contextlib
import http.client
import json
import multiprocessing as mp
import statistics
import sys
import time
from collections import Counter
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import websockets

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_slider  # noqa: E402

PROBE_INTERVAL = 0.025  # s between health probes
PROBE_TIMEOUT = 10.0  # a probe that takes longer counts as a freeze


@dataclass
class Report:
    """What one attack got, and the health latencies measured meanwhile (seconds)."""

    name: str
    outcome: dict[str, Any]
    health: list[float] = field(default_factory=list)
    health_failures: int = 0
    seconds: float = 0.0

    def summary(self) -> dict[str, Any]:
        lat = sorted(self.health)
        return {"attack": self.name, "outcome": self.outcome, "seconds": self.seconds,
                "probes": len(lat), "probe_failures": self.health_failures,
                "health_ms": {"median": _ms(statistics.median(lat)) if lat else None,
                              "p99": _ms(quantile(lat, 0.99)),
                              "max": _ms(lat[-1] if lat else None)}}


def quantile(ordered: list[float], q: float) -> float | None:
    """The ``q`` quantile of an ascending list (nearest rank), None if empty."""
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else None


def _ms(x: float | None) -> float | None:
    return None if x is None else round(x * 1000, 2)


def serve(**env: str) -> contextlib.AbstractContextManager[str]:
    """``python -m app`` of its own with ``CONTROL_LAB_*`` ``env`` and the product's default
    limits (not the benchmark servers' relaxed ones); yields its URL once warm."""
    defaults = {"CONTROL_LAB_WARM": "fig5.14", "CONTROL_LAB_WORKERS": "2",
                "CONTROL_LAB_BATCH_WORKERS": "1"}
    # the settings a benchmark server relaxes, back at the product's defaults
    product = {name: "" for name in bench_slider.BENCH_SERVER_ENV}
    return bench_slider._server(None, {**product, **defaults, **env})


Attack = Callable[[str], Awaitable[dict[str, Any]]]


def _probe(base: str, stop: Any, results: Any) -> None:  # pragma: no cover - a child
    """Child process: ``GET /api/health`` every :data:`PROBE_INTERVAL` s until ``stop``;
    sends ``(latencies, failures)``. A process of its own, so that the attacking client's
    own work (encoding megabytes of JSON) never delays a probe."""
    host, port = base.removeprefix("http://").split(":")
    latencies: list[float] = []
    failures = 0
    while not stop.is_set():
        t0 = time.perf_counter()
        conn = http.client.HTTPConnection(host, int(port), timeout=PROBE_TIMEOUT)
        try:
            conn.request("GET", "/api/health")
            r = conn.getresponse()
            r.read()
            if r.status == 200:
                latencies.append(time.perf_counter() - t0)
            else:
                failures += 1
        except OSError:
            failures += 1
        finally:
            conn.close()
        time.sleep(PROBE_INTERVAL)
    results.send((latencies, failures))


async def measure(base: str, attack: Attack) -> Report:
    """Run ``attack`` while a separate process probes ``/api/health`` every
    :data:`PROBE_INTERVAL` s."""
    report = Report(attack.__name__, {})
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    receiver, sender = ctx.Pipe(duplex=False)
    prober = ctx.Process(target=_probe, args=(base, stop, sender), daemon=True)
    prober.start()
    await asyncio.sleep(0.5)  # the child's interpreter is up and probing
    t0 = time.perf_counter()
    try:
        report.outcome = await attack(base)
    finally:
        report.seconds = round(time.perf_counter() - t0, 3)
        stop.set()
        if await asyncio.to_thread(receiver.poll, PROBE_TIMEOUT + 5):
            report.health, report.health_failures = receiver.recv()
        prober.join(5)
    return report


async def idle(base: str) -> dict[str, Any]:
    """No attack: the baseline the others compare with (2 s)."""
    await asyncio.sleep(2.0)
    return {}


async def big_grid(base: str) -> dict[str, Any]:
    """``/api/batch`` with a million-value grid of invalid values (3.8 MB), 5 times."""
    body = json.dumps({"scenario": "fig5.14", "grid": {"T_f": ["bad"] * 1_000_000}})
    async with httpx.AsyncClient(base_url=base, timeout=60) as c:
        codes = [(await c.post("/api/batch", content=body,
                               headers={"content-type": "application/json"})).status_code
                 for _ in range(5)]
    return {"status": dict(Counter(codes))}


async def many_unknown_params(base: str) -> dict[str, Any]:
    """300 000 unknown parameters on ``/run`` (REST) and on ``/ws/tune``."""
    params = {f"p{i}": 1 for i in range(300_000)}
    body = json.dumps({"params": params})
    async with httpx.AsyncClient(base_url=base, timeout=60) as c:
        r = await c.post("/api/scenarios/fig5.14/run", content=body,
                         headers={"content-type": "application/json"})
    ws_close = None
    url = base.replace("http", "ws") + "/ws/tune"
    async with websockets.connect(url, max_size=None) as ws:
        try:
            await ws.send(json.dumps({"type": "run", "seq": 1, "scenario": "fig5.14",
                                      "params": params}))
            await asyncio.wait_for(ws.recv(), 10)
        except websockets.ConnectionClosed as exc:
            ws_close = exc.rcvd.code if exc.rcvd is not None else None
    return {"rest_status": r.status_code, "rest_bytes": len(r.content), "ws_close": ws_close}


async def huge_replies(base: str) -> dict[str, Any]:
    """20 concurrent ``/run`` with ``duration 600, max_points 200000``, then a normal run."""
    async with httpx.AsyncClient(base_url=base, timeout=120) as c:
        rs = await asyncio.gather(*(c.post("/api/scenarios/fig5.14/run", json={
            "duration": 600.0, "max_points": 200_000}) for _ in range(20)))
        after = await c.post("/api/scenarios/fig5.14/run", json={"max_points": 100})
    return {"status": dict(Counter(r.status_code for r in rs)),
            "largest_reply_bytes": max(len(r.content) for r in rs),
            "normal_run_after": after.status_code}


async def idle_websockets(base: str, n: int = 400) -> dict[str, Any]:
    """``n`` idle websockets from one client, held for a second, then closed."""
    url = base.replace("http", "ws") + "/ws/tune"
    opened: list[Any] = []
    refused = 0
    for _ in range(n):
        try:
            opened.append(await websockets.connect(url, open_timeout=5))
        except (websockets.InvalidStatus, websockets.InvalidHandshake, OSError):
            refused += 1
    async with httpx.AsyncClient(base_url=base, timeout=10) as c:
        during = (await c.get("/api/health")).json().get("websockets")
        await asyncio.sleep(1.0)
        for ws in opened:
            await ws.close()
        await asyncio.sleep(0.5)
        after = (await c.get("/api/health")).json().get("websockets")
    return {"accepted": len(opened), "refused": refused, "during": during, "after": after}


async def login_burst(base: str, n: int = 290) -> dict[str, Any]:
    """``n`` concurrent logins with wrong passwords (each a password hash if admitted)."""
    async with httpx.AsyncClient(base_url=base, timeout=120,
                                 limits=httpx.Limits(max_connections=n)) as c:
        rs = await asyncio.gather(*(c.post("/api/auth/login", json={
            "student_id": f"burst{i:04d}", "password": "wrong password 123"})
            for i in range(n)), return_exceptions=True)
    codes = Counter(r.status_code if isinstance(r, httpx.Response) else type(r).__name__
                    for r in rs)
    return {"status": dict(codes)}


async def register_unknown_course(base: str, n: int = 100) -> dict[str, Any]:
    """``n`` concurrent registrations with a course code that does not exist."""
    async with httpx.AsyncClient(base_url=base, timeout=120) as c:
        rs = await asyncio.gather(*(c.post("/api/auth/register", json={
            "course_code": "NOPE", "student_id": f"reg{i:04d}",
            "password": "a long enough passphrase 9"}) for i in range(n)))
    return {"status": dict(Counter(r.status_code for r in rs))}


ATTACKS: tuple[Attack, ...] = (idle, big_grid, many_unknown_params, huge_replies,
                               idle_websockets, login_burst, register_unknown_course)
