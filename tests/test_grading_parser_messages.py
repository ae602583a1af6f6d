"""What a student reads when the parser rejects an answer: the exact English and Japanese
messages, the text they quote (as typed), and the position they point at."""

from __future__ import annotations

import pytest

from exercises import ParseError, SymbolSpec, parse, variable

SYMS = [SymbolSpec("mu_1"), SymbolSpec("omega_n"), SymbolSpec("k"), variable("s"),
        variable("t")]
FUNCS = ("abs, acos, acosh, acoth, acsch, arccos, arccosh, arcosh, arcsin, arcsinh, arctan, "
         "arctan2, arctanh, arsinh, artanh, asech, asin, asinh, atan, atan2, atanh, binomial, cos, "
         "cosec, cosech, cosh, cot, coth, csc, csch, exp, factorial, lg, ln, log, log10, max, min, "
         "root, sec, sech, sgn, sign, signum, sin, sinh, sqrt, tan, tanh")


def _error(text: str, syms: list[SymbolSpec] = SYMS) -> ParseError:
    with pytest.raises(ParseError) as ei:
        parse(text, syms)
    return ei.value


# ---------------------------------------------------------------------- quoted text


@pytest.mark.parametrize(("text", "quoted"), [
    ("(s+1)23+1", "23"),
    ("(s+1)２３+1", "２３"),  # full-width digits: quoted as typed, not as normalized
    ("s 2.5e3 + 1", "2.5e3"),
])
def test_missing_operator_quotes_the_whole_number(text: str, quoted: str) -> None:
    err = _error(text)
    assert err.message == f"missing operator before {quoted!r}"
    assert err.message_ja == f"{quoted!r} の前に演算子がありません"
    assert err.position == text.index(quoted)


def test_unclosed_parenthesis_says_end_of_answer() -> None:
    err = _error("(s+1")
    assert err.message == "expected ')' but found end of answer"
    assert err.message_ja == "')' が必要ですが 解答の終わり があります"
    assert err.position == 4


def test_wrong_closing_bracket_is_quoted() -> None:
    err = _error("sin(s]")
    assert err.message == "expected ')' but found ']'"
    assert err.message_ja == "')' が必要ですが ']' があります"
    assert err.position == 5


# ---------------------------------------------------------------------- unknown names


@pytest.mark.parametrize("text", ["sinn(t)", "1 + sinn(t)"])
def test_unknown_function_with_suggestions(text: str) -> None:
    err = _error(text)
    # "sign" (issue 18) is as close to "sinn" as "asin" and sorts after it
    assert err.message == (f"unknown function 'sinn'; functions: {FUNCS} — did you mean sin or "
                           "sinh or sign?")
    assert err.message_ja == (f"不明な関数 'sinn' です。使える関数: {FUNCS}（sin または sinh "
                              "または sign のことですか？）")
    assert err.position == text.index("sinn")


def test_unknown_function_after_other_terms() -> None:
    # "qqq(" is a function call wherever it stands in the answer
    err = _error("1 + qqq(t)")
    assert err.message == f"unknown function 'qqq'; functions: {FUNCS}"
    assert err.position == 4
    assert _error("qqq + (t)").message.startswith("unknown name 'qqq'")


def test_at_most_three_suggestions() -> None:
    syms = [SymbolSpec(f"T_{i}") for i in range(1, 6)]
    # five names are equally close to the typo; the message offers three of them
    err = _error("T_0", syms)
    head, _, names = err.message.partition(" — did you mean ")
    assert head == "unknown name 'T_0'" and names.endswith("?")
    offered = names[:-1].split(" or ")
    assert len(offered) == 3 and set(offered) <= {s.name for s in syms}


def test_long_unknown_name_is_cut_after_30_characters() -> None:
    assert _error("q" * 30).message.startswith(f"unknown name '{'q' * 30}';")
    for n in (31, 32):
        err = _error("q" * n)
        assert err.message.startswith(f"unknown name '{'q' * 30}…';"), n
        assert err.message_ja.startswith(f"不明な名前 '{'q' * 30}…'"), n


@pytest.mark.parametrize(("text", "position"), [("2ksin t", 2), ("2 + ksin t", 5)])
def test_function_inside_a_split_name_is_located(text: str, position: int) -> None:
    # "ksin" is k·sin; the missing parentheses are reported at "sin", not at "k"
    err = _error(text)
    assert err.message == "function 'sin' needs parentheses: sin(…)"
    assert err.position == position


@pytest.mark.parametrize("text", ["_x", "x__y", "s__1"])
def test_underscore_names_are_refused_with_their_own_message(text: str) -> None:
    err = _error(text)
    assert err.message == ("names starting with '_' or containing '__' are not allowed: "
                           f"{text!r}")
    assert err.position == 0


# ---------------------------------------------------------------------- subscripts


def test_subscript_digit_after_a_letter_is_an_underscore_subscript() -> None:
    # with auto aliases off only "mu_1" and "μ_1" are spellings: "μ₁" must become "μ_1"
    syms = [SymbolSpec("mu_1", aliases=("μ_1",), auto_aliases=False)]
    for text in ("μ₁", "mu₁", "mu_₁", "μ_₁"):
        assert parse(text, syms).canonical == "mu_1", text
    with pytest.raises(ParseError, match="unknown name 'mu1'"):
        parse("mu1", syms)


@pytest.mark.parametrize("text", ["₁", "₁+s"])
def test_leading_subscript_is_a_parse_error(text: str) -> None:
    err = _error(text)
    assert err.message == "names starting with '_' or containing '__' are not allowed: '_1'"
    assert err.position == 0
