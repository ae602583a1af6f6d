"""Server-side run time of every scenario, and fig. 5.14 against a python-control baseline.

Run with ``make bench`` (or ``.venv/bin/python bench/bench_scenarios.py``). Writes
``bench/results/scenarios-<date>.json`` and rewrites ``bench/results/README.md``.

What is timed
-------------
* ``sims.run(id, max_points=2000)`` — everything the API does for one run request except
  JSON encoding: validation, build, closed-loop simulation, the sampled-loop stability
  check, metrics on every sample and decimation. One warm-up call first (numba loads or
  compiles its kernels), then ``--reps`` timed calls. Frequency-kind scenarios have no
  time steps and are timed in a separate table, as are static-kind ones (a fit, fig9.9).
* The same call as a slider move makes it: the sampled-loop stability check is cached by
  the plant's and controller's parameters (:func:`sims.runner.sampled_loop_stable`), which
  a repeated call hits and a moved slider never does; so each rep is also timed with that
  cache emptied first (``slider_*`` keys). The target holds for both.
* The baseline: the same fig. 5.14 closed loop (IMC around the saturated P loop) as one
  continuous-time ``control.nlsys`` with state ``[y, y_M, x_f]``, simulated by
  ``control.input_output_response`` on the same 1 ms grid (``t_eval``). Several solver
  settings are timed; the speedup is taken against the fastest one that matches our
  result to within the accuracy bound (``ACCURACY_BOUND``).

Benchmarks are never timed assertions in the test suite: this script reports, and says
whether the targets are met, but exits 0 either way (non-zero only if it crashes).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import sims  # noqa: E402
from sims import runner  # noqa: E402

RESULTS = ROOT / "bench" / "results"
TARGET_MEDIAN_S = 0.005  # every time scenario, median server-side run time
TARGET_FIG514_S = 0.003  # fig5.14
TARGET_SPEEDUP = 20.0  # vs python-control at matching accuracy
ACCURACY_BOUND = 1e-4  # m: max |y_ours - y_baseline| for a baseline run to count as matching

# fig. 5.14 defaults, read off sims/scenarios/ch5.py and sims/design/cart.py (F_1 = 1/T)
FIG514 = {"T": 0.5, "T_f": 0.5, "v_max": 0.015, "a0": 0.02, "omega": 0.25}

# python-control solver settings timed for the baseline (name, method, solve_ivp kwargs)
BASELINE_CONFIGS: list[tuple[str, str, dict[str, float]]] = [
    ("RK45 default tolerances", "RK45", {}),
    ("RK45 rtol=1e-5 atol=1e-8", "RK45", {"rtol": 1e-5, "atol": 1e-8}),
    ("RK45 rtol=1e-7 atol=1e-9", "RK45", {"rtol": 1e-7, "atol": 1e-9}),
    ("LSODA rtol=1e-8 atol=1e-10", "LSODA", {"rtol": 1e-8, "atol": 1e-10}),
    ("RK45 max_step=1 ms", "RK45", {"max_step": 1e-3}),
]


def _stats(samples: list[float]) -> dict[str, float]:
    a = np.asarray(samples)
    return {
        "median_s": float(np.median(a)),
        "p10_s": float(np.percentile(a, 10)),
        "p90_s": float(np.percentile(a, 90)),
        "min_s": float(a.min()),
        "max_s": float(a.max()),
        "mean_s": float(a.mean()),
        "stdev_s": float(statistics.stdev(samples)) if len(samples) > 1 else 0.0,
        "reps": len(samples),
    }


def _time(fn, reps: int) -> list[float]:
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def bench_scenarios(reps: int, cpp: Any = None) -> list[dict[str, Any]]:
    """Every scenario's ``sims.run``; ``cpp()`` (fig5.14's C++ loop) timed between reps."""
    rows = []
    for sc in sims.list_scenarios():
        kind = getattr(sc, "kind", "time")

        def call(sid=sc.id):
            return sims.run(sid, max_points=2000)

        t0 = time.perf_counter()
        first = call()
        warmup = time.perf_counter() - t0
        samples, moved, ref = [], [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            call()
            samples.append(time.perf_counter() - t0)
            runner._STABILITY.clear()  # as after a slider move: new parameters, no hit
            t0 = time.perf_counter()
            call()
            moved.append(time.perf_counter() - t0)
            if cpp is not None:
                t0 = time.perf_counter()
                cpp()
                ref.append(time.perf_counter() - t0)
        row: dict[str, Any] = {
            "id": sc.id, "chapter": sc.chapter, "method": getattr(sc, "method", ""),
            "kind": kind, "duration_s": sc.duration, "dt_s": sc.dt,
            "steps": int(round(sc.duration / sc.dt)) + 1 if kind == "time" else None,
            "first_call_s": warmup, "stable": bool(first.metrics.get("stable", True)),
            **_stats(samples),
        }
        if ref:  # the same load: per-rep ratio to the C++ reference loop
            row["cpp_fig514_median_s"] = float(np.median(ref))
            row["over_cpp_fig514"] = float(np.median(np.array(samples) / np.array(ref)))
        row.update({f"slider_{k}": v for k, v in _stats(moved).items()})
        if kind == "time":
            target = TARGET_FIG514_S if sc.id == "fig5.14" else TARGET_MEDIAN_S
            row["target_median_s"] = target
            row["meets_target"] = max(row["median_s"], row["slider_median_s"]) <= target
        rows.append(row)
        print(f"  {sc.id:10s} {kind:9s} median {row['median_s'] * 1e3:7.2f} ms "
              f"(p10 {row['p10_s'] * 1e3:.2f}, p90 {row['p90_s'] * 1e3:.2f}; slider move "
              f"{row['slider_median_s'] * 1e3:.2f}; first call {warmup:.2f} s)", flush=True)
    return rows


def fig514_baseline_system():
    """fig. 5.13/5.14 as one continuous-time python-control nlsys, state [y, y_M, x_f].

    Plant ẏ = v_0 (5.1); P loop v_0 = sat(F_1 (x_f − y), v_max) (5.17), (5.21); the
    internal model y_M' = sat(F_1 (x_f − y_M), v_max); the IMC filter
    x_f = C_0(s)[r − (y − y_M)] with C_0 = 1/(T_f s + 1) (5.24).
    """
    import control as ct

    def sat(v: float, v_max: float) -> float:
        return min(max(v, -v_max), v_max)

    def updfcn(t, x, u, p):
        y, y_m, x_f = x
        r = u[0]
        return [
            sat(p["F_1"] * (x_f - y), p["v_max"]),
            sat(p["F_1"] * (x_f - y_m), p["v_max"]),
            (r - (y - y_m) - x_f) / p["T_f"],
        ]

    def outfcn(t, x, u, p):
        return x[0:1]

    params = {"F_1": 1.0 / FIG514["T"], "T_f": FIG514["T_f"], "v_max": FIG514["v_max"]}
    sys_ = ct.nlsys(updfcn, outfcn, inputs=["r"], outputs=["y"], states=["y", "y_M", "x_f"],
                    params=params, name="imc_p_loop")
    return sys_, params


def bench_baseline(reps: int, skip_slow: bool) -> dict[str, Any]:
    import control as ct

    sc = sims.get_scenario("fig5.14")
    ours = sims.run("fig5.14", max_points=None)
    y_ours = np.asarray(ours.signals["y"])
    t = np.asarray(ours.t)
    r = FIG514["a0"] * np.sign(np.sin(FIG514["omega"] * t))  # (5.19)
    # the same reference the scenario feeds the controller
    assert np.allclose(r, ours.signals["r"]), "fig5.14 reference differs from (5.19)"
    sys_, params = fig514_baseline_system()

    configs = []
    for name, method, kw in BASELINE_CONFIGS:
        if skip_slow and kw.get("max_step", 1.0) < 1e-2:
            continue

        def call(method=method, kw=kw):
            return ct.input_output_response(sys_, t, r, [0.0, 0.0, 0.0], params=params,
                                            t_eval=t, solve_ivp_method=method,
                                            solve_ivp_kwargs=dict(kw))

        res = call()
        y_base = np.asarray(res.outputs).ravel()
        err = float(np.max(np.abs(y_base - y_ours)))
        # interleave our run with each baseline run, so both see the same machine load
        samples, paired = [], []
        for _ in range(reps):
            samples += _time(call, 1)
            paired += _time(lambda: sims.run("fig5.14", max_points=2000), 3)
        row = {"name": name, "ours_interleaved_median_s": float(np.median(paired)),
               "solve_ivp_method": method, "solve_ivp_kwargs": kw,
               "max_abs_dy_m": err, "matches": err <= ACCURACY_BOUND, **_stats(samples)}
        configs.append(row)
        print(f"  python-control {name:28s} median {row['median_s']:6.3f} s  "
              f"max|Δy| {err:.2e} m  {'matches' if row['matches'] else 'INACCURATE'}",
              flush=True)
    return {"scenario": "fig5.14", "steps": len(t), "dt_s": sc.dt, "duration_s": sc.duration,
            "params": {**FIG514, "F_1": params["F_1"]}, "accuracy_bound_m": ACCURACY_BOUND,
            "configs": configs}


def machine() -> dict[str, Any]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import control
    import numba
    import scipy

    return {
        "cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
        "python": platform.python_version(), "numpy": np.__version__,
        "scipy": scipy.__version__, "numba": numba.__version__,
        "control": control.__version__,
        "loadavg_1_5_15": list(os.getloadavg()),
        "openblas_env": {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
                         if k in os.environ},
    }


def _ms(s: float) -> str:
    return f"{s * 1e3:.1f}"


def _worst(row: dict[str, Any]) -> float:
    """The slower median of a row: repeated call or slider move (older files: the first)."""
    return max(row["median_s"], row.get("slider_median_s", 0.0))


def summarize(result: dict[str, Any]) -> dict[str, Any]:
    rows = result["scenarios"]
    timed = [r for r in rows if r.get("target_median_s") is not None]
    base = result["baseline"]
    ours = next(r for r in rows if r["id"] == "fig5.14")
    matching = [c for c in base["configs"] if c["matches"]]
    best = min(matching, key=lambda c: c["median_s"]) if matching else None
    # ours timed interleaved with the baseline runs (same load), not the table's median
    speedup = best["median_s"] / best["ours_interleaved_median_s"] if best else math.nan
    return {
        "all_within_target": bool(timed) and all(r["meets_target"] for r in timed),
        "worst_median_s": max((_worst(r) for r in timed), default=math.nan),
        "worst_scenario": max(timed, key=_worst)["id"] if timed else None,
        "fig514_median_s": best["ours_interleaved_median_s"] if best else ours["median_s"],
        "baseline_best_matching": best["name"] if best else None,
        "baseline_best_matching_median_s": best["median_s"] if best else None,
        "baseline_max_abs_dy_m": best["max_abs_dy_m"] if best else None,
        "speedup_vs_best_matching_baseline": speedup,
        "speedup_meets_target": bool(best) and speedup >= TARGET_SPEEDUP,
        # min/min is less sensitive to other load on a shared machine than median/median
        "speedup_min_vs_min": best["min_s"] / ours["min_s"] if best else math.nan,
    }


def write_readme(result: dict[str, Any], json_name: str) -> str:
    m, s, base = result["machine"], result["summary"], result["baseline"]
    yes = {True: "**met**", False: "**NOT met**"}
    lines = [
        "# Benchmark results",
        "",
        f"Latest run: {result['date']} (raw data: [`{json_name}`]({json_name})). "
        "Produced by `make bench` (`bench/bench_scenarios.py`); older JSON files are kept "
        "for comparison.",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores; Python {m['python']}, numpy "
        f"{m['numpy']}, scipy {m['scipy']}, numba {m['numba']}, python-control "
        f"{m['control']}; {m['platform']}. Load average at the end (1/5/15 min): "
        + "/".join(f"{x:.1f}" for x in m["loadavg_1_5_15"]) + ".",
        "",
        "## Server-side run time per scenario",
        "",
        f"`sims.run(id, max_points=2000)` after one warm-up call, {result['reps']} "
        "repetitions: validation, build, closed-loop simulation, sampled-loop stability "
        "check, metrics on every sample, decimation (no JSON encoding, no HTTP).",
        "",
        "| scenario | method | steps | median [ms] | p10–p90 [ms] | min [ms] "
        "| slider move [ms] | first call [s] | ÷ C++ fig5.14 | within target |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in result["scenarios"]:
        if r["kind"] != "time":
            continue
        ok = ("yes" if r["meets_target"] else "**no**") if "meets_target" in r else "–"
        lines.append(
            f"| {r['id']} | {r['method']} | {r['steps']} | {_ms(r['median_s'])} | "
            f"{_ms(r['p10_s'])}–{_ms(r['p90_s'])} | {_ms(r['min_s'])} | "
            f"{_ms(r['slider_median_s'])} | "
            f"{r['first_call_s']:.2f} | {r.get('over_cpp_fig514', math.nan):.1f} | {ok} |")
    freq = [r for r in result["scenarios"] if r["kind"] != "time"]
    if freq:
        lines += ["", "Frequency- and static-kind scenarios (no time steps: a Bode plot, a fit "
                  "to the lecture's data):", "",
                  "| scenario | kind | median [ms] | p10–p90 [ms] |", "|---|---|---:|---:|"]
        lines += [f"| {r['id']} | {r['kind']} | {_ms(r['median_s'])} | "
                  f"{_ms(r['p10_s'])}–{_ms(r['p90_s'])} |" for r in freq]
    lines += [
        "",
        "'slider move' is the median of the same call with the sampled-loop stability "
        "check's cache emptied first, as every call after a moved slider finds it; the "
        "target holds for both medians. "
        "'first call' is the warm-up: numba loads its on-disk cache (or compiles, the first "
        "time on a machine, several seconds) and the scenario module is imported. "
        "'÷ C++ fig5.14' is each run's time over that of fig5.14's closed loop written in "
        "C++ (`bench/cpp/fig5_14_loop.cpp`, g++ -O2) run right after it: a ratio to a fixed "
        "amount of native work on the same machine under the same load. Targets: every "
        f"scenario ≤ {TARGET_MEDIAN_S * 1e3:g} ms, fig5.14 ≤ {TARGET_FIG514_S * 1e3:g} ms "
        "median; the engine against C++ and a plain Python loop side by side: "
        "`engine-<date>.json` (`bench/bench_engine.py`).",
        "",
        "## fig. 5.14 against python-control",
        "",
        "The same closed loop (IMC around the saturated P loop, figs. 5.13/5.14): plant "
        "ẏ = v₀, v₀ = sat(F₁(x_f − y), v_max), internal model "
        "ẏ_M = sat(F₁(x_f − y_M), v_max), x_f = C₀(s)[r − (y − y_M)], C₀ = 1/(T_f s + 1); "
        f"F₁ = 1/T = {base['params']['F_1']:g}, v_max = {base['params']['v_max']:g} m/s, "
        f"T_f = {base['params']['T_f']:g} s, r = {base['params']['a0']:g}·sgn(sin "
        f"{base['params']['omega']:g}t), {base['duration_s']:g} s at Δt = 1 ms "
        f"({base['steps']} samples). Baseline: one `control.nlsys` with state "
        "[y, y_M, x_f], `control.input_output_response(..., t_eval=<the 1 ms grid>)`, "
        f"{result['baseline_reps']} repetitions per setting. Accuracy: max |y_ours − "
        f"y_baseline| over all samples; a setting matches when it is ≤ "
        f"{base['accuracy_bound_m']:g} m.",
        "",
        "| python-control setting | median [s] | p10–p90 [s] | max abs Δy [m] | matches |",
        "|---|---:|---:|---:|---|",
    ]
    for c in base["configs"]:
        lines.append(f"| {c['name']} | {c['median_s']:.3f} | {c['p10_s']:.3f}–"
                     f"{c['p90_s']:.3f} | {c['max_abs_dy_m']:.1e} | "
                     f"{'yes' if c['matches'] else '**no**'} |")
    lines += [
        "",
        "The ~5e-6 m left with every tight setting is the model difference, not solver "
        "error: ours is the sampled controller the Arduino runs (IMC filter discretized "
        "exactly per sample, internal model and P loop held over each 1 ms), the baseline "
        "is the continuous-time loop. With its default tolerances RK45 steps across the "
        "square-wave edges and misses by ~6e-4 m, so it does not count as matching.",
        "",
        "## Targets",
        "",
        f"* Every scenario ≤ {TARGET_MEDIAN_S * 1e3:g} ms median server-side (fig5.14 ≤ "
        f"{TARGET_FIG514_S * 1e3:g} ms): {yes[s['all_within_target']]} (worst median "
        f"{_ms(s['worst_median_s'])} ms, {s['worst_scenario']}).",
    ]
    if s["baseline_best_matching"]:
        lines.append(
            f"* ≥ {TARGET_SPEEDUP:g}× faster than python-control at matching accuracy: "
            f"{yes[s['speedup_meets_target']]} — fig5.14 {_ms(s['fig514_median_s'])} ms vs "
            f"{s['baseline_best_matching_median_s']:.3f} s ({s['baseline_best_matching']}, "
            f"the fastest matching setting), "
            f"**{s['speedup_vs_best_matching_baseline']:.0f}×** median/median "
            f"({s['speedup_min_vs_min']:.0f}× min/min); max |Δy| = "
            f"{s['baseline_max_abs_dy_m']:.1e} m.")
    else:
        lines.append("* speedup: no python-control setting matched within the bound.")
    lines += [
        "",
        "The comparison is conservative for python-control: our time includes the metrics, "
        "the stability check and decimation, the baseline's only the integration. Our time "
        "in the speedup is measured interleaved with the baseline runs (3 of ours after "
        "each of theirs), so both see the same load. The "
        "machine is shared (2 cores, other work running), so medians move by ±30 % between "
        "runs; compare p10/min across runs, and rerun before reading much into a change.",
        "",
    ]
    return "\n".join(lines)


def update_readme_summary(result: dict[str, Any], readme: Path = ROOT / "README.md") -> bool:
    """Rewrite the table between the ``bench-summary`` markers of the top-level README."""
    start, end = "<!-- bench-summary -->", "<!-- /bench-summary -->"
    if not readme.exists():
        return False
    text = readme.read_text()
    if start not in text or end not in text:
        return False
    s = result["summary"]
    rows = [f"Run of {result['date']} on {result['machine']['cpu']} "
            f"({result['machine']['cores']} cores), median of {result['reps']}:", "",
            "| scenario | steps | median [ms] | p10–p90 [ms] | slider move [ms] "
            "| within target |",
            "|---|---:|---:|---:|---:|---|"]
    for r in result["scenarios"]:
        if r["kind"] != "time":
            continue
        ok = ("yes" if r["meets_target"] else "**no**") if "meets_target" in r else "–"
        rows.append(f"| {r['id']} | {r['steps']} | {_ms(r['median_s'])} | "
                    f"{_ms(r['p10_s'])}–{_ms(r['p90_s'])} | {_ms(r['slider_median_s'])} | "
                    f"{ok} |")
    if s["baseline_best_matching"]:
        rows += ["", f"fig5.14 vs python-control ({s['baseline_best_matching']}, the fastest "
                 f"setting within {ACCURACY_BOUND:g} m): "
                 f"{s['baseline_best_matching_median_s']:.3f} s vs "
                 f"{_ms(s['fig514_median_s'])} ms, **{s['speedup_vs_best_matching_baseline']:.0f}× "
                 f"faster** (target ≥ {TARGET_SPEEDUP:g}×: "
                 f"{'met' if s['speedup_meets_target'] else 'NOT met'}), max |Δy| = "
                 f"{s['baseline_max_abs_dy_m']:.1e} m. Every scenario ≤ "
                 f"{TARGET_MEDIAN_S * 1e3:g} ms median (fig5.14 ≤ {TARGET_FIG514_S * 1e3:g} "
                 f"ms): {'met' if s['all_within_target'] else 'NOT met'}."]
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    readme.write_text(head + start + "\n" + "\n".join(rows) + "\n" + end + tail)
    return True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=30, help="timed runs per scenario")
    ap.add_argument("--baseline-reps", type=int, default=3, help="timed runs per setting")
    ap.add_argument("--quick", action="store_true",
                    help="skip the slow max_step baseline, 5 reps; writes no files")
    args = ap.parse_args(argv)
    if args.quick:
        args.reps, args.baseline_reps = 5, 1

    print(f"scenarios ({args.reps} reps each after one warm-up):", flush=True)
    import tempfile

    from bench_engine import cpp_reference

    with tempfile.TemporaryDirectory() as tmp:
        cpp, _ = cpp_reference(Path(tmp))
        rows = bench_scenarios(args.reps, cpp)
    print(f"baseline ({args.baseline_reps} reps each):", flush=True)
    base = bench_baseline(args.baseline_reps, skip_slow=args.quick)
    now = dt.datetime.now()
    result: dict[str, Any] = {
        "date": now.strftime("%Y-%m-%d %H:%M"), "reps": args.reps,
        "baseline_reps": args.baseline_reps, "machine": machine(), "scenarios": rows,
        "baseline": base,
    }
    result["summary"] = summarize(result)
    s = result["summary"]
    print(f"every scenario within target: {'met' if s['all_within_target'] else 'NOT met'} "
          f"(worst {s['worst_median_s'] * 1e3:.1f} ms, {s['worst_scenario']}); speedup vs "
          f"python-control "
          f"{s['speedup_vs_best_matching_baseline']:.0f}× "
          f"({'met' if s['speedup_meets_target'] else 'NOT met'}, target ≥ "
          f"{TARGET_SPEEDUP:g}×)")
    if args.quick:
        return 0
    RESULTS.mkdir(parents=True, exist_ok=True)
    json_name = f"scenarios-{now:%Y-%m-%d}.json"
    (RESULTS / json_name).write_text(json.dumps(result, indent=2) + "\n")
    (RESULTS / "README.md").write_text(write_readme(result, json_name))
    print(f"wrote bench/results/{json_name} and bench/results/README.md")
    if update_readme_summary(result):
        print("updated the benchmark table in README.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
