"""Grading per answer kind: equivalent forms accepted, plausible wrong answers rejected,
slips named without revealing the key."""

from __future__ import annotations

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
    RationalFunctionAnswer,
    SelfCheckAnswer,
    SymbolSpec,
    TrueFalseAnswer,
    grade,
    pole_placement,
    preview,
    specs,
)

wn, z, s, t, T, K, x = sp.symbols("omega_n zeta s t T K x")
G2 = wn**2 / (s**2 + 2 * z * wn * s + wn**2)
RF = RationalFunctionAnswer(symbols=specs("omega_n", "zeta", "s", domain="positive"))


@pytest.mark.parametrize("ans", [
    "omega_n^2/(s^2+2*zeta*omega_n*s+omega_n^2)",
    "1/((s/omega_n)^2 + 2*zeta*s/omega_n + 1)",
    "ω_n²/(s²+2ζω_n s+ω_n²)",
    "2wn^2/(2s^2+4 zeta wn s+2wn^2)",
    "wn^2/((s+zeta wn)^2 + wn^2(1-zeta^2))",
])
def test_rational_function_equivalent_forms(ans: str) -> None:
    r = grade(ans, RF, G2)
    assert r.verdict == "correct" and r.correct is True and r.score == r.max_score == 1.0
    assert r.tex and r.canonical


@pytest.mark.parametrize(("ans", "slip"), [
    ("omega_n/(s^2+2*zeta*omega_n*s+omega_n^2)", None),
    ("omega_n^2/(s^2+zeta*omega_n*s+omega_n^2)", None),
    ("-omega_n^2/(s^2+2*zeta*omega_n*s+omega_n^2)", "sign"),
    ("(s^2+2*zeta*omega_n*s+omega_n^2)/omega_n^2", "reciprocal"),
    ("2 omega_n^2/(s^2+2*zeta*omega_n*s+omega_n^2)", "factor"),
])
def test_rational_function_wrong(ans: str, slip: str | None) -> None:
    r = grade(ans, RF, G2)
    assert r.verdict == "incorrect" and r.correct is False and r.score == 0
    assert r.details.get("slip", "") == (slip or "")


def test_slip_feedback_texts() -> None:
    assert "sign error" in grade("-wn^2/(s^2+2zeta wn s+wn^2)", RF, G2).feedback_en
    assert "reciprocal" in grade("(s^2+2zeta wn s+wn^2)/wn^2", RF, G2).feedback_en
    r = grade("3wn^2/(s^2+2zeta wn s+wn^2)", RF, G2)
    assert r.feedback_en == "off by a constant factor" and "定数倍" in r.feedback_ja
    assert "3" not in r.feedback_en  # the factor is not revealed


def test_invalid_is_a_result_not_an_exception() -> None:
    r = grade("omga_n^2/(s^2+1)", RF, G2)
    assert r.verdict == "invalid" and r.score == 0 and r.correct is None
    assert "did you mean omega_n" in r.feedback_en and "のことですか" in r.feedback_ja
    assert r.details["position"] == 0
    assert grade("[1, 2]", RF, G2).verdict == "invalid"


def test_expression_kind() -> None:
    kind = ExpressionAnswer(symbols=specs("k", "T", domain="positive"))
    k, T_ = sp.symbols("k T")
    key = sp.sqrt(k / T_)
    for ans in ("sqrt(k/T)", "sqrt(k)/sqrt(T)", "(k/T)^(1/2)", "√k/√T"):
        assert grade(ans, kind, key).verdict == "correct", ans
    for ans in ("k/T", "sqrt(T/k)", "sqrt(k T)"):
        assert grade(ans, kind, key).verdict == "incorrect", ans
    assert grade("sqrt(T/k)", kind, key).details["slip"] == "reciprocal"


def test_polynomial_kind() -> None:
    kind = PolynomialAnswer(symbols=specs("s"))
    key = s**2 + 3 * s + 2
    assert grade("(s+1)(s+2)", kind, key).verdict == "correct"
    assert grade("s^2+3s+2", kind, key).verdict == "correct"
    assert grade("(s+1)(s+3)", kind, key).verdict == "incorrect"
    r = grade("1/(s+1)", kind, key)
    assert r.verdict == "incorrect" and "not a polynomial" in r.feedback_en
    assert grade("2s^2+6s+4", kind, key).details["slip"] == "factor"
    loose = PolynomialAnswer(symbols=specs("s"), up_to_factor=True)
    assert grade("2s^2+6s+4", loose, key).verdict == "correct"
    assert grade("2s^2+6s+5", loose, key).verdict == "incorrect"


def test_function_of_t() -> None:
    kind = FunctionOfTAnswer(symbols=specs("T", "t"))
    key = 1 - sp.exp(-t / T)
    for ans in ("1-e^(-t/T)", "1 - exp(-t/T)", "(e^(t/T)-1)/e^(t/T)"):
        assert grade(ans, kind, key).verdict == "correct", ans
    for ans in ("1-e^(-T t)", "e^(-t/T)", "1+e^(-t/T)"):
        assert grade(ans, kind, key).verdict == "incorrect", ans


def test_number_kind() -> None:
    kind = NumberAnswer(unit="rad/s", rel_tol=1e-3)
    key = 1 / np.sqrt(2)
    for ans in ("0.7071", "1/sqrt(2)", "sqrt(2)/2", "0.70711 rad/s", "７.０７１e-1"):
        assert grade(ans, kind, key).verdict == "correct", ans
    assert grade("-0.7071", kind, key).details["slip"] == "sign"
    assert grade("1.4142", kind, key).details["slip"] == "reciprocal"
    assert grade("707.1", kind, key).details["slip"] == "power_of_ten"
    assert grade("0.8", kind, key).verdict == "incorrect"
    assert grade("0.7071 s", kind, key).verdict == "invalid"
    assert grade("1, 2", kind, key).verdict == "invalid"  # ',' is never a digit separator
    hz = NumberAnswer()
    assert grade("2pi*0.5", hz, 0.5).details["slip"] == "two_pi"
    assert grade("-1+2j", hz, complex(-1, 2)).verdict == "correct"


def test_number_set_any_order_and_complex() -> None:
    kind = NumberSetAnswer()
    key = [-1 + 2j, -1 - 2j, -3]
    for ans in ("-1+2j, -1-2j, -3", "-3, -1-2j, -1+2j", "{-3, -1±2j}", "[-3 -1+2j -1-2j]",
                "[-3; -1+2i; -1-2i]"):
        assert grade(ans, kind, key).verdict == "correct", ans
    r = grade("-1+2j, -1-2j, -4", kind, key)
    assert r.verdict == "partial" and r.score == pytest.approx(2 / 3)
    assert "one pole differs" in r.feedback_en and "-4" in r.feedback_en
    assert "-3" not in r.feedback_en  # the key's pole is never revealed
    assert grade("1+2j, 1-2j, 3", kind, key).feedback_en.startswith("sign error")
    r = grade("-1+2j, -3", kind, key)
    assert r.verdict == "partial" and "expected 3 poles, got 2" in r.feedback_en
    assert "conjugate" in grade("-1+2j, -1+2j, -3", kind, key).feedback_en
    assert grade("-1+2j, -1-2j, -3.0001", kind, key).verdict == "correct"  # tolerance


def test_matrix_per_entry_credit() -> None:
    kind = MatrixAnswer(symbols=specs("omega_n"))
    key = sp.Matrix([2 * wn, 2 * wn**2])
    for ans in ("[2*omega_n; 2*omega_n^2]", "[2wn; 2wn²]", "[2wn, 2wn^2]", "[[2wn],[2wn^2]]"):
        assert grade(ans, kind, key).verdict == "correct", ans
    r = grade("[2wn; 3wn^2]", kind, key)
    assert r.verdict == "partial" and r.score == 0.5 and r.details["entries"] == [[True], [False]]
    assert grade("[-2wn; -2wn^2]", kind, key).details["slip"] == "sign"
    assert grade("[2wn; 2wn; 1]", kind, key).details["slip"] == "shape"
    strict = MatrixAnswer(symbols=specs("omega_n"), orientation_matters=True)
    r = grade("[2wn, 2wn^2]", strict, key)
    assert r.verdict == "incorrect" and "orientation" in r.feedback_en
    assert grade("[2wn; 2wn^2]", strict, key).verdict == "correct"


def test_matrix_key_given_as_a_flat_list_is_a_column() -> None:
    # a 1-D key (list or array) is the column vector of the lecture's x = [x1; x2]
    strict = MatrixAnswer(orientation_matters=True)
    for key in ([1.0, 2.0], np.array([1.0, 2.0, 3.0, 4.0])):
        n = len(key)
        column = "[" + "; ".join(str(v) for v in key) + "]"
        assert grade(column, strict, key).verdict == "correct", key
        r = grade(column.replace(";", ","), strict, key)
        assert r.verdict == "incorrect" and "orientation" in r.feedback_en, n


def test_matrix_sign_slip_only_within_1e6_of_minus_one() -> None:
    kind, key = MatrixAnswer(), np.array([1.0, 2.0])
    assert grade("[-1; -2]", kind, key).details["slip"] == "sign"
    # every entry -(1 - 1e-6 j) times the key: |ratio + 1| = 1e-6 exactly is no sign slip
    r = grade("[-1+0.000001j; -2+0.000002j]", kind, key)
    assert r.verdict == "incorrect" and r.details.get("slip") != "sign"


def test_matrix_numeric_and_transpose() -> None:
    kind = MatrixAnswer()
    key = np.array([[0.0, 1.0], [-2.0, -3.0]])
    assert grade("[0 1; -2 -3]", kind, key).verdict == "correct"
    assert grade("[[0,1],[-2,-3]]", kind, key).verdict == "correct"
    r = grade("[0 -2; 1 -3]", kind, key)
    assert r.verdict == "incorrect" and r.details["slip"] == "transpose"
    r = grade("[0 1; -2 -4]", kind, key)
    assert r.verdict == "partial" and r.score == 0.75


def test_property_graded_gain() -> None:
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    kind = MatrixPropertyAnswer(check=pole_placement(A, B, [-2, -3]), shape=(1, 2))
    for ans in ("[6, 5]", "[6 5]", "[6; 5]", "[12/2, 5.0]"):
        assert grade(ans, kind).verdict == "correct", ans
    r = grade("[5, 6]", kind)
    assert r.verdict == "incorrect"
    assert "closed-loop poles are" in r.feedback_en  # the student's own poles
    assert "-2," not in r.feedback_en
    assert grade("[6, 5, 1]", kind).details.get("slip") == "shape"
    strict = MatrixPropertyAnswer(check=pole_placement(A, B, [-2, -3]), shape=(1, 2),
                                  orientation_matters=True)
    assert grade("[6; 5]", strict).details.get("slip") == "orientation"


def test_equation_up_to_factor() -> None:
    kind = EquationAnswer(symbols=specs("omega_n", "zeta", "s"))
    key = sp.Eq(s**2 + 2 * z * wn * s + wn**2, 0)
    for ans in ("s^2 + 2 zeta wn s + wn^2 = 0", "2s^2 = -4 zeta wn s - 2wn^2",
                "s^2 = -2ζω_n s - ω_n²", "0 = -s^2 - 2 zeta wn s - wn^2"):
        assert grade(ans, kind, key).verdict == "correct", ans
    for ans in ("s^2 + wn^2 = 0", "s^2 + 2 zeta wn s = wn^2", "s^2 + 2 zeta wn s + wn^2 = 1"):
        assert grade(ans, kind, key).verdict == "incorrect", ans
    assert grade("s^2+2 zeta wn s+wn^2", kind, key).verdict == "invalid"
    bare = EquationAnswer(symbols=specs("omega_n", "zeta", "s"), allow_bare_expression=True)
    assert grade("s^2+2 zeta wn s+wn^2", bare, key).verdict == "correct"
    assert grade("s = s", kind, key).details["slip"] == "trivial"
    # "trivial" means 0 = 0 to within the rounding of the sides (1e-14 of their size)
    # and abs_tol
    exact = EquationAnswer(symbols=specs("omega_n", "zeta", "s"), abs_tol=0.0)
    assert grade("s = s + 1e-15", exact, key).details["slip"] == "trivial"
    assert grade("s = s + 1e-12", exact, key).details.get("slip") != "trivial"
    assert grade("s = s + 1e-12", kind, key).details["slip"] == "trivial"  # zero_tol 1e-12


def test_true_false_and_choice() -> None:
    tf = TrueFalseAnswer()
    for ans in ("true", "T", "yes", "正", "はい", "○"):
        assert grade(ans, tf, True).verdict == "correct", ans
    for ans in ("false", "no", "誤", "×"):
        assert grade(ans, tf, True).verdict == "incorrect", ans
    assert grade("maybe", tf, True).verdict == "invalid"
    ch = ChoiceAnswer(choices=("a", "b", "c"))
    assert grade("b", ch, "b").verdict == "correct"
    assert grade("c", ch, "b").verdict == "incorrect"
    assert grade("d", ch, "b").verdict == "invalid"
    # at most 500 characters (after NFKC), blanks included
    assert grade("b" + " " * 499, ch, "b").verdict == "correct"
    assert grade("b" + " " * 500, ch, "b").feedback_en == "answer too long"
    assert grade("a,b", ch, "b").verdict == "invalid"
    multi = ChoiceAnswer(choices=("a", "b", "c"), multiple=True, partial_credit=True)
    assert grade("b, a", multi, {"a", "b"}).verdict == "correct"
    r = grade("a", multi, {"a", "b"})
    assert r.verdict == "partial" and r.score == 0.5


def test_free_text_pending_and_self_check() -> None:
    r = grade("因果律を満たさないから", FreeTextAnswer())
    assert r.verdict == "pending" and r.correct is None and r.score == 0
    assert r.canonical == "因果律を満たさないから"
    r = grade("I think it is stable", SelfCheckAnswer(), wn**2)
    assert r.verdict == "self_check" and r.show_model_answer
    assert r.model_answer == r"\omega_{n}^{2}"
    assert grade("x" * 6000, FreeTextAnswer()).verdict == "invalid"


def test_preview() -> None:
    ok = preview("wn^2/(s^2+1)", RF)
    assert ok["ok"] and ok["tex"] == r"\frac{\omega_{n}^{2}}{s^{2} + 1}"
    bad = preview("wn^2/(s^2+", RF)
    assert not bad["ok"] and bad["position"] == 10 and bad["message_ja"]


def test_key_errors_raise_for_the_caller() -> None:
    with pytest.raises(ValueError, match="not declared"):
        grade("s", RF, sp.Symbol("q") * s)
    with pytest.raises(ValueError):
        grade("s", RF, "s")  # keys are never strings


# -- symbolic fallback ---------------------------------------------------------------------

X = (SymbolSpec("x", domain="positive"),)
# e^e^e^e^e^x overflows floats at every (positive) sample point: the numeric check is
# inconclusive
TOWER_KEY = sp.exp(sp.exp(sp.exp(sp.exp(sp.exp(sp.Symbol("x") + 1)))))


def test_symbolic_fallback_proves_equality() -> None:
    kind = ExpressionAnswer(symbols=X, symbolic_timeout=20.0)
    r = grade("exp(exp(exp(exp(exp((x^2-1)/(x-1))))))", kind, TOWER_KEY)
    assert r.verdict == "correct" and r.details.get("symbolic") is True


@pytest.fixture
def process_worker():
    """The app's symbolic runner: a process killed when a job exceeds its time limit."""
    from app.services import grading_worker
    from exercises import symbolic

    worker = grading_worker.install()
    yield worker
    worker.shutdown()
    symbolic.use(None)


def test_symbolic_timeout_gives_unverified(process_worker) -> None:
    kind = ExpressionAnswer(symbols=X, symbolic_timeout=0.001)
    # equal to the key, but proving it means cancelling degree-60 polynomials inside the tower
    nasty = "exp(exp(exp(exp(exp((x^2-1)^30/((x-1)^30 (x+1)^29))))))"
    r = grade(nasty, kind, TOWER_KEY)
    assert r.verdict == "unverified" and r.correct is None and r.score == 0
    assert r.feedback_en == "could not be verified — simplify your answer"
    assert r.feedback_ja == "検証できませんでした。式を簡単にしてください"
    # the killed worker is replaced on demand
    pid = process_worker.pid
    kind2 = ExpressionAnswer(symbols=X, symbolic_timeout=20.0)
    assert grade("exp(exp(exp(exp(exp((x^2-1)/(x-1))))))", kind2, TOWER_KEY).verdict == "correct"
    assert process_worker.pid not in (None, pid)


def test_library_default_runs_in_process() -> None:
    from exercises import symbolic

    assert symbolic._runner is symbolic.in_process  # no process unless a service asks
    x = sp.Symbol("x")
    assert symbolic.run("diff", (x**2 - 1) / (x - 1), x + 1, 1.0) == "zero"


@pytest.mark.parametrize(("key", "principal", "other_side"), [
    (sp.sqrt((x + 1) / (1 - x)), "i*sqrt((x+1)/(x-1))", "-i*sqrt((x+1)/(x-1))"),
    (sp.log((x + 1) / (1 - x)), "log((x+1)/(x-1))+i*pi", "log((x+1)/(x-1))-i*pi"),
])
def test_the_principal_branch_after_a_division(key, principal: str, other_side: str) -> None:
    """Issue 18, item 1: for x in [1.5, 3], 1/(1 − x) is evaluated without a −0
    imaginary part, so sqrt and log take the principal value (sympy's), not the one
    below the cut."""
    kind = ExpressionAnswer(symbols=(SymbolSpec("x", domain="real", sample=(1.5, 3.0)),))
    assert grade(principal, kind, key).verdict == "correct"
    wrong = grade(other_side, kind, key)
    assert wrong.verdict == "incorrect" and wrong.correct is False
    assert grade(str(key).replace("I", "i"), kind, key).verdict == "correct"


def test_a_count_message_agrees_in_number() -> None:
    """Issue 18, item 7: one expected value is "1 pole", not "1 poles"."""
    assert grade("-2, -3", NumberSetAnswer(), [-2.0]).feedback_en == "expected 1 pole, got 2"
    assert grade("-2", NumberSetAnswer(), [-2.0, -3.0]).feedback_en == \
        "expected 2 poles, got 1"
