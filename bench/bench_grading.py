"""Grading latency per answer kind, and how fast hostile answers are rejected.

Run with ``.venv/bin/python bench/bench_grading.py`` (``--reps N``, default 100). Writes
``bench/results/grading-<date>.json`` and prints a table.

What is timed
-------------
* ``exercises.grade(answer, kind, key)`` — parse, build sympy objects, numeric
  comparison (and slip detection for wrong answers) — for a correct and a wrong answer of
  every kind, warm: a few untimed calls first, then ``--reps`` timed calls.
* The symbolic fallback (an answer the numeric check cannot decide, settled by ``simplify``
  in the worker process), with the worker already started.
* ``parse`` of each hostile input until it is rejected.

Benchmarks are never timed assertions in the test suite; this script only reports.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.services import grading_worker  # noqa: E402
from exercises import (  # noqa: E402
    ChoiceAnswer,
    EquationAnswer,
    ExpressionAnswer,
    FreeTextAnswer,
    FunctionOfTAnswer,
    MatrixAnswer,
    MatrixPropertyAnswer,
    NumberAnswer,
    NumberSetAnswer,
    ParseError,
    PolynomialAnswer,
    RationalFunctionAnswer,
    SelfCheckAnswer,
    SymbolSpec,
    TrueFalseAnswer,
    grade,
    parse,
    pole_placement,
    specs,
)

RESULTS = ROOT / "bench" / "results"


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_info() -> dict[str, Any]:
    """Date and machine of a grading benchmark run (this one's and grading_fixtures')."""
    return {"date": dt.date.today().isoformat(), "cpu": _cpu_model(), "cores": os.cpu_count(),
            "python": platform.python_version(), "sympy": sp.__version__,
            "numpy": np.__version__, "platform": platform.platform()}


def _stats(samples: list[float]) -> dict[str, float]:
    a = np.asarray(samples)
    return {"p50_ms": float(np.percentile(a, 50) * 1e3),
            "p95_ms": float(np.percentile(a, 95) * 1e3),
            "max_ms": float(a.max() * 1e3), "reps": len(samples)}


def _time(fn: Callable[[], Any], reps: int, warm: int = 3) -> list[float]:
    for _ in range(warm):
        fn()
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _cases() -> list[tuple[str, str, Any, Any, str]]:
    """(label, answer, kind, key, expected verdict)."""
    wn, z, s, t, T, k = sp.symbols("omega_n zeta s t T k")
    g2 = wn**2 / (s**2 + 2 * z * wn * s + wn**2)
    rf = RationalFunctionAnswer(symbols=specs("omega_n", "zeta", "s", domain="positive"))
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    prop = MatrixPropertyAnswer(check=pole_placement(A, B, [-2, -3]), shape=(1, 2))
    mat = MatrixAnswer(symbols=specs("omega_n", domain="positive"))
    eq = EquationAnswer(symbols=specs("omega_n", "zeta", "s", domain="positive"))
    return [
        ("number", "1/sqrt(2)", NumberAnswer(), 1 / np.sqrt(2), "correct"),
        ("number (wrong, slip)", "-0.7071", NumberAnswer(), 1 / np.sqrt(2), "incorrect"),
        ("expression", "sqrt(k)/sqrt(T)",
         ExpressionAnswer(symbols=specs("k", "T", domain="positive")),
         sp.sqrt(k / T), "correct"),
        ("rational function", "1/((s/wn)^2 + 2 zeta s/wn + 1)", rf, g2, "correct"),
        ("rational function (wrong)", "-ω_n²/(s²+2ζω_n s+ω_n²)", rf, g2, "incorrect"),
        ("polynomial", "(s+1)(s+2)(s+3)", PolynomialAnswer(symbols=specs("s")),
         s**3 + 6 * s**2 + 11 * s + 6, "correct"),
        ("function of t", "1-e^(-t/T)",
         FunctionOfTAnswer(symbols=specs("T", "t", domain="positive")),
         1 - sp.exp(-t / T), "correct"),
        ("number set (poles)", "-3, -1±2j", NumberSetAnswer(), [-1 + 2j, -1 - 2j, -3],
         "correct"),
        ("number set (one wrong)", "-4, -1±2j", NumberSetAnswer(), [-1 + 2j, -1 - 2j, -3],
         "partial"),
        ("vector (symbolic)", "[2wn; 2wn^2]", mat, sp.Matrix([2 * wn, 2 * wn**2]), "correct"),
        ("matrix 3x3 numeric", "[0 1 0; 0 0 1; -6 -11 -6]", MatrixAnswer(),
         np.array([[0, 1, 0], [0, 0, 1], [-6, -11, -6]]), "correct"),
        ("matrix by property (K)", "[6, 5]", prop, None, "correct"),
        ("equation", "2s^2 = -4 zeta wn s - 2wn^2", eq,
         sp.Eq(s**2 + 2 * z * wn * s + wn**2, 0), "correct"),
        ("true/false", "はい", TrueFalseAnswer(), True, "correct"),
        ("choice", "b", ChoiceAnswer(choices=("a", "b", "c")), "b", "correct"),
        ("free text", "位相余裕が小さいため", FreeTextAnswer(), None, "pending"),
        ("self-check", "done", SelfCheckAnswer(), wn**2, "self_check"),
        ("invalid (did you mean)", "omga_n^2/(s^2+1)", rf, g2, "invalid"),
    ]


HOSTILE: dict[str, str] = {
    "__import__('os').system('ls')": "__import__('os').system('ls')",
    "().__class__.__bases__": "().__class__.__bases__",
    "9^9^9^9": "9^9^9^9",
    "(((…1000 deep…)))": "(" * 1000 + "1" + ")" * 1000,
    "(((…60 deep…)))": "(" * 60 + "1" + ")" * 60,
    "100 kB answer": "s+" * 50_000 + "1",
    "foo(s)": "foo(s)",
    "'x'*10000": "x" * 10000,
    "'x'*1999 (one name)": "x" * 1999,
    "'x*'*600": "*".join(["x"] * 600),
    "(10^12)^100": "(10^12)^100",
    "10^abs(10^11)": "10^abs(10^11)",
    "((s^100)^100)^100": "((s^100)^100)^100",
    "11x11 matrix": "[" + "; ".join(" ".join("1" for _ in range(11)) for _ in range(11)) + "]",
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=100)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()

    t0 = time.perf_counter()
    worker = grading_worker.install()  # as the app grades: simplify in a process
    worker.warm_up()
    worker_start_s = time.perf_counter() - t0

    rows: list[dict[str, Any]] = []
    for label, ans, kind, key, want in _cases():
        r = grade(ans, kind, key)
        if r.verdict != want:
            raise SystemExit(f"{label}: verdict {r.verdict}, expected {want}")
        st = _stats(_time(lambda a=ans, k=kind, y=key: grade(a, k, y), args.reps))
        rows.append({"kind": label, "answer": ans, "verdict": r.verdict, **st})

    # symbolic fallback: numeric check overflows at every point, simplify settles it
    x = SymbolSpec("x", domain="positive")  # overflows at every positive point
    xs = sp.Symbol("x")
    tower = sp.exp(sp.exp(sp.exp(sp.exp(sp.exp(xs + 1)))))
    fb_kind = ExpressionAnswer(symbols=(x,), symbolic_timeout=10.0)
    fb_ans = "exp(exp(exp(exp(exp((x^2-1)/(x-1))))))"
    r = grade(fb_ans, fb_kind, tower)
    st = _stats(_time(lambda: grade(fb_ans, fb_kind, tower), max(10, args.reps // 5), warm=1))
    rows.append({"kind": "expression (symbolic fallback, warm worker)", "answer": fb_ans,
                 "verdict": r.verdict, **st})

    hostile: list[dict[str, Any]] = []
    sp_specs = specs("omega_n", "zeta", "s", "x", domain="positive")
    for label, text in HOSTILE.items():
        def rej(text: str = text) -> str:
            try:
                parse(text, sp_specs)
            except ParseError as e:
                return e.message
            return "ACCEPTED"
        msg = rej()
        st = _stats(_time(rej, 20, warm=1))
        hostile.append({"input": label, "chars": len(text), "rejected": msg != "ACCEPTED",
                        "message": msg, **st})
    worker.shutdown()

    info = {**machine_info(), "reps": args.reps, "symbolic_worker_start_s": worker_start_s}
    out = args.out or RESULTS / f"grading-{info['date']}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": info, "grading": rows, "hostile": hostile},
                              indent=2, ensure_ascii=False) + "\n", encoding="utf-8")

    print(f"{info['cpu']}, {info['cores']} cores, Python {info['python']}, "
          f"sympy {info['sympy']}; worker start {worker_start_s:.2f} s")
    print(f"\n{'answer kind':46s} {'verdict':11s} {'p50 ms':>8s} {'p95 ms':>8s}")
    for r_ in rows:
        print(f"{r_['kind']:46s} {r_['verdict']:11s} {r_['p50_ms']:8.2f} {r_['p95_ms']:8.2f}")
    print(f"\n{'hostile input':30s} {'rejected':8s} {'p50 ms':>8s} {'max ms':>8s}  message")
    for h in hostile:
        print(f"{h['input']:30s} {str(h['rejected']):8s} {h['p50_ms']:8.3f} {h['max_ms']:8.3f}"
              f"  {h['message'][:60]}")
    print(f"\nwrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
