"""Issue 18, items 3 and 4: the vocabulary an engineering student uses (log10, log to a base,
bars, reciprocal and inverse hyperbolic functions, sign, min/max, factorials, binomials, n-th
roots, sin^2(x)), the reading notes a parse carries, and limits that bound the work of
reading an answer instead of refusing long numbers or high powers; the spellings of STACK
and PrairieLearn (lg, root(x), cosec, sech/csch/coth, signum, Abs/Max/Min, max(x), atan2)
and exact factorials beyond the float range (175!·56!/(55!·176!))."""

from __future__ import annotations

import re
import time

import pytest
import sympy as sp

from exercises import Limits, ParseError, SymbolSpec, make_table, parse, variable

SYMS = [
    SymbolSpec("G", domain="complex"),
    SymbolSpec("K", domain="real"),
    SymbolSpec("k"),
    SymbolSpec("n", domain="integer"),
    SymbolSpec("x", domain="real"),
    SymbolSpec("y", domain="real"),
    variable("s"),
    variable("t"),
]
TABLE = make_table(SYMS)
G, K, k, n, x, y, s, t = (TABLE.symbols[name] for name in "G K k n x y s t".split())


DEFAULT = Limits()


def _error(text: str, limits: Limits = DEFAULT) -> ParseError:
    with pytest.raises(ParseError) as ei:
        parse(text, SYMS, limits)
    err = ei.value
    assert err.message_ja and err.message_ja != err.message
    return err


# ---------------------------------------------------------------------- logarithms


def test_decibels_with_log10() -> None:
    p = parse("20*log10(abs(G))", SYMS)
    assert p.value == 20 * sp.log(sp.Abs(G)) / sp.log(10)
    assert p.tex == r"20 \log_{10}\left(\left|G\right|\right)"
    assert parse("20 log10(|G|)", SYMS).value == p.value


@pytest.mark.parametrize(("text", "value", "tex"), [
    ("log(8, 2)", sp.Integer(3), r"\log_{2}\left(8\right)"),
    ("log(x, 2)", sp.log(x) / sp.log(2), r"\log_{2}\left(x\right)"),
    ("log(s, k)", sp.log(s) / sp.log(k), r"\log_{k}\left(s\right)"),
    ("log(1000, 10)", sp.Integer(3), r"\log_{10}\left(1000\right)"),
])
def test_log_to_a_base(text: str, value: sp.Expr, tex: str) -> None:
    p = parse(text, SYMS)
    assert p.value == value
    assert p.tex == tex
    assert p.notes == ()  # the base is explicit: nothing to say


def test_ln_has_no_base() -> None:
    err = _error("ln(x, 2)")
    assert err.message == ("function 'ln' takes one argument; write log(x, b) for the "
                           "logarithm to base b")
    assert err.position == 4


def test_log_with_three_arguments() -> None:
    err = _error("log(x, 2, 3)")
    assert err.message == "function 'log' takes one or two arguments: log(x) or log(x, b)"
    assert err.message_ja == "関数 'log' の引数は一つか二つです: log(x) または log(x, b)"
    assert err.position == 8


# ---------------------------------------------------------------------- absolute-value bars


@pytest.mark.parametrize(("text", "value"), [
    ("|x|", sp.Abs(x)),
    ("|x|*|y|", sp.Abs(x) * sp.Abs(y)),
    ("|x||y|", sp.Abs(x) * sp.Abs(y)),  # a bar after a closed one opens the next
    ("|x| |y|", sp.Abs(x) * sp.Abs(y)),
    ("|x - |y||", sp.Abs(x - sp.Abs(y))),
    ("||x| - 1|", sp.Abs(sp.Abs(x) - 1)),
    ("|-x|", sp.Abs(x)),
    ("2|x - 1|", 2 * sp.Abs(x - 1)),
    ("|x|^2", x**2),
    ("abs(|x| - y)", sp.Abs(sp.Abs(x) - y)),
    ("(|x|)", sp.Abs(x)),
    ("√|x|", sp.sqrt(sp.Abs(x))),
    ("|G|/|s + 1|", sp.Abs(G) / sp.Abs(s + 1)),
])
def test_bars(text: str, value: sp.Expr) -> None:
    assert parse(text, SYMS).value == value


def test_bars_preview_and_matrix_entries() -> None:
    assert parse("|x - |y||", SYMS).tex == r"\left|x - \left|y\right|\right|"
    p = parse("[|x| |y|; 1 |x - 1|]", SYMS)
    assert p.value == sp.ImmutableMatrix([[sp.Abs(x), sp.Abs(y)], [1, sp.Abs(x - 1)]])


UNBALANCED = "unbalanced '|': absolute-value bars come in pairs like |x| (or write abs(x))"
UNBALANCED_JA = ("'|' が対応していません。絶対値の縦棒は |x| のように対で書いてください"
                 "（abs(x) とも書けます）")


@pytest.mark.parametrize(("text", "position"), [
    ("|x", 0),
    ("x|", 1),
    ("|x + 1", 0),
    ("(|x)", 1),
    ("|x|y|", 4),  # |x|·y·|…: the last bar opens and is never closed
    ("||", 1),
    ("|x, y|", 0),
])
def test_unbalanced_bar_is_located(text: str, position: int) -> None:
    err = _error(text)
    assert err.message == UNBALANCED
    assert err.message_ja == UNBALANCED_JA
    assert err.position == position


# ---------------------------------------------------------------------- new functions


@pytest.mark.parametrize(("text", "value", "tex"), [
    ("sec(t)", sp.sec(t), r"\sec\left(t\right)"),
    ("csc(t)", sp.csc(t), r"\csc\left(t\right)"),
    ("cot(t)", sp.cot(t), r"\cot\left(t\right)"),
    ("asinh(t)", sp.asinh(t), r"\operatorname{arsinh}\left(t\right)"),
    ("arcsinh(t)", sp.asinh(t), r"\operatorname{arsinh}\left(t\right)"),
    ("arsinh(t)", sp.asinh(t), r"\operatorname{arsinh}\left(t\right)"),
    ("acosh(t)", sp.acosh(t), r"\operatorname{arcosh}\left(t\right)"),
    ("arccosh(t)", sp.acosh(t), r"\operatorname{arcosh}\left(t\right)"),
    ("atanh(t)", sp.atanh(t), r"\operatorname{artanh}\left(t\right)"),
    ("arctanh(t)", sp.atanh(t), r"\operatorname{artanh}\left(t\right)"),
    ("sign(x)", sp.sign(x), r"\operatorname{sgn}\left(x\right)"),
    ("sgn(x)", sp.sign(x), r"\operatorname{sgn}\left(x\right)"),
    ("min(x, y)", sp.Min(x, y), r"\min\left(x, y\right)"),
    ("max(x, y, 1)", sp.Max(x, y, 1), r"\max\left(x, y, 1\right)"),
    ("binomial(n, 2)", sp.binomial(n, 2), r"\binom{n}{2}"),
    ("root(x, 3)", sp.root(x, 3), r"\sqrt[3]{x}"),
    ("factorial(n)", sp.factorial(n), "n!"),
    # STACK/Maxima and PrairieLearn spellings
    ("root(x)", sp.sqrt(x), r"\sqrt{x}"),
    ("lg(x)", sp.log(x) / sp.log(10), r"\log_{10}\left(x\right)"),
    ("lg(x, 2)", sp.log(x) / sp.log(2), r"\log_{2}\left(x\right)"),
    ("lg^2(t)", sp.log(t) ** 2 / sp.log(10) ** 2, r"\log_{10}\left(t\right)^{2}"),
    ("cosec(t)", sp.csc(t), r"\csc\left(t\right)"),
    ("sech(t)", sp.sech(t), r"\operatorname{sech}\left(t\right)"),
    ("csch(t)", sp.csch(t), r"\operatorname{csch}\left(t\right)"),
    ("cosech(t)", sp.csch(t), r"\operatorname{csch}\left(t\right)"),
    ("coth(t)", sp.coth(t), r"\coth\left(t\right)"),
    ("coth^2(t)", sp.coth(t) ** 2, r"\coth\left(t\right)^{2}"),
    ("asech(t)", sp.asech(t), r"\operatorname{arsech}\left(t\right)"),
    ("acsch(t)", sp.acsch(t), r"\operatorname{arcsch}\left(t\right)"),
    ("acoth(t)", sp.acoth(t), r"\operatorname{arcoth}\left(t\right)"),
    ("signum(x)", sp.sign(x), r"\operatorname{sgn}\left(x\right)"),
    ("Abs(x)", sp.Abs(x), r"\left|x\right|"),
    ("Max(x, y)", sp.Max(x, y), r"\max\left(x, y\right)"),
    ("Min(x, y, 1)", sp.Min(x, y, 1), r"\min\left(x, y, 1\right)"),
    ("max(x)", x, r"\max\left(x\right)"),
    ("min(x)", x, r"\min\left(x\right)"),
    ("atan2(y, x)", sp.atan2(y, x), r"\operatorname{atan2}\left(y, x\right)"),
    ("arctan2(y, x)", sp.atan2(y, x), r"\operatorname{atan2}\left(y, x\right)"),
])
def test_new_functions(text: str, value: sp.Expr, tex: str) -> None:
    p = parse(text, SYMS)
    assert p.value == value
    assert p.tex == tex


@pytest.mark.parametrize(("text", "value"), [
    ("sec(0)", 1), ("cot(pi/4)", 1), ("sign(-3)", -1), ("min(3, 2, 5)", 2),
    ("max(3, 2, 5)", 5), ("binomial(5, 2)", 10), ("root(8, 3)", 2), ("root(16, 4)", 2),
    ("binomial(-3, 2)", 6), ("binomial(5, 7)", 0),
    ("root(16)", 4), ("lg(1000)", 3), ("lg(8, 2)", 3), ("sech(0)", 1), ("signum(-2)", -1),
    ("Abs(-2)", 2), ("Max(3, 2)", 3), ("Min(3, 2)", 2), ("max(7)", 7), ("min(-7)", -7),
])
def test_new_functions_of_constants(text: str, value: int) -> None:
    assert parse(text, SYMS).value == value


def test_atan2_of_constants_is_the_angle_of_the_point() -> None:
    assert parse("atan2(1, 1)", SYMS).value == sp.pi / 4
    assert parse("arctan2(-1, -1)", SYMS).value == -3 * sp.pi / 4  # quadrant III, not atan(1)
    assert parse("atan2(1, 0)", SYMS).value == sp.pi / 2


def test_capitalized_sympy_spellings_are_only_abs_max_min() -> None:
    # Abs, Max, Min as sympy (and PrairieLearn) spell them; names stay case-sensitive
    assert parse("Abs(x) + Max(x, 1)", SYMS).value == sp.Abs(x) + sp.Max(x, 1)
    for text in ("Sin(x)", "ABS(x)", "Sqrt(x)"):
        assert _error(text).message.startswith("unknown function")


def test_lg_is_base_ten_without_a_note() -> None:
    assert parse("lg(x)", SYMS).notes == ()  # unlike log(x), lg(x) is never the natural log
    assert parse("20 lg(|G|)", SYMS).value == parse("20 log10(abs(G))", SYMS).value
    assert parse("klg(t)", SYMS).value == k * sp.log(t) / sp.log(10)


def test_root_is_the_principal_root() -> None:
    # root(x, n) = x^(1/n) (sympy.root): the cube root of -8 is 1 + √3 j, not -2
    v = parse("root(-8, 3)", SYMS).value
    assert v == sp.root(-8, 3) and v != -2
    assert complex(v) == pytest.approx(1 + 3**0.5 * 1j)


@pytest.mark.parametrize(("text", "message", "position"), [
    ("root(x, 2, 3)", "function 'root' takes one or two arguments: root(x) or root(x, n)", 9),
    ("lg(x, 2, 3)", "function 'lg' takes one or two arguments: lg(x) or lg(x, b)", 7),
    ("log10(x, 2)", "function 'log10' takes one argument", 7),
    ("atan2(y)", "function 'atan2' takes two arguments: atan2(y, x)", 7),
    ("arctan2(y, x, 1)", "function 'arctan2' takes two arguments: atan2(y, x)", 12),
    ("binomial(1, 2, 3)", "function 'binomial' takes two arguments: binomial(n, k)", 13),
    ("sin(x, y)", "function 'sin' takes one argument", 5),
    ("max(2, 3j)", "max(…) compares real values only", 0),
    ("sec t", "function 'sec' needs parentheses: sec(…)", 0),
])
def test_wrong_arguments(text: str, message: str, position: int) -> None:
    err = _error(text)
    assert (err.message, err.position) == (message, position)


# ---------------------------------------------------------------------- factorial


@pytest.mark.parametrize(("text", "value", "tex"), [
    ("5!", sp.Integer(120), "5!"),
    ("3! + 1", sp.Integer(7), "3! + 1"),
    ("n!", sp.factorial(n), "n!"),
    ("(n+1)!", sp.factorial(n + 1), r"\left(n + 1\right)!"),
    ("2n!", 2 * sp.factorial(n), "2 n!"),  # the factorial binds to n only
    ("n!^2", sp.factorial(n) ** 2, "n!^{2}"),  # (n!)^2
    ("2^3!", sp.Integer(64), "2^{3!}"),  # 2^(3!)
    ("-3!", sp.Integer(-6), "-3!"),  # -(3!)
    ("(3!)!", sp.Integer(720), r"\left(3!\right)!"),
    ("|x|!", sp.factorial(sp.Abs(x)), r"\left|x\right|!"),
    ("factorial(4)", sp.Integer(24), "4!"),
    ("n!/(n-2)!", sp.factorial(n) / sp.factorial(n - 2), r"\frac{n!}{\left(n - 2\right)!}"),
])
def test_factorial(text: str, value: sp.Expr, tex: str) -> None:
    p = parse(text, SYMS)
    assert p.value == value
    assert p.tex == tex


def test_double_factorial_is_refused() -> None:
    err = _error("n!!")
    assert err.message == ("n!! (double factorial) is not supported; write (n!)! for the "
                           "factorial of a factorial")
    assert err.position == 2


DIGITS = "numbers too large (at most 1000 digits in an exact number)"
DIGITS_JA = "数が大きすぎます（正確な数は 1000 桁まで）"


@pytest.mark.parametrize(("text", "value"), [
    ("175!*56!/(55!*176!)", sp.Rational(7, 22)),  # 175! (318 digits) is beyond any float
    ("170!", sp.factorial(170)),
    ("171!", sp.factorial(171)),
    ("175!", sp.factorial(175)),
    ("factorial(200)/199!", sp.Integer(200)),
    ("449!", sp.factorial(449)),  # 997 digits
    ("binomial(1100, 550)", sp.binomial(1100, 550)),  # 330 digits
    ("binomial(10^300, 2)", sp.binomial(10**300, 2)),
    ("(175!/176!)^3", sp.Rational(1, 176**3)),
    ("10^200*10^200", sp.Integer(10) ** 400),
    ("175! - 175! + 1", sp.Integer(1)),
])
def test_exact_integers_are_bounded_by_their_digits(text: str, value: sp.Expr) -> None:
    assert parse(text, SYMS).value == value


@pytest.mark.parametrize(("text", "position"), [
    ("1000!", 4), ("450!", 3), ("((3!)!)!", 7), ("factorial(500)", 0), ("9999!", 4),
    ("(10^300)!", 8), ("binomial(10^9, 10^5)", 0), ("binomial(4000, 2000)", 0),
    ("binomial(10^299, 10^298)", 0), ("binomial(-10^300, 10^300)", 0), ("(s-s+1000)!", 10),
    ("binomial(s-s+10^9, 10^5)", 0), ("175!*176!*177!*178!", 14),
    ("(((999999999999/999999999998)^10)^10)^10", 33),
])
def test_exact_integers_beyond_max_number_digits(text: str, position: int) -> None:
    t0 = time.perf_counter()
    err = _error(text)
    assert time.perf_counter() - t0 < 1.0
    assert (err.message, err.message_ja, err.position) == (DIGITS, DIGITS_JA, position)


@pytest.mark.parametrize("text", ["(10^300)!", "9999!", "binomial(10^9, 10^5)", "1000!",
                                  "factorial(10^300)", "(s-s+10^300)!",
                                  "binomial(s-s+10^300, s-s+10^299)"])
def test_huge_factorials_are_refused_before_computing(text: str) -> None:
    parse("1", SYMS)  # warm
    best = min(_elapsed(text) for _ in range(3))
    assert best < 0.05, f"{text}: {best * 1000:.1f} ms"


def _elapsed(text: str) -> float:
    t0 = time.perf_counter()
    with pytest.raises(ParseError):
        parse(text, SYMS)
    return time.perf_counter() - t0


@pytest.mark.parametrize(("text", "position"), [
    ("(170.5)!", 7),  # Γ(171.5) in floats: no exact value
    ("175!*pi", 4), ("175!*1.5", 4), ("exp(175!)", 0), ("(175!)^2", 6), ("2^990*1000.0", 5),
])
def test_floats_and_powers_stay_bounded_by_max_constant(text: str, position: int) -> None:
    # only exact arithmetic is bounded in digits; a float beyond max_constant (and a constant
    # power beyond it, as before) is "too large"
    err = _error(text)
    assert (err.message, err.position) == ("number too large (|value| ≤ 1e+300)", position)


@pytest.mark.parametrize(("text", "value"), [
    ("sqrt(175!)", 1.0604006276336016e159), ("175!^0.5", 1.0604006276336016e159),
    ("root(175!, 3)", 1.0398722387081562e106), ("log(175!)", 732.3393531467393),
    ("lg(175!)", 318.0509399522257),
])
def test_roots_and_logs_of_exact_integers_beyond_floats(text: str, value: float) -> None:
    # folded in logs for the limits: the value is far below max_constant
    assert complex(parse(text, SYMS).value) == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize("text", [
    "(10^300)!", "9999!", "binomial(10^9, 10^5)", "binomial(175!, 1/2)", "175!^(1/2)",
    "exp(175!)", "(170.5)!", "binomial(10^300 + 1/2, 10^299)", "binomial(s-s+175!+1/2, 1/2)",
    "sin(175!)^(175!)", "10^300*10^300*10^300*10^300", "(s-s+175!)^(1/2)", "175!!",
    "log(175!)", "atan2(175!, 1)", "cosh(175!)", "1/(175!-175!)", "(-175!)^0.5",
])
def test_folding_never_raises_overflow_error(text: str) -> None:
    try:
        parse(text, SYMS)
    except ParseError as err:
        assert err.message and err.message_ja and err.position >= 0


def test_factorial_of_a_negative_integer_is_undefined() -> None:
    assert _error("(-1)!").message == "undefined value (division by zero?)"


def test_binomial_bounds() -> None:
    assert parse("binomial(1000, 500)", SYMS).value == sp.binomial(1000, 500)  # 2.7e299
    assert parse("binomial(3000, 1500)", SYMS).value == sp.binomial(3000, 1500)  # 902 digits
    assert _error("binomial(4000, 2000)").message == DIGITS  # 1203 digits
    assert _error("binomial(10^299, 10^298)").message == DIGITS
    assert parse("binomial(n, 20)", SYMS).value == sp.binomial(n, 20)
    # a symbolic n: sympy (and a numeric check) multiplies k factors one by one
    err = _error("binomial(n, 21)")
    assert err.message == "binomial(n, k) of a symbolic or non-integer n: |k| ≤ 20"
    assert parse("binomial(1/2, 3)", SYMS).value == sp.Rational(1, 16)


# ---------------------------------------------------------------------- sin^2(x), sin^-1(x)


@pytest.mark.parametrize(("text", "value"), [
    ("sin^2(x)", sp.sin(x) ** 2),
    ("sin²(x)", sp.sin(x) ** 2),
    ("sin^(2)(x)", sp.sin(x) ** 2),
    ("cos^3(t) + sin^2(t)", sp.cos(t) ** 3 + sp.sin(t) ** 2),
    ("sec^2(t)", sp.sec(t) ** 2),
    ("tanh^2(t)", sp.tanh(t) ** 2),
    ("ln^2(t)", sp.log(t) ** 2),
    ("ksin^2(t)", k * sp.sin(t) ** 2),
    ("sin^2(x)^2", sp.sin(x) ** 4),
])
def test_prefix_power_is_a_power_of_the_value(text: str, value: sp.Expr) -> None:
    assert parse(text, SYMS).value == value


def test_prefix_power_preview_shows_the_reading() -> None:
    assert parse("sin^2(x)", SYMS).tex == r"\sin\left(x\right)^{2}"


@pytest.mark.parametrize(("text", "value", "typed"), [
    ("sin^-1(x)", sp.asin(x), "sin^-1"),
    ("sin⁻¹(x)", sp.asin(x), "sin⁻¹"),
    ("cos^(-1)(x)", sp.acos(x), "cos^(-1)"),
    ("tan^-1(x)", sp.atan(x), "tan^-1"),
    ("tanh^-1(x)", sp.atanh(x), "tanh^-1"),
])
def test_minus_one_is_the_inverse_function(text: str, value: sp.Expr, typed: str) -> None:
    p = parse(text, SYMS)
    assert p.value == value
    inv = type(value).__name__
    name = typed.split("^")[0].rstrip("⁻¹")
    assert p.notes == ((f"{typed}(x) is read as the inverse function {inv}(x), not "
                        f"1/{name}(x)",
                        f"{typed}(x) は逆関数 {inv}(x) と読みます（1/{name}(x) ではありません）"),)


@pytest.mark.parametrize(("text", "message", "position"), [
    ("sin^-2(x)", "write sin(x)^-2 for a power of sin(x)", 3),
    ("sin^0(x)", "write sin(x)^0 for a power of sin(x)", 3),
    ("sqrt^2(x)", "write sqrt(x)^2 for a power of sqrt(x)", 4),
    ("exp^2(x)", "write exp(x)^2 for a power of exp(x)", 3),
    ("sec^-1(x)", "sec^-1(…) is not supported: write 1/sec(x) for the reciprocal", 3),
    ("sin^x(t)", "after sin^ a whole number is expected, as in sin^2(x)", 3),
    ("sin^2 x", "function 'sin' needs parentheses: sin(…)", 0),
])
def test_other_prefix_powers_are_refused(text: str, message: str, position: int) -> None:
    err = _error(text)
    assert (err.message, err.position) == (message, position)


# ---------------------------------------------------------------------- names and splitting


@pytest.mark.parametrize(("text", "value"), [
    ("ksin(t)", k * sp.sin(t)),
    ("kcot(t)", k * sp.cot(t)),
    ("klog10(t)", k * sp.log(t) / sp.log(10)),
    ("kmax(t, 1)", k * sp.Max(t, 1)),
    ("2kasinh(t)", 2 * k * sp.asinh(t)),
])
def test_function_after_declared_names(text: str, value: sp.Expr) -> None:
    assert parse(text, SYMS).value == value


def test_a_function_name_without_parentheses_stays_declared_names() -> None:
    # m·a·x before max was a function: it stays that unless "(" follows
    syms = [SymbolSpec("m"), SymbolSpec("a"), SymbolSpec("x"), SymbolSpec("c"),
            SymbolSpec("o"), SymbolSpec("t")]
    m, a, xx, c, o, tt = (make_table(syms).symbols[name] for name in "m a x c o t".split())
    assert parse("max", syms).value == m * a * xx
    assert parse("max^2", syms).value == m * a * xx**2
    assert parse("max(a, x)", syms).value == sp.Max(a, xx)
    assert parse("cot", syms).value == c * o * tt
    assert parse("cot^2(t)", syms).value == sp.cot(tt) ** 2


# ---------------------------------------------------------------------- reading notes

LOG_NOTE = ("log is the natural logarithm (ln); write log10(x) for base 10",
            "log は自然対数 (ln) です。常用対数は log10(x) と書いてください")


@pytest.mark.parametrize("text", ["log(x)", "2 log(t) + 1", "klog(t)", "log^2(t)",
                                  "log(s) + log(t)"])
def test_log_says_it_is_natural(text: str) -> None:
    assert parse(text, SYMS).notes == (LOG_NOTE,)  # once, however often log is used


@pytest.mark.parametrize("text", ["ln(x)", "log10(x)", "log(x, 10)", "s + 1", "1/(2s)",
                                  "|x|", "2s/3"])
def test_no_notes(text: str) -> None:
    assert parse(text, SYMS).notes == ()


@pytest.mark.parametrize(("text", "fragment", "reading"), [
    ("1/2x", "1/2x", "1/(2x)"),
    ("K/s(s+1)", "K/s(s+1)", "K/(s(s+1))"),
    ("1 + 1/2 x", "1/2 x", "1/(2 x)"),
    ("3k/2s", "3k/2s", "3k/(2s)"),
])
def test_implicit_product_under_a_division(text: str, fragment: str, reading: str) -> None:
    p = parse(text, SYMS)
    assert p.notes == ((f"{fragment} is read as {reading}", f"{fragment} は {reading} と読みます"),)


def test_notes_are_deduplicated_and_few() -> None:
    p = parse("log(x) + 1/2x + 1/2x + 1/3x + 1/4x + 1/5x", SYMS)
    assert p.notes[0] == LOG_NOTE
    assert p.notes[1][0] == "1/2x is read as 1/(2x)"
    assert p.notes[2][0] == "1/3x is read as 1/(3x)"
    assert len(p.notes) == 3


def test_japanese_notes_have_no_english_words() -> None:
    p = parse("log(x) + 1/2x + sin^-1(x)", SYMS)
    allowed = {"log", "ln", "x", "sin", "asin"}  # function names and the student's text
    for _, ja in p.notes:
        assert set(re.findall(r"[A-Za-z]+", ja)) <= allowed, ja


# ---------------------------------------------------------------------- constant folding


@pytest.mark.parametrize("call", [
    "sec(0)", "csc(1)", "cot(0.5)", "asinh(1)", "acosh(2)", "atanh(0.5)", "log10(100)",
    "log(8, 2)", "sign(-3)", "min(1, 2)", "max(1, 2)", "3!", "factorial(3)",
    "binomial(4, 2)", "root(8, 3)", "|-2|", "root(4)", "lg(100)", "lg(8, 2)", "cosec(1)",
    "sech(0)", "csch(1)", "cosech(1)", "coth(1)", "asech(0.5)", "acsch(1)", "acoth(2)",
    "signum(-3)", "Abs(-2)", "Max(1, 2)", "Min(1, 2)", "max(2)", "atan2(1, 1)",
    "arctan2(1, -1)",
])
def test_new_functions_fold_for_the_limits(call: str) -> None:
    # (100·f)^200 exceeds 1e300 for each of these values: only a folded f can tell
    err = _error(f"(100*{call})^200")
    assert err.message == "number too large (|value| ≤ 1e+300)"
    assert parse(f"({call})^2", SYMS).shape == "scalar"


@pytest.mark.parametrize("text", ["cot(0)", "csc(0)", "atanh(1)", "log(0)", "log(2, 1)",
                                  "root(s, 0)", "coth(0)", "csch(0)", "cosec(0)", "acoth(1)",
                                  "asech(0)", "acsch(0)", "lg(0)", "lg(2, 1)", "atan2(0, 0)"])
def test_poles_are_undefined_not_too_large(text: str) -> None:
    assert _error(text).message == "undefined value (division by zero?)"


@pytest.mark.parametrize(("text", "position"), [
    ("1e100*1e100*1e100*1e100", 17),
    ("exp(exp(exp(exp(1000))))", 12),
    ("cosh(700)", 0),
    ("(1000+1001)^100", 11),
])
def test_float_overflow_in_folding_is_located(text: str, position: int) -> None:
    err = _error(text)
    assert err.message == "number too large (|value| ≤ 1e+300)"
    assert err.message_ja == "数が大きすぎます（絶対値 1e+300 まで）"
    assert err.position == position


# ---------------------------------------------------------------------- limits bound the work

POLY = ("x^13 + 12345678901234*x^12 - 98765432109876*x^11 + 11111111111111*x^10 "
        "+ 22222222222222*x^9 + 33333333333333*x^8 + 44444444444444*x^7 + 55555555555555*x^6 "
        "+ 66666666666666*x^5 + 77777777777777*x^4 + 88888888888888*x^3 "
        "+ 99999999999999*x^2 + 10101010101010*x + 12121212121212")


def test_expanded_degree_13_polynomial_with_14_digit_coefficients() -> None:
    coeffs = [1, 12345678901234, -98765432109876, 11111111111111, 22222222222222,
              33333333333333, 44444444444444, 55555555555555, 66666666666666, 77777777777777,
              88888888888888, 99999999999999, 10101010101010, 12121212121212]
    p = parse(POLY, SYMS)
    assert p.value == sum(c * x ** (13 - i) for i, c in enumerate(coeffs))
    assert sp.Poly(p.value, x).all_coeffs() == coeffs


def test_integer_literals_up_to_300_digits() -> None:
    assert parse("9" * 300 + "*s", SYMS).value == (10**300 - 1) * s
    err = _error("9" * 301)
    assert (err.message, err.position) == ("number too large (at most 300 digits)", 0)


@pytest.mark.parametrize("limits", [Limits(), Limits(max_length=200_000)])
def test_literal_of_100_000_digits_is_rejected_quickly(limits: Limits) -> None:
    t0 = time.perf_counter()
    err = _error("1" * 100_000, limits)
    assert time.perf_counter() - t0 < 1.0
    assert err.message in ("answer too long (at most 2000 characters)",
                           "number too large (at most 300 digits)")


def test_integer_powers_of_symbols_up_to_10000() -> None:
    assert parse("s^10000", SYMS).value == s**10000
    assert parse("(s^100)^100", SYMS).value == s**10000
    assert parse("1/(s+1)^10000", SYMS).value == (s + 1) ** -10000
    err = _error("s^10001")
    assert (err.message, err.position) == ("exponent too large (|exponent| ≤ 10000)", 1)
    assert err.message_ja == "指数が大きすぎます（絶対値 10000 まで）"


HOSTILE: list[tuple[str, str]] = [
    ("10^10^10", "exponent too large (|exponent| ≤ 10000)"),
    ("9^9^9", "exponent too large (|exponent| ≤ 10000)"),
    ("(s^10)^10^10", "exponent too large (|exponent| ≤ 10000)"),
    ("((s^100)^100)^100", "powers of powers too large (product of the exponents ≤ 10000)"),
    ("s^s^s^s", "power tower too tall (like a^b^c^d)"),
    ("2^5000", "number too large (|value| ≤ 1e+300)"),
    ("(10^299)^2", "number too large (|value| ≤ 1e+300)"),
    # constants sympy finds where the text shows none are checked on sympy's exact values
    ("2^(s-s+10^11)", "exponent too large (|exponent| ≤ 10000)"),
    ("exp((s-s+10^6)*log(2))", "exponent too large (|exponent| ≤ 10000)"),
    ("e^((s-s+10^6) log(2))", "exponent too large (|exponent| ≤ 10000)"),
    ("(s-s+3)^5000", "numbers too large (at most 1000 digits in an exact number)"),
    ("(2s)^5000", "numbers too large (at most 1000 digits in an exact number)"),
    ("(s-s+1000)!", "numbers too large (at most 1000 digits in an exact number)"),
    ("(10^300)!", "numbers too large (at most 1000 digits in an exact number)"),
    ("binomial(10^9, 10^5)", "numbers too large (at most 1000 digits in an exact number)"),
    ("(((999999999999/999999999998)^10)^10)^10",
     "numbers too large (at most 1000 digits in an exact number)"),
    ("sin^99999(s)", "exponent too large (|exponent| ≤ 10000)"),
    ("root(s, 0.00001)", "exponent too large (|exponent| ≤ 10000)"),
    ("|" * 60, "nested too deeply (more than 50 levels)"),
    ("3!!!!", "n!! (double factorial) is not supported; write (n!)! for the factorial of a "
              "factorial"),
]


@pytest.mark.parametrize(("text", "message"), HOSTILE, ids=[h[0][:30] for h in HOSTILE])
def test_hostile_rejected_quickly(text: str, message: str) -> None:
    t0 = time.perf_counter()
    err = _error(text)
    assert time.perf_counter() - t0 < 1.0  # a sanity bound; these take well under 50 ms
    assert err.message == message
    assert 0 <= err.position < len(text)


def _big(digits: int, seed: int) -> str:
    return str(10 ** (digits - 1) + 7919 * seed + 1)


def test_roots_of_large_exact_numbers_are_bounded_in_all() -> None:
    # sympy searches a radicand for perfect powers; sqrt(a)·sqrt(b) is sqrt(a·b)
    two = "*".join(f"sqrt(s - s + {_big(250, i)})" for i in range(2))
    assert parse(two, SYMS).shape == "scalar"
    three = "*".join(f"sqrt(s - s + {_big(250, i)})" for i in range(3))
    t0 = time.perf_counter()
    err = _error(three)
    assert time.perf_counter() - t0 < 1.0
    assert err.message == "numbers under roots too large (at most 600 digits in all)"
    assert err.message_ja == "根号の中の数が大きすぎます（合わせて 600 桁まで）"


def test_exact_results_can_always_be_printed() -> None:
    # a 900-digit numerator and denominator: within max_number_digits, and str() works
    n, d = _big(300, 1), _big(300, 2)
    p = parse(f"({n}/{d})^3", SYMS)
    assert len(p.canonical) > 1700
    assert _error(f"({n}/{d})^4").message == (
        "numbers too large (at most 1000 digits in an exact number)")


def test_max_number_digits_exactly() -> None:
    lim = Limits(max_number_digits=10)
    assert parse("(2s)^33", SYMS, lim).value == 2**33 * s**33  # 9.9 digits
    assert _error("(2s)^34", lim).message == (
        "numbers too large (at most 10 digits in an exact number)")


def test_max_nodes_exactly() -> None:
    lim = Limits(max_nodes=5)
    assert parse("s+s+s", SYMS, lim).value == 3 * s  # s, s, +, s, +
    err = _error("s+s+s+s", lim)
    assert err.message == "answer too complex (more than 5 parts)"
    assert err.message_ja == "式が複雑すぎます（要素が 5 個を超えています）"
    assert err.position == 6


def test_max_seconds() -> None:
    err = _error("s + 1", Limits(max_seconds=0.0))
    assert err.message == "answer too complex to read within 0 s"
    assert err.message_ja == "式が複雑すぎて 0 秒以内に読み取れません"


def test_a_function_name_that_is_also_declared_names_gets_a_note() -> None:
    # a pendulum declares l and g: lg(…) is the base-10 logarithm, and the note says how to
    # write the product; without "(" the name stays l·g
    syms = [SymbolSpec("m"), SymbolSpec("l"), SymbolSpec("g"), SymbolSpec("x", domain="real")]
    m, ll, g, xx = (make_table(syms).symbols[name] for name in "m l g x".split())
    note = ("lg(…) is read as the function lg; write l*g*(…) for the product",
            "lg(…) は関数 lg と読みます。積は l*g*(…) と書いてください")
    p = parse("mlg(1 - x)", syms)
    assert p.value == m * sp.log(1 - xx) / sp.log(10)
    assert p.notes == (note,)
    assert parse("lg(x)", syms).notes == (note,)
    assert parse("m*l*g*(1 - x)", syms).value == m * ll * g * (1 - xx)
    assert parse("lg", syms).value == ll * g
    assert parse("sqrt(l/g)", syms).notes == ()
