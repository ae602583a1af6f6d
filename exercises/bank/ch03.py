"""Chapter 3 exercises (inverse-based design, IMC/SIMC PI, 3.4 演習問題; answers A.3).

:math:`K(s)` (3.5) is solved from (3.1)–(3.4); :math:`C(s)` (3.9) from (3.6) with the Taylor
approximation (3.8); the open-loop margins (3.18) are those of the exercise's
:math:`L(s) = C(s)G(s)` (first-order Padé delay), computed by the same design function as
the fig. 3.4 scenario (:func:`sims.design.simc.pi_fopdt_margins`).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import sympy as sp

from sims.design.simc import half_rule, pi_fopdt_margins, simc_pi
from sims.params import Text

from ..kinds import ExpressionAnswer, NumberAnswer, RationalFunctionAnswer, specs
from .base import Exercise, Part, Variant
from .equations import cite

__all__ = ["EXERCISES", "inverse_controller", "margins", "pi_parameters", "simc_controller"]

s = sp.Symbol("s")
k, T, L, T_c = sp.symbols("k T L T_c", positive=True)


@functools.cache
def inverse_controller() -> sp.Expr:
    """:math:`K(s)` solving (3.1) :math:`T_d = GK` with (3.2)–(3.4) (gives (3.5))."""
    K = sp.Symbol("K")
    G1 = k / (T * s + 1)
    G2 = sp.exp(-L * s)
    f = 1 / (T_c * s + 1)
    sol = sp.solve(sp.Eq(f * G2, G1 * G2 * K), K)
    return sp.factor(sp.simplify(sol[0]))


@functools.cache
def simc_controller() -> sp.Expr:
    """:math:`C(s) = K/(1 - KG)` (3.6) with :math:`G_2 \\simeq 1 - Ls` (3.8) (gives (3.9))."""
    G = k / (T * s + 1) * (1 - L * s)
    Kc = inverse_controller()
    return sp.factor(sp.cancel(Kc / (1 - Kc * G)))


@functools.cache
def pi_parameters() -> tuple[sp.Expr, sp.Expr]:
    """:math:`K_P, T_I` of (3.11) by matching (3.9) with (3.10) :math:`K_P + K_P/(T_I s)`."""
    Cs = simc_controller()
    c1 = sp.limit(Cs, s, sp.oo)  # K_P: the proportional part
    c0 = sp.limit(s * Cs, s, 0)  # K_P / T_I: the residue of the integrator
    return sp.factor(c1), sp.simplify(c1 / c0)


def _round3(x: float) -> float:
    """Three significant figures (as the lecture prints (3.17))."""
    return float(f"{x:.3g}")


@functools.cache
def _margins(kk: float, TT: float, LL: float, KP: float, TI: float
             ) -> tuple[float, float, float, float]:
    """(3.18) of :math:`L(s) = C(s)G(s)` by the scenario's design function (cached)."""
    m = pi_fopdt_margins(KP, TI, kk, TT, LL)  # the same code as fig. 3.4's design
    return (m["w_gain_crossover"], m["phase_margin_deg"], m["w_phase_crossover"],
            m["gain_margin"])


def margins(v: Variant) -> tuple[float, float, float, float]:
    """:math:`\\omega_P`, :math:`\\phi_M` [deg], :math:`\\omega_Q`, :math:`G_M` of (3.18).

    Parameters
    ----------
    v : mapping
        ``k, T, L`` of :math:`G(s)` and ``K_P, T_I`` of :math:`C(s)`.

    Returns
    -------
    (omega_P, phi_M, omega_Q, G_M)
        Gain-crossover frequency, phase margin in degrees, phase-crossover frequency, gain
        margin as a ratio (not dB).
    """
    return _margins(float(v["k"]), float(v["T"]), float(v["L"]), float(v["K_P"]),
                    float(v["T_I"]))


_HALF_RULE = half_rule(2.21, 2.13, 1.0)  # (3.14)-(3.16): T = 3.275 s, L = 2.065 s
# (3.17) as the design computes it (T_c = L (3.13)): 0.8067 and 3.275 s, which (3.17)
# prints rounded as 0.807 and 3.28. (3.18) is reproduced by these gains (φ_M = 61.93°),
# not by the rounded ones (61.99°, which would print as 62.0°).
_LECTURE_PI = simc_pi(0.983, _HALF_RULE[0], _HALF_RULE[1], _HALF_RULE[1]).gains


def _ex33_variants(rng: np.random.Generator) -> dict[str, float]:
    """k, T, L of the FOPDT model; K_P, T_I by SIMC (3.12), 3 digits.

    :math:`T_c` is drawn in :math:`[0.5L, 1.5L]` around the recommendation (3.13) (with
    :math:`T_c = L` exactly, :math:`\\phi_M` and :math:`G_M` would be the same for everyone).
    """
    while True:
        kk = round(float(rng.uniform(0.8, 1.2)), 3)
        TT = round(float(rng.uniform(2.0, 5.0)), 3)
        LL = round(float(rng.uniform(0.8, 2.5)), 3)
        Tc = float(rng.uniform(0.5, 1.5)) * LL
        simc = simc_pi(kk, TT, LL, Tc)  # (3.12)
        KP, TI = _round3(simc.gains["K_P"]), _round3(simc.gains["T_I"])
        v = {"k": kk, "T": TT, "L": LL, "K_P": KP, "T_I": TI}
        if all(math.isfinite(x) and x > 0 for x in margins(v)):
            return v


EX3_1 = Exercise(
    chapter=3, number=1,
    title=Text("逆ベースコントローラ (3.5)", "Inverse-based controller (3.5)"),
    statement=Text(
        "(3.5) 式を導出せよ. ただし $T_d(s) = G(s)K(s)$ (3.1), $G(s) = G_1(s)G_2(s)$, "
        "$G_1(s) = \\frac{k}{Ts+1}$, $G_2(s) = e^{-Ls}$ (3.2), $T_d(s) = f(s)G_2(s)$ (3.3), "
        "$f(s) = \\frac{1}{T_c s + 1}$ (3.4) とする.",
        "Derive (3.5), given $T_d(s) = G(s)K(s)$ (3.1), $G(s) = G_1(s)G_2(s)$, "
        "$G_1(s) = \\frac{k}{Ts+1}$, $G_2(s) = e^{-Ls}$ (3.2), $T_d(s) = f(s)G_2(s)$ (3.3) and "
        "$f(s) = \\frac{1}{T_c s + 1}$ (3.4)."),
    parts=(
        Part("1", Text("$K(s)$ を $k, T, T_c, s$ で答えよ.", "Give $K(s)$ in $k, T, T_c, s$."),
             RationalFunctionAnswer(symbols=specs("k", "T", "T_c", "s", domain="positive")),
             key=lambda v: inverse_controller(),
             appendix="省略 — text (3.5): K = f G1^-1 = (Ts+1)/(k(T_c s+1))"),
    ),
    source="ch. 3.4, exercise 1; A.3",
)

EX3_2 = Exercise(
    chapter=3, number=2,
    title=Text("PI コントローラ (3.9)", "PI controller (3.9)"),
    statement=Text(
        "(3.9) 式を導出せよ. すなわち (3.6) 式 $C(s) = \\frac{K(s)}{1 - K(s)G(s)}$ に (3.2), "
        "(3.5) 式を代入し, $G_2(s) = e^{-Ls} \\simeq 1 - Ls$ (3.8) と近似せよ.",
        "Derive (3.9): substitute (3.2), (3.5) into (3.6) "
        "$C(s) = \\frac{K(s)}{1 - K(s)G(s)}$ and approximate $G_2(s) = e^{-Ls} \\simeq 1 - Ls$ "
        "(3.8)."),
    parts=(
        Part("a", Text("$C(s)$ を $k, T, T_c, L, s$ で答えよ.",
                       "Give $C(s)$ in $k, T, T_c, L, s$."),
             RationalFunctionAnswer(symbols=specs("k", "T", "T_c", "L", "s", domain="positive")),
             key=lambda v: simc_controller(),
             appendix="省略 — text (3.9): (Ts+1)/(k(T_c+L)s)"),
        Part("b", Text("(3.10) 式 $C(s) = K_P(1 + \\frac{1}{T_I s})$ の $K_P$ を答えよ.",
                       "Give $K_P$ of the form (3.10) $C(s) = K_P(1 + \\frac{1}{T_I s})$."),
             ExpressionAnswer(symbols=specs("k", "T", "T_c", "L", domain="positive")),
             key=lambda v: pi_parameters()[0], appendix="text (3.11): T/(k(T_c+L))"),
        Part("c", Text("$T_I$ を答えよ.", "Give $T_I$."),
             ExpressionAnswer(symbols=specs("k", "T", "T_c", "L", domain="positive")),
             key=lambda v: pi_parameters()[1], appendix="text (3.11): T"),
    ),
    source="ch. 3.4, exercise 2; A.3",
    equations=cite("3.2", "3.4", "3.5"),
)

# "{k}" would be filled from the variant: the fraction's numerator is written "{ k }"
_MARGIN_STATEMENT = (
    "$L(s) = C(s)G(s)$, $C(s) = K_P\\left(1 + \\frac{1}{T_I s}\\right)$, "
    "$G(s) = \\frac{ k }{Ts+1}\\left(\\frac{1 - \\frac{1}{2}Ls}{1 + \\frac{1}{2}Ls}\\right)$, "
    "$k = {k}$, $T = {T}$ s, $L = {L}$ s, $K_P = {K_P}$, $T_I = {T_I}$ s")

EX3_3 = Exercise(
    chapter=3, number=3,
    title=Text("開ループ伝達関数の特性値 (3.18)*", "Open-loop margins (3.18)*"),
    statement=Text(
        "(3.18) 式に示される開ループ伝達関数の特性値は, 開ループ伝達関数 $L(s)$ を "
        + _MARGIN_STATEMENT + " とおいて Scilab で計算した. これらの特性値を計算する "
        "Scilab プログラムを作成し, このことを確かめよ ([11] 参照). (* は発展的問題)",
        "The open-loop characteristics (3.18) were computed in Scilab with "
        + _MARGIN_STATEMENT + ". Write a program (Scilab, Python …) that computes them and "
        "report the values. (* advanced problem)"),
    parts=(
        Part("a", Text("ゲイン交差周波数 $\\omega_P$ [rad/s]",
                       "Gain-crossover frequency $\\omega_P$ [rad/s]"),
             NumberAnswer(rel_tol=1e-2, unit="rad/s"), key=lambda v: margins(v)[0],
             appendix="ω_P = 0.242 rad/s"),
        Part("b", Text("位相余裕 $\\phi_M$ [deg]", "Phase margin $\\phi_M$ [deg]"),
             NumberAnswer(rel_tol=1e-2, unit="°"), key=lambda v: margins(v)[1],
             appendix="φ_M = 61.9°"),
        Part("c", Text("位相交差周波数 $\\omega_Q$ [rad/s]",
                       "Phase-crossover frequency $\\omega_Q$ [rad/s]"),
             NumberAnswer(rel_tol=1e-2, unit="rad/s"), key=lambda v: margins(v)[2],
             appendix="ω_Q = 0.969 rad/s"),
        Part("d", Text("ゲイン余裕 $G_M$（倍率, dB ではない）",
                       "Gain margin $G_M$ (as a ratio, not in dB)"),
             NumberAnswer(rel_tol=1e-2), key=lambda v: margins(v)[3], appendix="G_M = 4"),
    ),
    source="ch. 3.4, exercise 3*; A.3 (text (3.17), (3.18))",
    variants=_ex33_variants,
    # the lecture's numbers: the half-rule model (3.16) and the SIMC gains (3.17) of the
    # fig. 3.4 design, unrounded (see _LECTURE_PI)
    lecture_variant={"k": 0.983, "T": _HALF_RULE[0], "L": _HALF_RULE[1],
                     "K_P": _LECTURE_PI["K_P"], "T_I": _LECTURE_PI["T_I"]},
                     scenarios=("fig3.4",),
)

EXERCISES: tuple[Exercise, ...] = (EX3_1, EX3_2, EX3_3)
