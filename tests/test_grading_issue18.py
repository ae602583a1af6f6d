"""Issue 18: the grader agrees with established CAS graders (STACK, PrairieLearn).

One test per item of the issue, with the issue's own strings. The fixture suite translated
from those graders' tests is tests/test_grading_fixtures.py.
"""

from __future__ import annotations

import sympy as sp

from exercises import (
    EquationAnswer,
    ExpressionAnswer,
    MatrixAnswer,
    NumberAnswer,
    NumberSetAnswer,
    SymbolSpec,
    grade,
    preview,
    specs,
)
from exercises.bank import list_exercises

x, y, a, b, c = sp.symbols("x y a b c")


# -- item 1: principal branches -------------------------------------------------------------


def test_item1_principal_branch_after_a_division() -> None:
    kind = ExpressionAnswer(symbols=(SymbolSpec("x", domain="real", sample=(1.5, 3.0)),))
    key = sp.sqrt((x + 1) / (1 - x))
    assert grade("i*sqrt((x+1)/(x-1))", kind, key).verdict == "correct"
    assert grade("-i*sqrt((x+1)/(x-1))", kind, key).details == {"slip": "sign"}
    key = sp.log((x + 1) / (1 - x))
    assert grade("log((x+1)/(x-1)) + i*pi", kind, key).verdict == "correct"
    assert grade("log((x+1)/(x-1)) - i*pi", kind, key).verdict == "incorrect"


# -- item 2: equations up to a factor that cannot vanish where the key is defined -----------


def test_item2_clearing_a_denominator_keeps_the_solutions() -> None:
    kind = EquationAnswer(symbols=specs("x", "y"))  # complex: no sign to lean on
    r = grade("x*y = 1", kind, sp.Eq(y, 1 / x))
    assert (r.verdict, r.feedback_en) == ("correct", "correct (an equivalent form)")
    assert grade("1/x+1/y=2", kind, sp.Eq(y, x / (2 * x - 1))).verdict == "correct"
    assert grade("y (2x - 1) = x", kind, sp.Eq(1 / x + 1 / y, 2)).verdict == "correct"
    # multiplying by x adds the solutions x = 0 (any y): not the same equation
    r = grade("x^2 y = x", kind, sp.Eq(y, 1 / x))
    assert r.verdict == "incorrect" and r.details == {"slip": "vanishing_factor"}
    assert grade("x y = 2", kind, sp.Eq(y, 1 / x)).verdict == "incorrect"


def test_item2_a_key_that_is_an_identity() -> None:
    kind = EquationAnswer(symbols=specs("x", "y"))
    key = sp.Eq((x + 1) ** 2, x**2 + 2 * x + 1)  # reduces to 0 = 0
    assert grade("0 = 0", kind, key).verdict == "correct"
    assert grade("x = x", kind, key).verdict == "correct"
    assert grade("x = 1", kind, key).verdict == "incorrect"


# -- item 4: big numbers are numbers ---------------------------------------------------------


def _poly(coeffs: list[int]) -> str:
    return " + ".join(f"{k}*x^{n}" for n, k in enumerate(coeffs))


def test_item4_a_wrong_high_degree_polynomial_is_incorrect_not_unverified() -> None:
    kind = ExpressionAnswer(symbols=specs("x"))
    key = sp.expand(512 * (2 * x + 5) ** 13)
    r = grade(str(sp.expand(512 * (2 * x + 5) ** 13 + x**12)).replace("**", "^"), kind, key)
    assert r.verdict == "incorrect"
    coeffs = [int(k) for k in reversed(sp.Poly(key, x).all_coeffs())]
    assert max(len(str(k)) for k in coeffs) >= 14
    assert grade(_poly(coeffs), kind, key).verdict == "correct"
    coeffs[3] += 1
    assert grade(_poly(coeffs), kind, key).verdict == "incorrect"


def test_item4_huge_exponents_are_decided_exactly() -> None:
    # floats overflow or underflow at almost every point; exact arithmetic decides
    kind = ExpressionAnswer(symbols=specs("x", "a", domain="real"))
    assert grade("(x-a)^6000", kind, (x - a) ** 5999).verdict == "incorrect"
    assert grade("(a-x)^6000", kind, (x - a) ** 6000).verdict == "correct"
    eq = EquationAnswer(symbols=specs("x", "y", "a", domain="real"))
    assert grade("y=(x-a)^5999", eq, sp.Eq(y, (x - a) ** 6000)).verdict == "incorrect"
    assert grade("y=(a-x)^6000", eq, sp.Eq(y, (x - a) ** 6000)).verdict == "correct"
    assert grade("y=(a-x)^5999", eq, sp.Eq(y, (x - a) ** 5999)).verdict == "incorrect"


# -- item 5: tolerances ----------------------------------------------------------------------


def test_item5_exact_rationals_are_compared_exactly() -> None:
    kind = ExpressionAnswer(symbols=specs("x"))
    key = sp.Rational(99999998, 99999999)
    assert grade("99999999/10^8", kind, key).verdict == "incorrect"
    assert grade("99999998/99999999", kind, key).verdict == "correct"
    assert grade("99999998 x/99999999", kind, key * x).verdict == "correct"
    assert grade("99999999 x/10^8", kind, key * x).verdict == "incorrect"
    # a decimal answer is a measurement: the tolerance applies
    assert grade("0.99999998999999", kind, key).verdict == "correct"
    # an exercise that widened the tolerance widens it for exact forms too
    loose = ExpressionAnswer(symbols=specs("x"), rel_tol=1e-3)
    assert grade("99999999/10^8", loose, key).verdict == "correct"


def test_item5_no_fixed_absolute_floor_beside_a_small_key() -> None:
    assert grade("0", NumberAnswer(), 1.6e-19).verdict == "incorrect"
    assert grade("1.6e-19", NumberAnswer(), 1.6e-19).verdict == "correct"
    assert grade("1.6009e-19", NumberAnswer(), 1.6e-19).verdict == "correct"
    assert grade("0", NumberAnswer(), 0).verdict == "correct"
    assert grade("1e-10", NumberAnswer(), 0).verdict == "correct"  # the zero key's tolerance
    assert grade("0", NumberAnswer(abs_tol=1e-3), 1e-4).verdict == "correct"  # set: kept
    kind = ExpressionAnswer(symbols=specs("x"))
    assert grade("0", kind, 1e-13 * x).verdict == "incorrect"
    assert grade("1e-13 x", kind, 1e-13 * x).verdict == "correct"
    # rounding noise in a zero entry next to entries of order one is still absorbed
    assert grade("[1, 0]", MatrixAnswer(), sp.Matrix([1, 3e-17])).verdict == "correct"
    assert grade("0, 1e-12", NumberSetAnswer(), [0, 1e-12]).verdict == "correct"
    assert grade("-1, 0", NumberSetAnswer(), [-1, 1e-9]).verdict == "correct"


def test_item5_the_bound_itself_is_inside() -> None:
    assert grade("1.05", NumberAnswer(rel_tol=0.05), 1).verdict == "correct"
    assert grade("1.0500001", NumberAnswer(rel_tol=0.05), 1).verdict == "incorrect"


# -- item 6: domains -------------------------------------------------------------------------


def test_item6_the_default_domain_assumes_nothing() -> None:
    kind = ExpressionAnswer(symbols=specs("x", "a", "b", "c"))
    assert grade("sqrt(x^2)", kind, x).verdict == "incorrect"
    assert grade("(a^b)^c", kind, a ** (b * c)).verdict == "incorrect"
    eq = EquationAnswer(symbols=specs("x", "y"))
    # not accepted; the factor rule cannot reason through |x|, so it is not called wrong
    # either (|x| = |y| IS (x - y)(x + y) = 0 for real x, y)
    assert grade("abs(x) = abs(y)", eq, sp.Eq(x, y)).verdict == "unverified"
    real = EquationAnswer(symbols=specs("x", "y", domain="real"))
    assert grade("|x| = |y|", real, sp.Eq((x - y) * (x + y), 0)).verdict == "unverified"
    # for real x, y the answer has the solution x = -y that the key lacks: found on a line
    assert grade("|x| = |y|", real, sp.Eq(x, y)).verdict == "incorrect"
    assert SymbolSpec("x").domain == "complex"
    # declared positive, the identities hold
    pos = ExpressionAnswer(symbols=specs("x", "a", "b", "c", domain="positive"))
    assert grade("sqrt(x^2)", pos, x).verdict == "correct"
    assert grade("(a^b)^c", pos, a ** (b * c)).verdict == "correct"


def test_item6_every_exercise_declares_its_domains() -> None:
    # complex only where the lecture's symbol is complex: s, z, and G standing for G(s)
    complex_ok = {"s", "z", "G"}
    seen: dict[str, set[str]] = {}
    for ex in list_exercises():
        for part in ex.parts:
            for spec in getattr(part.kind, "symbols", ()) or ():
                seen.setdefault(spec.domain, set()).add(spec.name)
    assert seen.get("complex", set()) <= complex_ok, seen.get("complex")
    # the gains of ch. 4 and ch. 5 may have either sign; the magnitudes are positive
    assert {"F_v", "F_0", "F_1"} <= seen["real"]
    assert {"R", "C", "T", "L", "k", "g", "omega_n"} <= seen["positive"]


# -- item 7: counts --------------------------------------------------------------------------


def test_item7_one_element_set_and_count_message() -> None:
    kind = NumberSetAnswer()
    assert grade("-2", kind, [-2]).verdict == "correct"
    assert grade("-1, -2", kind, [-2]).feedback_en == "expected 1 pole, got 2"
    assert grade("-2", kind, [-2, -3]).feedback_en == "expected 2 poles, got 1"


# -- preview: the reading is said ------------------------------------------------------------


def test_preview_says_how_log_and_implicit_products_are_read() -> None:
    kind = ExpressionAnswer(symbols=specs("x"))
    notes = preview("log(x)", kind)["notes"]
    assert any("natural logarithm" in n["en"] and "log10" in n["en"] for n in notes)
    assert all("自然対数" in n["ja"] for n in notes)
    notes = preview("1/2x", kind)["notes"]
    assert any("1/(2x)" in n["en"] or "1/(2 x)" in n["en"] for n in notes), notes
    assert preview("x + 1", kind)["notes"] == []


def test_log_for_log10_is_named() -> None:
    kind = ExpressionAnswer(symbols=specs("x", domain="positive"))
    r = grade("20 log(x)", kind, 20 * sp.log(x, 10))
    assert r.verdict == "incorrect" and r.details == {"slip": "log_base"}
    assert "log10" in r.feedback_en and "log10" in r.feedback_ja
    assert grade("20 log10(x)", kind, 20 * sp.log(x, 10)).verdict == "correct"
    # a negative ratio is a sign error as well: not called a base slip
    assert grade("-20 log(x)", kind, 20 * sp.log(x, 10)).details != {"slip": "log_base"}
