"""Chapter 1 exercises (RC circuits, 1.4 演習問題; answers A.1).

Keys are derived here from the circuit equations of figs 1.1/1.3 (Kirchhoff's laws in the
Laplace domain, solved by sympy) and from (1.3)–(1.7); nothing is typed in as a result.
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from sims.params import Text

from ..kinds import EquationAnswer, ExpressionAnswer, NumberSetAnswer, RationalFunctionAnswer, specs
from .base import Exercise, Part, Variant
from .equations import cite

__all__ = ["EXERCISES", "E12", "alpha_equation", "rc1_time_constant", "rc1_transfer_function",
           "rc2_transfer_function", "time_constants"]

s = sp.Symbol("s")
R, C = sp.symbols("R C", positive=True)
R_1, R_2, C_1, C_2 = sp.symbols("R_1 R_2 C_1 C_2", positive=True)
T_11, T_22, T_12, alpha = sp.symbols("T_11 T_22 T_12 alpha", positive=True)

E12: tuple[float, ...] = (1.0, 1.2, 1.5, 1.8, 2.2, 2.7, 3.3, 3.9, 4.7, 5.6, 6.8, 8.2)
"""The E12 preferred-number series (one decade)."""


@functools.cache
def rc1_transfer_function() -> sp.Expr:
    """:math:`E_o/E_i` of fig. 1.1 from Kirchhoff's voltage law (gives (1.1)).

    Returns
    -------
    sympy.Expr
        ``1/(R C s + 1)``, solved from :math:`E_i = R I + E_o`, :math:`I = C s E_o`.
    """
    Ei, Eo, I = sp.symbols("E_i E_o I")
    sol = sp.solve([sp.Eq(Ei, R * I + Eo), sp.Eq(I, C * s * Eo)], [Eo, I], dict=True)[0]
    return sp.factor(sp.cancel(sol[Eo] / Ei))


@functools.cache
def rc1_time_constant() -> sp.Expr:
    """Time constant of (1.1): the :math:`s` coefficient of the denominator of
    :func:`rc1_transfer_function` normalized to 1 at :math:`s = 0` (``R C``)."""
    den = sp.Poly(sp.fraction(rc1_transfer_function())[1], s)
    return sp.cancel(den.coeff_monomial(s) / den.coeff_monomial(1))


@functools.cache
def rc2_transfer_function() -> sp.Expr:
    """:math:`E_o/E_i` of the RC ladder of fig. 1.3 by nodal analysis (gives (1.3)).

    Node 1 (between :math:`R_1`, :math:`C_1`, :math:`R_2`) has voltage :math:`V_1`; the
    output :math:`E_o` is the voltage of :math:`C_2`.

    Returns
    -------
    sympy.Expr
        ``1/(R_1 C_1 R_2 C_2 s^2 + (R_1 C_1 + R_2 C_2 + R_1 C_2) s + 1)``.
    """
    Ei, Eo, V1 = sp.symbols("E_i E_o V_1")
    node1 = sp.Eq((Ei - V1) / R_1, C_1 * s * V1 + (V1 - Eo) / R_2)
    node2 = sp.Eq((V1 - Eo) / R_2, C_2 * s * Eo)
    sol = sp.solve([node1, node2], [V1, Eo], dict=True)[0]
    g = sp.cancel(sol[Eo] / Ei)
    num, den = sp.fraction(g)
    c0 = sp.Poly(den, s).coeff_monomial(1)
    return sp.cancel(num / c0) / sp.collect(sp.expand(den / c0), s)


@functools.cache
def alpha_equation() -> sp.Expr:
    """Left side of (1.6), from comparing (1.3) and (1.4) under the assumption (1.5).

    With :math:`T_1 = T_{11}\\alpha`, :math:`T_2 = T_{22}/\\alpha` the :math:`s^2` coefficients
    agree (:math:`T_1 T_2 = T_{11}T_{22}`); the :math:`s` coefficients give
    :math:`T_1 + T_2 = T_{11} + T_{22} + T_{12}`, multiplied by :math:`\\alpha`.

    Returns
    -------
    sympy.Expr
        ``T_11 alpha^2 - (T_11 + T_22 + T_12) alpha + T_22`` (``= 0``).
    """
    T1, T2 = T_11 * alpha, T_22 / alpha
    den13 = T_11 * T_22 * s**2 + (T_11 + T_22 + T_12) * s + 1
    den14 = sp.expand((T1 * s + 1) * (T2 * s + 1))
    diff = sp.Poly(sp.expand(den14 - den13), s)
    if sp.simplify(diff.coeff_monomial(s**2)) != 0:  # (1.5) makes the s^2 terms agree
        raise ArithmeticError("s^2 coefficients of (1.3) and (1.4) differ")
    eq = sp.expand(diff.coeff_monomial(s) * alpha)
    return sp.collect(eq, alpha)


def time_constants(R1_kohm: float, R2_kohm: float, C1_uF: float, C2_uF: float
                   ) -> tuple[float, float]:
    """:math:`T_1, T_2` of (1.4) from (1.5)–(1.7) for the given parts.

    Parameters
    ----------
    R1_kohm, R2_kohm : float
        Resistances in kΩ.
    C1_uF, C2_uF : float
        Capacitances in µF.

    Returns
    -------
    (float, float)
        :math:`T_1 = T_{11}\\alpha`, :math:`T_2 = T_{22}/\\alpha` in s for the larger root
        :math:`\\alpha` of (1.6) (the other root swaps them).
    """
    t11, t22, t12 = (R1_kohm * C1_uF * 1e-3, R2_kohm * C2_uF * 1e-3, R1_kohm * C2_uF * 1e-3)
    coeffs = sp.Poly(alpha_equation().subs({T_11: t11, T_22: t22, T_12: t12}), alpha)
    roots = np.roots([float(c) for c in coeffs.all_coeffs()])
    a = float(np.max(roots.real))
    return t11 * a, t22 / a


def _ex14_variants(rng: np.random.Generator) -> dict[str, float]:
    """E12 values: R in 1.0–8.2 kΩ, C in 100–1000 µF."""
    caps = tuple(round(100 * v) for v in E12) + (1000,)
    return {"R1": float(rng.choice(E12)), "R2": float(rng.choice(E12)),
            "C1": float(rng.choice(caps)), "C2": float(rng.choice(caps))}


def _ex14_key(v: Variant) -> list[float]:
    return list(time_constants(v["R1"], v["R2"], v["C1"], v["C2"]))


EX1_1 = Exercise(
    chapter=1, number=1,
    title=Text("RC 回路（1 次遅れ系）の伝達関数",
               "Transfer function of the RC circuit (first order)"),
    statement=Text(
        "図 1.1 の RC 回路系 (1 次遅れ系) の伝達関数 $\\frac{E_o(s)}{E_i(s)}$ を導出せよ.",
        "Derive the transfer function $\\frac{E_o(s)}{E_i(s)}$ of the RC circuit of fig. 1.1 "
        "(first-order lag: resistor $R$ in series, output $e_o$ across the capacitor $C$)."),
    parts=(
        Part("a", Text("$\\frac{E_o(s)}{E_i(s)}$ を $R, C, s$ で答えよ.",
                       "Give $\\frac{E_o(s)}{E_i(s)}$ in $R, C, s$."),
             RationalFunctionAnswer(symbols=specs("R", "C", "s", domain="positive")),
             key=lambda v: rc1_transfer_function(),
             appendix="「システムと制御」講義ノート第8章参照 — text (1.1): 1/(Ts+1), T=RC"),
        Part("b", Text("時定数 $T$ を $R, C$ で答えよ.", "Give the time constant $T$ in $R, C$."),
             ExpressionAnswer(symbols=specs("R", "C", domain="positive")),
             key=lambda v: rc1_time_constant(),
             appendix="text (1.1): T = RC"),
    ),
    source="ch. 1.4, exercise 1; A.1",
    scenarios=("fig1.2",),
)

EX1_2 = Exercise(
    chapter=1, number=2,
    title=Text("RC 回路（2 次遅れ系）の伝達関数",
               "Transfer function of the RC ladder (second order)"),
    statement=Text(
        "図 1.3 の RC 回路系 (2 次遅れ系) の伝達関数 $\\frac{E_o(s)}{E_i(s)}$ を導出せよ.",
        "Derive the transfer function $\\frac{E_o(s)}{E_i(s)}$ of the RC circuit of fig. 1.3 "
        "(second-order lag: $R_1$, $C_1$, then $R_2$, $C_2$; output across $C_2$)."),
    parts=(
        Part("1", Text("$\\frac{E_o(s)}{E_i(s)}$ を $R_1, R_2, C_1, C_2, s$ で答えよ.",
                       "Give $\\frac{E_o(s)}{E_i(s)}$ in $R_1, R_2, C_1, C_2, s$."),
             RationalFunctionAnswer(symbols=specs("R_1", "R_2", "C_1", "C_2", "s",
                                                  domain="positive")),
             key=lambda v: rc2_transfer_function(),
             appendix="同上 — text (1.3): 1/(T11 T22 s^2 + (T11+T22+T12) s + 1)"),
    ),
    source="ch. 1.4, exercise 2; A.1",
    scenarios=("fig1.4",),
)

EX1_3 = Exercise(
    chapter=1, number=3,
    title=Text("$\\alpha$ に関する方程式 (1.6)", "The equation (1.6) for $\\alpha$"),
    statement=Text(
        "(1.6) 式を導出せよ. すなわち, (1.3), (1.4) 式と (1.5) 式 "
        "$T_1 = T_{11}\\alpha,\\ T_2 = T_{22}\\frac{1}{\\alpha}$ から $\\alpha$ に関する"
        "方程式を求めよ.",
        "Derive (1.6): from (1.3), (1.4) and the assumption (1.5) "
        "$T_1 = T_{11}\\alpha,\\ T_2 = T_{22}/\\alpha$, find the equation for $\\alpha$."),
    parts=(
        Part("1", Text("$\\alpha$ に関する方程式を $T_{11}, T_{22}, T_{12}, \\alpha$ で "
                       "（等式 $\\cdots = 0$ の形で）答えよ.",
                       "Give the equation for $\\alpha$ in $T_{11}, T_{22}, T_{12}, \\alpha$ "
                       "(as an equation, e.g. $\\cdots = 0$)."),
             EquationAnswer(symbols=specs("T_11", "T_22", "T_12", "alpha", domain="positive")),
             key=lambda v: sp.Eq(alpha_equation(), 0),
             appendix="省略 — text (1.6): T11 α² − (T11+T22+T12) α + T22 = 0"),
    ),
    source="ch. 1.4, exercise 3; A.1",
    equations=cite("1.3", "1.4"),
    scenarios=("fig1.4",),
)

EX1_4 = Exercise(
    chapter=1, number=4,
    title=Text("2 次遅れ系の時定数 $T_1, T_2$",
               "Time constants $T_1, T_2$ of the second-order lag"),
    statement=Text(
        "図 1.3 の RC 回路系 (2 次遅れ系) の伝達関数は次式で表される. "
        "$\\frac{E_o(s)}{E_i(s)} = \\frac{1}{(T_1 s + 1)(T_2 s + 1)}$ "
        "抵抗とコンデンサに以下を用いた場合の $T_1$, $T_2$ を計算せよ. "
        "$R_1 = {R1}\\ \\mathrm{k\\Omega},\\ R_2 = {R2}\\ \\mathrm{k\\Omega},\\ "
        "C_1 = {C1}\\ \\mu\\mathrm{F},\\ C_2 = {C2}\\ \\mu\\mathrm{F}$",
        "The transfer function of the RC circuit of fig. 1.3 is "
        "$\\frac{E_o(s)}{E_i(s)} = \\frac{1}{(T_1 s + 1)(T_2 s + 1)}$. Compute $T_1$, $T_2$ for "
        "$R_1 = {R1}\\ \\mathrm{k\\Omega},\\ R_2 = {R2}\\ \\mathrm{k\\Omega},\\ "
        "C_1 = {C1}\\ \\mu\\mathrm{F},\\ C_2 = {C2}\\ \\mu\\mathrm{F}$ (use (1.5)–(1.7))."),
    parts=(
        Part("1", Text("$T_1, T_2$ [s] をコンマで区切って答えよ（順序は問わない）.",
                       "Give $T_1, T_2$ in s, separated by a comma (any order)."),
             NumberSetAnswer(rel_tol=5e-3, item_en="time constant", item_ja="時定数"),
             key=_ex14_key,
             appendix="T1 = 5.236 [s], T2 = 0.764 [s]"),
    ),
    source="ch. 1.4, exercise 4; A.1",
    variants=_ex14_variants,
    lecture_variant={"R1": 2.0, "R2": 2.0, "C1": 1000.0, "C2": 1000.0},
    scenarios=("fig1.4", "fig1.5"),
)

EXERCISES: tuple[Exercise, ...] = (EX1_1, EX1_2, EX1_3, EX1_4)
