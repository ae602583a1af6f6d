"""Parser of students' answers: accepted forms build the intended sympy objects; rejections
carry a position and an English and a Japanese message."""

from __future__ import annotations

import pytest
import sympy as sp

from exercises.parser import (
    Limits,
    ParseError,
    SymbolSpec,
    make_table,
    parse,
    to_tex,
    variable,
)

SPECS = (
    SymbolSpec("omega_n", domain="positive"),
    SymbolSpec("zeta", domain="positive"),
    SymbolSpec("T", domain="positive"),
    SymbolSpec("T_f", domain="positive"),
    SymbolSpec("k", domain="positive"),
    SymbolSpec("mu_1", domain="positive"),
    SymbolSpec("K", domain="real"),
    SymbolSpec("alpha", domain="positive"),
    variable("s"),
    variable("t"),
)
TABLE = make_table(SPECS)
wn, z, T, Tf, k, mu1, K, al, s, t = (TABLE.symbols[n] for n in (
    "omega_n", "zeta", "T", "T_f", "k", "mu_1", "K", "alpha", "s", "t"))
G2 = wn**2 / (s**2 + 2 * z * wn * s + wn**2)

ACCEPTED: list[tuple[str, sp.Basic]] = [
    ("omega_n^2/(s^2+2*zeta*omega_n*s+omega_n^2)", G2),
    ("omega_n**2/(s**2+2*zeta*omega_n*s+omega_n**2)", G2),
    ("ω_n²/(s²+2ζω_n s+ω_n²)", G2),
    ("wn^2/(s^2+2 zeta wn s+wn^2)", G2),
    ("ωₙ²/(s²+2ζωₙs+ωₙ²)", G2),
    ("ω_n²", wn**2),
    ("2wn", 2 * wn),
    ("2w_n", 2 * wn),
    ("2ωn", 2 * wn),
    ("2 omega_n", 2 * wn),
    ("omegan", wn),
    ("wnT", wn * T),
    ("ζωn", z * wn),
    ("2s", 2 * s),
    ("s(s+1)", s * (s + 1)),
    ("(s+1)(s+2)", (s + 1) * (s + 2)),
    ("2π", 2 * sp.pi),
    ("2pi", 2 * sp.pi),
    ("1/2s", 1 / (2 * s)),
    ("K/s(s+1)", K / (s * (s + 1))),
    ("K/(s*(s+1))", K / (s * (s + 1))),
    ("−2s", -2 * s),
    ("3×s", 3 * s),
    ("3·s", 3 * s),
    ("6÷s", 6 / s),
    ("（s＋１）／２", (s + 1) / 2),
    ("e^(-t/T)", sp.exp(-t / T)),
    ("exp(-t/T)", sp.exp(-t / T)),
    ("sqrt(k/T)", sp.sqrt(k / T)),
    ("√(k/T)", sp.sqrt(k / T)),
    ("j", sp.I),
    ("2j", 2 * sp.I),
    ("-1+2i", -1 + 2 * sp.I),
    ("0.7+1.3j", sp.Float(0.7) + sp.Float(1.3) * sp.I),
    ("1e-3", sp.Float(1e-3)),
    (".5s", sp.Float(0.5) * s),
    ("T_f s + 1", Tf * s + 1),
    ("Tf s + 1", Tf * s + 1),
    ("μ₁", mu1),
    ("mu_1 + μ1", 2 * mu1),
    ("α+alpha", 2 * al),
    ("s^-1", 1 / s),
    ("s⁻¹", 1 / s),
    ("-s^2", -(s**2)),
    ("2^3^2", sp.Integer(2**9)),
    ("sin(t)+cos(t)+tan(t)", sp.sin(t) + sp.cos(t) + sp.tan(t)),
    ("atan(t)+sinh(t)+cosh(t)+tanh(t)", sp.atan(t) + sp.sinh(t) + sp.cosh(t) + sp.tanh(t)),
    ("log(t)+ln(T)+abs(K)", sp.log(t) + sp.log(T) + sp.Abs(K)),
    ("ksin(t)", k * sp.sin(t)),
    ("e", sp.E),
    ("2e", 2 * sp.E),
]


@pytest.mark.parametrize(("text", "expected"), ACCEPTED, ids=[a for a, _ in ACCEPTED])
def test_accepted_scalar(text: str, expected: sp.Basic) -> None:
    p = parse(text, SPECS)
    assert p.shape == "scalar"
    assert sp.simplify(p.value - expected) == 0, (p.value, expected)


def test_structure_is_kept_not_just_value() -> None:
    # the built expression is the same object sympy builds directly
    assert parse("omega_n^2/(s^2+2*zeta*omega_n*s+omega_n^2)", SPECS).value == G2
    assert parse("(s+1)(s+2)", SPECS).value == (s + 1) * (s + 2)


def test_symbol_assumptions() -> None:
    p = parse("omega_n + s + K + t", SPECS)
    syms = {x.name: x for x in p.value.free_symbols}
    assert syms["omega_n"].is_positive
    assert syms["s"].is_complex and syms["s"].is_real is None
    assert syms["K"].is_real and syms["K"].is_positive is None
    assert syms["t"].is_nonnegative


def test_column_vector() -> None:
    p = parse("[2*omega_n; 2*omega_n^2]", SPECS)
    assert p.shape == "matrix"
    assert p.value == sp.ImmutableMatrix([[2 * wn], [2 * wn**2]])


@pytest.mark.parametrize("text", ["[[1,0],[0,1]]", "[1 0; 0 1]", "[1, 0; 0, 1]", "[[1 0];[0 1]]"])
def test_identity_matrix(text: str) -> None:
    p = parse(text, SPECS)
    assert p.shape == "matrix" and p.value == sp.eye(2)


def test_matrix_space_rules() -> None:
    assert parse("[1 -2]", SPECS).value == sp.ImmutableMatrix([[1, -2]])
    assert parse("[1 - 2]", SPECS).value == sp.ImmutableMatrix([[-1]])
    assert parse("[2s 1]", SPECS).value == sp.ImmutableMatrix([[2 * s, 1]])
    assert parse("[s + 1, 2 s]", SPECS).value == sp.ImmutableMatrix([[s + 1, 2 * s]])
    assert parse("[1, 2]", SPECS).value.shape == (1, 2)


def test_lists_and_equations() -> None:
    p = parse("-1, -2", SPECS)
    assert p.shape == "list" and p.value == (-1, -2)
    assert parse("{-1, -2}", SPECS).value == (-1, -2)
    assert set(parse("-1±2j", SPECS).value) == {-1 + 2 * sp.I, -1 - 2 * sp.I}
    e = parse("s^2 + 2 zeta wn s + wn^2 = 0", SPECS)
    assert e.shape == "equation"
    assert e.value == (s**2 + 2 * z * wn * s + wn**2, 0)


def test_declared_e_and_j_are_symbols() -> None:
    specs = (SymbolSpec("e", domain="real"), SymbolSpec("j", domain="real"))
    p = parse("e + j", specs)
    assert {x.name for x in p.value.free_symbols} == {"e", "j"}
    assert parse("2e-3", specs).value == sp.Float(0.002)


def test_explicit_alias() -> None:
    specs = (SymbolSpec("omega_c", aliases=("wc", "ωc", "omega_cutoff")), variable("s"))
    assert parse("omega_cutoff s", specs).value == make_table(specs).symbols["omega_c"] * s


def test_tex_preview() -> None:
    p = parse("omega_n^2/(s^2+2*zeta*omega_n*s+omega_n^2)", SPECS)
    assert p.tex == r"\frac{\omega_{n}^{2}}{s^{2} + 2 \zeta \omega_{n} s + \omega_{n}^{2}}"
    assert to_tex(p) == p.tex
    assert to_tex(p.node, TABLE) == p.tex
    assert parse("T_f s + 1", SPECS).tex == r"T_{f} s + 1"
    assert parse("[1 0; 0 1]", SPECS).tex == r"\begin{bmatrix} 1 & 0 \\ 0 & 1 \end{bmatrix}"
    assert parse("sqrt(k/T)", SPECS).tex == r"\sqrt{\frac{k}{T}}"


def test_canonical_string() -> None:
    assert parse("2wn", SPECS).canonical == "2*omega_n"
    assert parse("-1, -2", SPECS).canonical == "-1, -2"


REJECTED: list[tuple[str, int, str]] = [
    ("omga_n", 0, "did you mean omega_n"),
    ("2*omga_n", 2, "did you mean omega_n"),
    ("foo(s)", 0, "unknown function 'foo'"),
    ("x + 1", 0, "unknown name 'x'"),
    ("s +* 2", 3, "unexpected"),
    ("(s+1", 4, "expected ')'"),
    ("s+1)", 3, "unmatched"),
    ("s $ 2", 2, "unexpected character"),
    ("'s'", 0, "unexpected character"),
    ("s.real", 1, "unexpected character"),
    ("__import__", 0, "not allowed"),
    ("sin t", 0, "needs parentheses"),
    ("2 3", 2, "missing operator"),
    ("[1 2; 3]", 4, "different lengths"),
    ("2*[1, 2]", 2, "whole answer"),
    ("s[0]", 1, "unexpected '['"),
    ("9^9^9^9", 3, "exponent too large"),
    ("s^100000", 1, "exponent too large"),
    ("1/0", 1, "undefined"),
    ("", 0, "empty"),
    ("1 = 2 = 3", 6, "only one '='"),
    ("1" + "0" * 300, 0, "number too large"),
    ("s ± 1 + 2 ± 3", -2, "'±'"),
]


@pytest.mark.parametrize(("text", "pos", "needle"), REJECTED,
                         ids=[r[0][:30] or "empty" for r in REJECTED])
def test_rejected_with_position(text: str, pos: int, needle: str) -> None:
    with pytest.raises(ParseError) as ei:
        parse(text, SPECS)
    err = ei.value
    assert needle in err.message, err.message
    if pos >= 0:
        assert err.position == pos, (err.position, err.message)
    else:
        assert 0 <= err.position < len(text)
    assert err.message_ja and err.message_ja != err.message
    assert str(err).endswith(f"(at position {err.position})")


def test_did_you_mean_japanese() -> None:
    with pytest.raises(ParseError) as ei:
        parse("omga_n", SPECS)
    assert ei.value.message == "unknown name 'omga_n' — did you mean omega_n?"
    assert ei.value.message_ja == "不明な名前 'omga_n'（omega_n のことですか？）"


def test_unknown_name_lists_allowed() -> None:
    with pytest.raises(ParseError) as ei:
        parse("qq", SPECS)
    assert "omega_n" in ei.value.message and "zeta" in ei.value.message


def test_position_maps_to_original_text() -> None:
    # superscripts expand during normalization; the position still points into the input
    with pytest.raises(ParseError) as ei:
        parse("ω_n²+x", SPECS)
    assert ei.value.position == 5


def test_limits_configurable() -> None:
    with pytest.raises(ParseError, match="too long"):
        parse("s+1", SPECS, Limits(max_length=2))
    with pytest.raises(ParseError, match="nested too deeply"):
        parse("((((s))))", SPECS, Limits(max_depth=3))
    with pytest.raises(ParseError, match="matrix too large"):
        parse("[1,2,3]", SPECS, Limits(max_matrix=2))
    with pytest.raises(ParseError, match="tokens"):
        parse("s+s+s", SPECS, Limits(max_tokens=4))


def test_bad_spec_name_rejected() -> None:
    with pytest.raises(ValueError):
        make_table((SymbolSpec("ω"),))
