"""Resource limits of the answer parser at their exact values: an answer exactly at a limit is
accepted, one step over it is rejected with the limit in the message."""

from __future__ import annotations

import time

import pytest
import sympy as sp

from sims.exercises import Limits, ParseError, SymbolSpec, make_table, parse, variable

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
