"""Issue 9's grading cases, with the strings a student types.

* an equation times a factor that never vanishes is correct (ex15.1 in the lecture's own
  (15.4) form, ex1.3 divided by T_11, ex15.5 times T_r); a factor that can vanish or change
  sign is not, and a wrong equation is still "incorrect";
* ex7.3: appendix A.7's ``-[1+sqrt(1+rho), …]`` (unary minus before a vector);
* ``eps``/``epsilon`` for ε (ex16.3, ex16.6);
* ex4.1(b): the lecture's printed (4.13), a known typo, gets its own ja/en feedback.
"""

from __future__ import annotations

import re

import pytest
import sympy as sp

from exercises import EquationAnswer, grade, parse, preview, specs
from exercises.bank import get_exercise
from exercises.parser import SymbolSpec
from exercises.symbolic import factor_verdict

# --------------------------------------------------------------------- positive factors

# the lecture's (15.4) form of (15.1): (15.1) divided by m L (issue 9, verbatim)
EX15_1_154 = "L theta_dd + 2 L_d theta_d + g sin(theta) - r_dd cos(theta) = 0"
# the core of that equation, for the factors below
_CORE = "(L theta_dd + 2 L_d theta_d + g sin(theta) - r_dd cos(theta))"


def _g(ex_id: str, part: str, text: str):
    ex = get_exercise(ex_id)
    return ex.grade(part, text, ex.variant_for(None))


def test_ex15_1_in_the_form_of_15_4_is_correct() -> None:
    r = _g("ex15.1", "theta", EX15_1_154)
    assert r.verdict == "correct" and r.score == r.max_score
    assert r.details["factor"] == "signed"


@pytest.mark.parametrize("text", [
    EX15_1_154,
    # (15.4) itself, solved for theta_dd (the key divided by m L²)
    "theta_dd = -2 (L_d/L) theta_d - (g/L) sin(theta) + (r_dd/L) cos(theta)",
    "theta_dd = -2*L_d/L*theta_d - g/L*sin(theta) + r_dd/L*cos(theta)",
    # (15.1) as printed: the key itself
    "m L^2 theta_dd + 2 m L L_d theta_d + m g L sin(theta) - m L r_dd cos(theta) = 0",
    # other factors that are never zero
    f"-m*{_CORE} = 0",
    f"exp(theta)*{_CORE} = 0",
    f"(1 + theta^2)*{_CORE} = 0",
    f"(sin(theta)^2 + cos(theta)^2)*{_CORE} = 0",
])
def test_ex15_1_equivalent_forms(text: str) -> None:
    assert _g("ex15.1", "theta", text).verdict == "correct", text


@pytest.mark.parametrize("text", [
    f"theta*{_CORE} = 0",  # vanishes at theta = 0
    f"theta_d^2*{_CORE} = 0",  # vanishes at theta_d = 0
])
def test_ex15_1_factor_that_vanishes(text: str) -> None:
    r = _g("ex15.1", "theta", text)
    assert r.verdict == "incorrect" and r.score == 0
    assert r.details["slip"] == "vanishing_factor"
    assert "factor" in r.feedback_en and "因子" in r.feedback_ja


@pytest.mark.parametrize("text", [
    f"cos(theta)*{_CORE} = 0",  # changes sign
    f"(L - m)*{_CORE} = 0",  # vanishes at L = m
    f"(L - 2)*{_CORE} = 0",
    # wrong equations
    "L theta_dd + 2 L_d theta_d + g sin(theta) + r_dd cos(theta) = 0",
    "L theta_dd + L_d theta_d + g sin(theta) - r_dd cos(theta) = 0",
    "L theta_dd + 2 L_d theta_d + g cos(theta) - r_dd sin(theta) = 0",
    "theta_dd = -2 L_d/L theta_d - g/L sin(theta) + r_dd/L cos(theta)",  # L_d/(L theta_d)
])
def test_ex15_1_still_incorrect(text: str) -> None:
    r = _g("ex15.1", "theta", text)
    assert r.verdict == "incorrect" and r.score == 0, text
    assert r.feedback_en == "incorrect" and r.feedback_ja == "不正解です"


# ex1.3: the key T_11 α² − (T_11 + T_22 + T_12) α + T_22 = 0, both sides divided by T_11
EX1_3_BY_T11 = "alpha^2 - (1 + T_22/T_11 + T_12/T_11) alpha + T_22/T_11 = 0"


@pytest.mark.parametrize("text", [
    EX1_3_BY_T11,
    "α² − (1 + T22/T11 + T12/T11)α + T22/T11 = 0",
    "(T_11 alpha^2 - (T_11 + T_22 + T_12) alpha + T_22)/T_11 = 0",
    "alpha^2 + T_22/T_11 = (1 + (T_22 + T_12)/T_11) alpha",
    # divided by alpha (> 0) as well
    "T_11 alpha - (T_11 + T_22 + T_12) + T_22/alpha = 0",
])
def test_ex1_3_divided_by_T11(text: str) -> None:
    r = _g("ex1.3", "1", text)
    assert r.verdict == "correct", (text, r)


@pytest.mark.parametrize("text", [
    "alpha^2 - (1 + T_22/T_11 + T_12/T_11) alpha + T_12/T_11 = 0",
    "alpha^2 - (1 + T_22/T_11 - T_12/T_11) alpha + T_22/T_11 = 0",
    "(T_11 - T_22)*(T_11 alpha^2 - (T_11 + T_22 + T_12) alpha + T_22) = 0",
])
def test_ex1_3_wrong(text: str) -> None:
    assert _g("ex1.3", "1", text).verdict == "incorrect", text


# ex15.5: (15.25) s³ + (2ζω_m + 1/T_r)s² + ω_m² s + ω_m²/T_r = 0 multiplied by T_r
EX15_5_TIMES_TR = "T_r s^3 + (2 zeta omega_m T_r + 1) s^2 + omega_m^2 T_r s + omega_m^2 = 0"


@pytest.mark.parametrize("text", [
    EX15_5_TIMES_TR,
    "T_r s^3 + (2 zeta omega_m T_r + 1) s^2 + omega_m^2 T_r s + omega_m^2",  # bare: = 0
    "s^3 + (2 zeta omega_m + 1/T_r) s^2 + omega_m^2 s + omega_m^2/T_r = 0",  # (15.25)
    "T_r s^3 + (2ζω_m T_r + 1)s² + ω_m² T_r s + ω_m² = 0",
    "(T_r s^3 + (2 zeta omega_m T_r + 1) s^2 + omega_m^2 T_r s + omega_m^2)/(zeta omega_m) = 0",
])
def test_ex15_5_times_Tr(text: str) -> None:
    assert _g("ex15.5", "char", text).verdict == "correct", text


def test_ex15_5_times_s_is_not_the_characteristic_equation() -> None:
    r = _g("ex15.5", "char",
           "s (T_r s^3 + (2 zeta omega_m T_r + 1) s^2 + omega_m^2 T_r s + omega_m^2) = 0")
    assert r.verdict == "incorrect" and r.details["slip"] == "vanishing_factor"
    for text in ("T_r s^3 + (2 zeta omega_m T_r + 1) s^2 + omega_m^2 T_r s + omega_m = 0",
                 "(s + 1)(T_r s^3 + (2 zeta omega_m T_r + 1) s^2 + omega_m^2 T_r s "
                 "+ omega_m^2) = 0"):
        assert _g("ex15.5", "char", text).verdict == "incorrect", text


def test_factor_rule_on_plain_symbols() -> None:
    # K positive, x real (either sign), s complex
    kind = EquationAnswer(symbols=(*specs("K", "s", domain="positive"),
                                   SymbolSpec("x", domain="real")))
    K, s = sp.Symbol("K", positive=True), sp.Symbol("s", complex=True)
    x = sp.Symbol("x", real=True)
    key = sp.Eq(s + K + x, 0)
    assert grade("K (s + K + x) = 0", kind, key).verdict == "correct"
    assert grade("(s + K + x)/K^2 = 0", kind, key).verdict == "correct"
    assert grade("-3 K (s + K + x) = 0", kind, key).verdict == "correct"
    assert grade("2j (s + K + x) = 0", kind, key).verdict == "correct"  # a constant
    assert grade("(K + x^2) (s + K + x) = 0", kind, key).verdict == "correct"
    assert grade("x (s + K + x) = 0", kind, key).details["slip"] == "vanishing_factor"
    assert grade("s (s + K + x) = 0", kind, key).details["slip"] == "vanishing_factor"
    assert grade("x^2 (s + K + x) = 0", kind, key).details["slip"] == "vanishing_factor"
    for text in ("(K - 1)(s + K + x) = 0", "(K + x)(s + K + x) = 0", "s + K - x = 0",
                 "(s + K + x)^2 = 0"):
        r = grade(text, kind, key)
        assert r.verdict == "incorrect" and r.details.get("slip") != "vanishing_factor", text
    assert grade("0 = 0", kind, key).details["slip"] == "trivial"


def test_factor_verdict() -> None:
    L, m = sp.symbols("L m", positive=True)
    th = sp.Symbol("theta", real=True)
    e = th + L
    assert factor_verdict(m * e, e) == "signed"
    # a divisor is a denominator: the numerators agree (issue 18, item 2)
    assert factor_verdict(e / (m * L**2), e) == "const"
    assert factor_verdict(3 * e, e) == "const"
    assert factor_verdict(th * e, e) == "monomial"
    assert factor_verdict(sp.cos(th) * e, e) == "other"
    assert factor_verdict((L - m) * e, e) == "other"
    assert factor_verdict(th + 2 * L, e) == "other"


@pytest.fixture
def process_worker():
    """The app's symbolic runner (a separate process with a time limit)."""
    from app.services import grading_worker
    from exercises import symbolic

    worker = grading_worker.install()
    yield worker
    worker.shutdown()
    symbolic.use(None)


def test_factor_rule_through_the_app_worker(process_worker) -> None:
    assert _g("ex15.1", "theta", EX15_1_154).verdict == "correct"
    assert _g("ex1.3", "1", EX1_3_BY_T11).verdict == "correct"
    assert _g("ex15.5", "char", EX15_5_TIMES_TR).verdict == "correct"
    assert _g("ex15.1", "theta", f"theta*{_CORE} = 0").details["slip"] == "vanishing_factor"
    assert _g("ex15.1", "theta", f"cos(theta)*{_CORE} = 0").verdict == "incorrect"


# --------------------------------------------------------------------- ex7.3: -[…]


def _a7_answer() -> str:
    """F_ρ as appendix A.7 writes it, typed: -[1 + sqrt(1+rho), sqrt(2+2 sqrt(1+rho))/ω_n]."""
    tex = (r"- \begin{bmatrix} 1 + \sqrt{1 + \rho} & \frac{\sqrt{2 + 2\sqrt{1 + \rho}}}"
           r"{\omega_n} \end{bmatrix}")  # A.7, item 3 (last line)
    body = tex.split(r"\begin{bmatrix}")[1].split(r"\end{bmatrix}")[0]
    first, second = (e.strip() for e in body.split("&"))
    typed = []
    for entry in (first, second):
        t = re.sub(r"\\frac\{(.*)\}\{(.*)\}$", r"(\1)/\2", entry)
        t = t.replace(r"\sqrt{", "sqrt(").replace("}", ")").replace(r"\rho", "rho")
        t = t.replace(r"\omega_n", "omega_n").replace("2sqrt", "2 sqrt")
        typed.append(t)
    return f"-[{typed[0]}, {typed[1]}]"


def test_a7_string() -> None:
    assert _a7_answer() == "-[1 + sqrt(1 + rho), (sqrt(2 + 2 sqrt(1 + rho)))/omega_n]"


@pytest.mark.parametrize("text", [
    _a7_answer(),
    "-[1+sqrt(1+rho), sqrt(2+2sqrt(1+rho))/omega_n]",  # issue 9's spelling
    "-[1 + sqrt(1+rho), sqrt(2 + 2 sqrt(1+rho))/omega_n]",  # the Part's appendix field
    "-[1+sqrt(1+rho) sqrt(2+2*sqrt(1+rho))/omega_n]",  # space-separated
    "−[1 + √(1+ρ), √(2 + 2√(1+ρ))/ω_n]",
    "[-1-sqrt(1+rho), -sqrt(2+2sqrt(1+rho))/omega_n]",
])
def test_ex7_3_unary_minus_before_the_vector(text: str) -> None:
    r = _g("ex7.3", "a", text)
    assert r.verdict == "correct", (text, r)


def test_ex7_3_part_b_and_preview() -> None:
    assert _g("ex7.3", "b", "-[2, 2/omega_n]").verdict == "correct"
    assert _g("ex7.3", "b", "-[2; 2/omega_n]").verdict == "correct"  # orientation is free
    r = _g("ex7.3", "a", "[1+sqrt(1+rho), sqrt(2+2sqrt(1+rho))/omega_n]")
    assert r.verdict == "incorrect" and r.details["slip"] == "sign"
    kind = get_exercise("ex7.3").part("a").kind
    pv = preview("-[1+sqrt(1+rho), 2]", kind)
    assert pv["ok"] and pv["tex"].startswith(r"-\begin{bmatrix}")


def test_unary_minus_matrix_parse() -> None:
    p = parse("-[1, 2; 3, 4]")
    assert p.shape == "matrix" and p.value == sp.ImmutableMatrix([[-1, -2], [-3, -4]])
    assert parse("--[1, 2]").value == sp.ImmutableMatrix([[1, 2]])
    assert parse("+[1, 2]").value == sp.ImmutableMatrix([[1, 2]])
    for bad in ("-[1, 2] + 1", "2 - [1, 2]", "-[1, 2], 3", "x = -[1, 2]"):
        with pytest.raises(ValueError, match="whole answer"):
            parse(bad, specs("x"))


# --------------------------------------------------------------------- eps for ε


@pytest.mark.parametrize("text", ["-omega_n/eps", "-omega_n/epsilon", "-ω_n/ε", "-wn/eps",
                                  "-omega_n/ϵ", "-omega_n/varepsilon"])
def test_ex16_3_eps(text: str) -> None:
    assert _g("ex16.3", "k0_placed", text).verdict == "correct", text


@pytest.mark.parametrize("text", ["(omega_n + eps)/(s - omega_n)",
                                  "(wn + epsilon)/(s - wn)", "(ω_n + ε)/(s − ω_n)"])
def test_ex16_6_eps(text: str) -> None:
    assert _g("ex16.6", "GF", text).verdict == "correct", text


def test_eps_only_where_epsilon_is_declared() -> None:
    r = grade("eps", EquationAnswer(symbols=specs("K"), allow_bare_expression=True), 0)
    assert r.verdict == "invalid"
    # an explicitly declared "eps" wins over the auto alias
    kind = EquationAnswer(symbols=(*specs("epsilon"), SymbolSpec("eps_x", aliases=("eps",))),
                          allow_bare_expression=True)
    eps_x = sp.Symbol("eps_x", positive=True)
    assert grade("eps = 1", kind, sp.Eq(eps_x, 1)).verdict == "correct"


# --------------------------------------------------------------------- ex4.1(b): (4.13)

PRINTED_4_13 = "F_v k/(1 + F_v k s)"  # (4.13) as the lecture prints it


@pytest.mark.parametrize("text", [PRINTED_4_13, "F_v*k/(1+F_v*k*s)", "Fv k/(1 + Fv k s)",
                                  "k F_v/(F_v k s + 1)", "1/(1/(F_v k) + s)"])
def test_ex4_1b_printed_typo_is_flagged(text: str) -> None:
    r = _g("ex4.1", "b", text)
    assert r.verdict == "incorrect" and r.score == 0
    assert r.details["slip"] == "printed_typo"
    assert "(4.13)" in r.feedback_en and "typo" in r.feedback_en
    assert "(4.13)" in r.feedback_ja and "誤植" in r.feedback_ja
    # what is wrong is said; the right form is not
    assert "s = 0" in r.feedback_en and "s = 0" in r.feedback_ja
    for leak in ("(1 + F_v k)", "(1+F_v k)", "K_a", "1 + F_v k)"):
        assert leak not in r.feedback_en and leak not in r.feedback_ja


def test_ex4_1b_right_and_other_wrong_answers() -> None:
    assert _g("ex4.1", "b", "F_v k/((1 + F_v k) s)").verdict == "correct"
    r = _g("ex4.1", "b", "F_v k/(1 + F_v k)")
    assert r.verdict == "incorrect" and r.details.get("slip") != "printed_typo"
    assert r.feedback_en == "incorrect"
    r = _g("ex4.1", "b", "2 F_v k/(1 + F_v k s)")
    assert r.details.get("slip") != "printed_typo"
    # the known slip never reaches the student's page
    assert "known_slips" not in str(get_exercise("ex4.1").render({}))
