"""Brackets that are not a well-formed vector or matrix: which error a student sees and
where it points."""

from __future__ import annotations

import pytest
import sympy as sp

from exercises import ParseError, parse, parse_ast, variable

SYMS = [variable("s")]
NESTED = "mixed or nested brackets: write [[1,2],[3,4]] or [1 2; 3 4]"


def _error(text: str) -> ParseError:
    with pytest.raises(ParseError) as ei:
        parse(text, SYMS)
    return ei.value


@pytest.mark.parametrize("text", ["[[1,2],[3,4]]", "[[1,2];[3,4]]", "[[1,2] [3,4]]"])
def test_rows_in_brackets(text: str) -> None:
    assert parse(text, SYMS).value == sp.ImmutableMatrix([[1, 2], [3, 4]])


@pytest.mark.parametrize(("text", "position"), [
    ("[[1,2], 3]", 8),  # points at the entry that is not a row
    ("[3, [1,2]]", 1),
    ("[[1;2],[3,4]]", 1),  # a row may not itself have rows
])
def test_mixed_or_nested_brackets(text: str, position: int) -> None:
    err = _error(text)
    assert err.message == NESTED
    assert err.position == position


def test_empty_brackets_and_empty_rows() -> None:
    err = _error("[]")
    assert (err.message, err.position) == ("empty brackets", 0)
    err = _error("[1;]")
    assert (err.message, err.position) == ("empty row", 3)
    err = _error("[;1]")
    assert (err.message, err.position) == ("empty row", 1)


@pytest.mark.parametrize(("text", "position"), [("[1 2", 4), ("[1, 2", 5), ("[1,", 3)])
def test_unclosed_bracket(text: str, position: int) -> None:
    err = _error(text)
    assert err.message == "missing ']'"
    assert err.message_ja == "']' がありません"
    assert err.position == position


@pytest.mark.parametrize(("text", "position"), [("[1 2)]", 4), ("[1, 2 )]", 6)])
def test_stray_token_after_an_entry(text: str, position: int) -> None:
    err = _error(text)
    assert err.message == "expected ',', ';' or ']' but found ')'"
    assert err.position == position


def test_vector_inside_an_expression_is_rejected_by_parse_ast() -> None:
    # parse_ast already rejects it: a vector inside an expression never reaches sympy
    with pytest.raises(ParseError) as ei:
        parse_ast("2*[1, 2]", SYMS)
    assert ei.value.message == "a vector or matrix must be the whole answer"
    assert ei.value.position == 2
