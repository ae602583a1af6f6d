"""Declared symbols of the answer parser: the special variables' domains and sampling ranges,
which spellings (auto aliases) a declaration accepts, and how an undeclared name is split
into declared names."""

from __future__ import annotations

import pytest
import sympy as sp

from exercises import ParseError, SymbolSpec, make_table, parse, variable

# ---------------------------------------------------------------------- special variables


def test_time_is_nonnegative_and_sampled_from_0_1_to_5() -> None:
    # FunctionOfTAnswer documents t sampled in 0.1…5; t = 0 is a legal time, so t is
    # non-negative (not positive)
    assert variable("t") == SymbolSpec("t", domain="nonnegative", sample=(0.1, 5.0))
    t = parse("t", [variable("t")]).value
    assert t.is_nonnegative is True and t.is_positive is None


def test_other_variables_are_positive_with_the_default_range() -> None:
    assert variable("omega") == SymbolSpec("omega", domain="positive")
    # s is sampled in the right half-plane (where the transform converges); a symbol
    # declared without a domain assumes nothing (issue 18, item 6)
    assert variable("s") == SymbolSpec("s", domain="complex", sample=(0.3, 1.2))
    assert SymbolSpec("x").domain == "complex" and parse("x", [SymbolSpec("x")]).value.is_real \
        is None


def test_integer_domain_lets_sympy_use_integrality() -> None:
    n = SymbolSpec("n", domain="integer")
    assert parse("sin(pi n)", [n]).value == 0
    assert parse("cos(2 pi n)", [n]).value == 1
    assert parse("n", [n]).value.is_integer is True


# ---------------------------------------------------------------------- auto aliases


@pytest.mark.parametrize(("name", "typed"), [("zeta", "w"), ("K", "w"), ("T_f", "w_f")])
def test_w_is_a_spelling_of_omega_only(name: str, typed: str) -> None:
    with pytest.raises(ParseError, match=f"unknown name '{typed}'"):
        parse(typed, [SymbolSpec(name)])
    assert parse("wn", [SymbolSpec("omega_n")]).canonical == "omega_n"


def test_explicit_alias_wins_over_an_auto_alias() -> None:
    # "wn" would be omega_n's auto spelling, but the instructor gave it to W
    syms = [SymbolSpec("omega_n"), SymbolSpec("W", aliases=("wn",))]
    assert parse("wn", syms).canonical == "W"
    assert parse("w_n", syms).canonical == "omega_n"


def test_auto_alias_of_two_symbols_is_dropped() -> None:
    # "Kpi" is the no-underscore spelling of both K_pi and Kp_i: neither gets it
    syms = [SymbolSpec("K_pi"), SymbolSpec("Kp_i")]
    with pytest.raises(ParseError) as ei:
        parse("Kpi", syms)
    assert ei.value.message.startswith("unknown name 'Kpi'")
    assert parse("K_pi", syms).canonical == "K_pi"


def test_alias_declared_for_two_symbols_is_refused() -> None:
    with pytest.raises(ValueError, match="alias 'k' declared for both K and k"):
        make_table([SymbolSpec("K", aliases=("k",)), SymbolSpec("k")])
    # an alias repeating the symbol's own name is harmless
    assert parse("ω", [SymbolSpec("omega", aliases=("omega", "ω"))]).canonical == "omega"


def test_tf_is_t_times_f_when_both_are_declared() -> None:
    syms = [SymbolSpec("T"), SymbolSpec("f"), SymbolSpec("T_f")]
    T, f = make_table(syms).symbols["T"], make_table(syms).symbols["f"]
    assert parse("Tf", syms).value == T * f
    assert parse("T_f", syms).canonical == "T_f"


def test_tf_is_t_f_when_only_f_is_declared() -> None:
    assert parse("Tf", [SymbolSpec("T_f"), SymbolSpec("f")]).canonical == "T_f"


def test_no_underscore_spelling_with_a_longer_subscript() -> None:
    # "taud": tau and d are declared, so it reads tau·d, not tau_d
    syms = [SymbolSpec("tau"), SymbolSpec("d"), SymbolSpec("tau_d")]
    tab = make_table(syms)
    assert parse("taud", syms).value == tab.symbols["tau"] * tab.symbols["d"]
    # with only the subscript declared the spelling is tau_d's
    assert parse("taud", [SymbolSpec("d"), SymbolSpec("tau_d")]).canonical == "tau_d"


def test_auto_aliases_after_a_skipped_one_still_work() -> None:
    # T_f's "Tf" is skipped (T and f are declared); omega_n, declared after it, keeps "wn"
    syms = [SymbolSpec("T"), SymbolSpec("f"), SymbolSpec("T_f"), SymbolSpec("omega_n")]
    assert parse("wn", syms).canonical == "omega_n"
    assert parse("omegan", syms).canonical == "omega_n"


# ---------------------------------------------------------------------- splitting names


def test_split_uses_an_alias_longer_than_any_function_name() -> None:
    # "omega_n" has 7 characters, more than "arctan"
    syms = [SymbolSpec("omega_n"), SymbolSpec("T")]
    tab = make_table(syms)
    assert parse("omega_nT", syms).value == tab.symbols["omega_n"] * tab.symbols["T"]


@pytest.mark.parametrize(("text", "func"), [("ksin(t)", sp.sin), ("karctan(t)", sp.atan)])
def test_split_ends_in_a_function_longer_than_every_symbol(text: str, func: type) -> None:
    syms = [SymbolSpec("k"), variable("t")]
    tab = make_table(syms)
    k, t = tab.symbols["k"], tab.symbols["t"]
    assert parse(text, syms).value == k * func(t)


def test_split_takes_the_longest_declared_name_first() -> None:
    # "Kps": the explicit alias Kp (K_p) comes before K·p
    syms = [SymbolSpec("K_p", aliases=("Kp",)), SymbolSpec("K"), SymbolSpec("p"), variable("s")]
    tab = make_table(syms)
    assert parse("Kps", syms).value == tab.symbols["K_p"] * tab.symbols["s"]


def test_split_into_single_letters() -> None:
    syms = [SymbolSpec("T"), variable("s")]
    tab = make_table(syms)
    T, s = tab.symbols["T"], tab.symbols["s"]
    assert parse("Ts", syms).value == T * s
    assert parse("sTs", syms).value == T * s**2


def test_name_of_200_letters_is_split_201_is_not() -> None:
    k = SymbolSpec("k")
    assert parse("k" * 200, [k]).value == make_table([k]).symbols["k"] ** 200
    with pytest.raises(ParseError, match="unknown name"):
        parse("k" * 201, [k])


def test_split_method_respects_max_parts_and_the_200_character_bound() -> None:
    # SymbolTable.split is public; parse() itself never limits the parts (max_tokens does)
    tab = make_table([SymbolSpec("k")])
    assert tab.split("kkk", 2) is None
    assert [piece for _, piece, _, _ in tab.split("kkk", 3) or []] == ["k", "k", "k"]
    assert len(tab.split("k" * 200, 500) or []) == 200
    assert tab.split("k" * 201, 500) is None
