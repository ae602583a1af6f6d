"""Grading of parsed answers against keys, for every answer kind.

Entry point: :func:`grade` ``(answer_text, kind, key) -> GradeResult``. It never raises for
anything a student types: parse errors give verdict ``"invalid"``, answers that cannot be
decided give ``"unverified"``. Errors of the *caller* (a key that does not fit the kind, a key
with undeclared symbols) raise ``ValueError``/``TypeError``.

Expressions are compared numerically first: both sides are evaluated (vectorized numpy,
directly over the sympy tree — no ``lambdify``) at random points of each symbol's domain
(positive symbols in [0.5, 3], real in [-3, 3], both stratified: one point in each of
``points`` equal bins; ``s``/``z`` at complex points around 0.7 ± 1.3j; symbols without
assumptions (the default) in all four quadrants up to about 4 in modulus; ``t`` in
[0.1, 5]); points where a side is not finite, underflowed to 0, or far above its typical
size (near a pole) are skipped. Equal at all valid points (relative tolerance, 1e-8 by
default) → correct; clearly different at a point → incorrect. Two exact rational functions
(no decimals) are compared in exact rational arithmetic too, which overrides the floats
(see :func:`_exact_verdict`). Otherwise (too few valid points, borderline differences)
the answer goes to ``sympy.simplify(a - b) == 0`` through :mod:`exercises.symbolic` — in a
worker process with a time limit when a service has installed one (the app does); a
timeout gives ``"unverified"``.

Equations: ``lhs - rhs`` must be the key's times a constant (numerically, or exactly), or
have the key's numerator times a factor that never vanishes (symbolically); a rational
solution of the key where the answer fails, or a real root of one side where the other
clearly does not vanish, makes an undecided equation incorrect.

Feedback names slips without revealing the key: sign error, reciprocal, constant factor,
transposed matrix, wrong orientation, which of the *student's* poles is not right.
"""

from __future__ import annotations

import cmath
import logging
import math
import unicodedata
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.special
import sympy

from . import symbolic
from .kinds import (
    TOLERANCE_SLACK,
    AnswerKind,
    ChoiceAnswer,
    EquationAnswer,
    ExpressionAnswer,
    FreeTextAnswer,
    MatrixAnswer,
    MatrixPropertyAnswer,
    NumberAnswer,
    NumberSetAnswer,
    PolynomialAnswer,
    PropertyResult,
    RationalFunctionAnswer,
    SelfCheckAnswer,
    TrueFalseAnswer,
    _fmt_c,
    absolute_floor,
    compares_exactly,
    match_sets,
)
from .parser import Parsed, ParseError, SymbolSpec, SymbolTable, parse

__all__ = ["GradeResult", "grade", "preview"]

log = logging.getLogger(__name__)

UNVERIFIED_EN = "could not be verified — simplify your answer"
UNVERIFIED_JA = "検証できませんでした。式を簡単にしてください"
FACTOR_EN = ("your equation is a correct one multiplied by a factor that can be zero (or "
             "infinite) for some values of the symbols, so it has other solutions — remove "
             "that factor")
FACTOR_JA = ("正しい等式に、記号の値によっては 0（または無限大）になる因子を掛けた形です。"
             "解が変わってしまうので、その因子を取り除いてください")


@dataclass(frozen=True)
class GradeResult:
    """Outcome of grading one answer.

    Attributes
    ----------
    correct : bool or None
        None for pending, self-check, unverified and invalid answers.
    score, max_score : float
    verdict : str
        ``"correct" | "incorrect" | "partial" | "unverified" | "pending" | "self_check" |
        "invalid"``.
    feedback_en, feedback_ja : str
        Shown to the student; never reveals the key (except for self-check, via
        ``model_answer``).
    canonical : str
        Canonical string of the parsed answer (sympy ``str``).
    tex : str
        TeX preview of the answer as typed.
    show_model_answer : bool
        The UI shows the model answer now (self-check).
    model_answer : str
        TeX of the key, filled only when ``show_model_answer``.
    details : dict
        Kind-specific data (per-entry results of a matrix, parse error position …).
    """

    correct: bool | None
    score: float
    max_score: float
    verdict: str
    feedback_en: str = ""
    feedback_ja: str = ""
    canonical: str = ""
    tex: str = ""
    show_model_answer: bool = False
    model_answer: str = ""
    details: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


def _res(kind: AnswerKind, verdict: str, fb_en: str = "", fb_ja: str = "",
         parsed: Parsed | None = None, score: float | None = None,
         **details: Any) -> GradeResult:
    correct = {"correct": True, "incorrect": False, "partial": False}.get(verdict)
    if score is None:
        score = kind.max_score if verdict == "correct" else 0.0
    return GradeResult(
        correct=correct, score=float(score), max_score=kind.max_score, verdict=verdict,
        feedback_en=fb_en, feedback_ja=fb_ja,
        canonical=parsed.canonical if parsed is not None else "",
        tex=parsed.tex if parsed is not None else "", details=dict(details))


def _invalid(kind: AnswerKind, err: ParseError) -> GradeResult:
    return _res(kind, "invalid", str(err), err.message_ja + (
        f"（位置 {err.position}）" if err.position >= 0 else ""),
        position=err.position, message=err.message)


def _wrong_shape(kind: AnswerKind, parsed: Parsed, want_en: str, want_ja: str) -> GradeResult:
    return _res(kind, "invalid", f"expected {want_en}", f"{want_ja}で答えてください", parsed)


# --------------------------------------------------------------------------------------------
# numeric evaluation over the sympy tree
# --------------------------------------------------------------------------------------------

_NP_FUNCS: dict[type, Callable[[np.ndarray], np.ndarray]] = {
    sympy.exp: np.exp, sympy.sin: np.sin, sympy.cos: np.cos, sympy.tan: np.tan,
    sympy.sinh: np.sinh, sympy.cosh: np.cosh, sympy.tanh: np.tanh, sympy.atan: np.arctan,
    sympy.asin: np.arcsin, sympy.acos: np.arccos, sympy.log: np.log,
    sympy.Abs: lambda z: np.abs(z).astype(complex),
    sympy.sec: lambda z: 1 / np.cos(z), sympy.csc: lambda z: 1 / np.sin(z),
    sympy.cot: lambda z: np.cos(z) / np.sin(z), sympy.asinh: np.arcsinh,
    sympy.acosh: np.arccosh, sympy.atanh: np.arctanh,
    sympy.sech: lambda z: 1 / np.cosh(z), sympy.csch: lambda z: 1 / np.sinh(z),
    sympy.coth: lambda z: 1 / np.tanh(z),
    # sympy's own definitions (their branch cuts, not numpy's arccosh(1/z) …)
    sympy.asech: lambda z: np.log(1 / z + np.sqrt(1 / z - 1) * np.sqrt(1 / z + 1)),
    sympy.acsch: lambda z: np.log(1 / z + np.sqrt(1 + 1 / z**2)),
    sympy.acoth: lambda z: (np.log(1 + 1 / z) - np.log(1 - 1 / z)) / 2,
    # not np.sign: for complex input it is the sign of the real part on numpy < 2
    sympy.sign: lambda z: np.where(z == 0, 0, z / np.where(z == 0, 1, np.abs(z))),
    sympy.factorial: lambda z: scipy.special.gamma(z + 1),
}  # fmt: skip


def _real_or_nan(v: np.ndarray) -> np.ndarray:
    return np.where(np.abs(v.imag) <= 1e-12 * np.maximum(np.abs(v.real), 1.0), v.real, np.nan)


#: functions of several arguments: min, max of real values (NaN where one is complex)
_NP_NARY: dict[type, Callable[[list[np.ndarray]], np.ndarray]] = {
    sympy.Min: lambda vs: np.minimum.reduce([_real_or_nan(v) for v in vs]) + 0j,
    sympy.Max: lambda vs: np.maximum.reduce([_real_or_nan(v) for v in vs]) + 0j,
    sympy.atan2: lambda vs: np.arctan2(_real_or_nan(vs[0]), _real_or_nan(vs[1])) + 0j,
    sympy.binomial: lambda vs: (scipy.special.gamma(vs[0] + 1) / (
        scipy.special.gamma(vs[1] + 1) * scipy.special.gamma(vs[0] - vs[1] + 1))),
}


def _const_complex(e: sympy.Expr) -> complex:
    try:
        return complex(e)
    except (OverflowError, TypeError, ValueError):
        return complex("nan")


def _values_at(e: sympy.Basic, env: dict[str, np.ndarray], n: int) -> np.ndarray:
    """Evaluate ``e`` at ``n`` points (``env``: symbol name → complex array).

    Every node's value has its signed zeros made positive (``z + 0j``: −0.0 + 0.0 = +0.0):
    complex arithmetic leaves a −0 imaginary part (``1/(1 − x)`` for real x > 1 is
    ``−a − 0j``), and ``sqrt``/``log``/powers would then take the value below their branch
    cut instead of the principal one sympy means (issue 18, item 1).
    """
    return _node_values(e, env, n) + 0j


def _no_underflow(v: np.ndarray, base: np.ndarray) -> np.ndarray:
    """``v`` with NaN where it underflowed to 0 from a non-zero base: 0.5^6000 is not 0,
    and two underflowed sides are not "equal" there (issue 18, item 4)."""
    return np.where((v == 0) & (base != 0), complex("nan"), v)


def _node_values(e: sympy.Basic, env: dict[str, np.ndarray], n: int) -> np.ndarray:
    if e.is_Symbol:
        return env[e.name]
    if e.is_Number or e.is_NumberSymbol or e is sympy.I:
        return np.full(n, _const_complex(e))
    if e.is_Add:
        out = np.zeros(n, dtype=complex)
        for a in e.args:
            out = out + _values_at(a, env, n)
        return out
    if e.is_Mul:
        out = np.ones(n, dtype=complex)
        for a in e.args:
            out = out * _values_at(a, env, n)
        return out
    if e.is_Pow:
        base = _values_at(e.base, env, n)
        ex = e.exp
        if ex.is_Integer and abs(int(ex)) <= 10_000:
            return _no_underflow(base ** int(ex), base)
        if ex == sympy.Rational(1, 2):
            return np.sqrt(base)
        return _no_underflow(np.power(base, _values_at(ex, env, n)), base)
    if isinstance(e, sympy.exp):
        arg = _values_at(e.args[0], env, n)
        return _no_underflow(np.exp(arg), np.ones_like(arg))
    f = _NP_FUNCS.get(type(e))
    if f is not None and len(e.args) == 1:
        return f(_values_at(e.args[0], env, n))
    g = _NP_NARY.get(type(e))
    if g is not None:
        return g([_values_at(x, env, n) for x in e.args])
    # anything else (Heaviside, re, im, … from a key): point by point through sympy
    out = np.empty(n, dtype=complex)
    syms = sorted(e.free_symbols, key=lambda s: s.name)
    for k in range(n):
        try:
            v = e.subs({s: complex(env[s.name][k]) for s in syms}).evalf()
            out[k] = complex(v)
        except (TypeError, ValueError, OverflowError, ZeroDivisionError):
            out[k] = complex("nan")
    return out


def _sample(specs: Sequence[SymbolSpec], n: int, rng: np.random.Generator
            ) -> dict[str, np.ndarray]:
    env: dict[str, np.ndarray] = {}
    for sp in specs:
        lo, hi = sp.sample if sp.sample is not None else {
            "positive": (0.5, 3.0), "nonnegative": (0.1, 3.0), "real": (-3.0, 3.0),
            "complex": (0.3, 1.2), "integer": (1, 6)}[sp.domain]
        if sp.domain == "complex" and sp.sample is None:
            # a symbol with no assumption: every quadrant, moduli to about 4, so that
            # sqrt(x^2) is not x and (a^b)^c not a^(bc) at some points (issue 18, item 6)
            re_ = rng.uniform(0.3, 3.0, n) * rng.choice([-1.0, 1.0], n)
            im_ = rng.uniform(0.3, 3.0, n) * rng.choice([-1.0, 1.0], n)
            env[sp.name] = re_ + 1j * im_
        elif sp.domain == "complex":
            re_ = rng.uniform(lo, hi, n)
            im_ = rng.uniform(0.6, 2.0, n) * rng.choice([-1.0, 1.0], n)
            env[sp.name] = re_ + 1j * im_
        elif sp.domain == "integer":
            env[sp.name] = rng.integers(int(lo), int(hi) + 1, n).astype(complex)
        else:
            # stratified: one point in each of n equal bins (in random order), so that
            # every stretch of the range 1/n wide is visited — where a power of a negative
            # base changes branch, say (issue 18: (n+1)^(1/(n+1)) differs on (-2, -1) only)
            u = (rng.permutation(n) + rng.uniform(0.0, 1.0, n)) / n
            env[sp.name] = (lo + (hi - lo) * u).astype(complex)
    return env


def _valid(v: np.ndarray) -> np.ndarray:
    """Finite points, less those near a pole: far above the typical magnitude of ``v``.

    Not a fixed ceiling: a degree-13 polynomial with 14-digit coefficients is 1e20 at
    every point, and discarding them all left a clearly wrong answer "unverified"
    (issue 18, item 4).
    """
    finite = np.isfinite(v)
    if not finite.any():
        return finite
    typical = float(np.median(np.abs(v[finite])))
    with np.errstate(invalid="ignore"):
        return finite & (np.abs(v) <= max(1e12, 1e8 * typical))


def _key_scale(values: Sequence[np.ndarray]) -> float:
    """Typical size of a key over the sample points: the median over points of its
    largest entry (one entry per array), for :func:`~exercises.kinds.absolute_floor`."""
    mags = np.abs(np.vstack([np.asarray(v) for v in values]))
    per_point = np.max(np.where(np.isfinite(mags), mags, -1.0), axis=0)
    per_point = per_point[per_point >= 0]  # points where some entry is finite
    return float(np.median(per_point)) if per_point.size else 0.0


@dataclass
class _Cmp:
    status: str  # "equal" | "different" | "inconclusive"
    ratio_const: complex | None = None  # answer/key constant across points
    product_one: bool = False  # answer * key == 1
    mostly_equal: bool = False  # "different" at a minority of the points only


def _close(a: np.ndarray, b: np.ndarray, rel: float, abs_: float) -> np.ndarray:
    return np.abs(a - b) <= rel * np.maximum(np.abs(a), np.abs(b)) + abs_


def _compare_values(a: np.ndarray, k: np.ndarray, rel: float, abs_: float) -> _Cmp:
    ok = _valid(a) & _valid(k)
    if ok.sum() < 3:
        return _Cmp("inconclusive")
    a, k = a[ok], k[ok]
    if bool(np.all(_close(a, k, rel, abs_))):
        return _Cmp("equal")
    scale = np.maximum(np.maximum(np.abs(a), np.abs(k)), 1e-300)
    reldiff = np.abs(a - k) / scale
    clear = max(1e-5, min(100.0 * rel, 0.1))  # a factor 2 is clear at any tolerance
    if float(np.max(reldiff)) <= clear and float(np.max(np.abs(a - k))) > abs_:
        return _Cmp("inconclusive")
    out = _Cmp("different", mostly_equal=bool(np.mean(_close(a, k, rel, abs_)) >= 0.5))
    nz = np.abs(k) > 1e-12
    if nz.sum() >= 3:
        r = a[nz] / k[nz]
        if bool(np.all(_close(r, np.full_like(r, r[0]), 1e-7, 1e-12))) and abs(r[0]) > 1e-12:
            out.ratio_const = complex(r[0])
        if bool(np.all(_close(a[nz] * k[nz], np.ones_like(r), 1e-7, 1e-12))):
            out.product_one = True
    return out


#: exact evaluation gives up beyond this size of a number (a few ms per operation at most)
_EXACT_MAX_BITS = 65_536
_EXACT_MAX_EXPONENT = 10_000


def _exact_value(e: sympy.Basic, point: dict[str, Fraction]) -> Fraction | None:
    """``e`` at a rational point in exact arithmetic, if ``e`` is a rational function with
    rational coefficients (None otherwise, or when the numbers grow too large; a pole at
    the point raises ``ZeroDivisionError``)."""
    if e.is_Symbol:
        return point.get(e.name)
    if e.is_Rational:
        return Fraction(int(e.p), int(e.q))
    if e.is_Add or e.is_Mul:
        vals = [_exact_value(x, point) for x in e.args]
        if any(v is None for v in vals):
            return None
        out = Fraction(0) if e.is_Add else Fraction(1)
        for v in vals:
            out = out + v if e.is_Add else out * v  # type: ignore[operator]
            if max(out.numerator.bit_length(), out.denominator.bit_length()) > _EXACT_MAX_BITS:
                return None
        return out
    if e.is_Pow and e.exp.is_Integer and abs(int(e.exp)) <= _EXACT_MAX_EXPONENT:
        base = _exact_value(e.base, point)
        if base is None:
            return None
        size = max(abs(base.numerator), base.denominator).bit_length() * abs(int(e.exp))
        return None if size > _EXACT_MAX_BITS else base ** int(e.exp)
    return None


def _exact_points(specs: Sequence[SymbolSpec], seed: int, count: int
                  ) -> list[dict[str, Fraction]]:
    """Random rational points (small numerators and denominators: powers stay small)."""
    rng = np.random.default_rng(seed)
    return [{sp.name: (Fraction(int(rng.integers(1, 7))) if sp.domain == "integer"
                       else Fraction(int(rng.integers(3, 30)), int(rng.integers(2, 8))))
             for sp in specs} for _ in range(count)]


def _exact_verdict(a: sympy.Expr, k: sympy.Expr, specs: Sequence[SymbolSpec],
                   seed: int) -> str | None:
    """``"different"``/``"equal"`` for two exact rational functions, else None.

    Floating point calls ``99999999/10^8`` and ``99999998/99999999`` equal within 1e-8;
    written without decimals, both are exact and are compared exactly (issue 18, item 5).
    Different at one rational point is different; equal at three random ones is equal
    (a non-zero rational function vanishes at random rational points only by accident):
    this also decides ``(x - a)^6000`` against ``(x - a)^5999``, whose float values
    overflow or underflow almost everywhere. Only for answers and keys free of floats and
    of other functions.
    """
    if a.has(sympy.Float) or k.has(sympy.Float):
        return None
    equal = 0
    for point in _exact_points(specs, seed, 6):
        try:
            va, vk = _exact_value(a, point), _exact_value(k, point)
        except ZeroDivisionError:
            continue  # a pole at this point: try another one
        if va is None or vk is None:
            return None  # not both rational functions: the numeric verdict stands
        if va != vk:
            return "different"
        equal += 1
        if equal == 3:
            return "equal"
    return None


def _in_domain(value: Fraction, spec: SymbolSpec) -> bool:
    if spec.domain == "positive":
        return value > 0
    if spec.domain == "nonnegative":
        return value >= 0
    return value.denominator == 1 if spec.domain == "integer" else True


def _exact_equation(ar: sympy.Expr, krs: sympy.Expr, specs: Sequence[SymbolSpec],
                    seed: int) -> str | None:
    """Exact arithmetic for an equation the float values cannot decide (``y = (x-a)^5999``).

    ``"const"``: ``lhs - rhs`` is the key's times one constant at three random rational
    points. ``"misses"``: the key, solved for a variable it is linear in, has a rational
    solution where the answer does not hold. None: undecided (or not exact forms).
    """
    if ar.has(sympy.Float) or krs.has(sympy.Float):
        return None
    ratios: list[Fraction] = []
    for point in _exact_points(specs, seed, 6):
        try:
            va, vk = _exact_value(ar, point), _exact_value(krs, point)
        except ZeroDivisionError:
            continue
        if va is None or vk is None:
            return None
        if vk != 0:
            ratios.append(va / vk)
        if len(ratios) == 3:
            break
    if len(ratios) == 3 and ratios[0] != 0 and all(r == ratios[0] for r in ratios):
        return "const"
    by_name = {sp.name: sp for sp in specs}
    for var in sorted(krs.free_symbols, key=lambda s: s.name):
        slope = sympy.diff(krs, var)  # the key's: trusted, and cheap for a linear variable
        if var in slope.free_symbols or var.name not in by_name:
            continue
        for point in _exact_points(specs, seed + 1, 3):
            try:
                c1, c0 = _exact_value(slope, point), _exact_value(krs.xreplace({var: 0}), point)
                if c1 is None or c0 is None or c1 == 0:
                    continue
                point[var.name] = -c0 / c1
                if not _in_domain(point[var.name], by_name[var.name]):
                    continue
                va, vk = _exact_value(ar, point), _exact_value(krs, point)
            except ZeroDivisionError:
                continue
            if va is None:
                return None
            if vk == 0 and va != 0:
                return "misses"
    return None


def _compare_exprs(pairs: Sequence[tuple[sympy.Expr, sympy.Expr]],
                   kind: ExpressionAnswer | MatrixAnswer) -> list[_Cmp]:
    """Compare answer/key pairs at the same random points; retry rounds for invalid points.

    The absolute floor is the kind's (:func:`~exercises.kinds.absolute_floor`), scaled by
    the key as a whole (all its entries) over the first round's points.
    """
    rng = np.random.default_rng(kind.seed)
    points, specs = kind.points, _specs_of(kind)
    results: list[_Cmp | None] = [None] * len(pairs)
    acc_a: list[list[np.ndarray]] = [[] for _ in pairs]
    acc_k: list[list[np.ndarray]] = [[] for _ in pairs]
    floor: float | None = None
    with np.errstate(all="ignore"):
        for _round in range(3):
            env = _sample(specs, points, rng)
            todo = [i for i, r in enumerate(results) if r is None or r.status == "inconclusive"]
            if not todo:
                break
            for i in todo:
                a, k = pairs[i]
                try:
                    va = _values_at(a, env, points)
                except (KeyError, RecursionError, ValueError, TypeError, OverflowError):
                    va = np.full(points, complex("nan"))
                acc_a[i].append(va)
                acc_k[i].append(_values_at(k, env, points))
            if floor is None:
                floor = absolute_floor(kind.abs_tol, kind.zero_tol,
                                       _key_scale([acc[0] for acc in acc_k]))
            for i in todo:
                results[i] = _compare_values(np.concatenate(acc_a[i]),
                                             np.concatenate(acc_k[i]), kind.rel_tol, floor)
    # exact forms: "equal" within the tolerance may still differ exactly; floats may call an
    # identity "different" (an expanded polynomial near a multiple root cancels its digits
    # away); an inconclusive comparison of two rational functions is decided the same way
    exact = compares_exactly(kind)
    for i, r in enumerate(results):
        if r is None or (r.status == "different" and not r.mostly_equal):
            continue  # different at most points: no rounding explains that
        verdict = _exact_verdict(*pairs[i], specs, kind.seed)
        if verdict == "equal" and r.status != "equal":
            results[i] = _Cmp("equal")
        elif verdict == "different" and r.status != "different" and (
                exact or r.status == "inconclusive"):
            results[i] = _Cmp("different")
    return [r if r is not None else _Cmp("inconclusive") for r in results]


# --------------------------------------------------------------------------------------------
# keys
# --------------------------------------------------------------------------------------------


class _KeyError(ValueError):
    """The key does not fit the kind (an exercise-bank bug, re-raised by :func:`grade`)."""


def _key_number(key: Any) -> complex:
    if isinstance(key, sympy.Basic):
        v = _to_complex(key)
    elif isinstance(key, (int, float, complex, np.number)) and not isinstance(key, bool):
        v = complex(key)
    else:
        v = None
    if v is None or not cmath.isfinite(v):
        raise _KeyError(f"number key must be a finite constant, got {key!r}")
    return v


def _key_expr(key: Any, table: SymbolTable) -> sympy.Expr:
    """The key with its symbols replaced by the table's symbols (matched by name)."""
    if isinstance(key, bool) or isinstance(key, str):
        raise _KeyError("keys are sympy expressions or numbers, never strings/bools")
    if isinstance(key, (int, np.integer)):
        return sympy.Integer(int(key))
    if isinstance(key, (float, np.floating)):
        return sympy.Float(float(key))
    if isinstance(key, (complex, np.complexfloating)):
        k = complex(key)
        return sympy.Float(k.real) + sympy.I * sympy.Float(k.imag)
    if not isinstance(key, sympy.Basic):
        raise _KeyError(f"key must be a sympy expression, got {type(key).__name__}")
    subs = {}
    for sym in key.free_symbols:
        if sym.name not in table.symbols:
            raise _KeyError(f"key uses symbol {sym.name!r} that is not declared")
        subs[sym] = table.symbols[sym.name]
    return key.xreplace(subs) if subs else key


def _key_matrix(key: Any, table: SymbolTable) -> sympy.ImmutableMatrix:
    if isinstance(key, sympy.MatrixBase):
        m = key
    else:
        arr = np.asarray(key, dtype=object)
        if arr.ndim == 1:
            arr = arr.reshape(-1, 1)
        if arr.ndim != 2:
            raise _KeyError("matrix key must be 1- or 2-dimensional")
        m = sympy.ImmutableMatrix([[_key_expr(v.item() if isinstance(v, np.generic) else v,
                                              table) for v in row] for row in arr])
    return sympy.ImmutableMatrix(m.shape[0], m.shape[1],
                                 [_key_expr(v, table) for v in m])


def _specs_of(kind: AnswerKind) -> tuple[SymbolSpec, ...]:
    return tuple(kind.table.specs.values())


# --------------------------------------------------------------------------------------------
# slip feedback
# --------------------------------------------------------------------------------------------


def _slip_feedback(c: _Cmp) -> tuple[str, str, str]:
    """(slip id, en, ja) for a 'different' comparison."""
    if c.ratio_const is not None:
        r = c.ratio_const
        if abs(r + 1) < 1e-6:
            return "sign", "sign error: your answer is the negative of the expected one", \
                "符号の誤り：期待される答えと符号が逆です"
        return "factor", "off by a constant factor", "定数倍ずれています"
    if c.product_one:
        return "reciprocal", "your answer is the reciprocal of the expected one", \
            "期待される答えの逆数になっています"
    return "", "incorrect", "不正解です"


# --------------------------------------------------------------------------------------------
# per-kind graders
# --------------------------------------------------------------------------------------------


LOG_BASE_EN = ("off by the factor ln 10: log is the natural logarithm (ln) here — write "
               "log10(x) for the base-10 logarithm")
LOG_BASE_JA = "ln 10 倍ずれています。log は自然対数 (ln) です。常用対数は log10(x) と書いてください"


def _log_base_slip(ratio: complex | None, answer: sympy.Expr) -> bool:
    """The answer uses ``log`` and is the key times ln 10 or 1/ln 10 (powers included:
    ``20 log|G|`` for decibels is ``ln 10`` times ``20 log10|G|``)."""
    if ratio is None or not answer.has(sympy.log) or ratio.real <= 0:
        return False  # a negative ratio is (also) a sign error: said as such
    n = math.log(abs(ratio)) / math.log(math.log(10.0))
    return abs(ratio.imag) <= 1e-9 * abs(ratio) and abs(n - round(n)) < 1e-6 and round(n) != 0


def _symbolic(kind: ExpressionAnswer | MatrixAnswer, op: str, a: sympy.Expr,
              b: sympy.Expr) -> str:
    return symbolic.run(op, a, b, kind.symbolic_timeout)


def _grade_expression(text: str, kind: ExpressionAnswer, key: Any) -> GradeResult:
    table = kind.table
    k = _key_expr(key, table)
    p = parse(text, table, kind.limits)
    if p.shape != "scalar":
        return _wrong_shape(kind, p, "a single expression", "一つの式")
    a: sympy.Expr = p.value  # type: ignore[assignment]
    var = getattr(kind, "var", None)
    vsym = table.symbols.get(var) if var else None
    hint_en, hint_ja = "", ""
    if isinstance(kind, PolynomialAnswer) and vsym is not None and not a.is_polynomial(vsym):
        return _res(kind, "incorrect", f"not a polynomial in {var}",
                    f"{var} の多項式ではありません", p, slip="not_polynomial")
    if isinstance(kind, RationalFunctionAnswer) and vsym is not None \
            and not a.is_rational_function(vsym):
        hint_en = f" (not a rational function of {var})"
        hint_ja = f"（{var} の有理関数ではありません）"
    if a == k:  # structurally identical: nothing to compute
        return _res(kind, "correct", "correct", "正解です", p)
    c = _compare_exprs([(a, k)], kind)[0]
    if c.status == "equal":
        return _res(kind, "correct", "correct", "正解です", p)
    if c.status == "different":
        if isinstance(kind, PolynomialAnswer) and kind.up_to_factor and c.ratio_const is not None:
            return _res(kind, "correct", "correct (up to a constant factor)",
                        "正解です（定数倍は問いません）", p)
        slip, en, ja = _slip_feedback(c)
        if slip == "factor" and _log_base_slip(c.ratio_const, a):
            en, ja = LOG_BASE_EN, LOG_BASE_JA
            slip = "log_base"
        return _res(kind, "incorrect", en + hint_en, ja + hint_ja, p, slip=slip)
    v = _symbolic(kind, "diff", a, k)
    if v == "zero":
        return _res(kind, "correct", "correct", "正解です", p, symbolic=True)
    if v == "nonzero":
        return _res(kind, "incorrect", "incorrect" + hint_en, "不正解です" + hint_ja, p,
                    symbolic=True)
    return _res(kind, "unverified", UNVERIFIED_EN, UNVERIFIED_JA, p, symbolic=v)


#: functions the equation factor rule cannot reason through (piecewise, not analytic)
_NOT_ANALYTIC = (sympy.Abs, sympy.sign, sympy.Min, sympy.Max)


def _root_mismatch(ar: sympy.Expr, krs: sympy.Expr, specs: Sequence[SymbolSpec],
                   rng: np.random.Generator) -> bool:
    """A real solution of one equation at which the other clearly does not hold.

    Along a line through a random point, in the direction of one real variable, each
    side's sign changes are bisected to a root (a true root: the value shrinks there, not
    a pole); the other side is then evaluated at that root. ``|x| = |y|`` has the root
    ``x = -y`` that ``x = y`` lacks.
    """
    names = {s.name for s in (ar.free_symbols | krs.free_symbols)}
    line = [sp for sp in specs if sp.name in names
            and sp.domain in ("real", "positive", "nonnegative")]
    n = 241
    for sp in line:
        lo, hi = sp.sample if sp.sample is not None else {
            "positive": (0.5, 3.0), "nonnegative": (0.1, 3.0), "real": (-3.0, 3.0)}[sp.domain]
        for _slice in range(2):
            base = {k: v[0] for k, v in _sample(specs, 1, rng).items()}

            def at(e: sympy.Expr, xs: np.ndarray, base: dict = base, name: str = sp.name
                   ) -> np.ndarray:
                env = {k: np.full(xs.size, v) for k, v in base.items()}
                env[name] = xs.astype(complex)
                return _values_at(e, env, xs.size)

            grid = np.linspace(lo, hi, n)
            for f, g in ((ar, krs), (krs, ar)):
                vf, vg = at(f, grid), at(g, grid)
                real = np.isfinite(vf) & (np.abs(vf.imag) <= 1e-9 * np.abs(vf))
                scale_g = np.abs(vg[np.isfinite(vg)])
                if not real.any() or scale_g.size == 0:
                    continue
                typical_g = float(np.median(scale_g))
                flips = np.nonzero(real[:-1] & real[1:]
                                   & (np.sign(vf.real[:-1]) * np.sign(vf.real[1:]) < 0))[0]
                if flips.size == 0:
                    continue
                # every sign change bisected at once: 50 evaluations of f, however many
                a, b, fa = grid[flips], grid[flips + 1], vf.real[flips]
                for _step in range(50):
                    m = 0.5 * (a + b)
                    fm = at(f, m).real
                    same = np.sign(fm) == np.sign(fa)
                    a, fa, b = np.where(same, m, a), np.where(same, fm, fa), np.where(same, b, m)
                roots = 0.5 * (a + b)
                f_roots, g_roots = np.abs(at(f, roots)), at(g, roots)
                true_root = f_roots <= 1e-6 * (np.abs(vf[flips]) + np.abs(vf[flips + 1]))
                misses = true_root & np.isfinite(g_roots) & (
                    np.abs(g_roots) > 1e-4 * max(typical_g, 1e-300))  # not a pole of f
                if bool(misses.any()):
                    return True
    return False


def _grade_equation(text: str, kind: EquationAnswer, key: Any) -> GradeResult:
    table = kind.table
    if isinstance(key, sympy.Equality):
        kl, kr = key.lhs, key.rhs
    elif isinstance(key, tuple) and len(key) == 2:
        kl, kr = key
    else:
        kl, kr = key, sympy.Integer(0)
    key_l, key_r = _key_expr(kl, table), _key_expr(kr, table)
    krs = _key_expr(sympy.Add(key_l, -key_r), table)
    p = parse(text, table, kind.limits)
    if p.shape == "scalar" and kind.allow_bare_expression:
        lhs, rhs = p.value, sympy.Integer(0)
    elif p.shape != "equation":
        return _wrong_shape(kind, p, "an equation (lhs = rhs)", "等式（左辺 = 右辺）")
    else:
        lhs, rhs = p.value  # type: ignore[misc]
    ar: sympy.Expr = sympy.Add(lhs, -rhs)  # type: ignore[arg-type]
    with np.errstate(all="ignore"):
        rng = np.random.default_rng(kind.seed)
        specs = _specs_of(kind)
        va_l, vk_l, sa_l, sk_l = [], [], [], []
        for _ in range(3):
            env = _sample(specs, kind.points, rng)
            al, ar_, kl_, kr_ = (_values_at(e, env, kind.points) for e in (lhs, rhs, key_l, key_r))
            va_l.append(al - ar_)
            vk_l.append(kl_ - kr_)
            sa_l.append(np.abs(al) + np.abs(ar_))  # sizes of the sides: what rounding scales
            sk_l.append(np.abs(kl_) + np.abs(kr_))
            va, vk = np.concatenate(va_l), np.concatenate(vk_l)
            sa, sk = np.concatenate(sa_l), np.concatenate(sk_l)
            valid = _valid(va) & _valid(vk) & np.isfinite(sa) & np.isfinite(sk)
            # a side difference at rounding level of the sides is 0 (an identity there)
            zero_floor = kind.abs_tol if kind.abs_tol is not None else kind.zero_tol
            zero_a = np.abs(va) <= 1e-14 * sa + zero_floor
            zero_k = np.abs(vk) <= 1e-14 * sk + zero_floor
            ok = valid & ~zero_k
            if ok.sum() >= 3 or (valid.sum() >= 3 and bool(np.all(zero_k[valid]))):
                break
    if valid.sum() >= 3 and bool(np.all(zero_k[valid])):
        # the key itself is an identity (0 = 0): so must the answer be (issue 18, item 2)
        if bool(np.all(zero_a[valid])):
            return _res(kind, "correct", "correct", "正解です", p)
        return _res(kind, "incorrect", "incorrect", "不正解です", p)
    real_signed = True  # the answer/key ratio could be a real factor of one sign
    if ok.sum() >= 3:
        if bool(np.all(zero_a[ok])):
            return _res(kind, "incorrect", "your equation holds for every value (0 = 0)",
                        "この等式は恒等的に成り立ちます（0 = 0）", p, slip="trivial")
        r = va[ok] / vk[ok]
        floor = absolute_floor(kind.abs_tol, kind.zero_tol, abs(r[0]))
        if bool(np.all(_close(r, np.full_like(r, r[0]), kind.rel_tol, floor))) \
                and abs(r[0]) > 1e-12:
            return _res(kind, "correct", "correct", "正解です", p)
        # whatever sympy's assumptions say, a factor that never vanishes is real and of one
        # sign at every point (a denominator cleared may make it vary: then its numerators
        # must agree up to a constant, "const")
        real_signed = bool(np.all(np.abs(r.imag) <= 1e-9 * np.abs(r))) and (
            bool(np.all(r.real > 0)) or bool(np.all(r.real < 0)))
    # exact arithmetic first (cheap): a constant ratio, or a solution of the key the
    # answer lacks, decides without the symbolic step
    exact = _exact_equation(ar, krs, specs, kind.seed)
    if exact == "const":
        return _res(kind, "correct", "correct", "正解です", p)
    if exact == "misses":
        return _res(kind, "incorrect", "incorrect", "不正解です", p)
    if ok.sum() < 3:
        v = _symbolic(kind, "ratio", ar, krs)
        if v == "const":
            return _res(kind, "correct", "correct", "正解です", p, symbolic=True)
    # not a constant multiple: the same numerator up to a factor that never vanishes?
    v = _symbolic(kind, "factor", ar, krs)
    if v == "const" or (v == "signed" and real_signed):
        return _res(kind, "correct", "correct (an equivalent form)", "正解です（同値な形）", p,
                    factor=v)
    if v == "monomial":
        return _res(kind, "incorrect", FACTOR_EN, FACTOR_JA, p, slip="vanishing_factor")
    undecided = v not in ("other", "signed") or (
        # |x| = |y| is (x - y)(x + y) = 0 for real x, y through the factor |x| + |y|, which
        # the factor rule cannot see: not proven is not wrong
        v == "other" and (ar.has(*_NOT_ANALYTIC) or krs.has(*_NOT_ANALYTIC)))
    if not undecided:
        return _res(kind, "incorrect", "incorrect", "不正解です", p)
    with np.errstate(all="ignore"):
        if _root_mismatch(ar, krs, specs, np.random.default_rng(kind.seed + 1)):
            return _res(kind, "incorrect", "incorrect", "不正解です", p)
    return _res(kind, "unverified", UNVERIFIED_EN, UNVERIFIED_JA, p,
                symbolic=v if v not in ("other", "signed") else "unknown")


def _to_complex(e: sympy.Expr) -> complex | None:
    if e.free_symbols:
        return None
    with np.errstate(all="ignore"):
        v = complex(_values_at(e, {}, 1)[0])
    return v if cmath.isfinite(v) else None


def _strip_unit(text: str, unit: str | None) -> str:
    if not unit:
        return text
    t = text.strip()
    u = unicodedata.normalize("NFKC", unit).strip()
    tn = unicodedata.normalize("NFKC", t)
    if u and tn.endswith("]") and tn[:-1].rstrip().endswith(u):  # "0.5 [rad/s]"
        tn = tn[:-1].rstrip()
    if u and tn.endswith(u) and len(tn) > len(u):
        return tn[: -len(u)].rstrip(" []")
    return text


def _grade_number(text: str, kind: NumberAnswer, key: Any) -> GradeResult:
    kv = _key_number(key)
    p = parse(_strip_unit(text, kind.unit), (), kind.limits)
    if p.shape != "scalar":
        return _wrong_shape(kind, p, "a single number", "一つの数")
    a = _to_complex(p.value)  # type: ignore[arg-type]
    if a is None:
        return _res(kind, "invalid", "not a finite number", "有限の数ではありません", p)

    floor = absolute_floor(kind.abs_tol, kind.zero_tol, abs(kv))

    def near(x: complex, y: complex) -> bool:  # the bound inside, up to binary rounding
        return abs(x - y) <= (kind.rel_tol * abs(y) + floor) * TOLERANCE_SLACK

    if near(a, kv):
        return _res(kind, "correct", "correct", "正解です", p)
    slips: list[tuple[str, complex, str, str]] = [
        ("sign", -kv, "sign error", "符号の誤りです"),
        ("reciprocal", 1 / kv if kv else math.inf, "you gave the reciprocal", "逆数になっています"),
        ("two_pi", kv * 2 * math.pi, "off by a factor 2π (rad/s vs Hz?)",
         "2π 倍ずれています（rad/s と Hz？）"),
        ("two_pi", kv / (2 * math.pi), "off by a factor 2π (rad/s vs Hz?)",
         "2π 倍ずれています（rad/s と Hz？）"),
    ]
    for e in (1, 2, 3, 6):
        for f in (10.0**e, 10.0**-e):
            slips.append(("power_of_ten", kv * f, "off by a power of ten — check the units",
                          "10 のべき乗倍ずれています。単位を確認してください"))
    for slip, val, en, ja in slips:
        if kv != 0 and cmath.isfinite(val) and near(a, val):
            return _res(kind, "incorrect", en, ja, p, slip=slip)
    return _res(kind, "incorrect", "incorrect", "不正解です", p)


def _numbers_of(p: Parsed) -> list[sympy.Expr] | None:
    if p.shape == "list":
        return list(p.value)  # type: ignore[arg-type]
    if p.shape == "matrix":
        m: sympy.ImmutableMatrix = p.value  # type: ignore[assignment]
        return list(m) if 1 in m.shape else None
    if p.shape == "scalar":
        return [p.value]  # type: ignore[list-item]
    return None


def _grade_number_set(text: str, kind: NumberSetAnswer, key: Any) -> GradeResult:
    want = [_key_number(v) for v in np.asarray(key, dtype=object).ravel()]
    p = parse(text, (), kind.limits)
    items = _numbers_of(p)
    if items is None:
        return _wrong_shape(kind, p, "a list of numbers like -1, -2+3j, -2-3j",
                            "-1, -2+3j, -2-3j のような数の並び")
    got: list[complex] = []
    for it in items:
        v = _to_complex(it)
        if v is None:
            return _res(kind, "invalid", f"not a finite number: {it}",
                        f"有限の数ではありません: {it}", p)
        got.append(v)
    floor = absolute_floor(kind.abs_tol, kind.zero_tol, max(abs(w) for w in want) if want else 0)
    bad_g, bad_w = match_sets(got, want, kind.rel_tol, floor)
    nk, ng = len(want), len(got)
    matched = ng - len(bad_g)
    if not bad_g and not bad_w:
        return _res(kind, "correct", "correct", "正解です", p)
    score = kind.max_score * matched / max(nk, ng) if kind.partial_credit else 0.0
    verdict = "partial" if kind.partial_credit and matched > 0 else "incorrect"
    it_en, it_ja = kind.item_en, kind.item_ja
    if ng != nk:
        # "expected 1 pole", "expected 2 poles" (issue 18, item 7)
        en = f"expected {nk} {it_en}{'' if nk == 1 else 's'}, got {ng}"
        ja = f"{it_ja}は {nk} 個のはずですが、{ng} 個あります"
    elif len(bad_g) == 1:
        z = _fmt_c(got[bad_g[0]])
        en = f"one {it_en} differs: your {it_en} {z} is not right"
        ja = f"{it_ja}が一つ違います：あなたの {z} は正しくありません"
    elif not match_sets([-g for g in got], want, kind.rel_tol, floor)[0]:
        en = "sign error: all values have the wrong sign"
        ja = "符号の誤り：すべての値の符号が逆です"
    else:
        wrong = ", ".join(_fmt_c(got[i]) for i in bad_g)
        en = f"these {it_en}s are not right: {wrong}"
        ja = f"次の{it_ja}は正しくありません: {wrong}"
    want_closed = not match_sets([w.conjugate() for w in want], want, 1e-9, 1e-9)[0]
    got_closed = not match_sets([g.conjugate() for g in got], got, kind.rel_tol, floor)[0]
    if want_closed and not got_closed:
        en += " (complex values come in conjugate pairs)"
        ja += "（複素数の値は共役の対になります）"
    return _res(kind, verdict, en, ja, p, score=score, matched=matched, expected_count=nk)


def _student_matrix(p: Parsed) -> sympy.ImmutableMatrix | None:
    if p.shape == "matrix":
        return p.value  # type: ignore[return-value]
    if p.shape == "list":
        return sympy.ImmutableMatrix([list(p.value)])  # type: ignore[arg-type]
    if p.shape == "scalar":
        return sympy.ImmutableMatrix([[p.value]])
    return None


def _is_vector(shape: tuple[int, int]) -> bool:
    return 1 in shape


def _shape_name(shape: tuple[int, int]) -> tuple[str, str]:
    r, c = shape
    if c == 1 and r > 1:
        return f"a column vector ({r}×1)", f"列ベクトル（{r}×1）"
    if r == 1 and c > 1:
        return f"a row vector (1×{c})", f"行ベクトル（1×{c}）"
    return f"a {r}×{c} matrix", f"{r}×{c} 行列"


def _grade_matrix(text: str, kind: MatrixAnswer, key: Any) -> GradeResult:
    table = kind.table
    K = _key_matrix(key, table)
    p = parse(text, table, kind.limits)
    A = _student_matrix(p)
    if A is None:
        return _wrong_shape(kind, p, "a vector or matrix", "ベクトルまたは行列")
    orient_en = orient_ja = ""
    if A.shape != K.shape:
        if A.shape == K.shape[::-1] and _is_vector(K.shape):
            if kind.orientation_matters:
                en, ja = _shape_name(K.shape)
                return _res(kind, "incorrect", f"wrong orientation: expected {en}",
                            f"向きが違います：{ja}です", p, slip="orientation")
            A = A.T
            orient_en = " (read as transposed)"
            orient_ja = "（転置として読みました）"
        else:
            en, ja = _shape_name(K.shape)
            return _res(kind, "incorrect", f"wrong size: expected {en}",
                        f"大きさが違います：{ja}です", p, slip="shape")
    pairs = list(zip(list(A), list(K), strict=True))
    cmps = _compare_exprs(pairs, kind)
    ok: list[bool | None] = []
    for (a, k), c in zip(pairs, cmps, strict=True):
        if c.status == "equal":
            ok.append(True)
        elif c.status == "different":
            ok.append(False)
        else:
            v = _symbolic(kind, "diff", a, k)
            ok.append(True if v == "zero" else False if v == "nonzero" else None)
    n = len(ok)
    good = sum(1 for x in ok if x)
    entries = [[ok[i * K.shape[1] + j] for j in range(K.shape[1])] for i in range(K.shape[0])]
    if good == n:
        return _res(kind, "correct", "correct" + orient_en, "正解です" + orient_ja, p,
                    entries=entries)
    if K.shape[0] == K.shape[1] and K.shape[0] > 1:
        tc = _compare_exprs(list(zip(list(A.T), list(K), strict=True)), kind)
        if all(c.status == "equal" for c in tc):
            return _res(kind, "incorrect", "your matrix is the transpose of the expected one",
                        "転置になっています", p, slip="transpose", entries=entries)
    if any(x is None for x in ok) and good + sum(1 for x in ok if x is None) == n:
        return _res(kind, "unverified", UNVERIFIED_EN, UNVERIFIED_JA, p, entries=entries)
    if all(c.status == "different" and c.ratio_const is not None and abs(c.ratio_const + 1) < 1e-6
           for c in cmps):
        return _res(kind, "incorrect", "sign error: every entry has the wrong sign",
                    "符号の誤り：すべての要素の符号が逆です", p, slip="sign", entries=entries)
    score = kind.max_score * good / n if kind.partial_credit else 0.0
    verdict = "partial" if kind.partial_credit and good > 0 else "incorrect"
    return _res(kind, verdict, f"{good} of {n} entries are correct" + orient_en,
                f"{n} 個中 {good} 個の要素が正しいです" + orient_ja, p, score=score,
                entries=entries)


def _grade_property(text: str, kind: MatrixPropertyAnswer, key: Any) -> GradeResult:
    p = parse(text, kind.table, kind.limits)
    A = _student_matrix(p)
    if A is None:
        return _wrong_shape(kind, p, "a vector or matrix", "ベクトルまたは行列")
    vals = [_to_complex(e) for e in A]
    if any(v is None for v in vals):
        return _res(kind, "invalid", "entries must be numbers", "要素は数である必要があります", p)
    M = np.array(vals, dtype=complex).reshape(A.shape)
    if np.all(np.abs(M.imag) <= 1e-12):
        M = M.real
    if kind.shape is not None and M.shape != tuple(kind.shape):
        if M.shape == tuple(kind.shape)[::-1] and _is_vector(kind.shape) \
                and not kind.orientation_matters:
            M = M.T
        else:
            en, ja = _shape_name(tuple(kind.shape))  # type: ignore[arg-type]
            slip = "orientation" if M.shape == tuple(kind.shape)[::-1] else "shape"
            return _res(kind, "incorrect", f"wrong size: expected {en}",
                        f"大きさが違います：{ja}です", p, slip=slip)
    r = kind.check(M)
    if not isinstance(r, PropertyResult):
        r = PropertyResult(bool(r))
    if r.ok:
        return _res(kind, "correct", r.feedback_en or "correct", r.feedback_ja or "正解です", p)
    frac = r.score if r.score is not None else 0.0
    verdict = "partial" if frac > 0 else "incorrect"
    return _res(kind, verdict, r.feedback_en or "incorrect", r.feedback_ja or "不正解です", p,
                score=kind.max_score * frac)


_TRUE = {"true", "t", "yes", "y", "1", "正", "真", "はい", "○", "〇", "◯", "o", "✓", "✔", "正しい"}
_FALSE = {"false", "f", "no", "n", "0", "誤", "偽", "いいえ", "×", "x", "✗", "✘", "誤り",
          "正しくない"}


def _grade_bool(text: str, kind: TrueFalseAnswer, key: Any) -> GradeResult:
    t = unicodedata.normalize("NFKC", text).strip().lower()
    if len(t) > 20 or (t not in _TRUE and t not in _FALSE):
        return _res(kind, "invalid", "answer true or false",
                    "正（true）か誤（false）で答えてください")
    val = t in _TRUE
    canon = "true" if val else "false"
    r = _res(kind, "correct" if val == bool(key) else "incorrect",
             "correct" if val == bool(key) else "incorrect",
             "正解です" if val == bool(key) else "不正解です")
    return GradeResult(**{**asdict(r), "canonical": canon, "tex": rf"\text{{{canon}}}"})


def _grade_choice(text: str, kind: ChoiceAnswer, key: Any) -> GradeResult:
    want = {key} if isinstance(key, str) else set(key)
    if not want <= set(kind.choices):
        raise _KeyError("choice key not among the choices")
    t = unicodedata.normalize("NFKC", text)
    if len(t) > 500:
        return _res(kind, "invalid", "answer too long", "解答が長すぎます")
    got = [c.strip() for c in t.replace(";", ",").split(",") if c.strip()]
    unknown = [c for c in got if c not in kind.choices]
    if unknown or not got:
        return _res(kind, "invalid", f"choose from {', '.join(kind.choices)}",
                    f"{', '.join(kind.choices)} から選んでください")
    if not kind.multiple and len(got) > 1:
        return _res(kind, "invalid", "choose one", "一つ選んでください")
    gs = set(got)
    canon = ",".join(sorted(gs))
    if gs == want:
        r = _res(kind, "correct", "correct", "正解です")
    elif kind.multiple and kind.partial_credit:
        frac = max(0.0, (len(gs & want) - len(gs - want)) / len(want))
        r = _res(kind, "partial" if frac > 0 else "incorrect",
                 "partly correct" if frac > 0 else "incorrect",
                 "一部正解です" if frac > 0 else "不正解です", score=kind.max_score * frac)
    else:
        r = _res(kind, "incorrect", "incorrect", "不正解です")
    return GradeResult(**{**asdict(r), "canonical": canon, "tex": ""})


def _key_tex(key: Any) -> str:
    if key is None:
        return ""
    if isinstance(key, sympy.Basic):
        return sympy.latex(key)
    if isinstance(key, np.ndarray):
        return sympy.latex(sympy.Matrix(key.tolist()))
    return str(key)


def _grade_text(text: str, kind: FreeTextAnswer | SelfCheckAnswer, key: Any) -> GradeResult:
    if len(text) > kind.max_length:
        return _res(kind, "invalid", f"answer too long (at most {kind.max_length} characters)",
                    f"解答が長すぎます（{kind.max_length} 文字まで）")
    t = text.strip()
    if isinstance(kind, FreeTextAnswer):
        return GradeResult(None, 0.0, kind.max_score, "pending", "answer stored; graded later",
                           "解答を保存しました。後で採点されます", canonical=t)
    return GradeResult(None, 0.0, kind.max_score, "self_check",
                       "compare your answer with the model answer",
                       "模範解答と比べてください", canonical=t, show_model_answer=True,
                       model_answer=_key_tex(key))


_GRADERS: list[tuple[type, Callable[[str, Any, Any], GradeResult]]] = [
    (EquationAnswer, _grade_equation),
    (ExpressionAnswer, _grade_expression),  # also rational function, polynomial, f(t)
    (NumberAnswer, _grade_number),
    (NumberSetAnswer, _grade_number_set),
    (MatrixAnswer, _grade_matrix),
    (MatrixPropertyAnswer, _grade_property),
    (TrueFalseAnswer, _grade_bool),
    (ChoiceAnswer, _grade_choice),
    (FreeTextAnswer, _grade_text),
    (SelfCheckAnswer, _grade_text),
]


def grade(answer: str, kind: AnswerKind, key: Any = None) -> GradeResult:
    """Grade one answer.

    Parameters
    ----------
    answer : str
        What the student typed (never evaluated as code).
    kind : AnswerKind
        The answer kind with its options (see :mod:`exercises.kinds`).
    key : object
        The model answer as the exercise bank computes it: sympy expression (expression,
        rational function, polynomial, function of t), ``sympy.Eq``/(lhs, rhs)/expression
        (equation), number (number), sequence of numbers (number set), numpy array or
        sympy Matrix (matrix), bool (true/false), choice id or ids (choice); unused for
        property-graded matrices and free text; shown after the attempt for self-check.

    Returns
    -------
    GradeResult
        Never raises for student input: invalid answers give verdict ``"invalid"``.

    Raises
    ------
    TypeError, ValueError
        If the key does not fit the kind (an exercise-bank bug).
    """
    if not isinstance(answer, str):
        return _res(kind, "invalid", "answer must be text", "解答は文字列である必要があります")
    for cls, fn in _GRADERS:
        if isinstance(kind, cls):
            grader = fn
            break
    else:
        raise TypeError(f"unknown answer kind {type(kind).__name__}")
    try:
        return grader(answer, kind, key)
    except ParseError as err:
        return _invalid(kind, err)
    except _KeyError:
        raise
    except (TypeError, ValueError, KeyError, AttributeError, IndexError):
        log.exception("grading failed")
        return _res(kind, "unverified", UNVERIFIED_EN, UNVERIFIED_JA)
    except (RecursionError, MemoryError, OverflowError, ArithmeticError):
        log.exception("grading failed")
        return _res(kind, "unverified", UNVERIFIED_EN, UNVERIFIED_JA)


def preview(answer: str, kind: AnswerKind) -> dict[str, Any]:
    """Live preview while typing: TeX and canonical form, or the parse error.

    Parameters
    ----------
    answer : str
        Partial or complete answer.
    kind : AnswerKind
        Gives the declared symbols and limits.

    Returns
    -------
    dict
        ``{"ok": True, "tex", "canonical", "notes"}`` (``notes``: how the answer was read,
        ``[{"en", "ja"}]``: "log is the natural logarithm", "1/2x is read as 1/(2x)") or
        ``{"ok": False, "message", "message_ja", "position"}``.
    """
    if isinstance(kind, (TrueFalseAnswer, ChoiceAnswer, FreeTextAnswer, SelfCheckAnswer)):
        return {"ok": True, "tex": "", "canonical": answer.strip(), "notes": []}
    text = _strip_unit(answer, kind.unit) if isinstance(kind, NumberAnswer) else answer
    try:
        p = parse(text, kind.table, kind.limits)
    except ParseError as err:
        return {"ok": False, **err.to_dict()}
    return {"ok": True, "tex": p.tex, "canonical": p.canonical,
            "notes": [{"en": en, "ja": ja} for en, ja in p.notes]}
