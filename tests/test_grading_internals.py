"""The grader's building blocks: results, numeric evaluation over the sympy tree, sample
points, the numeric comparison and its slip detection, the retry rounds, keys.

Each helper is held to what the module docstring of :mod:`exercises.grading` promises:
values exactly as sympy evaluates the expression, sample points in the documented ranges,
a relative tolerance, points that are not finite or near a pole skipped, borderline
differences left to the symbolic check, slips named.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import sympy as sp

from exercises import ExpressionAnswer, NumberAnswer, SymbolSpec, grade, specs
from exercises.grading import (
    _NP_FUNCS,
    _close,
    _Cmp,
    _compare_exprs,
    _compare_values,
    _invalid,
    _res,
    _sample,
    _slip_feedback,
    _valid,
    _values_at,
)
from exercises.parser import ParseError, parse, variable

x, y = sp.symbols("x y")


# -- _res / _invalid ---------------------------------------------------------------------


def test_res_scores_max_score_only_for_correct() -> None:
    kind = NumberAnswer(max_score=2.5)
    r = _res(kind, "correct")
    assert (r.correct, r.score, r.max_score, r.verdict) == (True, 2.5, 2.5, "correct")
    for verdict, correct in (("incorrect", False), ("partial", False), ("invalid", None),
                             ("unverified", None), ("pending", None)):
        r = _res(kind, verdict)
        assert (r.correct, r.score, r.max_score) == (correct, 0.0, 2.5), verdict
        assert r.verdict == verdict


def test_res_given_score_wins() -> None:
    kind = NumberAnswer(max_score=4.0)
    r = _res(kind, "partial", "half", "半分", score=1)
    assert r.score == 1.0 and isinstance(r.score, float) and r.correct is False
    assert (r.feedback_en, r.feedback_ja) == ("half", "半分")
    assert _res(kind, "correct", score=3.0).score == 3.0


def test_res_canonical_and_tex_from_the_parsed_answer() -> None:
    kind = ExpressionAnswer(symbols=specs("x"))
    p = parse("x^2/2", kind.table, kind.limits)
    r = _res(kind, "correct", parsed=p, slip="none", n=3)
    assert r.canonical == p.canonical and r.canonical
    assert r.tex == p.tex and r.tex
    assert r.details == {"slip": "none", "n": 3}
    r = _res(kind, "incorrect")
    assert r.canonical == "" and r.tex == "" and r.details == {}


@pytest.mark.parametrize("pos", [0, 1, 7])
def test_invalid_appends_the_position(pos: int) -> None:
    r = _invalid(NumberAnswer(), ParseError("unexpected ')'", pos, "予期しない ')'"))
    assert r.verdict == "invalid" and r.correct is None and r.score == 0.0
    assert r.feedback_ja == f"予期しない ')'（位置 {pos}）"
    assert r.feedback_en == f"unexpected ')' (at position {pos})"
    assert r.details == {"position": pos, "message": "unexpected ')'"}


def test_invalid_without_a_position() -> None:
    r = _invalid(NumberAnswer(), ParseError("empty answer", -1, "解答が空です"))
    assert r.feedback_ja == "解答が空です" and r.feedback_en == "empty answer"
    assert r.details == {"position": -1, "message": "empty answer"}


def test_invalid_at_position_zero_through_grade() -> None:
    r = grade(")", NumberAnswer(), 1)
    assert r.verdict == "invalid" and r.details["position"] == 0
    assert r.feedback_ja.endswith("（位置 0）")


# -- _values_at: exactly as sympy evaluates ----------------------------------------------

PTS = np.array([1.3 + 0.7j, -0.8 + 1.1j, 2.1 - 0.4j, 0.6 - 1.7j, -1.4 - 0.9j])


def _sympy_at(e: sp.Expr, pts: np.ndarray) -> np.ndarray:
    return np.array([complex(e.subs({x: complex(p), y: complex(p) / 2 + 0.3}).evalf())
                     for p in pts])


def _ours_at(e: sp.Expr, pts: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        return _values_at(e, {"x": pts, "y": pts / 2 + 0.3}, len(pts))


@pytest.mark.parametrize("e", [
    x, x + 2, x + y + 1, 3 * x, x * y, -x / 7, x**2 + 2 * x * y - y**3,
    x**-1, x**-3, 1 / (x**2 + 1), x**7, x**99, x**-150,
    sp.sqrt(x), 1 / sp.sqrt(x), x**sp.Rational(1, 3), x**sp.Rational(3, 2), x**sp.Rational(-2, 5),
    sp.Pow(x, sp.Float(0.5)), x**y, 2**x, sp.pi**x,
    sp.exp(-x), sp.sin(x), sp.cos(x), sp.tan(x), sp.sinh(x), sp.cosh(x), sp.tanh(x),
    sp.atan(x), sp.asin(x), sp.acos(x), sp.log(x), sp.Abs(x), sp.Abs(x) * x,
    sp.exp(sp.sin(x) * y) + sp.log(1 + x**2),
    sp.Integer(3) * x, sp.Rational(-2, 7) + x, sp.Float(0.25) * x, sp.pi * x, sp.E**x,
    sp.I * x, (2 + 3 * sp.I) * x, sp.pi + x * 0 + sp.E,
    sp.re(x), sp.im(x), sp.arg(x), sp.conjugate(x) * x, sp.atan2(sp.im(x), sp.re(x)),
])
def test_values_at_agrees_with_sympy(e: sp.Expr) -> None:
    np.testing.assert_allclose(_ours_at(e, PTS), _sympy_at(e, PTS), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("c", [sp.Integer(3), sp.Rational(-2, 7), sp.Float(0.1), sp.pi, sp.E,
                               sp.I, sp.EulerGamma, sp.Integer(0)])
def test_values_at_constants(c: sp.Expr) -> None:
    v = _values_at(c, {}, 4)
    assert v.shape == (4,) and v.dtype == complex
    assert np.all(v == complex(c.evalf()))


def test_values_at_non_finite_constants() -> None:
    with np.errstate(all="ignore"):
        for c in (sp.zoo, sp.nan, sp.oo, sp.Integer(10)**400):
            assert not np.any(np.isfinite(_values_at(c, {}, 3))), c


@pytest.mark.parametrize("n", [10_000, 10_001, -10_000, -10_001, 20_000, 123_457])
def test_values_at_large_integer_exponents(n: int) -> None:
    # points of modulus close to 1, where the power neither overflows nor underflows
    pts = np.exp(1j * np.array([0.3, 1.7, -2.2, 3.0])) * (1 + np.array([1, -2, 3, -1]) * 1e-5)
    np.testing.assert_allclose(_ours_at(x**n, pts), _sympy_at(x**n, pts), rtol=1e-9)


def test_values_at_astronomical_exponents() -> None:
    big = np.array([1.5 + 0.6j, -2.0 + 0.1j, 1.2 - 1.0j])
    small = big / 4
    for e, pts in ((x ** (-10**30), big), (x ** (10**30), small), (x ** (-10**5), big)):
        ref = _sympy_at(e, pts)
        assert np.all(ref == 0)
        # a value that underflowed to 0 from a non-zero base is not a value: the point is
        # skipped (two underflowed sides are not "equal"; issue 18, item 4)
        assert np.all(np.isnan(_ours_at(e, pts)))


def test_values_at_sqrt_of_negative_reals_is_imaginary() -> None:
    # sympy: sqrt(-2.0) = 1.414...*I exactly, no real part; sqrt(2.25) = 1.5 exactly
    pts = np.array([-2.0, -0.5, -3.0, 2.25, 0.04]) + 0j
    ours = _ours_at(sp.sqrt(x), pts)
    ref = _sympy_at(sp.sqrt(x), pts)
    np.testing.assert_allclose(ours, ref, rtol=1e-15)
    assert np.all(ours.real[:3] == 0) and np.all(ref.real[:3] == 0)
    assert np.all(ours.imag[3:] == 0) and list(ours.real[3:]) == [1.5, 0.2]


@pytest.mark.parametrize(("e", "n"), [
    *((c, 20_000) for c in (sp.pi * x, sp.E + x, sp.I * x, sp.Rational(2, 3) * x, 3 * x)),
    *((f(x / 3), 3000) for f in _NP_FUNCS), (sp.sqrt(x), 3000), (x ** sp.Rational(1, 3), 3000),
])
def test_values_at_is_vectorized(e: sp.Expr, n: int) -> None:
    # numpy over the whole array at once: thousands of points in about a millisecond (point
    # by point through sympy this takes seconds)
    pts = np.exp(1j * np.linspace(0, 6, n)) * 1.3
    t0 = time.perf_counter()
    v = _values_at(e, {"x": pts}, len(pts))
    assert time.perf_counter() - t0 < 0.5
    np.testing.assert_allclose(v[::997], _sympy_at(e, pts[::997]), rtol=1e-12)


def test_values_at_point_by_point_fallback() -> None:
    r = np.array([-1.5, -0.2, 0.7, 2.5]) + 0j
    for e in (sp.Heaviside(x), sp.Heaviside(x - 1), sp.sign(x), sp.floor(x), sp.re(x) + 1,
              sp.Max(x, 0), sp.Min(x, y)):
        np.testing.assert_allclose(_ours_at(e, r), _sympy_at(e, r), rtol=1e-12, atol=0,
                                   err_msg=str(e))
    # Heaviside's value at 0 is sympy's 1/2
    assert _values_at(sp.Heaviside(x), {"x": np.array([0j])}, 1)[0] == 0.5


def test_values_at_fallback_gives_nan_where_sympy_has_no_number() -> None:
    v = _ours_at(sp.Heaviside(x), PTS)  # Heaviside of a complex number is not a number
    assert np.all(np.isnan(v))


# -- _sample: the documented ranges, reproducible --------------------------------------

SPECS = (SymbolSpec("a", domain="positive"), SymbolSpec("b", domain="nonnegative"),
         SymbolSpec("c", domain="real"),
         variable("s"), SymbolSpec("n", domain="integer"), variable("t"),
         SymbolSpec("w", domain="positive", sample=(10.0, 20.0)),
         SymbolSpec("m", domain="integer", sample=(-2, 2)),
         SymbolSpec("q", domain="complex", sample=(-1.0, -0.5)))
N = 4000


def _spread(v: np.ndarray, lo: float, hi: float) -> None:
    assert np.all(v >= lo) and np.all(v <= hi)
    width = hi - lo
    assert v.min() < lo + 0.01 * width and v.max() > hi - 0.01 * width


def test_sample_ranges() -> None:
    env = _sample(SPECS, N, np.random.default_rng(3))
    assert set(env) == {sp.name for sp in SPECS}
    for name, v in env.items():
        assert v.shape == (N,) and v.dtype == complex, name
    for name, (lo, hi) in {"a": (0.5, 3.0), "b": (0.1, 3.0), "c": (-3.0, 3.0), "t": (0.1, 5.0),
                           "w": (10.0, 20.0)}.items():
        assert np.all(env[name].imag == 0), name
        _spread(env[name].real, lo, hi)


@pytest.mark.parametrize(("name", "lo", "hi"), [("s", 0.3, 1.2), ("q", -1.0, -0.5)])
def test_sample_complex_points(name: str, lo: float, hi: float) -> None:
    v = _sample(SPECS, N, np.random.default_rng(4))[name]
    _spread(v.real, lo, hi)
    _spread(np.abs(v.imag), 0.6, 2.0)
    assert 0.4 < np.mean(v.imag > 0) < 0.6  # both half-planes


def test_sample_symbols_without_assumptions_in_every_quadrant() -> None:
    v = _sample((SymbolSpec("x"),), N, np.random.default_rng(5))["x"]
    _spread(np.abs(v.real), 0.3, 3.0)
    _spread(np.abs(v.imag), 0.3, 3.0)
    for part in (v.real, v.imag):
        assert 0.4 < np.mean(part > 0) < 0.6


def test_sample_integers_inclusive() -> None:
    env = _sample(SPECS, 600, np.random.default_rng(5))
    for name, want in (("n", set(range(1, 7))), ("m", set(range(-2, 3)))):
        v = env[name]
        assert np.all(v.imag == 0) and np.all(v.real == np.round(v.real))
        assert set(v.real.astype(int).tolist()) == want, name


def test_sample_reproducible_from_the_rng() -> None:
    one = _sample(SPECS, 20, np.random.default_rng(11))
    two = _sample(SPECS, 20, np.random.default_rng(11))
    other = _sample(SPECS, 20, np.random.default_rng(12))
    for name in one:
        np.testing.assert_array_equal(one[name], two[name])
        assert not np.array_equal(one[name], other[name])
    rng = np.random.default_rng(11)
    first, second = _sample(SPECS, 20, rng), _sample(SPECS, 20, rng)
    assert not np.array_equal(first["a"], second["a"])  # the rng moves on


# -- _valid / _close ---------------------------------------------------------------------


def test_valid_skips_non_finite_and_near_poles_of_any_sign_or_phase() -> None:
    ordinary = [1.0, 2.0, -1.5, 0.5j, 3.0, 0.0, 1.0 - 1.0j, 2.5, -0.7, 1.2, 2.2, 0.9, 1.1]
    v = np.array([*ordinary, -2.5e11, 3e11j, 1e13, -1e13, 1e13j, -1e13j, 1e13 + 1e13j,
                  complex("inf"), complex("nan"), complex(1, float("inf"))])
    # the typical |v| is about 1 here: the ceiling is 1e12 (1e8 times it is less)
    assert _valid(v).tolist() == [True] * len(ordinary) + [True, True, False, False, False,
                                                           False, False, False, False, False]


def test_valid_ceiling_is_relative_to_the_typical_value() -> None:
    # a point near a pole is far above the others; values that are all large are values
    # (a degree-13 polynomial with 14-digit coefficients: issue 18, item 4)
    assert _valid(np.array([1e12 - 1e-4, 1e12, 1e12 + 0.5, 1.0, 2.0, 3.0, 4.0])).tolist() == [
        True, True, False, True, True, True, True]
    big = np.array([3e20, -5e21, 7e19j, 2e20])
    assert _valid(big).all()
    assert _valid(np.append(big, 1e30)).tolist() == [True, True, True, True, False]


def test_close_tolerances() -> None:
    def c(a: complex, b: complex, rel: float, abs_: float) -> bool:
        return bool(_close(np.array([a]), np.array([b]), rel, abs_)[0])

    assert c(0, 0, 1e-8, 0) and c(0, 0, 1e-8, 1e-12) and c(1, 1, 0, 0)
    assert c(1e-13, 0, 1e-8, 1e-12) and not c(1e-11, 0, 1e-8, 1e-12)
    assert c(1e6 + 1e-3, 1e6, 1e-8, 0) and not c(1e6 + 1, 1e6, 1e-8, 0)
    assert not c(0, 1, 1e-8, 1e-12) and not c(1, 0, 1e-8, 1e-12)
    assert not c(1, -1, 1e-8, 1e-12) and not c(-1, 1, 1e-8, 1e-12)
    assert not c(3, 4, 1e-8, 1e-12) and not c(4, 3, 1e-8, 1e-12)
    # relative to the larger magnitude, whatever the signs or phases
    for a, b in ((-1.0, -0.5), (-0.5, -1.0), (-1j, -0.5j), (0.5j, 1j)):
        assert c(a, b, 0.6, 0), (a, b)
        assert not c(a, b, 0.4, 0), (a, b)


# -- _compare_values ----------------------------------------------------------------------

K = np.array([0.7, 1.3, 2.2, 2.9, 0.55, 1.8]) + 0j


def test_compare_equal_within_the_relative_tolerance() -> None:
    assert _compare_values(K, K.copy(), 1e-8, 1e-12).status == "equal"
    assert _compare_values(K * (1 + 5e-9), K, 1e-8, 1e-12).status == "equal"
    assert _compare_values(K * 1e6 * (1 + 5e-9), K * 1e6, 1e-8, 0).status == "equal"
    assert _compare_values(K * 2, K, 1e-8, 1e-12).status == "different"


def test_compare_skips_invalid_points_of_either_side() -> None:
    a = K.copy()
    a[0] = complex("nan")
    a[1] = 1e13
    k = K.copy()
    k[2] = complex("inf")
    assert _compare_values(a, k, 1e-8, 1e-12).status == "equal"
    assert _compare_values(k, a, 1e-8, 1e-12).status == "equal"


def test_compare_needs_three_valid_points() -> None:
    nan = complex("nan")
    a = np.array([1.0, 2.0, 3.0, nan, nan, nan])
    assert _compare_values(a, a.copy(), 1e-8, 1e-12).status == "equal"
    assert _compare_values(2 * a, a, 1e-8, 1e-12).status == "different"
    a[2] = nan
    assert _compare_values(a, a.copy(), 1e-8, 1e-12).status == "inconclusive"
    assert _compare_values(2 * a, a, 1e-8, 1e-12).status == "inconclusive"


@pytest.mark.parametrize("scale", [1.0, 1e-3, 1e3, -1.0, 1j])
def test_compare_borderline_is_inconclusive(scale: complex) -> None:
    k = K * scale
    # 2e-6 relative: above the 1e-8 tolerance, below the clear-difference threshold
    assert _compare_values(k * (1 + 2e-6), k, 1e-8, 1e-12).status == "inconclusive"
    assert _compare_values(k, k * (1 + 2e-6), 1e-8, 1e-12).status == "inconclusive"
    one = k.copy()
    one[3] *= 1 + 2e-6  # borderline at a single point, exact elsewhere
    assert _compare_values(one, k, 1e-8, 1e-12).status == "inconclusive"
    assert _compare_values(k * (1 + 2e-4), k, 1e-8, 1e-12).status == "different"


def test_compare_clear_threshold_follows_a_loose_tolerance() -> None:
    # with rel = 1e-6 (the matrix default) a difference below 100 * rel is borderline
    assert _compare_values(K * (1 + 5e-5), K, 1e-6, 1e-9).status == "inconclusive"
    assert _compare_values(K * (1 + 5e-4), K, 1e-6, 1e-9).status == "different"


def test_compare_clear_threshold_edges() -> None:
    # clear = max(1e-5, min(100 rel, 0.1)): a relative difference of exactly `clear` is
    # still borderline, just above it is different (binary-exact values)
    ten, nine = np.full(4, 10.0) + 0j, np.full(4, 9.0) + 0j
    assert _compare_values(ten, nine, 1e-3, 1e-9).status == "inconclusive"  # 1/10 = 0.1
    hundred = np.full(4, 100.0) + 0j
    assert _compare_values(hundred, hundred - 1.0, 1e-4, 1e-9).status == "inconclusive"
    assert _compare_values(hundred, hundred - 1.005, 1e-4, 1e-9).status == "different"


def test_compare_ratio_ignores_key_points_at_zero_and_a_zero_ratio() -> None:
    # a key value |k| <= 1e-12 is no point to take a ratio at: the answer is 2 × key
    k = np.array([1e-12, 1.0, 2.0, 3.0]) + 0j
    a = np.array([5.0, 2.0, 4.0, 6.0]) + 0j
    assert _compare_values(a, k, 1e-8, 1e-15).ratio_const == 2
    # a ratio of 1e-12 is no "constant factor" slip (the answer is just about zero)
    k = np.array([1.0, 2.0, 4.0, 8.0]) + 0j
    got = _compare_values(1e-12 * k, k, 1e-8, 1e-15)
    assert got.status == "different" and got.ratio_const is None


def test_sign_slip_only_within_1e6_of_minus_one() -> None:
    assert _slip_feedback(_Cmp("different", ratio_const=-1 + 0.9e-6j))[0] == "sign"
    assert _slip_feedback(_Cmp("different", ratio_const=complex(-1, 1e-6)))[0] == "factor"
    assert _slip_feedback(_Cmp("different", ratio_const=-2 + 0j))[0] == "factor"


def test_compare_clear_at_one_point_is_different() -> None:
    a = K.copy()
    a[0] *= 1 + 1e-6
    a[4] = 3.0
    assert _compare_values(a, K, 1e-8, 1e-12).status == "different"


@pytest.mark.parametrize("off", [1e6j, -1e6j, 1e6])
def test_compare_clearly_different_whatever_the_phase(off: complex) -> None:
    small = np.array([1.0, 2.0, 3.0, 1.5]) + 0j
    big = small + 1 + off
    assert _compare_values(big, small, 1e-8, 1e-12).status == "different"
    assert _compare_values(small, big, 1e-8, 1e-12).status == "different"


def test_compare_tiny_values_are_compared_relatively() -> None:
    # microsecond time constants: a factor 2 is a clear difference, not a borderline one
    k = K * 1e-6
    c = _compare_values(2 * k, k, 1e-8, 1e-12)
    assert c.status == "different" and c.ratio_const == pytest.approx(2)
    assert _compare_values(k * (1 + 2e-6), k, 1e-8, 1e-15).status == "inconclusive"


@pytest.mark.parametrize("factor", [2.0, 0.5, -1.0, -0.5, 1j, -3 + 4j, 1e-3])
@pytest.mark.parametrize("key", [K, -K, K * 1j, K * 0.1, -K * 0.01])
def test_compare_detects_a_constant_factor(factor: complex, key: np.ndarray) -> None:
    c = _compare_values(key * factor, key, 1e-8, 1e-12)
    assert c.status == "different" and c.ratio_const == pytest.approx(factor, rel=1e-9)
    assert c.product_one is False


def test_compare_ratio_ignores_zeros_of_the_key() -> None:
    k = np.array([0.0, 1.0, 2.0, 3.0])
    c = _compare_values(2 * k, k, 1e-8, 1e-12)
    assert c.status == "different" and c.ratio_const == pytest.approx(2)
    k = np.array([0.0, 0.0, 2.0, 3.0])
    c = _compare_values(2 * k + np.array([1.0, 1.0, 0, 0]), k, 1e-8, 1e-12)
    assert c.status == "different" and c.ratio_const is None  # two points are too few


@pytest.mark.parametrize("key", [K, -K, K * 1j, K * 0.1])
def test_compare_detects_the_reciprocal(key: np.ndarray) -> None:
    c = _compare_values(1 / key, key, 1e-8, 1e-12)
    assert c.status == "different" and c.product_one is True


ONES = np.ones(6, dtype=complex)


@pytest.mark.parametrize(("a", "k"), [
    (K + 0.1, K),  # ratio 1.03 … 1.2: not constant
    (K**2, K),
    (np.array([0.5, 0.6, 0.7, 0.8, 0.9, 0.65]) + 0j, ONES),  # products in (0, 2), not 1
    (np.array([1.0, 2.0, 3.0, 1.5, 2.5, 0.5]) + 0j, ONES),  # agrees at one point only
    (0.5 / K + 0.1, K),
])
def test_compare_plain_difference_names_no_slip(a: np.ndarray, k: np.ndarray) -> None:
    c = _compare_values(a, k, 1e-8, 1e-12)
    assert c.status == "different" and c.ratio_const is None and c.product_one is False
    assert _slip_feedback(c) == ("", "incorrect", "不正解です")


def test_compare_zero_answer_is_no_factor() -> None:
    c = _compare_values(np.zeros(6, dtype=complex), K, 1e-8, 1e-12)
    assert c.status == "different" and c.ratio_const is None and not c.product_one


# -- _slip_feedback -------------------------------------------------------------------------


@pytest.mark.parametrize(("cmp", "slip"), [
    (_Cmp("different", ratio_const=-1 + 0j), "sign"),
    (_Cmp("different", ratio_const=-1 + 5e-7j), "sign"),
    (_Cmp("different", ratio_const=-1.0000005 + 0j), "sign"),
    (_Cmp("different", ratio_const=-1.00001 + 0j), "factor"),
    (_Cmp("different", ratio_const=-0.5 + 0j), "factor"),
    (_Cmp("different", ratio_const=-2 + 0j), "factor"),
    (_Cmp("different", ratio_const=2 + 0j), "factor"),
    (_Cmp("different", ratio_const=1j), "factor"),
    (_Cmp("different", ratio_const=-1 + 0.5j), "factor"),
    (_Cmp("different", product_one=True), "reciprocal"),
    (_Cmp("different"), ""),
])
def test_slip_feedback(cmp: _Cmp, slip: str) -> None:
    got, en, ja = _slip_feedback(cmp)
    assert got == slip
    assert (en, ja) == {
        "sign": ("sign error: your answer is the negative of the expected one",
                 "符号の誤り：期待される答えと符号が逆です"),
        "factor": ("off by a constant factor", "定数倍ずれています"),
        "reciprocal": ("your answer is the reciprocal of the expected one",
                       "期待される答えの逆数になっています"),
        "": ("incorrect", "不正解です"),
    }[slip]


# -- _compare_exprs: same points for every pair, up to three rounds -----------------------

NSPEC = (SymbolSpec("n", domain="integer", sample=(0, 1)),)
n_ = sp.Symbol("n")


def _draws(seed: int, rounds: int) -> list[int]:
    rng = np.random.default_rng(seed)
    return [int(_sample(NSPEC, 1, rng)["n"][0].real) for _ in range(rounds)]


def _seed_with(pattern: list[int]) -> int:
    return next(s for s in range(10_000) if _draws(s, len(pattern)) == pattern)


def _kind(symbols: tuple[SymbolSpec, ...], points: int, seed: int) -> ExpressionAnswer:
    return ExpressionAnswer(symbols=symbols, points=points, seed=seed)


def test_compare_exprs_retries_inconclusive_pairs() -> None:
    # 1/n is a pole at n = 0; one point per round: the third round brings the third
    # valid point
    seed = _seed_with([1, 1, 1])
    c = _compare_exprs([(1 / n_, 1 / n_), (2 / n_, 1 / n_)], _kind(NSPEC, 1, seed))
    assert [r.status for r in c] == ["equal", "different"]
    assert c[1].ratio_const == pytest.approx(2)


def test_compare_exprs_at_most_three_rounds() -> None:
    seed = _seed_with([1, 0, 1, 1])  # only two valid points in three rounds
    decimal = sp.Float(1.0) / n_  # a decimal: no exact comparison after the rounds
    c = _compare_exprs([(decimal, 1 / n_)], _kind(NSPEC, 1, seed))
    assert c[0].status == "inconclusive"
    seed = _seed_with([0, 0, 0])
    assert _compare_exprs([(decimal, 1 / n_)], _kind(NSPEC, 1, seed))[0].status \
        == "inconclusive"
    # written exactly, the same pair is decided by exact arithmetic
    assert _compare_exprs([(1 / n_, 1 / n_)], _kind(NSPEC, 1, seed))[0].status == "equal"


def test_compare_exprs_decided_pairs_keep_their_verdict() -> None:
    seed = _seed_with([1, 1, 1])
    # pair 0 is decided in round 1 (no pole), pair 1 only in round 3
    c = _compare_exprs([(x + 0 * n_, x), (1 / n_, 1 / n_)],
                       _kind((SymbolSpec("x"), *NSPEC), 3, seed))
    assert [r.status for r in c] == ["equal", "equal"]


def test_compare_exprs_same_points_for_every_pair() -> None:
    xs = (SymbolSpec("x"),)
    c = _compare_exprs([(x, x), (-x, x), (1 / x, x), (x + 1, x)], _kind(xs, 6, 1))
    assert [r.status for r in c] == ["equal", "different", "different", "different"]
    assert c[1].ratio_const == pytest.approx(-1) and c[2].product_one
    assert c[3].ratio_const is None and not c[3].product_one


def test_compare_exprs_answer_that_cannot_be_evaluated_is_inconclusive() -> None:
    c = _compare_exprs([(sp.Symbol("undeclared"), x)], _kind((SymbolSpec("x"),), 6, 1))
    assert c[0].status == "inconclusive"
