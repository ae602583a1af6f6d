"""Spaces inside ``[ ]`` without commas separate entries as in MATLAB: which tokens start a
new entry and which continue the current one."""

from __future__ import annotations

import pytest
import sympy as sp

from exercises import SymbolSpec, make_table, parse, variable

SYMS = [SymbolSpec("omega_n"), SymbolSpec("T"), variable("s")]
wn, T, s = (make_table(SYMS).symbols[n] for n in ("omega_n", "T", "s"))


@pytest.mark.parametrize(("text", "rows"), [
    # a sign glued to what follows it starts an entry only after a space
    ("[s-1]", [[s - 1]]),
    ("[1 s-1]", [[1, s - 1]]),
    ("[1 -s]", [[1, -s]]),
    ("[1 - s]", [[1 - s]]),
    # '*' and '/' always continue the entry, with or without spaces
    ("[2 *s]", [[2 * s]]),
    ("[2 * s]", [[2 * s]]),
    ("[1 /s]", [[1 / s]]),
    # '(' and '√' after a space start an entry
    ("[1 (s+1)]", [[1, s + 1]]),
    ("[1 √2]", [[1, sp.sqrt(2)]]),
    # a name split into declared names is one entry: its parts have no space between them
    ("[1 wnT]", [[1, wn * T]]),
    ("[wnT; 1]", [[wn * T], [1]]),
])
def test_space_separated_entries(text: str, rows: list[list[sp.Expr]]) -> None:
    p = parse(text, SYMS)
    assert p.shape == "matrix"
    assert p.value == sp.ImmutableMatrix(rows)


def test_comma_inside_a_bracket_turns_spaces_into_plain_spaces() -> None:
    # the comma after "(s+1)" is at the bracket's own level: entries are split at ',' only,
    # so "2 (s+1)" is a product and "s -1" a difference
    p = parse("[2 (s+1), s -1]", SYMS)
    assert p.value == sp.ImmutableMatrix([[2 * (s + 1), s - 1]])
