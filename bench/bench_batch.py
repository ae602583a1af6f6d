"""Batch speed: points/s of fig5.14 sweeps, locally and on a Dask cluster (issue 13).

Run (starts its own servers on free ports, temporary data dirs)::

    .venv/bin/python bench/bench_batch.py [--points 200,2000] [--workers 2] [--repeats 3]

Writes ``bench/results/batch-<date>.json``. Two servers run side by side: one on the app's
local batch pool (``CONTROL_LAB_BATCH_WORKERS`` = ``--workers``), one with
``--dask-scheduler`` on a Dask cluster started as it is deployed — ``dask scheduler`` and
``dask worker --nworkers <workers> --nthreads 1``, separate processes. A sweep of N random
``T_f`` points (the lecture's full 50.3 s run each, one metric kept) is submitted with
``POST /api/batch`` and timed until ``GET /api/batch/{job}`` says ``done``: the wall time
of the whole path (validation, chunks in the workers, results written to the store, the
poll). The two engines and the references below take turns, ``--repeats`` rounds, so
that each sees the same shared machine; median and spread.

References, in this process, on the same points:

* **loop**: only the closed loop of each run (``sims.engine.simulate``: the numba kernel)
  — what a sweep cannot do without;
* **chunk**: :func:`app.services.worker.run_batch_chunk` on all points at once (loop,
  design, metrics), as a worker runs it.

Reported: points/s and points/s per worker, and each wall time as a ratio to the loop
time divided by the workers (1.0 would be: the engine adds nothing and the workers split
the loops perfectly). The machine is shared; the ratios are what to compare.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import json
import os
import platform
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_slider  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
SCENARIO, PARAM = "fig5.14", "T_f"


def sweep_points(n: int, seed: int) -> list[dict[str, float]]:
    """The points ``POST /api/batch`` draws for ``samples`` ``T_f`` ∈ [0.1, 2] (same rng)."""
    from app.services.batch import points

    spec = {"mode": "samples", "seed": seed, "n": n,
            "samples": {PARAM: {"min": 0.1, "max": 2.0, "kind": "float"}}}
    return points(spec)


def loop_seconds(pts: list[dict[str, Any]]) -> float:
    """Time of the closed loops alone (build outside the clock)."""
    from sims import get_scenario
    from sims.engine import simulate
    from sims.runner import validate_request

    sc = get_scenario(SCENARIO)
    total = 0.0
    for p in pts:
        values, plant, duration, _ = validate_request(sc, p, None, None, 10)
        b = sc.build(values, plant, sc.dt, duration)
        t0 = time.perf_counter()
        simulate(b.plant, b.controller, b.ref, sc.dt, sensor=b.sensor, d_in=b.d_in,
                 d_out=b.d_out, in_delay=b.in_delay, out_delay=b.out_delay,
                 reuse_buffers=True)
        total += time.perf_counter() - t0
    return total


def chunk_seconds(pts: list[dict[str, Any]]) -> float:
    from app.services.worker import run_batch_chunk

    t0 = time.perf_counter()
    run_batch_chunk(SCENARIO, pts, None, None, None, ["overshoot_pct"])
    return time.perf_counter() - t0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _get(url: str) -> dict[str, Any]:
    with urllib.request.urlopen(url, timeout=30) as r:
        return json.loads(r.read())


def server(env: dict[str, str]) -> contextlib.AbstractContextManager[str]:
    """``python -m app`` on a free port with ``env`` added; its URL once it is warm."""
    return bench_slider._server(None, env)


def timed_sweep(url: str, n: int, seed: int) -> float:
    """Seconds from ``POST /api/batch`` to ``done`` for ``n`` points."""
    body = json.dumps({"scenario": SCENARIO, "samples": {PARAM: {"min": 0.1, "max": 2.0}},
                       "n": n, "seed": seed, "metrics": ["overshoot_pct"]}).encode()
    req = urllib.request.Request(f"{url}/api/batch", body,
                                 {"Content-Type": "application/json"})
    t0 = time.perf_counter()
    with urllib.request.urlopen(req, timeout=30) as r:
        job = json.loads(r.read())["job"]
    while True:
        st = _get(f"{url}/api/batch/{job}?limit=1")
        if st["status"] in ("done", "failed", "cancelled"):
            if st["status"] != "done":
                raise RuntimeError(f"sweep {job} ended {st['status']}: {st.get('error')}")
            return time.perf_counter() - t0
        time.sleep(0.01)


@contextlib.contextmanager
def dask_cluster(workers: int) -> Iterator[str]:
    """``dask scheduler`` and ``dask worker`` processes; the scheduler's address."""
    port = _free_port()
    dask = str(Path(sys.executable).with_name("dask"))
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen([dask, "scheduler", "--port", str(port), "--no-dashboard"],
                                 **quiet)
    address = f"tcp://127.0.0.1:{port}"
    nodes = subprocess.Popen([dask, "worker", address, "--nworkers", str(workers),
                              "--nthreads", "1", "--no-dashboard"], cwd=ROOT, **quiet)
    try:
        from distributed import Client

        with Client(address, timeout=60) as c:
            c.wait_for_workers(workers, timeout=120)
        yield address
    finally:
        for proc in (nodes, scheduler):
            proc.terminate()
            proc.wait(30)


def summary(n: int, walls: list[float], workers: int, loop_s: float, chunk_s: float
            ) -> dict[str, Any]:
    med = statistics.median(walls)
    return {"points": n, "wall_s": [round(w, 3) for w in walls], "median_s": round(med, 3),
            "spread_s": round(max(walls) - min(walls), 3),
            "points_per_s": round(n / med, 1),
            "points_per_s_per_worker": round(n / med / workers, 1),
            "over_loop_per_worker": round(med / (loop_s / workers), 2),
            "over_chunk_per_worker": round(med / (chunk_s / workers), 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=lambda s: [int(x) for x in s.split(",")],
                    default=[200, 2000])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)

    chunk_seconds(sweep_points(5, 0))  # compile / load the kernels here first
    env = {"CONTROL_LAB_BATCH_WORKERS": str(args.workers), "CONTROL_LAB_WARM": SCENARIO,
           "CONTROL_LAB_WORKERS": "1"}
    refs: dict[int, dict[str, float]] = {}
    engines: dict[str, list[dict[str, Any]]] = {"local": [], "dask": []}
    with dask_cluster(args.workers) as address, server(env) as local, \
            server({**env, "CONTROL_LAB_DASK_SCHEDULER": address}) as on_dask:
        urls = {"local": local, "dask": on_dask}
        for url in urls.values():  # every worker imports and loads its kernels
            timed_sweep(url, 4 * args.workers, seed=99)
        for n in args.points:
            pts = sweep_points(n, 1)
            walls: dict[str, list[float]] = {"local": [], "dask": [], "loop": [], "chunk": []}
            for k in range(args.repeats):  # in turns: each sees the same machine
                walls["loop"].append(loop_seconds(pts))
                walls["chunk"].append(chunk_seconds(pts))
                for name, url in urls.items():
                    walls[name].append(timed_sweep(url, n, seed=k + 1))
            loop, chunk = statistics.median(walls["loop"]), statistics.median(walls["chunk"])
            refs[n] = {"loop_s": loop, "chunk_s": chunk,
                       "loop_spread_s": max(walls["loop"]) - min(walls["loop"]),
                       "chunk_spread_s": max(walls["chunk"]) - min(walls["chunk"])}
            print(f"in-process {n:5d} points: loops {loop:.2f} s, chunk {chunk:.2f} s "
                  f"({n / chunk:.0f} points/s on one core, × {chunk / loop:.2f} of its loops)",
                  flush=True)
            for name in urls:
                row = summary(n, walls[name], args.workers, loop, chunk)
                engines[name].append(row)
                print(f"{name:5s} {n:5d} points: {row['median_s']:6.2f} s "
                      f"({row['points_per_s']:7.1f} points/s, "
                      f"{row['points_per_s_per_worker']:6.1f} per worker; "
                      f"× {row['over_chunk_per_worker']:.2f} of the in-process chunk split "
                      f"over {args.workers})", flush=True)
    blocks = [{"engine": name, "workers": args.workers, "sweeps": rows}
              for name, rows in engines.items()]

    res = {"date": dt.datetime.now().isoformat(timespec="seconds"),
           "machine": {"platform": platform.platform(), "python": platform.python_version(),
                       "cpus": os.cpu_count(), "load_average": list(os.getloadavg())},
           "scenario": SCENARIO, "workers": args.workers, "repeats": args.repeats,
           "references": {str(n): {k: round(v, 4) for k, v in r.items()}
                          for n, r in refs.items()},
           "engines": blocks}
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = args.out or RESULTS / f"batch-{dt.date.today().isoformat()}.json"
    out.write_text(json.dumps(res, indent=2) + "\n")
    print(f"→ {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
