"""Hostile answers are rejected quickly (< 1 s each: a safety bound, not a benchmark), the
process stays healthy, and the grading code never evaluates text."""

from __future__ import annotations

import ast
import time
from pathlib import Path

import pytest
import sympy as sp

from exercises import (
    MatrixAnswer,
    ParseError,
    RationalFunctionAnswer,
    grade,
    parse,
    specs,
)

SPECS = specs("omega_n", "zeta", "s", "x")
ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "exercises"

HOSTILE: dict[str, str] = {
    "import": "__import__('os').system('ls')",
    "dunder_chain": "().__class__.__bases__",
    "subclasses": "[].__class__.__base__.__subclasses__()",
    "tower": "9^9^9^9",
    "tower_symbolic": "s^s^s^s",
    "deep_1000": "(" * 1000 + "1" + ")" * 1000,
    "deep_60": "(" * 60 + "1" + ")" * 60,
    "unary_chain": "-" * 400 + "1",
    "brackets_deep": "[" * 60 + "1" + "]" * 60,
    "100kB": "s+" * 50_000 + "1",
    "unknown_function": "foo(s)",
    "x_10000": "x" * 10000,
    "x_1999": "x" * 1999,
    "x_times_500": "*".join(["x"] * 600),
    "huge_int": "9" * 1999,
    "huge_float_exp": "1e999999",
    "power_of_power": "(10^12)^100",
    "abs_exponent": "10^abs(10^11)",
    "exp_overflow": "exp(exp(exp(exp(1000))))",
    "pow_chain": "((s^100)^100)^100",
    "lambda": "lambda: 0",
    "string": "'a'*10**9",
    "attribute": "s.__class__",
    "indexing": "s[0]",
    "semicolon_code": "1; import os",
    "backslash": "\\x41",
    "null_byte": "s\x00+1",
    "big_matrix": "[" + "; ".join(" ".join("1" for _ in range(11)) for _ in range(11)) + "]",
    "long_list": ",".join(["1"] * 300),
}


@pytest.mark.parametrize("text", list(HOSTILE.values()), ids=list(HOSTILE))
def test_hostile_rejected_fast(text: str) -> None:
    t0 = time.perf_counter()
    with pytest.raises(ParseError) as ei:
        parse(text, SPECS)
    dt = time.perf_counter() - t0
    assert dt < 1.0, f"took {dt:.3f} s"
    assert ei.value.message and ei.value.message_ja
    assert ei.value.position >= -1


@pytest.mark.parametrize("text", list(HOSTILE.values()), ids=list(HOSTILE))
def test_hostile_graded_invalid_fast(text: str) -> None:
    wn, z, s = sp.symbols("omega_n zeta s")
    kind = RationalFunctionAnswer(symbols=SPECS)
    t0 = time.perf_counter()
    r = grade(text, kind, wn**2 / (s**2 + 2 * z * wn * s + wn**2))
    assert time.perf_counter() - t0 < 1.0
    assert r.verdict == "invalid" and r.score == 0 and r.correct is None


def test_within_limits_large_but_fine() -> None:
    # legal answers near the limits still parse and grade quickly
    s = sp.Symbol("s")
    t0 = time.perf_counter()
    r = grade("(s+1)^100/(s+2)^100", RationalFunctionAnswer(symbols=SPECS),
              (s + 1) ** 100 / (s + 2) ** 100)
    assert r.verdict == "correct"
    r = grade("[" + "; ".join(" ".join("1" for _ in range(10)) for _ in range(10)) + "]",
              MatrixAnswer(), sp.ones(10, 10))
    assert r.verdict == "correct"
    assert time.perf_counter() - t0 < 5.0


def test_process_still_healthy() -> None:
    for text in HOSTILE.values():
        try:
            parse(text, SPECS)
        except ParseError:
            pass
    assert parse("omega_n^2/(s^2+1)", SPECS).canonical == "omega_n**2/(s**2 + 1)"
    # after every hostile input the grader still tells a right answer from a wrong one
    s, w = sp.symbols("s omega_n", positive=True)
    key = w**2 / (s**2 + 2 * w * s + w**2)
    kind = RationalFunctionAnswer(symbols=SPECS)
    assert grade("omega_n^2/(s+omega_n)^2", kind, key).verdict == "correct"
    assert grade("omega_n/(s+omega_n)^2", kind, key).verdict == "incorrect"


def _sources() -> dict[str, str]:
    # the grading package and the service's symbolic worker: neither evaluates text
    files = [*sorted(PKG.glob("*.py")), ROOT / "app" / "services" / "grading_worker.py"]
    return {p.name: p.read_text(encoding="utf-8") for p in files}


BANNED_NAMES = {"eval", "exec", "compile", "sympify", "parse_expr", "lambdify", "S",
                "literal_eval", "__import__", "parse_latex", "parse_mathematica"}


def test_no_eval_in_sources() -> None:
    srcs = _sources()
    assert {"parser.py", "grading.py", "kinds.py", "symbolic.py", "grading_worker.py"} <= set(srcs)
    for name, src in srcs.items():
        assert "eval(" not in src and "exec(" not in src, name
        tree = ast.parse(src)
        for node in ast.walk(tree):
            used = node.id if isinstance(node, ast.Name) else \
                node.attr if isinstance(node, ast.Attribute) else \
                None
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                    and node.value.id == "re":
                used = None  # re.compile of the tokenizer's own patterns
            if isinstance(node, ast.alias):
                used = node.name.split(".")[-1]
            assert used not in BANNED_NAMES, f"{used!r} used in {name} line {node.lineno}"
            if isinstance(node, ast.ImportFrom):
                assert node.module not in ("sympy.parsing", "sympy.parsing.sympy_parser"), name
