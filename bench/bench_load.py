"""A class tuning at once: N websocket clients dragging a slider at 20 Hz (issue 13).

Run against a running server or one of its own (``python -m app``, temporary data dir)::

    .venv/bin/python bench/bench_load.py [--base http://127.0.0.1:8000]
        [--clients 1,10,30,60] [--seconds 30] [--soak-minutes 10]

Writes ``bench/results/load-<date>.json``. Each client is what a scenario page does while a
slider moves (:class:`Client`): it opens ``WS /ws/tune?compress=deflate`` (large results
as deflated binary frames; ``--transport text`` for JSON text only), its hand changes
``T_f`` of ``fig5.14`` every 50 ms, and — as frontend/tune.js — it keeps one request in
flight and sends the newest change when the answer arrives (``--model flood``: every
change at once). The first request asks for the lecture's reference, the later ones do
not (the page caches it). While the slider is dragged the page asks for ``DRAG_POINTS`` =
400 points (frontend/scenario.js); every ``RELEASE_EVERY`` changes (2 s) the hand lets go
and that run asks for the full 1500 (the page's at 1000 px and wider); ``--full`` asks
for 1500 every time. ``--values`` chooses what the hand sends: the slider's own values,
the same with a ``v_max`` of each student's own, or values never sent before (see
:class:`Client`). Measured per block of N clients over ``--seconds``:

* **latency**: from a change of the slider to the result that shows it (p50, p95, p99);
  changes replaced by a newer one before they were computed have none;
* **results/s** of the whole server, and the share of changes answered; the server's
  result-cache counters over the block (``GET /api/health``);
* the **reference**: the same run in this process (``sims.run``, the loop work of one
  result), timed just before and after the block, so that the latencies are also given as
  ratios to it on the same loaded machine.

``--with-batch N`` submits a batch sweep of N random ``T_f`` points (``POST /api/batch``)
at the start of each block, so live tuning is measured while the batch pool works too.

``--soak-minutes`` then keeps the largest block running and samples the resident memory of
the server and its worker processes every 10 s (``/proc``): start, end, maximum, slope.

The clients run in this process, on the same machine as the server: they take some of its
CPU (they read only the head of each message). Benchmarks never fail a test run: this
script reports and exits 0 unless it crashes.
"""

from __future__ import annotations

import argparse
import asyncio
import datetime as dt
import json
import math
import os
import platform
import re
import statistics
import sys
import time
import urllib.request
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import websockets  # noqa: E402
from bench_slider import _server as server  # noqa: E402

import sims  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
SCENARIO, PARAM = "fig5.14", "T_f"
RATE_HZ = 20.0
MAX_POINTS = 1500
DRAG_POINTS = 400  # frontend/scenario.js
RELEASE_EVERY = 40
TARGETS = {"p95_ms_60_clients": 150.0, "p95_ms_1_client": 30.0}
HEAD = re.compile(rb'^\{"type":"(\w+)","seq":(\d+|null)')


def percentile(xs: list[float], q: float) -> float | None:
    """The ``q``-quantile (0–1) of ``xs`` by linear interpolation; None when empty."""
    if not xs:
        return None
    s = sorted(xs)
    pos = q * (len(s) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (pos - lo)


SLIDER_STEPS = 1000  # frontend/controls.js
T_F_RANGE = (0.01, 10.0)  # fig5.14's T_f range, on a log slider
V_MAX_RANGE = (1e-4, 1.0)  # and its v_max range


def slider_value(position: int, lo: float = T_F_RANGE[0], hi: float = T_F_RANGE[1]
                 ) -> float:
    """The value the page sends for a position of a log slider over ``[lo, hi]``
    (frontend/controls.js ``fromPos``: 3 significant digits)."""
    position = min(SLIDER_STEPS, max(0, position))
    f = position / SLIDER_STEPS
    v = math.exp(math.log(lo) + f * (math.log(hi) - math.log(lo)))
    return float(f"{v:.3g}")


class Client:
    """One page: its hand moves the slider at :data:`RATE_HZ`; each answer's latency.

    Parameters
    ----------
    url : str
        ``ws://…/ws/tune`` (with ``?compress=deflate`` for the page's binary results).
    index : int
        Sets the phase of this hand.
    full : bool
        Every request at full resolution.
    model : {"page", "flood"}
        ``page``: what frontend/tune.js does: at most one request in flight; a change made
        meanwhile waits as the one queued request, a newer change replaces it, and it
        leaves when the answer arrives. ``flood``: every change is sent at once and the
        server's latest-wins replaces them (``superseded``): a client that ignores the
        page's rule, the harder case for the server.
    values : {"slider", "own", "distinct"}
        ``slider``: the values the page's slider sends (:func:`slider_value`), so a
        position comes again as the hand goes back and forth, and students near each
        other share some; ``own``: the same, but each student has also set ``v_max`` to
        a value of its own, so only its own back-and-forth comes again; ``distinct``:
        every change a value never sent before (as if typed), so no result can be
        reused — the machine's raw capacity.

    Notes
    -----
    A latency runs from the change (the hand's move, not the send) to the result that
    shows it; changes replaced before they were computed have none.
    """

    def __init__(self, url: str, index: int, full: bool = False, model: str = "page",
                 values: str = "slider"):
        self.url = url
        self.values = values
        self.full = full
        self.index = index
        self.model = model
        self.changed: dict[int, float] = {}
        self.latencies: list[float] = []
        self.superseded = 0
        self.replaced_in_page = 0
        self.errors = 0
        self.requests = 0
        self.full_results = 0
        self.inflight: int | None = None
        self.queued: int | None = None

    def value(self, seq: int) -> float:
        """Where the hand has moved ``T_f`` at change ``seq``."""
        # back and forth over 200 of the slider's 1000 positions every 4 s, each student
        # around its own centre (positions 300-700: T_f 0.08-1.3 s) and at its own phase
        phase = 2 * math.pi * (seq / (RATE_HZ * 4) + self.index / 7)
        position = 300 + (self.index * 37) % 400 + round(100 * math.sin(phase))
        if self.values == "distinct":  # a value nobody asked before: nothing to share
            return 0.5 + 0.3 * math.sin(phase) + 1e-9 * (seq * 1000 + self.index)
        return slider_value(position)

    def message(self, seq: int) -> str:
        params: dict[str, float] = {PARAM: self.value(seq)}
        if self.values == "own":  # this student's own v_max: nothing shared with the others
            params["v_max"] = slider_value(520 + self.index, *V_MAX_RANGE)
        return json.dumps({"type": "run", "seq": seq, "scenario": SCENARIO,
                           "params": params, "with_reference": seq == 1,
                           "max_points": MAX_POINTS if self.release(seq) else DRAG_POINTS})

    def release(self, seq: int) -> bool:
        return self.full or seq == 1 or seq % RELEASE_EVERY == 0

    async def _send(self, ws: Any, seq: int) -> None:
        self.requests += 1
        self.inflight = seq
        await ws.send(self.message(seq))

    async def run(self, until: float) -> None:
        # the browser offers permessage-deflate; the server declines it (app/__main__.py)
        async with websockets.connect(self.url, max_size=None, compression="deflate") as ws:
            receiver = asyncio.create_task(self._receive(ws))
            loop = asyncio.get_running_loop()
            period = 1.0 / RATE_HZ
            tick = loop.time()
            seq = 0
            while time.perf_counter() < until:
                seq += 1
                self.changed[seq] = time.perf_counter()
                if self.model == "flood" or self.inflight is None:
                    await self._send(ws, seq)
                else:
                    if self.queued is not None:
                        self.replaced_in_page += 1
                        self.changed.pop(self.queued, None)
                    self.queued = seq
                tick += period
                await asyncio.sleep(max(0.0, tick - loop.time()))
            self.queued = None
            await asyncio.sleep(2.0)  # the last answers
            receiver.cancel()
            await asyncio.gather(receiver, return_exceptions=True)

    async def _receive(self, ws: Any) -> None:
        async for msg in ws:
            # a deflated result's head is plain JSON before its newline
            raw = msg[:80] if isinstance(msg, bytes) else msg[:80].encode()
            m = HEAD.match(raw)
            if not m or m.group(2) == b"null":
                self.errors += 1
                continue
            kind, seq = m.group(1), int(m.group(2))
            if kind == b"result":
                start = self.changed.pop(seq, None)
                if start is not None and seq > 1:  # the first carries the reference
                    self.latencies.append(time.perf_counter() - start)
                    self.full_results += self.release(seq)
            elif kind == b"superseded":
                self.superseded += 1
                self.changed.pop(seq, None)
                continue
            else:
                self.errors += 1
            if self.model == "page" and seq == self.inflight:
                self.inflight = None
                if self.queued is not None:
                    nxt, self.queued = self.queued, None
                    await self._send(ws, nxt)


def reference_ms(repeats: int = 15) -> float:
    """Median wall time of the same run in this process (its loop work) [ms]."""
    times = []
    for k in range(repeats):
        t0 = time.perf_counter()
        sims.run(SCENARIO, {PARAM: 0.5 + 0.01 * k})
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


async def block(ws_url: str, clients: int, seconds: float, full: bool = False,
                model: str = "page", values: str = "slider") -> dict[str, Any]:
    """``clients`` pages for ``seconds``: latencies, throughput, supersessions."""
    pages = [Client(ws_url, i, full, model, values) for i in range(clients)]
    t0 = time.perf_counter()
    until = t0 + seconds
    await asyncio.gather(*(p.run(until) for p in pages))
    lat = [x * 1e3 for p in pages for x in p.latencies]
    answered = sum(len(p.latencies) for p in pages)
    requests = sum(p.requests for p in pages)
    changes = requests + sum(p.replaced_in_page for p in pages)
    return {"clients": clients, "seconds": seconds, "changes": changes, "requests": requests,
            "results": answered, "results_per_s": round(answered / seconds, 2),
            "full_resolution_results": sum(p.full_results for p in pages),
            "answered_share": round(answered / max(1, changes), 3),
            "superseded": sum(p.superseded for p in pages),
            "replaced_in_page": sum(p.replaced_in_page for p in pages),
            "errors": sum(p.errors for p in pages),
            "p50_ms": percentile(lat, 0.5), "p95_ms": percentile(lat, 0.95),
            "p99_ms": percentile(lat, 0.99)}


def tree_rss_kib(pid: int) -> int:
    """Resident memory of ``pid`` and all its descendants [KiB], from ``/proc``."""
    return sum(tree_rss_by_pid(pid).values())


def tree_rss_by_pid(pid: int) -> dict[int, int]:
    """Resident memory [KiB] of ``pid`` and of each of its descendants, from ``/proc``."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rpartition(")")[2].split()[1])
        children.setdefault(ppid, []).append(int(entry))
    out: dict[int, int] = {}
    todo = [pid]
    while todo:
        p = todo.pop()
        todo += children.get(p, [])
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    out[p] = int(line.split()[1])
        except OSError:
            pass
    return out


async def soak(ws_url: str, clients: int, minutes: float, pid: int | None,
               full: bool = False, model: str = "page", values: str = "slider"
               ) -> dict[str, Any]:
    """``clients`` pages for ``minutes``, the server tree's RSS sampled every 10 s."""
    samples: list[tuple[float, int]] = []
    by_pid: list[dict[int, int]] = []
    t0 = time.perf_counter()

    async def sample() -> None:
        while True:
            if pid is not None:
                rss = tree_rss_by_pid(pid)
                samples.append((time.perf_counter() - t0, sum(rss.values())))
                by_pid.append(rss)
            await asyncio.sleep(10.0)

    sampler = asyncio.create_task(sample())
    result = await block(ws_url, clients, 60.0 * minutes, full, model, values)
    sampler.cancel()
    await asyncio.gather(sampler, return_exceptions=True)
    out: dict[str, Any] = {**result, "minutes": minutes}
    if len(samples) >= 2:
        t = [s[0] for s in samples]
        r = [s[1] / 1024 for s in samples]
        slope = statistics.linear_regression(t, r).slope * 60
        out.update(rss_mib={"start": round(r[0], 1), "end": round(r[-1], 1),
                            "max": round(max(r), 1), "slope_mib_per_min": round(slope, 3)},
                   rss_samples=[[round(a, 1), round(b, 1)] for a, b in zip(t, r, strict=True)])
        # which process moved: the app's own (the server pid) and each worker's
        first, last = by_pid[0], by_pid[-1]
        out["rss_mib_by_process"] = {
            ("app" if p == pid else str(p)): [round(first[p] / 1024, 1),
                                              round(last.get(p, 0) / 1024, 1)]
            for p in first}
    return out


def machine() -> dict[str, Any]:
    return {"platform": platform.platform(), "python": platform.python_version(),
            "cpus": os.cpu_count(), "load_average": list(os.getloadavg())}


def submit_batch(base: str, points: int) -> str:
    """A sweep of ``points`` random ``T_f`` values of :data:`SCENARIO`; its job id."""
    body = json.dumps({"scenario": SCENARIO, "samples": {PARAM: {"min": 0.1, "max": 5.0}},
                       "n": points, "seed": 1}).encode()
    req = urllib.request.Request(f"{base}/api/batch", body,
                                 {"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())["job"]


def cache_stats(base: str) -> dict[str, int] | None:
    """The server's live-tuning cache counters (``GET /api/health``)."""
    with urllib.request.urlopen(f"{base}/api/health", timeout=30) as r:
        return json.loads(r.read()).get("tune_cache")


def batch_progress(base: str, job: str) -> dict[str, Any]:
    with urllib.request.urlopen(f"{base}/api/batch/{job}?limit=1", timeout=30) as r:
        d = json.loads(r.read())
    return {"job": job, "status": d["status"], "done": d["done"], "total": d["total"]}


async def main_async(args: argparse.Namespace, base: str, pid: int | None
                     ) -> dict[str, Any]:
    ws_url = base.replace("http", "ws", 1) + "/ws/tune"
    if args.transport == "deflate":
        ws_url += "?compress=deflate"
    at_start = machine()
    blocks = []
    for n in args.clients:
        before = reference_ms()
        job = submit_batch(base, args.with_batch) if args.with_batch else None
        cache_before = cache_stats(base)
        res = await block(ws_url, n, args.seconds, args.full, args.model, args.values)
        if job:
            res["batch"] = batch_progress(base, job)
        cache_after = cache_stats(base)
        if cache_before and cache_after:
            res["tune_cache"] = {k: cache_after[k] - cache_before[k]
                                 for k in ("hits", "joined", "misses")}
        after = reference_ms()
        ref = statistics.mean((before, after))
        res.update(reference_run_ms=round(ref, 2), reference_before_ms=round(before, 2),
                   reference_after_ms=round(after, 2),
                   p50_over_reference=res["p50_ms"] and round(res["p50_ms"] / ref, 2),
                   p95_over_reference=res["p95_ms"] and round(res["p95_ms"] / ref, 2))
        blocks.append(res)
        print(f"{n:3d} clients: {res['results_per_s']:6.1f} results/s, p50 "
              f"{res['p50_ms'] or float('nan'):7.1f} ms, p95 {res['p95_ms'] or float('nan'):7.1f}"
              f" ms, p99 {res['p99_ms'] or float('nan'):7.1f} ms (run alone {ref:.1f} ms)",
              flush=True)
    out: dict[str, Any] = {"date": dt.datetime.now().isoformat(timespec="seconds"),
                           "machine": at_start, "scenario": SCENARIO, "param": PARAM,
                           "rate_hz": RATE_HZ, "max_points": MAX_POINTS,
                           "drag_points": MAX_POINTS if args.full else DRAG_POINTS,
                           "release_every": RELEASE_EVERY, "with_batch": args.with_batch,
                           "client_model": args.model, "transport": args.transport,
                           "values": args.values,
                           "targets": TARGETS,
                           "blocks": blocks}
    if args.soak_minutes > 0:
        out["soak"] = await soak(ws_url, max(args.clients), args.soak_minutes, pid, args.full,
                                 args.model, args.values)
        print(f"soak: {out['soak'].get('rss_mib')}", flush=True)
    out["machine_after"] = machine()
    by_n = {b["clients"]: b for b in blocks}
    out["targets_met"] = {
        "p95_ms_1_client": (by_n[1]["p95_ms"] or math.inf) <= TARGETS["p95_ms_1_client"]
        if 1 in by_n else None,
        "p95_ms_60_clients": (by_n[60]["p95_ms"] or math.inf) <= TARGETS["p95_ms_60_clients"]
        if 60 in by_n else None}
    return out


def _server_pid(base: str) -> int | None:
    """The pid listening on ``base``'s port (own server: found through /proc)."""
    port = int(base.rsplit(":", 1)[1])
    inodes = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        f = line.split()
        if int(f[1].split(":")[1], 16) == port and f[3] == "0A":  # LISTEN
            inodes.add(f[9])
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            for fd in os.listdir(f"/proc/{entry}/fd"):
                link = os.readlink(f"/proc/{entry}/fd/{fd}")
                if link.startswith("socket:[") and link[8:-1] in inodes:
                    return int(entry)
        except OSError:
            continue
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default=None,
                    help="a running python -m app (default: start one on a free port)")
    ap.add_argument("--clients", type=lambda s: [int(x) for x in s.split(",")],
                    default=[1, 10, 30, 60])
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--soak-minutes", type=float, default=0.0)
    ap.add_argument("--with-batch", type=int, default=0, metavar="N",
                    help="a batch sweep of N points running during each block")
    ap.add_argument("--full", action="store_true",
                    help="every request at full resolution (no drag resolution)")
    ap.add_argument("--model", choices=("page", "flood"), default="page",
                    help="page: one request in flight, as frontend/tune.js (default); "
                         "flood: every change sent at once")
    ap.add_argument("--values", choices=("slider", "own", "distinct"), default="slider",
                    help="slider: the page's slider positions (default); own: the same "
                         "with a v_max of each student's own (nothing shared between "
                         "students); distinct: every change a new value (nothing reused)")
    ap.add_argument("--transport", choices=("deflate", "text"), default="deflate",
                    help="deflate: large results as zlib frames (?compress=deflate, the "
                         "page's); text: JSON text frames only")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    with server(args.base) as base:
        base = base.rstrip("/")
        res = asyncio.run(main_async(args, base, _server_pid(base)))
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = args.out or RESULTS / f"load-{dt.date.today().isoformat()}.json"
    out.write_text(json.dumps(res, indent=2) + "\n")
    print(f"targets met: {res['targets_met']} → {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
