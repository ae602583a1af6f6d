"""Established graders' own test rows, run through this product's grader (issue 18).

Shared by ``tests/test_grading_fixtures.py`` (agreement, in CI) and
``bench/grading_fixtures.py`` (agreement by category and latency). The rows are in
``tests/fixtures/grader/*.json``, translated mechanically from STACK's answer-test fixtures
and PrairieLearn's sympy-helper tests by ``tests/fixtures/grader/translate.py`` (sources,
commits and the rules in ``tests/fixtures/grader/README.md``).

A row: ``answer`` (what the student types, graded as text, never evaluated), ``key`` (the
model answer in a small trusted mini-syntax that :func:`parse_key` turns into sympy with
``sympy.parse_expr`` — keys only, never answers), ``expected`` (``correct`` / ``incorrect``
/ ``invalid``: the source grader's result), ``kind`` + ``kind_options``, ``variables``
(name, domain) and ``scope`` (``"in"`` or why the row cannot be compared).

Where the product and the source disagree on an in-scope row, the row is listed here:

* :data:`CONVENTIONS` — a deliberate difference of convention, with its justification;
* :data:`KNOWN_FAULTS` — a fault of the product that an issue-18 item is about to fix
  (``(item, note)``); when a fix lands, its rows start to agree and leave the list.

Issue-18 items: 1 branch cuts, 2 equations up to a factor / the ``0 = 0`` key,
3 vocabulary, 4 limits (big integers/exponents, values ≥ 1e12 discarded),
5 tolerances / exact rationals / absolute floors, 6 domains (``sqrt(x^2)=x``,
``(a^b)^c``, ``|x|=|y|``).
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import sympy
from sympy.parsing.sympy_parser import (
    auto_number,
    convert_xor,
    factorial_notation,
    parse_expr,
)

from exercises.grading import GradeResult, grade
from exercises.kinds import (
    AnswerKind,
    EquationAnswer,
    ExpressionAnswer,
    MatrixAnswer,
    NumberAnswer,
    NumberSetAnswer,
)
from exercises.parser import SymbolSpec

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "grader"
FILES = ("stack_answertests.json", "prairielearn_sympy.json")

ITEMS = {
    1: "branch cuts",
    2: "equations up to a non-vanishing factor / the 0 = 0 key",
    3: "vocabulary (log10, |x|, sec, min/max, !, binomial, root …)",
    4: "limits (big integers/exponents, values ≥ 1e12 discarded)",
    5: "tolerances, exact rationals, absolute floors",
    6: "domains (sqrt(x^2)=x, (a^b)^c, |x|=|y|)",
}

#: row id → why the product deliberately differs from the source grader on that row
CONVENTIONS: dict[str, str] = {
    # decimals are numbers, compared by value (tolerance 1e-8); STACK's 0 comes from binary
    # floating point, which its own comments call out ("interesting rounding error")
    "stack-AlgEquiv-L107": "452 = 4.52·10² as written; STACK's 0 is Maxima's binary rounding of "
                           "4.52 (its comment: 'how many versions of Maxima the test fails')",
    "stack-AlgEquiv-L120": "100.4 − 80.0 = 20.4 as written; STACK's 0 is binary rounding "
                           "(its comment: 'Interesting rounding error')",
    # equivalence is by value at every point where both sides are defined
    "stack-AlgEquiv-L293": "log|x²−9| = log|x−3| + log|x+3| for every x ≠ ±3 (complex x too); "
                           "STACK's simplifier does not split the log, the row is not marked "
                           "as its expected failure but the identity holds",
    "stack-AlgEquiv-L378": "the two sets hold the same numbers ((2−2^(5/2))/2 = 1−2^(3/2)); "
                           "STACK compares set elements after simplification only (its section "
                           "note: 'Equivalence for elements of sets is different'; the next row "
                           "with radcan gives 1)",
    "stack-AlgEquiv-L422": "s² e^(st) = 0 ⇔ s² = 0 (exp of a real never vanishes): the grader "
                           "accepts a factor that never vanishes (EquationAnswer docstring); "
                           "STACK's equation test accepts constant ratios and factorizations "
                           "only",
    # an answer of the wrong shape is "invalid": the student is told the shape expected and
    # may answer again without losing the attempt; STACK scores it 0
    "stack-AlgEquiv-L402": "a bare expression where an equation is expected is invalid (named "
                           "shape error), not wrong",
    "stack-AlgEquiv-L494": "'{}' is not an equation: invalid (syntax), not wrong",
    "stack-AlgEquiv-L495": "'[]' is not an equation: invalid (empty brackets), not wrong",
    "stack-NumRelative-L2469": "'x=1.5' where a number is expected is invalid (undeclared name), "
                               "not wrong",
    # numbers are complex in this grader (poles, frequency responses)
    "stack-NumRelative-L2505": "0.99i is within 10 % of i: number answers may be complex (poles); "
                               "STACK's numerical tests take real numbers only",
    # the parser's documented reading of names and numbers (exercises/parser.py)
    "pl-expr_pairs-36": "'3jn': i, j and e are never parts of a split name, so 'jn' is an unknown "
                        "name (the message says so); PrairieLearn reads 3·j·n",
    "pl-expr_pairs-12": "functions need parentheses: 'log^2 2n' is rejected with that message",
    "pl-expr_pairs-25": "functions need parentheses: 'sin m', 'arccos 3n' are rejected with that "
                        "message",
    "pl-expr_pairs-26": "functions need parentheses: 'sin**2 (m)' is rejected with that message",
    "pl-expr_pairs-27": "functions need parentheses: 'sin 5n' is rejected with that message",
    "pl-no_simplification_expr_pairs-1": "functions need parentheses: 'sin atan n' is rejected "
                                         "with that message",
    "pl-test_scientific_notation_with_sign_as_euler-0": "'2e+3' is scientific notation (2000), as "
                                                        "on calculators; PrairieLearn bans "
                                                        "decimals and reads 2·e + 3",
    "pl-test_scientific_notation_with_sign_as_euler-1": "'2e-3' is 0.002 (scientific notation); "
                                                        "PrairieLearn reads 2·e − 3",
    "pl-test_scientific_notation_with_sign_as_euler-2": "'2E+3' is 2000 even with a variable E "
                                                        "declared; PrairieLearn reads 2·E + 3",
    "pl-test_scientific_notation_with_sign_as_euler-3": "'2E-3' is 0.002 even with a variable E "
                                                        "declared; PrairieLearn reads 2·E − 3",
    # number sets are multisets (poles with multiplicity)
    "pl-set_expr_pairs-37": "'{1, 1}' is two values (a double pole), not the set {1}",
    # decimals are measurements: compared within the expression tolerance (1e-8 relative,
    # like PrairieLearn's default rtol); exact forms are compared exactly (issue 18, item 5)
    "stack-AlgEquiv-L109": "0.333333333333333 is 1/3 to 1e-15: a decimal is compared within the "
                           "tolerance; STACK compares Maxima floats exactly",
    "stack-AlgEquiv-L111": "0.99999999 is 1 to 1e-8, the tolerance's bound (inside, as written)",
    "stack-AlgEquiv-L116": "0.333333333333333·x² is x²/3 to 1e-15 at every point (decimal)",
    "stack-AlgEquiv-L168": "1/5.1 = 0.19607843137254…, the key's 0.196078431373 to 2e-12 "
                           "(decimals)",
    # real variables of either sign, principal branches (issue 18, item 6): the identities
    # STACK's simplifier applies hold for positive values only; an exercise that means
    # positive symbols declares them positive, and then the grader accepts these
    "stack-AlgEquiv-L165": "x = −1: 1/√x = −i but √(1/x) = i",
    "stack-AlgEquiv-L177": "x = 1, k = 1/2: 6((−1)³)^(1/2) = 6i but 6(−1)^(3/2) = −6i",
    "stack-AlgEquiv-L187": "k = 1, m = −1: √(−1)·√(−1) = −1, not 1",
    "stack-AlgEquiv-L189": "k = 1, m = −1: 2π√(−1) = 2πi but 2π/√(−1) = −2πi",
    "stack-AlgEquiv-L227": "n = 1/2, x = π: (−1)^(1/2)·(−1)^(1/2) = −1 but 1^(1/2) = 1",
    "stack-AlgEquiv-L291": "a = −1, b = 1: log(1) = 0 but 2 log(−1) = 2πi",
    "stack-AlgEquiv-L296": "a = −1, x = 2: log(1)/log(−1) = 0, not 2",
    "stack-AlgEquiv-L300": "x = −1, n = 1/3: lg((−1)³) = iπ/ln 10 but lg(−1)·3 = 3iπ/ln 10",
    "stack-AlgEquiv-L305": "x = 2: log(−3) = ln 3 + iπ but −log(−1/3) = ln 3 − iπ (principal "
                           "logarithm; issue 18, item 1)",
    # the grader bounds its work instead of guessing (issue 18, item 4)
    "stack-AlgEquiv-L419": "an exponent of 59999 is over the parser's work bound (10 000): "
                           "invalid, with the limit named",
    "stack-AlgEquiv-L425": "unverified, not incorrect: degree 6001 (floats overflow at every "
                           "point, the key is linear in no variable, cancel is not attempted "
                           "above degree 400)",
    "stack-AlgEquiv-L548": "unverified, not incorrect: |x| = |y| is (x − y)(x + y) = 0 for real "
                           "x, y through the factor |x| + |y|, which the factor rule (analytic "
                           "expressions) cannot see",
}

#: row id → (issue-18 item, what goes wrong now)
KNOWN_FAULTS: dict[str, tuple[int, str]] = {
    # empty: every row of items 1–7 that disagreed when the suite was built agrees now, or
    # is a convention above (the test fails if a row listed here starts to agree, so the
    # list cannot go stale)
}  # fmt: skip


# --------------------------------------------------------------------------------------------
# rows
# --------------------------------------------------------------------------------------------


@lru_cache(maxsize=1)
def load_sources() -> dict[str, dict[str, Any]]:
    """File name → its JSON (``source`` with repository and commit, ``rows``)."""
    return {name: json.loads((FIXTURES / name).read_text(encoding="utf-8")) for name in FILES}


def load_rows() -> list[dict[str, Any]]:
    """Every row of every fixture file, in file order."""
    return [row for data in load_sources().values() for row in data["rows"]]


def in_scope(rows: list[dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """The rows the product can be compared on."""
    return [r for r in (load_rows() if rows is None else rows) if r["scope"] == "in"]


# --------------------------------------------------------------------------------------------
# keys (trusted text authored from the sources; answers never come here)
# --------------------------------------------------------------------------------------------


def _log(x: sympy.Expr, b: sympy.Expr | None = None) -> sympy.Expr:
    return sympy.log(x) if b is None else sympy.log(x) / sympy.log(b)


KEY_FUNCTIONS: dict[str, Any] = {
    "sqrt": sympy.sqrt, "exp": sympy.exp, "sin": sympy.sin, "cos": sympy.cos,
    "tan": sympy.tan, "sec": sympy.sec, "csc": sympy.csc, "cosec": sympy.csc,
    "cot": sympy.cot, "asin": sympy.asin, "acos": sympy.acos, "atan": sympy.atan,
    "arcsin": sympy.asin, "arccos": sympy.acos, "arctan": sympy.atan, "atan2": sympy.atan2,
    "arctan2": sympy.atan2, "sinh": sympy.sinh, "cosh": sympy.cosh, "tanh": sympy.tanh,
    "sech": sympy.sech, "csch": sympy.csch, "cosech": sympy.csch, "coth": sympy.coth,
    "asinh": sympy.asinh, "acosh": sympy.acosh, "atanh": sympy.atanh,
    "arcsinh": sympy.asinh, "arccosh": sympy.acosh, "arctanh": sympy.atanh,
    "log": _log, "ln": sympy.log, "lg": lambda x, b=10: _log(x, b),
    "log10": lambda x: _log(x, 10), "abs": sympy.Abs, "Abs": sympy.Abs,
    "signum": sympy.sign, "sign": sympy.sign, "sgn": sympy.sign,
    "min": sympy.Min, "max": sympy.Max, "Min": sympy.Min, "Max": sympy.Max,
    "factorial": sympy.factorial, "binomial": sympy.binomial,
    "root": lambda x, n=2: sympy.root(x, n),
}  # fmt: skip

_GLOBALS = {"Integer": sympy.Integer, "Float": sympy.Float, "Rational": sympy.Rational,
            "factorial": sympy.factorial, "__builtins__": {}}
_TRANSFORMS = (auto_number, factorial_notation, convert_xor)


def symbols_of(row: dict[str, Any]) -> tuple[SymbolSpec, ...]:
    """The row's variables as the product declares them."""
    return tuple(SymbolSpec(v["name"], tuple(v.get("aliases", ())), domain=v["domain"])
                 for v in row["variables"])


def _split(text: str, sep: str) -> list[str]:
    out, depth, cur = [], 0, ""
    for k, ch in enumerate(text):
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == sep and depth == 0 and not (sep == "=" and text[k - 1:k] in ("<", ">", "!")):
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return [*out, cur]


def parse_key(text: str, specs: tuple[SymbolSpec, ...] = ()) -> Any:
    """A key of the mini-syntax → sympy: an expression, ``(lhs, rhs)`` for ``a = b``, a
    list for ``[…]`` or ``{…}``. Undeclared names raise ``NameError`` (a fixture error)."""
    t = text.strip()
    if (t.startswith("[") and t.endswith("]")) or (t.startswith("{") and t.endswith("}")):
        inner = t[1:-1].strip()
        return [parse_key(x, specs) for x in _split(inner, ",")] if inner else []
    parts = _split(t, "=")
    if len(parts) == 2:
        return (parse_key(parts[0], specs), parse_key(parts[1], specs))
    local: dict[str, Any] = {"pi": sympy.pi, "e": sympy.E, "i": sympy.I, "_PI": sympy.pi,
                             "_E": sympy.E, "_I": sympy.I, "inf": sympy.oo,
                             **KEY_FUNCTIONS}
    for sp in specs:
        local[sp.name] = sp.symbol()
    t = re.sub(r"%pi\b", "_PI", t)
    t = re.sub(r"%e\b", "_E", t)
    t = re.sub(r"%i\b", "_I", t)
    return parse_expr(t, local_dict=local, global_dict=dict(_GLOBALS),
                      transformations=_TRANSFORMS)


def kind_of(row: dict[str, Any]) -> AnswerKind:
    """The answer kind the row is graded with."""
    opts = dict(row.get("kind_options", {}))
    specs = symbols_of(row)
    kind = row["kind"]
    if kind == "expression":
        return ExpressionAnswer(symbols=specs, **opts)
    if kind == "equation":
        return EquationAnswer(symbols=specs, **opts)
    if kind == "matrix":
        return MatrixAnswer(symbols=specs, **opts)
    if kind == "number":
        return NumberAnswer(**opts)
    if kind == "number_set":
        return NumberSetAnswer(**opts)
    raise ValueError(f"{row['id']}: unknown kind {kind!r}")


def key_of(row: dict[str, Any]) -> Any:
    """The row's key as :func:`exercises.grading.grade` takes it for the row's kind."""
    k = parse_key(row["key"], symbols_of(row))
    if row["kind"] == "matrix":
        return sympy.ImmutableMatrix([k if isinstance(k, list) else [k]])
    if row["kind"] == "number_set":
        return k if isinstance(k, list) else [k]
    if row["kind"] == "equation" and not isinstance(k, tuple):
        return (k, sympy.Integer(0))
    return k


# --------------------------------------------------------------------------------------------
# running
# --------------------------------------------------------------------------------------------


@dataclass
class Outcome:
    """One row graded: the product's verdict beside the source's."""

    row: dict[str, Any]
    verdict: str  # the product's verdict, "partial" read as "incorrect" (the source's 0)
    raw_verdict: str
    message: str
    seconds: float
    error: str = ""  # an exception grade() raised (never expected)

    @property
    def agrees(self) -> bool:
        return self.verdict == self.row["expected"]

    @property
    def status(self) -> str:
        """``agree`` / ``convention`` / ``known_fault`` / ``disagree``."""
        if self.agrees:
            return "agree"
        if self.row["id"] in CONVENTIONS:
            return "convention"
        if self.row["id"] in KNOWN_FAULTS:
            return "known_fault"
        return "disagree"


def run_row(row: dict[str, Any]) -> Outcome:
    """Grade one row (keys are parsed before the clock starts)."""
    kind = kind_of(row)
    key = key_of(row)
    t0 = time.perf_counter()
    try:
        res: GradeResult = grade(row["answer"], kind, key)
    except Exception as exc:  # noqa: BLE001 - reported as the row's error
        return Outcome(row, "error", "error", "", time.perf_counter() - t0,
                       f"{type(exc).__name__}: {exc}")
    dt = time.perf_counter() - t0
    verdict = "incorrect" if res.verdict == "partial" else res.verdict
    return Outcome(row, verdict, res.verdict, res.feedback_en, dt)


def run_all(rows: list[dict[str, Any]] | None = None) -> list[Outcome]:
    """Every in-scope row (or the given rows) graded once."""
    return [run_row(r) for r in (in_scope() if rows is None else rows)]
