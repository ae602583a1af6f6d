"""Exercise bank, chapters 1–8: every 演習問題 exists; computed keys agree with appendix A (or
the text's printed equation where A says 省略); keys are accepted in equivalent student forms
and plausible slips are rejected; per-student variants; free text / self-check verdicts."""

from __future__ import annotations

import cmath
import re
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
import sympy as sp
from scipy.linalg import solve_continuous_are

from exercises import FreeTextAnswer, SelfCheckAnswer, grade
from exercises.bank import Exercise, ch02, ch06, ch07, ch08, get_exercise, list_exercises
from sims import run

# ids found in the lecture text (1.4, 2.4, 3.4, 4.3, 5.5, 6.4, 7.4, 8.4 演習問題)
LECTURE_IDS = (
    "ex1.1", "ex1.2", "ex1.3", "ex1.4",
    "ex2.1", "ex2.2", "ex2.3",
    "ex3.1", "ex3.2", "ex3.3",
    "ex4.1", "ex4.2", "ex4.3", "ex4.4",
    "ex5.1", "ex5.2", "ex5.3", "ex5.4",
    "ex6.1", "ex6.2", "ex6.3",
    "ex7.1", "ex7.2", "ex7.3", "ex7.4", "ex7.5",
    "ex8.1", "ex8.2", "ex8.3",
)  # fmt: skip

# symbols of the printed results (names as the bank declares them)
s, t = sp.symbols("s t")
R, C, R1, R2, C1, C2 = sp.symbols("R C R_1 R_2 C_1 C_2", positive=True)
T11, T22, T12, al = sp.symbols("T_11 T_22 T_12 alpha", positive=True)
T, L, k, Tc, Fv, F0, F1 = sp.symbols("T L k T_c F_v F_0 F_1", positive=True)
G = sp.Symbol("G")
p1 = sp.Symbol("p_1", negative=True)
wn, rho = sp.symbols("omega_n rho", positive=True)
M = sp.Matrix


@dataclass(frozen=True)
class Case:
    """One auto-graded part: the printed result, equivalent answers, slips."""

    exercise: str
    part: str
    printed: Any  # the appendix's (or the text's) result, written here in sympy / numbers
    good: tuple[str, ...]
    wrong: tuple[str, ...]
    rtol: float = 1e-9  # for printed numbers rounded to 3–4 digits


CASES: tuple[Case, ...] = (
    # ---- ch. 1 (A.1; 1–3 refer to the text (1.1), (1.3), (1.6)) ----
    Case("ex1.1", "a", 1 / (R * C * s + 1), ("1/(R C s + 1)", "(1/(RC))/(s+1/(RC))"),
         ("1/(RCs-1)", "RCs/(RCs+1)", "RC/(RCs+1)")),
    Case("ex1.1", "b", R * C, ("RC", "C*R"), ("1/(RC)", "R/C")),
    Case("ex1.2", "1",
         1 / (R1 * C1 * R2 * C2 * s**2 + (R1 * C1 + R2 * C2 + R1 * C2) * s + 1),
         ("1/(R_1C_1R_2C_2 s^2 + (R_1C_1+R_2C_2+R_1C_2)s + 1)",
          "1/((R1C1s+1)(R2C2s+1)+R1C2s)"),
         ("1/(R1C1R2C2 s^2+(R1C1+R2C2+R2C1)s+1)", "1/((R1C1s+1)(R2C2s+1))")),
    Case("ex1.3", "1", T11 * al**2 - (T11 + T22 + T12) * al + T22,
         ("T11 α^2 - (T11+T22+T12)α + T22 = 0", "T_11 alpha^2 + T_22 = (T_11+T_22+T_12) alpha",
          "-2T11α²+2(T11+T22+T12)α-2T22=0"),
         ("T22 α^2 - (T11+T22+T12)α + T11 = 0", "T11 α^2 + (T11+T22+T12)α + T22 = 0")),
    Case("ex1.4", "1", [5.236, 0.764], ("5.236, 0.764", "0.7639, 5.2361"),
         ("2.618, 0.382", "5.236", "4, 1"), rtol=1e-3),
    # ---- ch. 2 (A.2) ----
    Case("ex2.1", "a", M([[-1 / T, 4 / L], [0, -2 / L]]),
         ("[[-1/T, 4/L],[0,-2/L]]", "[-1/T 4/L; 0 -2/L]"),
         ("[[-1/T, 4/T],[0,-2/L]]", "[[-1/T,0],[4/L,-2/L]]")),
    Case("ex2.1", "b", M([[-1], [1]]), ("[-1; 1]", "[[-1],[1]]"), ("[1; -1]", "[-1, 1]")),
    Case("ex2.1", "c", M([[k / T, 0]]), ("[k/T, 0]", "[k/T 0]"), ("[k, 0]", "[0, k/T]")),
    Case("ex2.2", "a", M([[1, -4 * T / (2 * T - L)], [0, 1]]),
         ("[[1, -4T/(2T-L)],[0,1]]", "[1 4T/(L-2T); 0 1]"),
         ("[[1, 4T/(2T-L)],[0,1]]", "[[1,0],[-4T/(2T-L),1]]")),
    Case("ex2.2", "b", M([[-1 / T, 0], [0, -2 / L]]), ("[[-1/T,0],[0,-2/L]]", "[-1/T 0; 0 -2/L]"),
         ("[[-1/T,4/L],[0,-2/L]]", "[[-2/L,0],[0,-1/T]]")),
    Case("ex2.2", "c", M([[(2 * T + L) / (2 * T - L)], [1]]),
         ("[(2T+L)/(2T-L); 1]", "[(L+2T)/(2T-L); 1]"), ("[(2T-L)/(2T+L); 1]", "[-1; 1]")),
    Case("ex2.2", "d", M([[k / T, -4 * k / (2 * T - L)]]),
         ("[k/T, -4k/(2T-L)]", "[k/T, 4k/(L-2T)]"), ("[k/T, 4k/(2T-L)]", "[k/T, -4k/(2T+L)]")),
    Case("ex2.3", "1", (2 * T - L) / (2 * T + L) * (p1 + 1 / T),
         ("(2T-L)/(2T+L)*(p_1+1/T)", "(2T-L)(T p1+1)/(T(2T+L))"),
         ("(2T+L)/(2T-L)*(p_1+1/T)", "(2T-L)/(2T+L)*(p_1-1/T)")),
    # ---- ch. 3 (A.3 省略/Scilab; text (3.5), (3.9), (3.11), (3.18)) ----
    Case("ex3.1", "1", (T * s + 1) / (k * (Tc * s + 1)),
         ("(Ts+1)/(k(T_c s+1))", "(T s+1)/(k Tc s + k)"),
         ("k(T_c s+1)/(Ts+1)", "(Ts+1)/(T_c s+1)")),
    Case("ex3.2", "a", (T * s + 1) / (k * (Tc + L) * s),
         ("(Ts+1)/(k(T_c+L)s)", "T/(k(T_c+L))*(1+1/(Ts))"),
         ("(Ts+1)/(k(T_c-L)s)", "(Ts+1)/(k(T_c+L))")),
    Case("ex3.2", "b", T / (k * (Tc + L)), ("T/(k(T_c+L))", "T/(k T_c + k L)"),
         ("T/(k T_c)", "k T/(T_c+L)")),
    Case("ex3.2", "c", T, ("T", "(T_c+L)T/(T_c+L)"), ("4(T_c+L)", "1/T")),
    Case("ex3.3", "a", 0.242, ("0.242", "0.2420 rad/s"), ("0.969", "2.42"), rtol=5e-3),
    Case("ex3.3", "b", 61.9, ("61.9", "62.0"), ("-61.9", "1.08"), rtol=5e-3),
    Case("ex3.3", "c", 0.969, ("0.969", "0.9690"), ("0.242", "9.69"), rtol=5e-3),
    Case("ex3.3", "d", 4.0, ("4", "4.00"), ("12.04", "0.25"), rtol=5e-3),
    # ---- ch. 4 (A.4; text (4.11), (4.13)/(4.15)) ----
    Case("ex4.1", "a", Fv * G / (1 + s * Fv * G), ("F_v G/(1+s F_v G)", "1/(1/(F_v G)+s)"),
         ("F_v G/(1-s F_v G)", "F_v G/(1+F_v G)")),
    # (4.13) printed as F_v k/(1 + F_v k s); (4.15) shows the intended (F_v k/(1 + F_v k))/s
    Case("ex4.1", "b", Fv * k / (1 + Fv * k) / s, ("F_v k/((1+F_v k)s)", "(Fv k/(1+Fv k))/s"),
         ("F_v k/(1+F_v k s)", "F_v k/s")),
    Case("ex4.2", "a", Fv * k / (1 + Fv * k), ("F_v k/(1+F_v k)", "1 - 1/(1+F_v k)"),
         ("1/(1+F_v k)", "F_v k")),
    Case("ex4.2", "b", 0.744, ("0.744", "0.7439"), ("2.905", "0.256"), rtol=1e-3),
    Case("ex4.3", "1", 0.00171, ("0.00171", "1.712e-3 mm"), ("0.0171", "0.0856", "1.71e-6"),
         rtol=2e-3),
    Case("ex4.4", "b", k * T / (T * s + 1), ("kT/(Ts+1)", "k/(s+1/T)"), ("k/s", "k/(Ts+1)")),
    # ---- ch. 5 (A.5 省略; text (5.3), (5.9), (5.12), (5.14), (5.16)) ----
    Case("ex5.1", "a", F1 / (s + F1), ("F_1/(s+F_1)", "1/(s/F1+1)"),
         ("F_1/(s-F_1)", "1/(s+F_1)")),
    Case("ex5.1", "b", 1 / (T * s + 1), ("1/(Ts+1)", "(1/T)/(s+1/T)"), ("T/(Ts+1)", "1/(s+T)")),
    Case("ex5.2", "a", (F1 * s + F0) / (s**2 + F1 * s + F0),
         ("(F_1 s+F_0)/(s^2+F_1 s+F_0)", "1-s^2/(s^2+F1 s+F0)"),
         ("F_0/(s^2+F_1 s+F_0)", "(F_0 s+F_1)/(s^2+F_1 s+F_0)")),
    Case("ex5.2", "b", (2 * T * s + 1) / (T * s + 1) ** 2,
         ("(2Ts+1)/(Ts+1)^2", "(2Ts+1)/(T^2s^2+2Ts+1)"), ("1/(Ts+1)^2", "(2Ts-1)/(Ts+1)^2")),
    Case("ex5.3", "a", F0 / (s**2 + F1 * s + F0), ("F_0/(s^2+F_1 s+F_0)", "F0/(s(s+F1)+F0)"),
         ("F_1/(s^2+F_1 s+F_0)", "F_0/(s^2+F_0 s+F_1)")),
    Case("ex5.3", "b", 1 / (T * s + 1) ** 2, ("1/(Ts+1)^2", "(1/T^2)/(s+1/T)^2"),
         ("1/(Ts+1)", "1/(T^2 s^2+1)")),
    # ---- ch. 6 (A.6) ----
    Case("ex6.1", "a", M([[0, 4 / L], [0, -2 / L]]), ("[[0,4/L],[0,-2/L]]", "[0 4/L; 0 -2/L]"),
         ("[[0,4/L],[0,2/L]]", "[[0,0],[4/L,-2/L]]")),
    Case("ex6.1", "b", M([[-1], [1]]), ("[-1;1]", "[[-1],[1]]"), ("[1;1]", "[-1, 1]")),
    Case("ex6.1", "c", M([[k, 0]]), ("[k, 0]", "[k 0]"), ("[0, k]", "[1, 0]")),
    Case("ex6.2", "a", M([[1, -2], [0, 1]]), ("[[1,-2],[0,1]]", "[1 -2; 0 1]"),
         ("[[1,2],[0,1]]", "[[1,0],[-2,1]]")),
    Case("ex6.2", "b", M([[0, 0], [0, -2 / L]]), ("[[0,0],[0,-2/L]]", "[0 0; 0 -2/L]"),
         ("[[0,4/L],[0,-2/L]]", "[[-2/L,0],[0,0]]")),
    Case("ex6.2", "c", M([[1], [1]]), ("[1;1]", "[[1],[1]]"), ("[-1;1]", "[1, 1]")),
    Case("ex6.2", "d", M([[k, -2 * k]]), ("[k, -2k]", "[k -2k]"), ("[k, 2k]", "[k, -2]")),
    Case("ex6.3", "1", p1, ("p_1", "p1"), ("-p_1", "1/p_1")),
    # ---- ch. 7 (A.7; 1, 5 省略 → text (7.8)) ----
    Case("ex7.1", "1", 1 / (T * s + 1) ** 2, ("1/(Ts+1)^2", "1/(T^2s^2+2Ts+1)"),
         ("1/(Ts+1)", "2/(Ts+1)^2")),
    Case("ex7.2", "a", M([[0, 1, 0, 0], [wn**2, 0, -wn**2, 0], [0, 0, -2 / T, 1],
                          [0, 0, -1 / T**2, 0]]),
         ("[[0,1,0,0],[wn^2,0,-wn^2,0],[0,0,-2/T,1],[0,0,-1/T^2,0]]",
          "[0 1 0 0; ω_n² 0 -ω_n² 0; 0 0 -2/T 1; 0 0 -1/T² 0]"),
         ("[[0,1,0,0],[-wn^2,0,wn^2,0],[0,0,-2/T,1],[0,0,-1/T^2,0]]",
          "[[0,wn^2,0,0],[1,0,0,0],[0,-wn^2,-2/T,-1/T^2],[0,0,1,0]]")),
    Case("ex7.2", "b", M([[0], [0], [0], [1 / T**2]]), ("[0;0;0;1/T^2]", "[[0],[0],[0],[T^(-2)]]"),
         ("[0;0;0;1/T]", "[0;0;1/T^2;0]")),
    Case("ex7.2", "c", M([[1, 0, 0, 0]]), ("[1,0,0,0]", "[1 0 0 0]"), ("[0,0,1,0]", "[1;0;0;0]")),
    Case("ex7.3", "a", -M([[1 + sp.sqrt(1 + rho), sp.sqrt(2 + 2 * sp.sqrt(1 + rho)) / wn]]),
         ("[-1-sqrt(1+rho), -sqrt(2+2sqrt(1+rho))/wn]",
          "[-(1+√(1+ρ)), -√2·√(1+√(1+ρ))/ω_n]"),
         ("[1+sqrt(1+rho), sqrt(2+2sqrt(1+rho))/wn]",
          "[-1-sqrt(1+rho), -sqrt(2+2sqrt(1+rho))*wn]")),
    Case("ex7.3", "b", -M([[2, 2 / wn]]), ("[-2, -2/wn]", "[-2 -2/ω_n]"),
         ("[2, 2/wn]", "[-2, -2wn]")),
    Case("ex7.4", "1", M([[2 * wn], [2 * wn**2]]), ("[2wn; 2wn^2]", "[2ω_n, 2ω_n²]"),
         ("[2wn^2; 2wn]", "[2wn; wn^2]")),
    Case("ex7.5", "1", 1 / (T * s + 1) ** 2, ("1/(Ts+1)^2", "(1/T^2)/(s^2+2s/T+1/T^2)"),
         ("1/(Ts+1)", "1/((Ts+1)(2Ts+1))")),
    # ---- ch. 8 (A.8) ----
    Case("ex8.1", "1", wn**2 / T**2, ("wn^2/T^2", "(ω_n/T)²"), ("-wn^2/T^2", "T^2/wn^2")),
    Case("ex8.3", "a", sp.Rational(6, 10) * (1 - sp.exp(-5 * t)),
         ("0.6(1-e^(-5t))", "0.6-0.6exp(-t/0.2)"), ("0.3(1-e^(-5t))", "0.6(1-e^(-0.2t))")),
    Case("ex8.3", "b", 3 * sp.exp(-5 * t), ("3e^(-5t)", "3exp(-t/0.2)"),
         ("-3e^(-5t)", "0.6e^(-5t)")),
)

NUMERIC = ("ex1.4", "ex3.3", "ex4.2", "ex4.3", "ex8.3")  # exercises with per-student numbers

# sample values by symbol name for comparing key and printed result
POINT = {"s": 0.3 + 1.1j, "t": 0.7, "p_1": -0.7, "G": 0.4 - 0.9j, "omega_n": 1.7, "rho": 0.6,
         "T": 1.3, "L": 0.9, "k": 0.8, "T_c": 1.1, "F_v": 2.3, "F_0": 1.9, "F_1": 0.6,
         "R": 1.2, "C": 0.7, "R_1": 1.4, "R_2": 0.8, "C_1": 1.6, "C_2": 0.5,
         "T_11": 1.5, "T_22": 0.6, "T_12": 0.9, "alpha": 1.8}


def _value(e: Any) -> complex:
    if not isinstance(e, sp.Basic):
        return complex(e)
    return complex(e.subs({sym: POINT[sym.name] for sym in e.free_symbols}).evalf())


def _agrees(key: Any, printed: Any, rtol: float) -> bool:
    if isinstance(printed, list):
        got, want = sorted(float(x) for x in key), sorted(printed)
        return len(got) == len(want) and all(
            abs(g - w) <= rtol * abs(w) for g, w in zip(got, want, strict=True))
    if isinstance(key, sp.Equality):  # (1.6) printed as "... = 0"
        key = key.lhs - key.rhs
    if isinstance(printed, (int, float)):
        return abs(float(key) - printed) <= rtol * abs(printed)
    if isinstance(printed, sp.MatrixBase):
        key = sp.Matrix(key)
        return key.shape == printed.shape and all(
            _agrees(a, b, rtol) for a, b in zip(key, printed, strict=True))
    a, b = _value(key), _value(printed)
    return cmath.isclose(a, b, rel_tol=max(rtol, 1e-9), abs_tol=1e-12)


def _ex(ex_id: str) -> Exercise:
    return get_exercise(ex_id)


def _autograded(ex: Exercise) -> list[str]:
    return [p.id for p in ex.parts if not isinstance(p.kind, (FreeTextAnswer, SelfCheckAnswer))]


# --------------------------------------------------------------------------------------------


def test_every_exercise_of_ch1_to_8_exists() -> None:
    ids = tuple(e.id for e in list_exercises() if e.chapter is not None and e.chapter <= 8)
    assert ids == LECTURE_IDS
    for ex_id in LECTURE_IDS:
        ex = _ex(ex_id)
        assert ex.title.ja and ex.title.en and ex.statement.ja and ex.statement.en
        assert ex.parts and len({p.id for p in ex.parts}) == len(ex.parts)
        assert ex.source.startswith(f"ch. {ex.chapter}.")
        assert (ex.variants is not None) == (ex_id in NUMERIC)
        for p in ex.parts:
            assert p.prompt.ja and p.prompt.en and p.appendix


def test_every_autograded_part_has_a_case() -> None:
    want = {(e, p) for e in LECTURE_IDS for p in _autograded(_ex(e))}
    have = {(c.exercise, c.part) for c in CASES}
    assert want == have


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.exercise}{c.part}")
def test_key_agrees_with_appendix(case: Case) -> None:
    ex = _ex(case.exercise)
    key = ex.part(case.part).key(ex.lecture_variant)
    assert _agrees(key, case.printed, case.rtol), (key, case.printed)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.exercise}{c.part}")
def test_equivalent_forms_accepted_and_slips_rejected(case: Case) -> None:
    ex = _ex(case.exercise)
    assert len(case.good) >= 2 and len(case.wrong) >= 2
    for ans in case.good:
        r = ex.grade(case.part, ans, ex.lecture_variant)
        assert r.verdict == "correct", (ans, r.verdict, r.feedback_en)
        assert "symbolic" not in r.details, ans  # decided numerically (fast path)
    for ans in case.wrong:
        r = ex.grade(case.part, ans, ex.lecture_variant)
        assert r.verdict in ("incorrect", "partial") and r.correct is False, (ans, r.verdict)


def _as_answer(key: Any) -> str:
    if isinstance(key, (list, tuple)):
        return ", ".join(f"{float(x):.6g}" for x in key)
    if isinstance(key, sp.Basic):
        return str(key)
    return f"{float(key):.6g}"


@pytest.mark.parametrize("ex_id", NUMERIC)
def test_variants_per_student(ex_id: str) -> None:
    ex = _ex(ex_id)
    va, vb = ex.variant_for("alice"), ex.variant_for("bob")
    assert va == ex.variant_for("alice") and vb == ex.variant_for("bob")
    assert va != vb
    assert ex.variant_for(None) == ex.lecture_variant
    assert set(va) == set(ex.lecture_variant)
    shown = ex.render(va)
    texts = [shown["statement"]["ja"], shown["statement"]["en"]]
    texts += [q["prompt"][lang] for q in shown["parts"] for lang in ("ja", "en")]
    for text in texts:
        assert not any("{" + name + "}" in text for name in va), text
        assert not re.search(r"\\frac[^{]", text), text  # a placeholder ate a TeX argument
    assert any(f"{va[name]:g}" in shown["statement"]["ja"] for name in va)
    numeric_parts = [p for p in ex.parts if p.key(va) != p.key(vb)]
    assert numeric_parts
    for p in numeric_parts:  # (symbolic parts of the same exercise do not vary)
        ka, kb = p.key(va), p.key(vb)
        assert ex.grade(p.id, _as_answer(ka), va).verdict == "correct", p.id
        assert ex.grade(p.id, _as_answer(kb), vb).verdict == "correct", p.id
        if ex_id == "ex3.3" and p.id in ("b", "d"):
            # φ_M and G_M depend on T_c/L only; they differ unless the draws are close
            if abs(float(ka) - float(kb)) < 0.02 * abs(float(kb)):
                continue
        assert ex.grade(p.id, _as_answer(kb), va).correct is False, p.id
        assert ex.grade(p.id, _as_answer(ka), vb).correct is False, p.id


def test_free_text_is_pending_and_self_check_shows_the_model_answer() -> None:
    ex = _ex("ex5.4")
    assert [p.id for p in ex.parts] == ["1", "2", "3", "4", "5"]
    for p in ex.parts:
        assert isinstance(p.kind, FreeTextAnswer) and p.model_answer is not None
        r = ex.grade(p.id, "偏差に比例した入力を与える制御", {})
        assert r.verdict == "pending" and r.correct is None and r.score == 0
    for ex_id, pid in (("ex4.4", "a"), ("ex8.2", "1")):
        ex = _ex(ex_id)
        p = ex.part(pid)
        assert isinstance(p.kind, SelfCheckAnswer) and p.model_answer is not None
        r = ex.grade(pid, "描いた", {})
        assert r.verdict == "self_check" and r.show_model_answer and r.model_answer
    assert r"\dot x_{i} = r_{f} - x_{1}" in grade("x", SelfCheckAnswer(),
                                                   _ex("ex8.2").part("1").key({})).model_answer


# ---- consistency of the computed models beyond the appendix --------------------------------


def _tf(A: sp.Matrix, B: sp.Matrix, C: sp.Matrix) -> sp.Expr:
    return sp.cancel((C * (s * sp.eye(A.shape[0]) - A).inv() * B)[0, 0])


def test_state_equations_realize_the_transfer_functions() -> None:
    pade = (1 - L * s / 2) / (1 + L * s / 2)
    d2, d6 = ch02.design(), ch06.design()
    assert sp.cancel(_tf(d2.A, d2.B, d2.C) - k / (T * s + 1) * pade) == 0  # (2.1)
    assert sp.cancel(_tf(d6.A, d6.B, d6.C) - k / s * pade) == 0  # (6.1)
    for d in (d2, d6):  # the transform keeps G(s) and diagonalizes A
        assert sp.cancel(_tf(d.At, d.Bt, d.Ct) - _tf(d.A, d.B, d.C)) == 0
        assert sp.simplify(d.At[0, 1]) == 0 and sp.simplify(d.At[1, 0]) == 0
    assert d2.S_mat.equals(M([[1, 4 * T / (2 * T - L)], [0, 1]]))  # (2.7)
    assert d6.S_mat == M([[1, 2], [0, 1]])  # (6.9)
    A, B, C = ch07.pendulum_state_space()
    assert sp.cancel(_tf(A, B, C) + wn**2 / ((T * s + 1) ** 2 * (s**2 - wn**2))) == 0  # (7.9)


def test_lq_gain_and_observer_gain_numerically() -> None:
    for w, r in ((6.22, 0.5), (1.3, 4.0)):
        Au = np.array([[0, 1], [w**2, 0]])
        Bu = np.array([[0], [-(w**2)]])
        Cu = np.array([[1.0, 0]])
        P = solve_continuous_are(Au, Bu, r * Cu.T @ Cu, np.eye(1))
        F = np.array(ch07.lqr_gain().subs({wn: w, rho: r}).evalf(), dtype=float)
        assert np.allclose(F, Bu.T @ P, rtol=1e-9)
        assert np.all(np.linalg.eigvals(Au - Bu @ F).real < 0)
        K = np.array(ch07.observer_gain().subs(wn, w).evalf(), dtype=float)
        assert np.allclose(np.linalg.eigvals(Au - K @ Cu), [-w, -w], atol=1e-6)


def test_determinant_relates_to_dc_gain() -> None:
    A, B, C = ch07.pendulum_state_space()
    g0 = (-C * A.inv() * B)[0, 0]  # G(0) = 1: no zero at the origin
    assert sp.simplify(g0) == 1
    assert sp.simplify(ch08.servo_determinant() + A.det() * g0) == 0


def test_ex3_3_key_is_the_fig3_4_design() -> None:
    """One implementation of (3.18): the exercise's lecture key is the scenario's value."""
    ex = _ex("ex3.3")
    v = ex.lecture_variant
    d = run("fig3.4", max_points=10).design
    # the exercise's givens are the scenario's model and gains
    assert (v["k"], v["T"], v["L"]) == (d["k"], d["T"], d["L"])
    assert (v["K_P"], v["T_I"]) == (d["K_P"], d["T_I"])
    keys = {p.id: float(p.key(v)) for p in ex.parts}
    assert keys["a"] == d["omega_P"]
    assert keys["b"] == d["phi_M_deg"]
    assert keys["c"] == d["omega_Q"]
    assert keys["d"] == d["G_M"]
    # (3.18) prints φ_M = 61.9°: the unrounded gains give it, the rounded 0.807/3.28 do not
    assert round(keys["b"], 1) == 61.9
    rounded = {**v, "K_P": 0.807, "T_I": 3.28}
    assert round(float(ex.part("b").key(rounded)), 1) != 61.9
