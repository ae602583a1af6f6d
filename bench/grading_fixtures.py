"""Agreement with established graders' own test rows, and grading latency on those rows.

Run with ``.venv/bin/python bench/grading_fixtures.py`` (``--reps N``, default 3; ``--out``).
Writes ``bench/results/grading-fixtures-<date>.json`` and prints tables.

What it reports
---------------
* Agreement (issue 18): every row of ``tests/fixtures/grader/*.json`` (STACK answer-test
  fixtures, PrairieLearn sympy-helper tests; see that folder's README), by source and
  category: rows, in scope, agree, convention (a listed deliberate difference), known
  fault (a listed issue-18 item), disagree unexplained. Rows and lists are
  ``tests/grader_fixtures.py``, the same the CI test ``tests/test_grading_fixtures.py`` uses.
* Latency: ``exercises.grade(answer, kind, key)`` per in-scope row — one untimed call, then
  the median of ``--reps`` timed calls per row; p50 / p95 / max over rows, overall and per
  category. The symbolic fallback runs in-process (the default runner, no worker process).
* Reference, side by side in the same process on the same pairs: plain sympy,
  ``sympy.simplify(a - b) == 0`` with ``a`` the grader's own parse of the answer (so the
  reference never reads the student's text with sympy) and ``b`` the key; equations
  compare ``lhs - rhs``. Rows whose answer does not parse, and lists/sets, have no
  reference. A reference call is stopped after 10 s (SIGALRM) and counted as 10 s. Reported:
  its time (same statistics), grader/reference ratios, and its own agreement with the
  source on the same rows.

Benchmarks are never timed assertions in the test suite; this script only reports.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))

import grader_fixtures as gf  # noqa: E402
from bench_grading import machine_info  # noqa: E402  (one description of the machine)

from exercises import grade  # noqa: E402
from exercises.parser import ParseError, parse  # noqa: E402

RESULTS = ROOT / "bench" / "results"
REF_TIMEOUT_S = 10


def _stats(samples: list[float]) -> dict[str, float]:
    if not samples:
        return {"n": 0}
    a = np.asarray(samples)
    return {"n": len(samples), "p50_ms": float(np.percentile(a, 50) * 1e3),
            "p95_ms": float(np.percentile(a, 95) * 1e3), "max_ms": float(a.max() * 1e3),
            "mean_ms": float(a.mean() * 1e3)}


def _median_time(fn: Any, reps: int) -> float:
    fn()
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return float(np.median(out))


class _TimeoutError(Exception):
    pass


def _alarm(_sig: int, _frm: Any) -> None:
    raise _TimeoutError


def _reference_pair(row: dict[str, Any]) -> tuple[sp.Expr, sp.Expr] | None:
    """(answer as the grader parses it, key), as scalars, or None (no reference)."""
    if row["kind"] not in ("expression", "equation", "number"):
        return None
    kind = gf.kind_of(row)
    try:
        p = parse(row["answer"], kind.table, kind.limits)
    except ParseError:
        return None
    key = gf.key_of(row)
    if row["kind"] == "equation":
        if p.shape != "equation" or not isinstance(key, tuple):
            return None
        (al, ar), (kl, kr) = p.value, key
        return al - ar, kl - kr
    if p.shape != "scalar" or isinstance(key, (tuple, list)):
        return None
    return p.value, key


def _reference_verdict(a: sp.Expr, b: sp.Expr, equation: bool) -> str:
    if equation:  # same solutions up to a constant factor (the plain sympy way)
        r = sp.simplify(a / b) if b != 0 else sp.simplify(a)
        ok = (b == 0 and r == 0) or (b != 0 and r.is_number and r != 0)
        return "correct" if ok else "incorrect"
    return "correct" if sp.simplify(a - b) == 0 else "incorrect"


def _run_reference(pair: tuple[sp.Expr, sp.Expr], equation: bool, reps: int
                   ) -> tuple[str, float]:
    signal.signal(signal.SIGALRM, _alarm)
    verdict = "timeout"
    samples = []
    for k in range(reps + 1):  # the first call is the untimed warm-up
        signal.alarm(REF_TIMEOUT_S)
        t0 = time.perf_counter()
        try:
            verdict = _reference_verdict(*pair, equation)
        except _TimeoutError:
            verdict = "timeout"
        except Exception:  # noqa: BLE001 - a failing reference is just "error"
            verdict = "error"
        finally:
            signal.alarm(0)
        dt_ = time.perf_counter() - t0
        if verdict == "timeout":
            return verdict, float(REF_TIMEOUT_S)
        if k:
            samples.append(dt_)
    return verdict, float(np.median(samples))


def _git_head() -> str:
    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=10", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    started = time.perf_counter()

    rows = gf.load_rows()
    agreement: dict[tuple[str, str], Counter[str]] = defaultdict(Counter)
    per_row: list[dict[str, Any]] = []
    lat_all: list[float] = []
    lat_cat: dict[str, list[float]] = defaultdict(list)
    ref_all: list[float] = []
    ref_cat: dict[str, list[float]] = defaultdict(list)
    ratios: list[float] = []
    ref_agree: Counter[str] = Counter()
    for row in rows:
        c = agreement[(row["source"], row["category"])]
        c["rows"] += 1
        if row["scope"] != "in":
            c["out_of_scope"] += 1
            continue
        c["in_scope"] += 1
        o = gf.run_row(row)
        c[o.status] += 1
        kind, key = gf.kind_of(row), gf.key_of(row)
        t = _median_time(lambda r=row, k=kind, y=key: grade(r["answer"], k, y), args.reps)
        lat_all.append(t)
        lat_cat[row["category"]].append(t)
        rec: dict[str, Any] = {"id": row["id"], "category": row["category"],
                               "expected": row["expected"], "got": o.raw_verdict,
                               "status": o.status, "grade_ms": t * 1e3}
        if o.status == "known_fault":
            rec["item"] = gf.KNOWN_FAULTS[row["id"]][0]
        pair = _reference_pair(row)
        if pair is not None:
            rv, rt = _run_reference(pair, row["kind"] == "equation", args.reps)
            ref_all.append(rt)
            ref_cat[row["category"]].append(rt)
            ratios.append(t / rt if rt > 0 else float("nan"))
            ref_agree["rows"] += 1
            ref_agree["agree" if rv == row["expected"] else rv if rv in (
                "timeout", "error") else "disagree"] += 1
            ref_agree["grader_agree"] += o.agrees
            rec.update(reference=rv, reference_ms=rt * 1e3)
        per_row.append(rec)

    # tables
    by_source: dict[str, Counter[str]] = defaultdict(Counter)
    for (src, _cat), c in agreement.items():
        by_source[src].update(c)
    keys = ("rows", "out_of_scope", "in_scope", "agree", "convention", "known_fault",
            "disagree")
    agree_rows = [{"source": s, "category": cat, **{k: c.get(k, 0) for k in keys}}
                  for (s, cat), c in sorted(agreement.items())]
    src_rows = [{"source": s, **{k: c.get(k, 0) for k in keys}}
                for s, c in sorted(by_source.items())]
    total = Counter()
    for c in by_source.values():
        total.update(c)
    faults_by_item = Counter(gf.KNOWN_FAULTS[r["id"]][0] for r in per_row
                             if r["status"] == "known_fault")
    sum_g = sum(r["grade_ms"] for r in per_row if "reference_ms" in r)
    sum_r = sum(r["reference_ms"] for r in per_row if "reference_ms" in r)
    latency = {
        "all_rows": _stats(lat_all),
        "per_category": {cat: _stats(v) for cat, v in sorted(lat_cat.items())},
        "reference_simplify": {
            "rows": len(ref_all), **_stats(ref_all),
            "per_category": {cat: _stats(v) for cat, v in sorted(ref_cat.items())},
            "grader_over_reference_sum": sum_g / sum_r if sum_r else None,
            "grader_over_reference_median_of_rows": float(np.nanmedian(ratios))
            if ratios else None,
            "timeout_s": REF_TIMEOUT_S,
            "agreement_with_source": dict(ref_agree),
        },
    }
    sources = {n: d["source"] for n, d in gf.load_sources().items()}
    info = {
        **machine_info(),
        "commit": _git_head(),
        "reps": args.reps,
        "symbolic_runner": "in-process (exercises.symbolic default)",
        "load_avg": os.getloadavg(),
        "wall_s": None,
    }
    info["wall_s"] = time.perf_counter() - started
    out = args.out or RESULTS / f"grading-fixtures-{info['date']}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "machine": info, "sources": sources,
        "totals": {k: total.get(k, 0) for k in keys},
        "by_source": src_rows, "by_category": agree_rows,
        "known_faults_by_item": {str(k): v for k, v in sorted(faults_by_item.items())},
        "latency": latency, "rows": per_row,
    }, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")

    print(f"{info['cpu']}, {info['cores']} cores, Python {info['python']}, sympy "
          f"{info['sympy']}; {info['wall_s']:.0f} s")
    head = f"{'source / category':32s}" + "".join(f"{k[:11]:>12s}" for k in keys)
    print("\n" + head)
    for r in src_rows:
        print(f"{r['source']:32s}" + "".join(f"{r[k]:12d}" for k in keys))
    print()
    for r in agree_rows:
        if r["in_scope"]:
            print(f"{r['source'][:5] + ' ' + r['category']:32s}"
                  + "".join(f"{r[k]:12d}" for k in keys))
    print(f"\nknown faults by issue-18 item: {dict(sorted(faults_by_item.items()))}")
    la, rf = latency["all_rows"], latency["reference_simplify"]
    print(f"\ngrade(): {la['n']} rows, p50 {la['p50_ms']:.2f} ms, p95 {la['p95_ms']:.2f} ms, "
          f"max {la['max_ms']:.1f} ms")
    if ref_all:
        print(f"simplify reference: {rf['rows']} rows, p50 {rf['p50_ms']:.2f} ms, p95 "
              f"{rf['p95_ms']:.2f} ms, max {rf['max_ms']:.1f} ms; grader/reference "
              f"sum {rf['grader_over_reference_sum']:.3f}, median of rows "
              f"{rf['grader_over_reference_median_of_rows']:.3f}; reference agreement "
              f"{dict(ref_agree)}")
    print(f"\n{'category':28s} {'n':>4s} {'p50 ms':>8s} {'p95 ms':>8s} {'max ms':>8s}")
    for cat, st in latency["per_category"].items():
        print(f"{cat:28s} {st['n']:4d} {st['p50_ms']:8.2f} {st['p95_ms']:8.2f} "
              f"{st['max_ms']:8.1f}")
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
