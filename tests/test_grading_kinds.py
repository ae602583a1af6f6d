"""`grade` on each answer kind: correct, incorrect with the right slip feedback, invalid with a
message, unverified; tolerances, near-pole points, keys that do not fit the kind."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
import sympy as sp

from exercises import (
    ChoiceAnswer,
    EquationAnswer,
    ExpressionAnswer,
    FreeTextAnswer,
    FunctionOfTAnswer,
    MatrixAnswer,
    MatrixPropertyAnswer,
    NumberAnswer,
    NumberSetAnswer,
    PolynomialAnswer,
    PropertyResult,
    RationalFunctionAnswer,
    SelfCheckAnswer,
    SymbolSpec,
    TrueFalseAnswer,
    grade,
    preview,
    specs,
    symbolic,
)
from exercises.grading import UNVERIFIED_EN, UNVERIFIED_JA

x, y, s, t, T, n, m = sp.symbols("x y s t T n m")
XK = ExpressionAnswer(symbols=specs("x"))


@pytest.fixture
def runner() -> Iterator[dict[str, str]]:
    """A symbolic runner that answers what the test says (per op), recording the calls."""
    said: dict[str, str] = {}
    before = symbolic._runner

    def fake(op: str, a: sp.Expr, b: sp.Expr, timeout: float) -> str:
        said.setdefault("calls", "")
        said["calls"] += op + ","
        return said.get(op, "unknown")

    symbolic.use(fake)
    try:
        yield said
    finally:
        symbolic.use(before)


# -- expressions ---------------------------------------------------------------------------


def test_expression_tolerance_is_relative_1e8_by_default() -> None:
    assert grade("x*(1+1e-9)", XK, x).verdict == "correct"
    assert grade("1000000 x*(1+1e-9)", XK, 1000000 * x).verdict == "correct"
    # written exactly, an exact answer is compared exactly (issue 18, item 5)
    assert grade("x*(1+10^-9)", XK, x).verdict == "incorrect"
    r = grade("x*(1+10^-4)", XK, x)
    assert r.verdict == "incorrect" and r.details["slip"] == "factor"
    loose = ExpressionAnswer(symbols=specs("x"), rel_tol=1e-3)
    assert grade("x*(1+10^-4)", loose, x).verdict == "correct"


@pytest.mark.parametrize("rel", [1e-3, 5e-3, 1e-2, 5e-2])
def test_loose_tolerance_still_names_clear_slips(rel: float) -> None:
    # a factor 2 or a sign is clearly different at any tolerance, never "unverified"
    kind = ExpressionAnswer(symbols=specs("x"), rel_tol=rel)
    assert grade("2x", kind, x).details == {"slip": "factor"}
    assert grade("-x", kind, x).details == {"slip": "sign"}
    assert grade("x + 1", kind, x).details == {"slip": ""}
    assert grade("x*(1 + 10^-4)", kind, x).verdict == "correct"
    mat = MatrixAnswer(symbols=specs("x"), rel_tol=rel)
    r = grade("[2x; 1]", mat, sp.Matrix([x, 1]))
    assert r.verdict == "partial" and r.details == {"entries": [[False], [True]]}


def test_expression_borderline_goes_to_the_symbolic_check() -> None:
    # too close to call numerically; simplify cannot decide (a rational function it could:
    # x·(1 + 1e-7) − x is not 0)
    r = grade("sin(x)*(1+1e-7)", XK, sp.sin(x))
    assert r.verdict == "unverified" and r.correct is None and r.score == 0
    assert (r.feedback_en, r.feedback_ja) == (UNVERIFIED_EN, UNVERIFIED_JA)
    assert r.details["symbolic"] == "unknown"
    r = grade("1 + 1/1000000", XK, sp.Integer(1))  # exact constants: compared exactly
    assert r.verdict == "incorrect" and r.feedback_en == "incorrect"
    assert r.feedback_ja == "不正解です" and "symbolic" not in r.details
    r = grade("1 + 1e-7 sin(1)", XK, sp.Integer(1))  # constants: simplify decides
    assert r.verdict == "incorrect" and r.details["symbolic"] is True


def test_expression_symbolic_zero(runner: dict[str, str]) -> None:
    runner["diff"] = "zero"
    r = grade("sin(x)*(1+1e-7)", XK, sp.sin(x))
    assert r.verdict == "correct" and r.details == {"symbolic": True}
    runner["diff"] = "nonzero"
    r = grade("sin(x)*(1+1e-7)", XK, sp.sin(x))
    assert r.verdict == "incorrect" and r.details == {"symbolic": True}
    runner["diff"] = "timeout"
    r = grade("sin(x)*(1+1e-7)", XK, sp.sin(x))
    assert r.verdict == "unverified" and r.details == {"symbolic": "timeout"}


def test_expression_decided_numerically_never_asks_simplify(runner: dict[str, str]) -> None:
    for ans in ("2x/2 + x - x", "x^2/x", "-x", "1/x", "x + 1"):
        grade(ans, XK, x)
    assert "calls" not in runner


@pytest.mark.parametrize(("ans", "slip", "en"), [
    ("-x/2", "factor", "off by a constant factor"),
    ("3x", "factor", "off by a constant factor"),
    ("-x", "sign", "sign error: your answer is the negative of the expected one"),
    ("1/x", "reciprocal", "your answer is the reciprocal of the expected one"),
    ("x + 1/10", "", "incorrect"),
    ("1/(2x)", "", "incorrect"),
    ("0", "", "incorrect"),
])
def test_expression_slips(ans: str, slip: str, en: str) -> None:
    r = grade(ans, XK, x)
    assert r.verdict == "incorrect" and r.correct is False and r.score == 0
    assert r.details == {"slip": slip} and r.feedback_en == en


def test_expression_near_poles_are_skipped() -> None:
    # n = 1 is a pole of the key: those points are left out, the others decide
    kind = ExpressionAnswer(symbols=(SymbolSpec("n", domain="integer", sample=(1, 2)),))
    assert grade("2/(2n - 2)", kind, 1 / (n - 1)).verdict == "correct"
    assert grade("-2/(2n - 2)", kind, 1 / (n - 1)).details["slip"] == "sign"


def test_rational_function_hint() -> None:
    rf = RationalFunctionAnswer(symbols=specs("s"))
    r = grade("exp(-s)/(s+1)", rf, 1 / (s + 1))
    assert r.feedback_en == "incorrect (not a rational function of s)"
    assert r.feedback_ja == "不正解です（s の有理関数ではありません）"
    r = grade("2 exp(-s)/(s+1)", rf, 2 * sp.exp(-s) / (s + 1) * 3)
    assert r.feedback_en == "off by a constant factor (not a rational function of s)"
    r = grade("1/(s+2)", rf, 1 / (s + 1))
    assert (r.feedback_en, r.feedback_ja) == ("incorrect", "不正解です")
    assert grade("1/(s+1)", rf, 1 / (s + 1)).verdict == "correct"
    assert grade("(s+2)/((s+1)(s+2))", rf, 1 / (s + 1)).verdict == "correct"


def test_rational_function_hint_on_the_symbolic_path(runner: dict[str, str]) -> None:
    runner["diff"] = "nonzero"
    rf = RationalFunctionAnswer(symbols=specs("s"))
    r = grade("exp(-s)*(1+10^-7)/(s+1)", rf, sp.exp(-s) / (s + 1))
    assert r.feedback_en == "incorrect (not a rational function of s)"
    assert r.feedback_ja == "不正解です（s の有理関数ではありません）"
    r = grade("(1+10^-7)/(s+1)", rf, 1 / (s + 1))
    assert (r.feedback_en, r.feedback_ja) == ("incorrect", "不正解です")


def test_function_of_t_has_no_rational_function_hint() -> None:
    kind = FunctionOfTAnswer(symbols=specs("t"))
    r = grade("exp(-2t)", kind, sp.exp(-t))
    assert (r.verdict, r.feedback_en, r.feedback_ja) == ("incorrect", "incorrect", "不正解です")
    assert grade("exp(-t)", kind, sp.exp(-t)).verdict == "correct"
    assert grade("e^(-t)*1", kind, sp.exp(-t)).verdict == "correct"


def test_polynomial_kind() -> None:
    kind = PolynomialAnswer(symbols=specs("s"))
    r = grade("1/s + s", kind, s**2 + 1)
    assert r.verdict == "incorrect" and r.details == {"slip": "not_polynomial"}
    assert (r.feedback_en, r.feedback_ja) == ("not a polynomial in s", "s の多項式ではありません")
    assert grade("(s+1)^2 - 2s", kind, s**2 + 1).verdict == "correct"
    assert grade("2s^2 + 2", kind, s**2 + 1).details == {"slip": "factor"}
    assert grade("s^2 + 2", kind, s**2 + 1).verdict == "incorrect"
    up = PolynomialAnswer(symbols=specs("s"), up_to_factor=True)
    r = grade("2s^2 + 2", up, s**2 + 1)
    assert r.verdict == "correct" and r.feedback_en == "correct (up to a constant factor)"
    assert r.feedback_ja == "正解です（定数倍は問いません）"
    r = grade("s^2 + 2", up, s**2 + 1)
    assert r.verdict == "incorrect" and r.details == {"slip": ""}
    assert grade("s^2 + 1", up, s**2 + 1).feedback_en == "correct"


def test_expression_kind_without_var_checks_no_form() -> None:
    rf = RationalFunctionAnswer(symbols=specs("x"), var="s")  # var not declared
    r = grade("exp(-x)", rf, sp.exp(-x) * 2)
    assert r.feedback_en == "off by a constant factor"
    poly = PolynomialAnswer(symbols=specs("x"), var="s")
    assert grade("1/x", poly, 1 / x).verdict == "correct"


def test_expression_wrong_shape() -> None:
    r = grade("[x, 1]", XK, x)
    assert r.verdict == "invalid" and r.feedback_en == "expected a single expression"
    assert r.feedback_ja == "一つの式で答えてください"


# -- keys -----------------------------------------------------------------------------------


def test_expression_keys_of_every_type() -> None:
    num = ExpressionAnswer()
    assert grade("3", num, 3).verdict == "correct"
    assert grade("3", num, np.int64(3)).verdict == "correct"
    assert grade("0.25", num, 0.25).verdict == "correct"
    assert grade("1+2j", num, 1 + 2j).verdict == "correct"
    assert grade("1-2j", num, 1 + 2j).verdict == "incorrect"
    assert grade("1+2j", num, np.complex128(1 + 2j)).verdict == "correct"
    assert grade("3j", num, 3j).verdict == "correct"
    for bad in (True, "3", [3], None):
        with pytest.raises(ValueError):
            grade("3", num, bad)
    with pytest.raises(ValueError, match="not declared"):
        grade("x", XK, y)
    assert grade("x", XK, sp.Symbol("x", positive=True)).verdict == "correct"


@pytest.mark.parametrize("key", [True, False, "1", float("inf"), complex("nan"), sp.oo, sp.zoo,
                                 sp.Symbol("x"), None, [1]])
def test_number_key_must_be_a_finite_constant(key: object) -> None:
    with pytest.raises(ValueError, match="finite constant"):
        grade("1", NumberAnswer(), key)


def test_number_keys_that_fit() -> None:
    kind = NumberAnswer()
    for key in (1, 1.0, 1 + 0j, np.float64(1), np.int32(1), sp.Integer(1), sp.cos(0)):
        assert grade("1", kind, key).verdict == "correct", key
    assert grade("sqrt(2)/2", kind, 1 / sp.sqrt(2)).verdict == "correct"


# -- equations ----------------------------------------------------------------------------

EQ = EquationAnswer(symbols=specs("x", "y", domain="positive"))


@pytest.mark.parametrize("key", [sp.Eq(y, 2 * x), (y, 2 * x), y - 2 * x, (y - 2 * x, 0)])
def test_equation_key_forms(key: object) -> None:
    for ans in ("y = 2x", "2x = y", "3y = 6x", "y - 2x = 0", "0 = 4x - 2y"):
        r = grade(ans, EQ, key)
        assert r.verdict == "correct" and r.feedback_en == "correct" and r.details == {}, ans
    for ans in ("y = -2x", "y = 2x + 1", "y = x", "y + 2x = 0"):
        assert grade(ans, EQ, key).verdict == "incorrect", ans


def test_equation_keys_that_do_not_fit() -> None:
    for key in ([y, 2 * x], "y = 2x", (y, 2 * x, 0)):
        with pytest.raises(ValueError):
            grade("y = 2x", EQ, key)


def test_equation_bare_expressions() -> None:
    r = grade("y - 2x", EQ, sp.Eq(y, 2 * x))
    assert r.verdict == "invalid" and r.feedback_en == "expected an equation (lhs = rhs)"
    assert r.feedback_ja == "等式（左辺 = 右辺）で答えてください"
    bare = EquationAnswer(symbols=specs("x", "y"), allow_bare_expression=True)
    assert grade("y - 2x", bare, sp.Eq(y, 2 * x)).verdict == "correct"
    assert grade("y + 2x", bare, sp.Eq(y, 2 * x)).verdict == "incorrect"
    assert grade("y = 2x", bare, sp.Eq(y, 2 * x)).verdict == "correct"
    assert grade("[y, x]", bare, sp.Eq(y, 2 * x)).verdict == "invalid"


@pytest.mark.parametrize("ans", ["x = x", "y + x = x + y", "sin(x)^2 + cos(x)^2 = 1",
                                 "1/(x+y) = 1/(y+x)"])
def test_equation_trivial(ans: str) -> None:
    r = grade(ans, EQ, sp.Eq(y, 2 * x))
    assert r.verdict == "incorrect" and r.details == {"slip": "trivial"}
    assert r.feedback_en == "your equation holds for every value (0 = 0)"


@pytest.mark.parametrize("ans", ["0 = x + 5", "x/10 = 0", "y = 2", "x = y/100"])
def test_equation_wrong_is_not_trivial(ans: str) -> None:
    r = grade(ans, EQ, sp.Eq(y, 2 * x))
    assert r.verdict == "incorrect" and r.details.get("slip") != "trivial"


def test_equation_integer_zero_at_some_points_is_not_trivial() -> None:
    kind = EquationAnswer(symbols=(SymbolSpec("n", domain="integer"),))
    r = grade("n = 2", kind, sp.Eq(n, 3))
    assert r.verdict == "incorrect" and r.details.get("slip") != "trivial"


@pytest.mark.parametrize("ans", ["x/2 = y/4", "-y = -2x", "1000000 y = 2000000 x",
                                 "y/1000000 = x/500000", "(1+2j) y = (2+4j) x"])
def test_equation_constant_multiples_are_plainly_correct(ans: str) -> None:
    r = grade(ans, EQ, sp.Eq(y, 2 * x))
    assert (r.verdict, r.feedback_en, r.feedback_ja, r.details) == \
        ("correct", "correct", "正解です", {})


def test_equation_points_where_a_side_is_undefined_are_skipped() -> None:
    # (n^2 - 1)/(n - 1) is 0/0 at n = 1; the key is zero wherever a = b
    kind = EquationAnswer(symbols=(SymbolSpec("n", domain="integer", sample=(1, 2)),
                                   SymbolSpec("y")))
    r = grade("y = (n^2 - 1)/(n - 1)", kind, sp.Eq(y, n + 1))
    assert (r.verdict, r.feedback_en, r.details) == ("correct", "correct", {})
    ab = EquationAnswer(symbols=(SymbolSpec("a", domain="integer", sample=(1, 2)),
                                 SymbolSpec("b", domain="integer", sample=(1, 2))))
    a, b = sp.symbols("a b")
    r = grade("2a = 2b", ab, sp.Eq(a, b))
    assert (r.verdict, r.feedback_en, r.details) == ("correct", "correct", {})


def test_equation_keys_of_any_sign_and_size_decided_numerically() -> None:
    for key, ans in ((sp.Eq(0, x + y), "x + y = 0"), (sp.Eq(x / 10, y / 10), "x = y"),
                     (sp.Eq(y * 1e-3, x * 1e-3), "1000 y = 1000 x")):
        r = grade(ans, EQ, key)
        assert (r.verdict, r.feedback_en, r.details) == ("correct", "correct", {}), ans


def _seed(pattern: list[int], spec: tuple[SymbolSpec, ...]) -> int:
    from exercises.grading import _sample
    for seed in range(10_000):
        rng = np.random.default_rng(seed)
        if [int(_sample(spec, 1, rng)["n"][0].real) for _ in pattern] == pattern:
            return seed
    raise AssertionError


NY = (SymbolSpec("n", domain="integer", sample=(0, 1)), SymbolSpec("y", domain="positive"))


def test_equation_three_valid_points_decide_numerically() -> None:
    # one point per round, n = 0 is a pole of the key: three rounds, three valid points
    kind = EquationAnswer(symbols=NY, points=1, seed=_seed([1, 1, 1], NY))
    r = grade("2y = 2/n", kind, sp.Eq(y, 1 / n))
    assert (r.verdict, r.feedback_en, r.details) == ("correct", "correct", {})
    r = grade("1/n = 1/n", kind, sp.Eq(y, 1 / n))
    assert r.details == {"slip": "trivial"}


def test_equation_at_most_three_rounds() -> None:
    kind = EquationAnswer(symbols=NY, points=1, seed=_seed([1, 0, 1, 1], NY))
    r = grade("2.0y = 2/n", kind, sp.Eq(y, 1 / n))  # two valid points: simplify decides
    assert (r.verdict, r.feedback_en, r.details) == ("correct", "correct", {"symbolic": True})
    r = grade("2y = 2/n", kind, sp.Eq(y, 1 / n))  # exact forms: exact arithmetic decides
    assert (r.verdict, r.feedback_en, r.details) == ("correct", "correct", {})


TOWER = sp.exp(sp.exp(sp.exp(sp.exp(sp.exp(x + 1)))))  # overflows at every sample point


def test_equation_no_valid_points_symbolic_ratio() -> None:
    kind = EquationAnswer(symbols=specs("x", "y", "T", domain="positive"))
    r = grade("2y = 2 exp(exp(exp(exp(exp(x+1)))))", kind, sp.Eq(y, TOWER))
    assert (r.verdict, r.feedback_en, r.details) == ("correct", "correct", {"symbolic": True})
    r = grade("T y = T exp(exp(exp(exp(exp(x+1)))))", kind, sp.Eq(y, TOWER))
    assert (r.verdict, r.feedback_en) == ("correct", "correct (an equivalent form)")
    assert r.details == {"factor": "signed"}


def test_equation_factor_rule() -> None:
    kind = EquationAnswer(symbols=(*specs("y", "T", domain="positive"),
                                   SymbolSpec("x", domain="real"), *specs("s")))
    key = sp.Eq(y, 1)
    for ans, factor in (("T y = T", "signed"), ("-(x^2 + 1)(y - 1) = 0", "signed"),
                        ("(10^6 T)(y - 1) = 0", "signed"), ("y/T = 1/T", "const")):
        r = grade(ans, kind, key)
        assert (r.verdict, r.feedback_en, r.feedback_ja) == \
            ("correct", "correct (an equivalent form)", "正解です（同値な形）"), ans
        assert r.details == {"factor": factor}, ans
    r = grade("s (s + 1) = 0", kind, sp.Eq(s + 1, 0))
    assert r.verdict == "incorrect" and r.details == {"slip": "vanishing_factor"}
    assert "factor that can be zero" in r.feedback_en and "因子" in r.feedback_ja
    # 4 T - 1 vanishes at T = 1/4 (outside the sample range, inside the domain)
    r = grade("(4T - 1)(y - 1) = 0", kind, key)
    assert (r.verdict, r.feedback_en, r.details) == ("incorrect", "incorrect", {})
    r = grade("x (y - 1) = 0", kind, key)
    assert r.verdict == "incorrect" and r.details.get("slip") == "vanishing_factor"


@pytest.mark.parametrize(("ans", "ok"), [
    ("(2 + x^2)(y - 1) = 0", True),  # real, positive
    ("-(2 + x^2)(y - 1) = 0", True),  # real, negative
    ("(2 + x j)(y - 1) = 0", False),  # real part positive, but not real
    ("(2 - (x^2 + 1) j)(y - 1) = 0", False),
    ("(1 + j (x - abs(x)))(y - 1) = 0", False),  # complex at some points only
    ("(x/4)(y - 1) = 0", False),  # both signs
    ("m^2 (y - 1) = 0", False),  # zero at m = 0
    ("-m^2 (y - 1) = 0", False),
])
def test_equation_factor_needs_one_sign_at_every_sample_point(runner: dict[str, str], ans: str,
                                                              ok: bool) -> None:
    # whatever the symbolic check claims, the numeric ratio must be real and of one sign
    runner["factor"] = "signed"
    kind = EquationAnswer(symbols=(SymbolSpec("x", domain="real"),
                                   SymbolSpec("y", domain="positive"),
                                   SymbolSpec("m", domain="integer", sample=(-1, 1))))
    r = grade(ans, kind, sp.Eq(y, 1))
    assert r.verdict == ("correct" if ok else "incorrect"), ans


@pytest.mark.parametrize(("said", "verdict", "details"), [
    ("const", "correct", {"factor": "const"}),
    ("monomial", "incorrect", {"slip": "vanishing_factor"}),
    ("other", "incorrect", {}),
    ("unknown", "unverified", {"symbolic": "unknown"}),
    ("timeout", "unverified", {"symbolic": "timeout"}),
])
def test_equation_factor_verdicts(runner: dict[str, str], said: str, verdict: str,
                                  details: dict[str, object]) -> None:
    runner["factor"] = said
    r = grade("(x + 1)(y - 1) = 0", EQ, sp.Eq(y, 1))
    assert r.verdict == verdict and r.details == details
    if said == "other":
        assert (r.feedback_en, r.feedback_ja) == ("incorrect", "不正解です")


def test_equation_signed_factor_without_valid_points(runner: dict[str, str]) -> None:
    runner["factor"] = "signed"
    r = grade("(x + 1) y = (x + 1) exp(exp(exp(exp(exp(x+1)))))", EQ, sp.Eq(y, TOWER))
    assert r.verdict == "correct" and r.details == {"factor": "signed"}
    assert runner["calls"] == "ratio,factor,"


# -- numbers -------------------------------------------------------------------------------


def test_number_tolerance() -> None:
    kind = NumberAnswer()  # rel 1e-3, abs 1e-9
    assert grade("2.0019", kind, 2.0).verdict == "correct"
    assert grade("1.9981", kind, 2.0).verdict == "correct"
    r = grade("2.0021", kind, 2.0)
    assert r.verdict == "incorrect" and r.details == {} and r.feedback_en == "incorrect"
    assert grade("1000.9", kind, 1000).verdict == "correct"
    assert grade("-1000.9", kind, -1000).verdict == "correct"
    assert grade("1001.1", kind, 1000).verdict == "incorrect"
    assert grade("2", kind, 2).verdict == "correct" and grade("-2", kind, 2).verdict != "correct"
    assert grade("0", kind, 0).verdict == "correct"
    assert grade("10^-10", kind, 0).verdict == "correct"
    assert grade("10^-8", kind, 0).verdict == "incorrect"
    assert grade("1+2j", kind, 1 + 2.001j).verdict == "correct"
    assert grade("1+2.01j", kind, 1 + 2j).verdict == "incorrect"
    exact = NumberAnswer(rel_tol=0.0, abs_tol=0.0)
    assert grade("0", exact, 0).verdict == "correct"
    assert grade("3/4", exact, 0.75).verdict == "correct"


@pytest.mark.parametrize(("ans", "slip"), [
    ("-0.5", "sign"), ("2", "reciprocal"), ("pi", "two_pi"), ("1/(4 pi)", "two_pi"),
    ("5", "power_of_ten"), ("0.05", "power_of_ten"), ("50", "power_of_ten"),
    ("0.005", "power_of_ten"), ("500", "power_of_ten"), ("0.0005", "power_of_ten"),
    ("500000", "power_of_ten"), ("5*10^-7", "power_of_ten"),
    ("5000", None), ("0.00005", None), ("5*10^7", None), ("1.5", None), ("-2", None),
    ("0.25", None), ("1", None), ("-5", None),
])
def test_number_slips(ans: str, slip: str | None) -> None:
    r = grade(ans, NumberAnswer(), 0.5)
    assert r.verdict == "incorrect"
    assert r.details.get("slip") == slip
    en = {"sign": "sign error", "reciprocal": "you gave the reciprocal",
          "two_pi": "off by a factor 2π (rad/s vs Hz?)",
          "power_of_ten": "off by a power of ten — check the units", None: "incorrect"}[slip]
    assert r.feedback_en == en


def test_number_slips_for_key_one_and_zero() -> None:
    kind = NumberAnswer()
    assert grade("-1", kind, 1).details["slip"] == "sign"
    assert grade("10", kind, 1).details["slip"] == "power_of_ten"
    assert grade("-1", kind, -1.0).verdict == "correct"
    r = grade("1", kind, 0)  # no slip can be named for a zero key
    assert r.verdict == "incorrect" and r.details == {}


def test_number_units_stripped() -> None:
    kind = NumberAnswer(unit="rad/s")
    for ans in ("0.5", "0.5 rad/s", "0.5rad/s", "0.5 [rad/s]", " 0.5 rad/s ", "0.5 ｒａｄ/ｓ",
                "1/2 rad/s"):
        assert grade(ans, kind, 0.5).verdict == "correct", ans
    assert grade("rad/s", kind, 0.5).verdict == "invalid"
    assert grade("0.5 s", kind, 0.5).verdict == "invalid"
    sec = NumberAnswer(unit="s")
    assert grade("0.5", sec, 0.5).verdict == "correct"
    assert grade("0.5s", sec, 0.5).verdict == "correct"
    assert grade("0.5 s", NumberAnswer(), 0.5).verdict == "invalid"
    assert grade("0.5 rad/s", NumberAnswer(unit=""), 0.5).verdict == "invalid"
    assert preview("0.5 rad/s", kind) == {"ok": True, "tex": preview("0.5", kind)["tex"],
                                          "canonical": preview("0.5", kind)["canonical"],
                                          "notes": []}


def test_number_invalid() -> None:
    kind = NumberAnswer()
    r = grade("[1, 2]", kind, 1)
    assert r.verdict == "invalid" and r.feedback_en == "expected a single number"
    r = grade("10^100*10^100*10^100*10^100", kind, 1)
    assert r.verdict == "invalid" and r.feedback_en == "not a finite number"
    assert r.feedback_ja == "有限の数ではありません"


# -- number sets --------------------------------------------------------------------------

POLES = [-1 + 2j, -1 - 2j, -3]


def test_number_set_shapes() -> None:
    kind = NumberSetAnswer()
    assert grade("-2", kind, [-2]).verdict == "correct"
    assert grade("[-2]", kind, [-2]).verdict == "correct"
    assert grade("[-1; -2]", kind, [-1, -2]).verdict == "correct"
    assert grade("[-1, -2]", kind, [-1, -2]).verdict == "correct"
    assert grade("-1, -2", kind, np.array([-2.0, -1.0])).verdict == "correct"
    r = grade("[1 2; 3 4]", kind, [1, 2, 3, 4])
    assert r.verdict == "invalid" and r.feedback_en.startswith("expected a list of numbers")
    r = grade("s = 1", kind, [1])
    assert r.verdict == "invalid"
    r = grade("10^100*10^100*10^100*10^100, 1", kind, [1, 2])
    assert r.verdict == "invalid" and r.feedback_en.startswith("not a finite number: ")


def test_number_set_scores() -> None:
    kind = NumberSetAnswer(max_score=3.0)
    r = grade("-1+2j, -1-2j, -3", kind, POLES)
    assert (r.verdict, r.score, r.correct, r.details) == ("correct", 3.0, True, {})
    r = grade("-1+2j, -1-2j, -3, -5", kind, POLES)  # one too many
    assert r.verdict == "partial" and r.score == pytest.approx(2.25)
    assert r.details == {"matched": 3, "expected_count": 3}
    assert r.feedback_en == "expected 3 poles, got 4"
    assert r.feedback_ja == "極は 3 個のはずですが、4 個あります"
    r = grade("-1+2j, -1-2j", kind, POLES)  # one missing
    assert r.verdict == "partial" and r.score == pytest.approx(2.0)
    assert r.feedback_en == "expected 3 poles, got 2"
    r = grade("-1+2j, -5, -6", kind, POLES)
    assert r.verdict == "partial" and r.score == pytest.approx(1.0)
    assert r.details == {"matched": 1, "expected_count": 3}
    r = grade("-7, -5, -6", kind, POLES)
    assert r.verdict == "incorrect" and r.score == 0 and r.details["matched"] == 0
    strict = NumberSetAnswer(partial_credit=False, max_score=3.0)
    r = grade("-1+2j, -1-2j, -4", strict, POLES)
    assert r.verdict == "incorrect" and r.score == 0 and r.correct is False


def test_number_set_feedback() -> None:
    kind = NumberSetAnswer()
    r = grade("-1+2j, -1-2j, -4", kind, POLES)
    assert r.feedback_en == "one pole differs: your pole -4 is not right"
    assert r.feedback_ja == "極が一つ違います：あなたの -4 は正しくありません"
    r = grade("-1+2j, -1-2j, -4, -5", kind, [-1 + 2j, -1 - 2j, -3, -6])
    assert r.feedback_en == "these poles are not right: -4, -5"
    assert r.feedback_ja == "次の極は正しくありません: -4, -5"
    r = grade("-4, -1-2j, -5", kind, POLES)
    assert r.feedback_en.startswith("these poles are not right: ")
    r = grade("1+2j, 1-2j, 3", kind, POLES)
    assert r.feedback_en == "sign error: all values have the wrong sign"
    assert r.feedback_ja == "符号の誤り：すべての値の符号が逆です"
    zeros = NumberSetAnswer(item_en="zero", item_ja="零点")
    r = grade("1", zeros, [1, 2])
    assert r.feedback_en == "expected 2 zeros, got 1" and r.feedback_ja.startswith("零点は 2 個")


def test_number_set_conjugate_pairs_remark() -> None:
    kind = NumberSetAnswer()
    r = grade("-1+2j, -1+2.5j, -3", kind, POLES)
    assert r.feedback_en == "one pole differs: your pole -1 + 2.5j is not right " \
        "(complex values come in conjugate pairs)"
    assert r.feedback_ja.endswith("（複素数の値は共役の対になります）")
    r = grade("-1+2.5j, -1-2.5j, -3", kind, POLES)  # conjugate pairs: no remark
    assert "conjugate" not in r.feedback_en and "共役" not in r.feedback_ja
    r = grade("1+0.6j", kind, [1 + 0.5j])  # the key itself is no conjugate-closed set
    assert r.feedback_en == "one pole differs: your pole 1 + 0.6j is not right"


# -- matrices -----------------------------------------------------------------------------


def test_matrix_entries_and_partial_credit() -> None:
    kind = MatrixAnswer(max_score=2.0)
    key = np.array([[1, 2, 3], [4, 5, 6]])
    r = grade("[1 2 3; 4 5 6]", kind, key)
    assert r.verdict == "correct" and r.score == 2.0 and r.feedback_en == "correct"
    assert r.details == {"entries": [[True] * 3] * 2}
    r = grade("[1 0 3; 4 5 0]", kind, key)
    assert r.verdict == "partial" and r.score == pytest.approx(4 / 3)
    assert r.details == {"entries": [[True, False, True], [True, True, False]]}
    assert r.feedback_en == "4 of 6 entries are correct"
    assert r.feedback_ja == "6 個中 4 個の要素が正しいです"
    r = grade("[0 0 0; 0 0 0]", kind, key)
    assert r.verdict == "incorrect" and r.score == 0
    assert r.feedback_en == "0 of 6 entries are correct"
    strict = MatrixAnswer(partial_credit=False, max_score=2.0)
    r = grade("[1 0 3; 4 5 0]", strict, key)
    assert r.verdict == "incorrect" and r.score == 0


def test_matrix_keys() -> None:
    kind = MatrixAnswer(orientation_matters=True)
    assert grade("[1; 2; 3]", kind, [1, 2, 3]).verdict == "correct"  # 1-D: a column
    assert grade("[1, 2, 3]", kind, [1, 2, 3]).details["slip"] == "orientation"
    assert grade("[1, 2, 3]", kind, [[1, 2, 3]]).verdict == "correct"
    assert grade("[1; 2]", kind, np.array([np.int64(1), np.float64(2.0)])).verdict == "correct"
    assert grade("5", kind, [[5]]).verdict == "correct"
    assert grade("5", kind, 5 * sp.eye(1)).verdict == "correct"
    assert grade("[1 2 3; 4 5 6]", kind, sp.Matrix([[1, 2, 3], [4, 5, 6]])).verdict == "correct"
    with pytest.raises(ValueError, match="1- or 2-dimensional"):
        grade("1", kind, np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="not declared"):
        grade("[1; 2]", kind, [x, 1])


def test_matrix_orientation_and_shape() -> None:
    key = sp.Matrix([2 * x, x**2])
    kind = MatrixAnswer(symbols=specs("x"))
    r = grade("[2x, x^2]", kind, key)
    assert r.verdict == "correct" and r.feedback_en == "correct (read as transposed)"
    assert r.feedback_ja == "正解です（転置として読みました）"
    r = grade("[2x, 2x^2]", kind, key)
    assert r.feedback_en == "1 of 2 entries are correct (read as transposed)"
    assert r.feedback_ja == "2 個中 1 個の要素が正しいです（転置として読みました）"
    assert r.details["entries"] == [[True], [False]]
    strict = MatrixAnswer(symbols=specs("x"), orientation_matters=True)
    r = grade("[2x, x^2]", strict, key)
    assert r.details == {"slip": "orientation"}
    assert r.feedback_en == "wrong orientation: expected a column vector (2×1)"
    assert r.feedback_ja == "向きが違います：列ベクトル（2×1）です"
    r = grade("[2x, x^2]", strict, key.T)
    assert r.verdict == "correct"
    r = grade("[2x; x^2]", strict, key.T)
    assert r.feedback_en == "wrong orientation: expected a row vector (1×2)"
    assert r.feedback_ja == "向きが違います：行ベクトル（1×2）です"


@pytest.mark.parametrize(("key", "ans", "en", "ja"), [
    ([[1], [2], [3]], "[1; 2]", "a column vector (3×1)", "列ベクトル（3×1）"),
    ([[1, 2, 3]], "[1, 2]", "a row vector (1×3)", "行ベクトル（1×3）"),
    ([[1], [2]], "[1; 2; 3]", "a column vector (2×1)", "列ベクトル（2×1）"),
    ([[1, 2]], "[1, 2, 3]", "a row vector (1×2)", "行ベクトル（1×2）"),
    ([[1, 2, 3], [4, 5, 6]], "[1 4; 2 5; 3 6]", "a 2×3 matrix", "2×3 行列"),
    ([[1]], "[1, 2]", "a 1×1 matrix", "1×1 行列"),
    ([[1, 2], [3, 4]], "[1, 2, 3, 4]", "a 2×2 matrix", "2×2 行列"),
    ([[1], [2], [3]], "[1 2; 3 4]", "a column vector (3×1)", "列ベクトル（3×1）"),
])
def test_matrix_wrong_size(key: list[list[int]], ans: str, en: str, ja: str) -> None:
    r = grade(ans, MatrixAnswer(), key)
    assert r.verdict == "incorrect" and r.details == {"slip": "shape"}
    assert r.feedback_en == f"wrong size: expected {en}"
    assert r.feedback_ja == f"大きさが違います：{ja}です"


def test_matrix_transpose_slip() -> None:
    kind = MatrixAnswer()
    key = np.array([[0.0, 1.0], [-2.0, -3.0]])
    r = grade("[0 -2; 1 -3]", kind, key)
    assert r.verdict == "incorrect" and r.details["slip"] == "transpose"
    assert r.feedback_en == "your matrix is the transpose of the expected one"
    assert r.feedback_ja == "転置になっています"
    assert r.details["entries"] == [[True, False], [False, True]]
    r = grade("[0 5; 7 -3]", kind, key)  # only the diagonal: not the transpose
    assert r.verdict == "partial" and "slip" not in r.details
    # 2×3: the transpose has another shape; the same numbers in column order are just wrong
    r = grade("[1 3 5; 2 4 6]", kind, np.array([[1, 2, 3], [4, 5, 6]]))
    assert r.verdict == "partial" and "slip" not in r.details
    assert r.feedback_en == "2 of 6 entries are correct"
    r = grade("[1; 3]", kind, [[1], [2]])
    assert r.verdict == "partial" and "slip" not in r.details


def test_matrix_sign_slip() -> None:
    kind = MatrixAnswer(symbols=specs("x"))
    key = sp.Matrix([2 * x, 2 * x**2])
    r = grade("[-2x; -2x^2]", kind, key)
    assert r.verdict == "incorrect" and r.details["slip"] == "sign"
    assert r.feedback_en == "sign error: every entry has the wrong sign"
    assert r.feedback_ja == "符号の誤り：すべての要素の符号が逆です"
    for ans in ("[-2x; 3x^2]", "[-x; -x^2]", "[-4x; -4x^2]", "[3x; 3x^2]", "[x + 1; x]"):
        r = grade(ans, kind, key)
        assert "slip" not in r.details, ans
    r = grade("[-x; -x^2]", kind, key)
    assert r.verdict == "incorrect" and r.feedback_en == "0 of 2 entries are correct"


def test_matrix_unverified_entries() -> None:
    kind = MatrixAnswer(symbols=specs("x", "y"))
    key = sp.Matrix([sp.sin(x), 1])
    # 1e-5 relative: borderline for the matrix tolerance 1e-6; simplify cannot decide
    r = grade("[sin(x)*(1 + 1e-5); 1]", kind, key)
    assert r.verdict == "unverified" and r.details == {"entries": [[None], [True]]}
    assert (r.feedback_en, r.feedback_ja) == (UNVERIFIED_EN, UNVERIFIED_JA)
    r = grade("[sin(x)*(1 + 1e-5); sin(y)*(1 + 1e-5)]", kind, sp.Matrix([sp.sin(x), sp.sin(y)]))
    assert r.verdict == "unverified" and r.details == {"entries": [[None], [None]]}
    r = grade("[sin(x)*(1 + 1e-5); 2]", kind, key)
    assert r.verdict == "incorrect" and r.details == {"entries": [[None], [False]]}
    assert r.feedback_en == "0 of 2 entries are correct"


def test_matrix_entries_decided_by_simplify(runner: dict[str, str]) -> None:
    kind = MatrixAnswer(symbols=specs("x"))
    runner["diff"] = "zero"
    r = grade("[sin(x)*(1 + 1e-5); 1]", kind, sp.Matrix([sp.sin(x), 1]))
    assert r.verdict == "correct" and r.details == {"entries": [[True], [True]]}
    runner["diff"] = "nonzero"
    r = grade("[sin(x)*(1 + 1e-5); 1]", kind, sp.Matrix([sp.sin(x), 1]))
    assert r.verdict == "partial" and r.details == {"entries": [[False], [True]]}


def test_matrix_wrong_shape_of_answer() -> None:
    r = grade("x = 1", MatrixAnswer(symbols=specs("x")), [[1]])
    assert r.verdict == "invalid" and r.feedback_en == "expected a vector or matrix"
    assert r.feedback_ja == "ベクトルまたは行列で答えてください"


# -- property-graded matrices -----------------------------------------------------------


def test_property_receives_a_real_or_complex_array() -> None:
    seen: list[np.ndarray] = []
    kind = MatrixPropertyAnswer(check=lambda M: seen.append(M) or True, shape=(1, 2))
    grade("[1, 2]", kind)
    grade("[1+2j, 3]", kind)
    grade("[1-2j, 3]", kind)
    grade("[1+0.5j, 3]", kind)
    grade("[3, 1-10^-20 j]", kind)
    assert [M.dtype.kind for M in seen] == ["f", "c", "c", "c", "f"]
    assert seen[1].tolist() == [[1 + 2j, 3]] and seen[0].shape == (1, 2)
    grade("[1; 2]", kind)  # a column for a row: read as transposed
    assert seen[-1].shape == (1, 2) and seen[-1].tolist() == [[1.0, 2.0]]


def test_property_shape() -> None:
    ok = MatrixPropertyAnswer(check=lambda M: True, shape=(2, 3))
    r = grade("[1 2; 3 4; 5 6]", ok)
    assert r.verdict == "incorrect" and r.details == {"slip": "orientation"}
    assert r.feedback_en == "wrong size: expected a 2×3 matrix"
    assert r.feedback_ja == "大きさが違います：2×3 行列です"
    r = grade("[1 2 3]", ok)
    assert r.details == {"slip": "shape"}
    row = MatrixPropertyAnswer(check=lambda M: True, shape=(1, 2))
    r = grade("[1, 2, 3]", row)
    assert r.details == {"slip": "shape"}
    assert r.feedback_en == "wrong size: expected a row vector (1×2)"
    strict = MatrixPropertyAnswer(check=lambda M: True, shape=(1, 2), orientation_matters=True)
    assert grade("[1; 2]", strict).details == {"slip": "orientation"}
    assert grade("[1, 2]", strict).verdict == "correct"
    free = MatrixPropertyAnswer(check=lambda M: M.shape == (2, 2))
    assert grade("[1 2; 3 4]", free).verdict == "correct"
    assert grade("[1 2 3]", free).verdict == "incorrect"


def test_property_results() -> None:
    def check(M: np.ndarray) -> bool | PropertyResult:
        v = M.ravel()[0]
        if v == 1:
            return True
        if v == 2:
            return False
        if v == 3:
            return PropertyResult(True, "well done", "よくできました")
        if v == 4:
            return PropertyResult(False, "poles at -1", "極は -1", score=0.5)
        if v == 5:
            return PropertyResult(False, score=0.0)
        return PropertyResult(False)

    kind = MatrixPropertyAnswer(check=check, max_score=2.0)
    r = grade("[1]", kind)
    assert (r.verdict, r.score, r.feedback_en, r.feedback_ja) == ("correct", 2.0, "correct",
                                                                  "正解です")
    r = grade("[2]", kind)
    assert (r.verdict, r.score, r.feedback_en, r.feedback_ja) == ("incorrect", 0.0, "incorrect",
                                                                  "不正解です")
    r = grade("[3]", kind)
    assert (r.verdict, r.feedback_en, r.feedback_ja) == ("correct", "well done", "よくできました")
    r = grade("[4]", kind)
    assert (r.verdict, r.score, r.feedback_en, r.feedback_ja) == ("partial", 1.0, "poles at -1",
                                                                  "極は -1")
    r = grade("[5]", kind)
    assert (r.verdict, r.score, r.feedback_en) == ("incorrect", 0.0, "incorrect")
    r = grade("[6]", kind)
    assert (r.verdict, r.score) == ("incorrect", 0.0)


def test_property_invalid() -> None:
    kind = MatrixPropertyAnswer(check=lambda M: True)
    r = grade("[10^100*10^100*10^100*10^100, 1]", kind)
    assert r.verdict == "invalid" and r.feedback_en == "entries must be numbers"
    assert r.feedback_ja == "要素は数である必要があります"
    r = grade("x = 1", kind)
    assert r.verdict == "invalid"


# -- true/false, choices, text ----------------------------------------------------------


def test_true_false() -> None:
    tf = TrueFalseAnswer(max_score=2.0)
    for ans in ("true", " TRUE ", "Yes", "y", "1", "正しい", "真", "✓", "ｙｅｓ"):
        r = grade(ans, tf, True)
        assert (r.verdict, r.score, r.canonical, r.tex) == ("correct", 2.0, "true",
                                                            r"\text{true}"), ans
        assert (r.feedback_en, r.feedback_ja) == ("correct", "正解です")
        r = grade(ans, tf, False)
        assert (r.verdict, r.feedback_en, r.feedback_ja) == ("incorrect", "incorrect", "不正解です")
    for ans in ("false", "F", "no", "0", "いいえ", "正しくない", "✗", "x"):
        r = grade(ans, tf, False)
        assert (r.verdict, r.canonical, r.tex) == ("correct", "false", r"\text{false}"), ans
        assert grade(ans, tf, True).verdict == "incorrect"
    for ans in ("maybe", "", "true false", "yes" + " " * 30 + "!"):
        r = grade(ans, tf, True)
        assert r.verdict == "invalid" and r.feedback_en == "answer true or false", ans
        assert r.feedback_ja == "正（true）か誤（false）で答えてください"


def test_choice_single() -> None:
    ch = ChoiceAnswer(choices=("a", "b", "c"), max_score=3.0)
    r = grade(" b ", ch, "b")
    assert (r.verdict, r.score, r.canonical, r.tex) == ("correct", 3.0, "b", "")
    r = grade("c", ch, "b")
    assert (r.verdict, r.score, r.feedback_en, r.canonical) == ("incorrect", 0.0, "incorrect", "c")
    for ans in ("d", "", ",", "a, d"):
        r = grade(ans, ch, "b")
        assert r.verdict == "invalid" and r.feedback_en == "choose from a, b, c", ans
        assert r.feedback_ja == "a, b, c から選んでください"
    r = grade("a, b", ch, "b")
    assert r.verdict == "invalid" and r.feedback_en == "choose one"
    assert grade("b,", ch, "b").verdict == "correct"
    r = grade("b" + " " * 600, ch, "b")
    assert r.verdict == "invalid" and r.feedback_en == "answer too long"
    with pytest.raises(ValueError):
        grade("a", ch, "z")


def test_choice_multiple() -> None:
    multi = ChoiceAnswer(choices=("a", "b", "c", "d"), multiple=True, max_score=4.0)
    r = grade("b; a", multi, ("a", "b"))
    assert (r.verdict, r.score, r.canonical) == ("correct", 4.0, "a,b")
    r = grade("a", multi, ("a", "b"))
    assert (r.verdict, r.score) == ("incorrect", 0.0)  # no partial credit unless asked
    everything = ("a", "b", "c", "d")
    assert grade("d,c,b,a", multi, everything).verdict == "correct"
    part = ChoiceAnswer(choices=("a", "b", "c", "d"), multiple=True, partial_credit=True,
                        max_score=4.0)
    for ans, want, verdict, score in (
            ("a", {"a", "b"}, "partial", 2.0),
            ("a, c", {"a", "b"}, "incorrect", 0.0),
            ("c", {"a", "b"}, "incorrect", 0.0),
            ("c, d", {"a", "b"}, "incorrect", 0.0),
            ("a, b, c", {"a", "b"}, "partial", 2.0),
            ("a, b, d", {"a", "b", "c"}, "partial", 4 / 3),
            ("a, b", {"a", "b", "c"}, "partial", 8 / 3),
            ("a, b", {"a", "b"}, "correct", 4.0)):
        r = grade(ans, part, want)
        assert r.verdict == verdict and r.score == pytest.approx(score), (ans, want)
        en = {"partial": "partly correct", "incorrect": "incorrect", "correct": "correct"}
        ja = {"partial": "一部正解です", "incorrect": "不正解です", "correct": "正解です"}
        assert (r.feedback_en, r.feedback_ja) == (en[verdict], ja[verdict])
    single = ChoiceAnswer(choices=("a", "b"), partial_credit=True)
    r = grade("a", single, "b")
    assert (r.verdict, r.score, r.feedback_en) == ("incorrect", 0.0, "incorrect")


def test_free_text_and_self_check() -> None:
    kind = FreeTextAnswer(max_length=10, max_score=5.0)
    r = grade(" 0123456789 "[1:-1], kind)
    assert (r.verdict, r.correct, r.score, r.max_score) == ("pending", None, 0.0, 5.0)
    assert r.canonical == "0123456789" and r.feedback_en == "answer stored; graded later"
    r = grade("01234567890", kind)
    assert r.verdict == "invalid"
    assert r.feedback_en == "answer too long (at most 10 characters)"
    assert r.feedback_ja == "解答が長すぎます（10 文字まで）"
    sc = SelfCheckAnswer(max_length=10)
    r = grade(" it is stable ", SelfCheckAnswer(), sp.Symbol("omega_n") ** 2)
    assert (r.verdict, r.correct, r.score, r.max_score) == ("self_check", None, 0.0, 0.0)
    assert r.show_model_answer is True and r.model_answer == r"\omega_{n}^{2}"
    assert r.canonical == "it is stable"
    assert grade("ok", SelfCheckAnswer(max_score=1.0), None).score == 0.0
    assert grade("ok", sc, None).model_answer == ""
    assert grade("ok", sc, "a stable pole").model_answer == "a stable pole"
    assert grade("ok", sc, np.array([[1, 0], [0, 1]])).model_answer == \
        sp.latex(sp.Matrix([[1, 0], [0, 1]]))
    assert grade("0123456789x", sc, None).verdict == "invalid"


# -- grade / preview -----------------------------------------------------------------------


def test_grade_dispatch() -> None:
    r = grade(None, NumberAnswer(max_score=2.0), 1)  # type: ignore[arg-type]
    assert (r.verdict, r.score, r.max_score) == ("invalid", 0.0, 2.0)
    assert r.feedback_en == "answer must be text"
    assert grade(b"1", NumberAnswer(), 1).verdict == "invalid"  # type: ignore[arg-type]
    # subclasses go to their own grader: an equation is not graded as an expression
    assert grade("y = 2x", EQ, sp.Eq(y, 2 * x)).verdict == "correct"
    assert grade("2y = 4x", EQ, sp.Eq(y, 2 * x)).verdict == "correct"
    assert grade("s/(s+1)", RationalFunctionAnswer(symbols=specs("s")), s / (s + 1)).verdict \
        == "correct"

    class Other:
        max_score = 1.0

    with pytest.raises(TypeError, match="unknown answer kind"):
        grade("1", Other(), 1)  # type: ignore[arg-type]


def test_preview_kinds() -> None:
    assert preview(" b ", ChoiceAnswer(choices=("a", "b"))) == {"ok": True, "tex": "",
                                                               "canonical": "b", "notes": []}
    assert preview(" yes ", TrueFalseAnswer())["canonical"] == "yes"
    ok = preview("x^2", XK)
    assert ok["ok"] is True and ok["tex"] == "x^{2}" and ok["canonical"] == "x**2"
    bad = preview("x^", XK)
    assert bad["ok"] is False and bad["position"] >= 0 and bad["message"] and bad["message_ja"]
    assert set(bad) == {"ok", "message", "message_ja", "position"}
