"""Resource limits of the answer parser at their exact values: an answer exactly at a limit is
accepted, one step over it is rejected with the limit in the message."""

from __future__ import annotations

import time

import pytest
import sympy as sp

from exercises import Limits, ParseError, SymbolSpec, make_table, parse, variable

SYMS = [SymbolSpec("k"), variable("s")]
k, s = (make_table(SYMS).symbols[n] for n in ("k", "s"))


def _error(text: str, limits: Limits) -> ParseError:
    with pytest.raises(ParseError) as ei:
        parse(text, SYMS, limits)
    return ei.value


# ---------------------------------------------------------------------- tokens


def test_max_tokens_exactly() -> None:
    lim = Limits(max_tokens=5)
    assert parse("1+2+s", SYMS, lim).value == s + 3  # 5 tokens
    err = _error("1+2+s+", lim)
    assert err.message == "answer too long: more than 5 tokens"
    assert err.position == 5  # the sixth token


def test_split_name_counts_its_parts_as_tokens() -> None:
    lim = Limits(max_tokens=5)
    assert parse("kkkkk", SYMS, lim).value == k**5
    # six declared letters are too long, not an unknown name
    err = _error("kkkkkk", lim)
    assert err.message == "answer too long: more than 5 tokens"
    assert err.position == 5
    assert _error("1+kkkk", lim).message == "answer too long: more than 5 tokens"


# ---------------------------------------------------------------------- nesting


def test_max_depth_exactly() -> None:
    lim = Limits(max_depth=3)
    assert parse("(((s)))", SYMS, lim).value == s
    err = _error("((((s))))", lim)
    assert err.message == "nested too deeply (more than 3 levels)"
    assert err.position == 3  # the fourth '('


def test_depth_is_nesting_not_a_count_of_groups() -> None:
    lim = Limits(max_depth=2)
    assert parse("(s)+(s)+(s)+(s)+((s))", SYMS, lim).value == 5 * s
    assert parse("-(s) - (k)", SYMS, lim).value == -s - k


def test_depth_after_a_closed_group_starts_again_from_zero() -> None:
    # a group that has been closed gives no credit to the next one
    lim = Limits(max_depth=3)
    err = _error("(1)+((((s))))", lim)
    assert err.message == "nested too deeply (more than 3 levels)"
    assert err.position == 7


# ---------------------------------------------------------------------- lists


@pytest.mark.parametrize("text", ["1, 2, 3", "{1, 2, 3}"])
def test_max_list_exactly(text: str) -> None:
    assert parse(text, SYMS, Limits(max_list=3)).value == (1, 2, 3)


@pytest.mark.parametrize("text", ["1, 2, 3, 4", "{1, 2, 3, 4}"])
def test_one_item_over_max_list(text: str) -> None:
    # the bare list counts its first item too (it was accepted with max_list + 1 items)
    assert _error(text, Limits(max_list=3)).message == "too many items (more than 3)"


def test_plus_minus_counts_as_two_items() -> None:
    lim = Limits(max_list=3)
    assert parse("1 ± 1, 5", SYMS, lim).value == (2, 0, 5)
    for text in ("1 ± 1, 2, 3", "1 ± 1 ± 1", "1 ± 1, 2 ± 2"):
        assert _error(text, lim).message == "too many items (more than 3)", text
    assert parse("-1 ± 2j", SYMS).value == (-1 + 2 * sp.I, -1 - 2 * sp.I)


def test_chained_plus_minus_cannot_explode() -> None:
    # each '±' doubles its item: 30 of them would be 2^30 values, built by sympy
    t0 = time.perf_counter()
    with pytest.raises(ParseError, match=r"too many items \(more than 50\)"):
        parse("1" + "±1" * 30, SYMS)
    assert time.perf_counter() - t0 < 1.0
    assert len(parse("1" + "±1" * 5, SYMS).value) == 32


# ---------------------------------------------------------------------- constants


def test_constant_folding_sees_the_sign_of_a_negated_base() -> None:
    # (-1000 + 1001)^100 is 1; read with the wrong sign it would be 2001^100 > 1e300
    assert parse("(-1000+1001)^100", SYMS).value == 1
    with pytest.raises(ParseError, match="number too large"):
        parse("(1000+1001)^100", SYMS)


# ---------------------------------------------------------------------- answer length


def test_max_length_exactly() -> None:
    assert parse("s+1", SYMS, Limits(max_length=3)).value == s + 1
    err = _error("s+12", Limits(max_length=3))
    assert err.message == "answer too long (at most 3 characters)"
    assert err.position == 3


# ---------------------------------------------------------------------- number literals


def test_integer_of_max_int_digits_is_accepted() -> None:
    assert parse("9" * 300, SYMS).value == 10**300 - 1  # 300 digits
    assert parse("0" + "9" * 300, SYMS).value == 10**300 - 1  # leading zero not counted
    assert _error("1" + "0" * 300, Limits()).message == "number too large (at most 300 digits)"
    assert _error("1000", Limits(max_int_digits=3)).message == (
        "number too large (at most 3 digits)")


@pytest.mark.parametrize("text", ["1e100", "1e-100", "2.5E+100"])
def test_literal_exponent_up_to_100(text: str) -> None:
    assert float(parse(text, SYMS).value) == float(text)  # a double, like every decimal


@pytest.mark.parametrize("text", ["1e101", "1e-101", "2.5E+101"])
def test_literal_exponent_over_100(text: str) -> None:
    err = _error(text, Limits())
    assert err.message == "exponent of the number too large (|exponent| ≤ 100)"
    assert err.position == 0


def test_decimal_with_20_significant_digits() -> None:
    twenty = "1.2345678901234567890"
    assert float(parse(twenty, SYMS).value) == float(twenty)
    assert parse("0.000" + twenty.replace(".", ""), SYMS).shape == "scalar"  # zeros in front
    assert _error(twenty + "1", Limits()).message == "too many digits"


# ---------------------------------------------------------------------- powers


@pytest.mark.parametrize("text", ["s^s^s", "2^2^s", "2^2^pi", "e^e^e", "2^2^0.5", "2^2^2"])
def test_tower_of_height_two_is_allowed(text: str) -> None:
    # Limits: "a^b^c has height 2 and is allowed", whatever the atoms are
    assert parse(text, SYMS).shape == "scalar"


def test_tower_hidden_in_a_sum_still_counts() -> None:
    err = _error("2^2^(s^s+1)", Limits())
    assert err.message == "power tower too tall (like a^b^c^d)"
    assert err.position == 1


THOUSAND = Limits(max_power_product=1000)


@pytest.mark.parametrize("base", ["s", "j", "1", "0.5"])
def test_power_product_exactly_at_the_limit(base: str) -> None:
    # exponents nested in bases multiply: 10·10·10 = 1000 = max_power_product
    assert parse(f"(({base}^10)^10)^10", SYMS, THOUSAND).shape == "scalar"
    err = _error(f"(({base}^10)^10)^11", THOUSAND)
    assert err.message == "powers of powers too large (product of the exponents ≤ 1000)"


def test_exponent_below_one_does_not_grow_the_power_product() -> None:
    assert parse("((s^100)^10)^0.5", SYMS).shape == "scalar"
    assert parse("((s^100)^10)^(-1)", SYMS).value == s**-1000


def test_power_product_seen_through_a_sum() -> None:
    # (s^100 + 1)^100 expands to degree 10000
    err = _error("(s^100+1)^100", THOUSAND)
    assert err.message == "powers of powers too large (product of the exponents ≤ 1000)"
    assert parse("(s^100+1)^10", SYMS, THOUSAND).shape == "scalar"
    # the default is degree 10 000
    assert parse("(s^100+1)^100", SYMS).shape == "scalar"
    assert _error("(s^100+1)^101", Limits()).message == (
        "powers of powers too large (product of the exponents ≤ 10000)")


@pytest.mark.parametrize("text", ["2^2^([1])", "((([1])^10)^10)^10", "[1]^s^s^s"])
def test_vector_in_a_power_is_reported_as_such(text: str) -> None:
    # not as a power limit: the power itself is within the limits
    assert _error(text, Limits()).message == "a vector or matrix must be the whole answer"


# ---------------------------------------------------------------------- constant powers

MILLION = Limits(max_constant=1e6)


@pytest.mark.parametrize("text", ["1000^2", "(-1000)^2", "(1001-2)^2", "(1998/2)^2"])
def test_constant_power_up_to_max_constant(text: str) -> None:
    assert parse(text, SYMS, MILLION).value <= 10**6


@pytest.mark.parametrize("text", ["1001^2", "(999+2)^2", "(1003-2)^2", "(7*143)^2",
                                  "(2002/2)^2", "(1001/1)^2"])
def test_constant_power_over_max_constant(text: str) -> None:
    # the base is folded through + - * / before the power is bounded
    assert _error(text, MILLION).message == "number too large (|value| ≤ 1e+06)"


@pytest.mark.parametrize("text", ["0^(-1)", "-abs(1/0)", "1/(s-s)"])
def test_undefined_values_are_rejected(text: str) -> None:
    err = _error(text, Limits())
    assert err.message == "undefined value (division by zero?)"
