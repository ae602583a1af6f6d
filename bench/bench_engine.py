"""The engine against the machine's own references, side by side in one process.

Run with ``.venv/bin/python bench/bench_engine.py`` (``make bench`` runs it too). Writes
``bench/results/engine-<date>.json`` and prints a table. This machine is shared and noisy,
so every speed is reported next to a reference timed in the same process, interleaved
rep by rep, and as the median of the per-rep ratios:

* **kernel vs C++** — fig5.14's closed loop (IMC around the saturated P loop of
  fig. 5.13 on the velocity-loop cart of fig. 4.11, 50 301 samples of 1 ms): sims'
  generated kernel (``sims.engine.kernel``) against ``bench/cpp/fig5_14_loop.cpp``, the
  same arithmetic and the same stores, built here with the machine's ``g++ -O2`` and
  called through ctypes. Both write into arrays allocated once. Target: ≤ 2×.
* **plain Python** — the same loop in plain Python floats (what a student would write),
  and ``sims.run("fig5.14")`` (validation, build, kernel, stability check, metrics,
  decimation; target ≤ 3 ms) next to it.
* **HTTP** — ``POST /api/scenarios/fig5.14/run`` to a running ``python -m app`` (keep-alive,
  the default 2000 points), next to the plain Python loop; target ≥ 5× faster.
* **first run after import** — ``python -c "import sims; sims.run('fig5.14')"`` in a fresh
  process with the kernel cache warm; target ≤ 2 s.

Benchmarks are never timed assertions in the test suite; this script only reports.
"""

from __future__ import annotations

import argparse
import ctypes
import datetime as dt
import http.client
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import sims  # noqa: E402
from sims import engine  # noqa: E402
from sims.blocks import zoh  # noqa: E402
from sims.runner import resolve_plant  # noqa: E402
from sims.scenarios import get_scenario  # noqa: E402

RESULTS = ROOT / "bench" / "results"
CPP_SOURCE = ROOT / "bench" / "cpp" / "fig5_14_loop.cpp"
TARGETS = {"kernel_over_cpp": 2.0, "run_ms": 3.0, "http_speedup_over_python": 5.0,
           "first_run_s": 2.0}


def _stats(a: list[float]) -> dict[str, float]:
    x = np.asarray(a)
    return {"median": float(np.median(x)), "p10": float(np.percentile(x, 10)),
            "p90": float(np.percentile(x, 90)), "min": float(x.min()), "reps": len(a)}


def fig514_setup() -> tuple[Any, Any, np.ndarray, float]:
    sc = get_scenario("fig5.14")
    values = {p.name: p.value for p in sc.params}
    setup = sc.build(values, resolve_plant(sc, None), sc.dt, sc.duration)
    ref = np.ascontiguousarray(setup.ref.reshape(len(setup.ref), -1), dtype=float)
    return setup.plant, setup.controller, ref, sc.dt


def build_cpp(workdir: Path) -> ctypes.CDLL:
    lib = workdir / "libfig514.so"
    subprocess.run(["g++", "-O2", "-shared", "-fPIC", "-o", str(lib), str(CPP_SOURCE)],
                   check=True)
    return ctypes.CDLL(str(lib))


def cpp_reference(workdir: Path) -> tuple[Any, int]:
    """``(call, steps)``: one run of fig5.14's C++ loop per ``call()`` (arrays allocated
    once), for timing next to anything else."""
    plant, ctrl, ref, dt_ = fig514_setup()
    n = ref.shape[0]
    Ad, Bd = zoh(plant.A, plant.B, dt_)
    z = np.zeros
    lib = build_cpp(workdir)
    D = ctypes.POINTER(ctypes.c_double)
    f = lib.fig514_loop
    f.restype = ctypes.c_long
    f.argtypes = [D, D, D, D, ctypes.c_double, ctypes.c_double, D, ctypes.c_long, D, D, D,
                  D, D, ctypes.c_double, ctypes.c_double] + [D] * 6
    c_state, c_x = z(2), z(1)
    c_in, c_out, c_noise, c_off, c_q = z((n, 1)), z((n, 3)), z((n, 3)), z(3), z(3)
    c_outs = [z((n, 1)), z((n, 3)), z((n, 3)), z((n, 1)), z((n, 1)), z((n, 3))]

    def ptr(a: np.ndarray) -> Any:
        return a.ctypes.data_as(D)

    def call() -> np.ndarray:
        c_state[:] = 0.0
        c_x[:] = 0.0
        f(ptr(c_state), ptr(ctrl.params), ptr(c_x), ptr(plant.p), Ad[0, 0], Bd[0, 0],
          ptr(ref), n, ptr(c_in), ptr(c_out), ptr(c_noise), ptr(c_off), ptr(c_q), dt_,
          float(plant.divergence_limit[0]), *map(ptr, c_outs))
        return c_outs[1]

    call.lib = lib  # keep the library loaded as long as the callable lives
    return call, n


def kernel_vs_cpp(reps: int) -> dict[str, Any]:
    plant, ctrl, ref, dt_ = fig514_setup()
    n = ref.shape[0]
    Ad, Bd = zoh(plant.A, plant.B, dt_)
    z = np.zeros
    with tempfile.TemporaryDirectory() as tmp:
        cpp, _ = cpp_reference(Path(tmp))
        sizes = (plant.nx, plant.nu, plant.ny, 1, len(ctrl.log_names), 2, 4, len(plant.p))
        loop = engine.kernel(ctrl.step, plant.rhs, plant.output, sizes, plant.linear,
                             plant.rk4_step)
        nb_state, nb_x = z(2), z(1)
        nb_outs = [z((n, 1)), z((n, 3)), z((n, 3)), z((n, 1)), z((n, 1)), z((n, 3))]
        nb_args = (nb_state, ctrl.params, nb_x, plant.p, Ad, Bd, 1, ref, z((n, 1)),
                   z((n, 3)), z((n, 3)), z(3), z(3), 0, 0, dt_, plant.divergence_limit,
                   z((1, 1)), z((1, 3)), *nb_outs)

        def numba() -> Any:
            nb_state[:] = 0.0
            nb_x[:] = 0.0
            return loop.closed_loop(*nb_args)

        y_cpp = cpp()
        numba()
        same = bool(np.array_equal(y_cpp, nb_outs[1]))  # Y: the same arithmetic
        tc, tn = [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            cpp()
            tc.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            numba()
            tn.append(time.perf_counter() - t0)
    ratios = [a / b for a, b in zip(tn, tc, strict=True)]
    return {"steps": n, "cpp_ns_per_step": _stats([t / n * 1e9 for t in tc]),
            "kernel_ns_per_step": _stats([t / n * 1e9 for t in tn]),
            "kernel_over_cpp": _stats(ratios), "bit_identical_y": same}


def plain_python_fig514(ref: np.ndarray, params: np.ndarray, pp: np.ndarray,
                        dt_: float) -> list[float]:
    """fig. 5.14 in plain Python floats: the same arithmetic as the kernel, y stored."""
    F_1, v_max, a_f, h = (float(v) for v in params)
    k, d, F_v, K_a = (float(v) for v in pp)
    x = x_f = y_m = 0.0
    out = []
    for r in ref[:, 0].tolist():
        y = x
        e = r - (y - y_m)
        x_f = a_f * x_f + (1.0 - a_f) * e  # C_0 (5.24)
        v = max(-v_max, min(v_max, F_1 * (x_f - y)))  # (5.21), (5.17)
        y_m = y_m + h * max(-v_max, min(v_max, F_1 * (x_f - y_m)))
        g = F_v * v / K_a  # the velocity loop of fig. 4.11 (no dead zone: d = 0)
        volt = (g + F_v * k * d) / (1.0 + F_v * k) if g > d else g
        x = x + h * k * volt
        out.append(y)
    return out


def run_vs_python(reps: int) -> dict[str, Any]:
    plant, ctrl, ref, dt_ = fig514_setup()
    sims.run("fig5.14")
    tr, tp = [], []
    for _ in range(reps):
        t0 = time.perf_counter()
        sims.run("fig5.14")
        tr.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        plain_python_fig514(ref, ctrl.params, plant.p, dt_)
        tp.append(time.perf_counter() - t0)
    return {"run_ms": _stats([t * 1e3 for t in tr]),
            "plain_python_ms": _stats([t * 1e3 for t in tp]),
            "python_over_run": _stats([b / a for a, b in zip(tr, tp, strict=True)])}


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _tree_cpu_seconds(root: int) -> float:
    """CPU time (user + system) so far of process ``root`` and all its descendants."""
    parent: dict[int, int] = {}
    cpu: dict[int, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:  # the process ended meanwhile
            continue
        pid = int(stat.parent.name)
        parent[pid] = int(fields[1])
        cpu[pid] = (int(fields[11]) + int(fields[12])) / tick
    total, todo = 0.0, [root]
    while todo:
        pid = todo.pop()
        total += cpu.get(pid, 0.0)
        todo.extend(child for child, ppid in parent.items() if ppid == pid)
    return total


def _wait_until_idle(root: int, limit_s: float = 180.0) -> float:
    """Wait until the server and its workers have finished warming up; seconds waited.

    The first answer comes before every worker of both pools and the grading worker has
    compiled and warmed, and a warming worker takes a core of this 2-core machine: timing
    then measures the warm-up, not a request. A lab's server is up long before the
    first click, so the round trip is timed once the tree uses < 5 % CPU over a second.
    """
    t0 = time.monotonic()
    before = _tree_cpu_seconds(root)
    while time.monotonic() - t0 < limit_s:
        time.sleep(1.0)
        now = _tree_cpu_seconds(root)
        if now - before < 0.05:
            break
        before = now
    return time.monotonic() - t0


def http_vs_python(reps: int) -> dict[str, Any]:
    plant, ctrl, ref, dt_ = fig514_setup()
    port = _free_port()
    with tempfile.TemporaryDirectory() as data:
        env = {**os.environ, "CONTROL_LAB_WARM": "fig5.14"}
        proc = subprocess.Popen([sys.executable, "-m", "app", "--port", str(port),
                                 "--data-dir", data], cwd=ROOT, env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
            body = json.dumps({}).encode()
            deadline = time.monotonic() + 180
            while True:
                try:
                    conn.request("POST", "/api/scenarios/fig5.14/run", body,
                                 {"Content-Type": "application/json"})
                    resp = conn.getresponse()
                    payload = resp.read()
                    if resp.status == 200:
                        break
                except OSError:
                    conn.close()
                    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
                if time.monotonic() > deadline:
                    raise RuntimeError("server did not answer")
                time.sleep(0.5)
            settled_s = _wait_until_idle(proc.pid)
            th, tp = [], []
            for _ in range(reps):
                t0 = time.perf_counter()
                conn.request("POST", "/api/scenarios/fig5.14/run", body,
                             {"Content-Type": "application/json"})
                payload = conn.getresponse().read()
                th.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                plain_python_fig514(ref, ctrl.params, plant.p, dt_)
                tp.append(time.perf_counter() - t0)
        finally:
            proc.terminate()
            proc.wait(10)
    return {"http_ms": _stats([t * 1e3 for t in th]),
            "plain_python_ms": _stats([t * 1e3 for t in tp]),
            "http_speedup_over_python": _stats([b / a for a, b in zip(th, tp, strict=True)]),
            "response_bytes": len(payload), "server_settled_after_s": settled_s}


def first_run(reps: int) -> dict[str, Any]:
    code = "import sims; sims.run('fig5.14')"
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)  # warm the cache
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)
        times.append(time.perf_counter() - t0)
    return {"first_run_s": _stats(times)}


def machine() -> dict[str, Any]:
    cpu = "unknown"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
    import numba

    gxx = subprocess.run(["g++", "--version"], capture_output=True, text=True).stdout
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "g++": gxx.splitlines()[0] if gxx else None,
            "loadavg_1_5_15": list(os.getloadavg())}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=40)
    ap.add_argument("--no-http", action="store_true", help="skip the HTTP round trip")
    args = ap.parse_args(argv)
    result: dict[str, Any] = {"date": dt.datetime.now().isoformat(timespec="minutes"),
                              "machine": machine(), "targets": TARGETS}
    result["kernel"] = kernel_vs_cpp(args.reps)
    result["run"] = run_vs_python(args.reps)
    if not args.no_http:
        result["http"] = http_vs_python(args.reps)
    result["first_run"] = first_run(max(3, args.reps // 8))
    result["machine"]["loadavg_end"] = list(os.getloadavg())
    k, r = result["kernel"], result["run"]
    met = {"kernel_over_cpp": k["kernel_over_cpp"]["median"] <= TARGETS["kernel_over_cpp"],
           "run_ms": r["run_ms"]["median"] <= TARGETS["run_ms"],
           "first_run_s": result["first_run"]["first_run_s"]["median"]
           <= TARGETS["first_run_s"]}
    if "http" in result:
        met["http_speedup_over_python"] = (result["http"]["http_speedup_over_python"]["median"]
                                           >= TARGETS["http_speedup_over_python"])
    result["met"] = met
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / f"engine-{dt.date.today().isoformat()}.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"kernel {k['kernel_ns_per_step']['median']:.1f} ns/step, C++ "
          f"{k['cpp_ns_per_step']['median']:.1f} ns/step: ratio "
          f"{k['kernel_over_cpp']['median']:.2f} (target ≤ 2), same y: {k['bit_identical_y']}")
    print(f"sims.run {r['run_ms']['median']:.2f} ms (target ≤ 3), plain Python "
          f"{r['plain_python_ms']['median']:.1f} ms ({r['python_over_run']['median']:.0f}×)")
    if "http" in result:
        h = result["http"]
        print(f"HTTP {h['http_ms']['median']:.2f} ms, {h['response_bytes']} B: "
              f"{h['http_speedup_over_python']['median']:.1f}× the plain Python loop "
              f"(target ≥ 5)")
    print(f"first run after import {result['first_run']['first_run_s']['median']:.2f} s "
          f"(target ≤ 2)")
    print(f"targets met: {met} -> {out}")
    return 0 if math.isfinite(k["kernel_over_cpp"]["median"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
