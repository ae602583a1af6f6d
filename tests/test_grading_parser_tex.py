"""The TeX preview a student checks before submitting: numbers, constants, functions,
products and powers are shown as typed and unambiguously."""

from __future__ import annotations

import pytest

from exercises import SymbolSpec, make_table, parse, to_tex, variable
from exercises.parser import BinOp, Neg, Num, Sym

SYMS = [variable("s"), SymbolSpec("K", domain="real")]


@pytest.mark.parametrize(("text", "tex"), [
    # numbers: a leading zero is added, exponents become powers of ten
    (".5", "0.5"),
    ("1.5", "1.5"),
    ("0.25", "0.25"),
    (".5e-3", r"0.5 \times 10^{-3}"),
    ("2.5e3", r"2.5 \times 10^{3}"),
    # constants, and the imaginary unit as the student wrote it
    ("2pi", r"2 \pi"),
    ("e^s", "e^{s}"),
    ("2j", "2 j"),
    ("2i", "2 i"),
    # functions
    ("abs(s)", r"\left|s\right|"),
    ("log(s)", r"\log\left(s\right)"),
    ("ln(s)", r"\ln\left(s\right)"),
    ("exp(s)", r"\exp\left(s\right)"),
    # a product whose right factor starts with a digit or a sign needs a dot
    ("2*3", r"2 \cdot 3"),
    ("s*2^3", r"s \cdot 2^{3}"),
    ("s*-2", r"s \cdot -2"),
    ("2s", "2 s"),
    ("s*K", "s K"),
    # powers: a plain number needs no parentheses, one written with "e" does
    ("2^s", "2^{s}"),
    (".5^s", "0.5^{s}"),
    ("1e3^s", r"\left(1 \times 10^{3}\right)^{s}"),
    ("(s+1)^2", r"\left(s + 1\right)^{2}"),
])
def test_preview(text: str, tex: str) -> None:
    assert parse(text, SYMS).tex == tex


@pytest.mark.parametrize(("text", "implicit"), [("2s", True), ("s(s+1)", True),
                                                ("2*s", False), ("2 * s", False)])
def test_ast_records_implicit_multiplication(text: str, implicit: bool) -> None:
    # Parsed.node keeps the answer as typed; juxtaposition is marked (BinOp.implicit)
    node = parse(text, SYMS).node
    assert isinstance(node, BinOp) and node.op == "*"
    assert node.implicit is implicit


def test_to_tex_brackets_a_compound_base_of_a_hand_built_power() -> None:
    # the parser only puts atoms under '^'; to_tex also takes ASTs built by other code
    table = make_table(SYMS)
    s = Sym(0, "s", "s")
    for base in (Neg(0, s), BinOp(0, "+", s, Num(0, 1, "1"))):
        tex = to_tex(BinOp(0, "^", base, Num(0, 2, "2")), table)
        assert tex.startswith(r"\left(") and tex.endswith(r"\right)^{2}"), tex
