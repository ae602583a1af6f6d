"""Exercises of ch. 9 (ball and beam (1)): state equations (9.9)/(9.10), (9.15)/(9.16) and
the observer gain of (9.23).

Keys are computed with sympy from the lecture's component models: the linearized ball
(9.3) ``r̈ = M_0 g θ``, the IP-compensated beam drive of fig. 9.5 (gains found by matching
``θ/v = 1/(Ts+1)^2`` (9.6)), the double-integrator beam of fig. 9.7 and the subsystem
(9.22). This module also holds the small helpers the ch. 10–16 modules share.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import cache
from typing import Any

import sympy as sp

from sims.params import Text

from ..kinds import MatrixAnswer, specs
from .base import Exercise, Part, Variant
from .equations import cite

__all__ = ["EXERCISES", "cached_key", "linear_state_space", "psym", "rsym", "t"]

s = sp.Symbol("s")


def t(ja: str, en: str) -> Text:
    """Shorthand for a ja/en :class:`~sims.params.Text`."""
    return Text(ja, en)


def psym(names: str) -> Any:
    """Positive sympy symbols (lecture parameters: ``T``, ``L``, ``M_0`` …)."""
    return sp.symbols(names, positive=True)


def rsym(names: str) -> Any:
    """Real sympy symbols (states, gains, angles)."""
    return sp.symbols(names, real=True)


def cached_key(fn: Callable[[], Any]) -> Callable[[Variant], Any]:
    """``key(variant)`` for a key that does not depend on the variant, computed once."""
    once = cache(fn)

    def key(variant: Variant) -> Any:
        return once()

    return key


def linear_state_space(x_of_p: Sequence[sp.Expr], p: Sequence[sp.Symbol],
                       p_dot: Sequence[sp.Expr], u: sp.Symbol
                       ) -> tuple[sp.Matrix, sp.Matrix]:
    """State matrices of a linear system given in physical variables.

    The state is ``x = P p`` (``x_of_p``: each state as a linear expression of the
    physical variables ``p``); ``ṗ = p_dot(p, u)`` are the component equations. Then
    ``ẋ = P ṗ = D p + E u`` and ``A = D P^{-1}``, ``B = E``.

    Parameters
    ----------
    x_of_p : sequence of sympy expressions
        States in terms of ``p``.
    p : sequence of Symbol
        Physical variables (the same number as states).
    p_dot : sequence of sympy expressions
        Time derivative of each ``p`` in terms of ``p`` and ``u``.
    u : Symbol
        The input.

    Returns
    -------
    (A, B) : sympy Matrix
    """
    P = sp.Matrix(x_of_p).jacobian(list(p))
    xdot = P * sp.Matrix(p_dot)
    D = xdot.jacobian(list(p))
    E = xdot.jacobian([u])
    return sp.simplify(D * P.inv()), sp.simplify(E)


# ------------------------------------------------------------------------------------------
# models
# ------------------------------------------------------------------------------------------

M0, g, T, mu1 = psym("M_0 g T mu_1")
r, rd, th, thd, u1, v = rsym("r r_d theta theta_d u_1 v")


@cache
def ip_beam_gains() -> tuple[sp.Expr, sp.Expr]:
    """Gains of the IP controller of fig. 9.5: ``u_0 = u_1 - f_p θ``, ``u̇_1 = k_i (v - θ)``.

    With the beam ``θ/u_0 = 1/s`` (9.5) the loop is ``θ/v = k_i/(s^2 + f_p s + k_i)``;
    matching it with ``1/(Ts+1)^2`` (9.6) gives ``f_p = 2/T``, ``k_i = 1/T^2``.
    """
    fp, ki = sp.symbols("f_p k_i")
    den = sp.Poly(s**2 + fp * s + ki, s).all_coeffs()
    want = sp.Poly(sp.expand((T * s + 1) ** 2 / T**2), s).all_coeffs()
    sol = sp.solve([a - b for a, b in zip(den, want, strict=True)], [fp, ki], dict=True)[0]
    return sol[fp], sol[ki]


@cache
def ss_fig96() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(9.9), (9.10): state ``x = [r, ṙ, θ, u_1]'`` (9.8) of fig. 9.6."""
    fp, ki = ip_beam_gains()
    p = [r, rd, th, u1]
    p_dot = [rd, M0 * g * th, u1 - fp * th, ki * (v - th)]  # (9.3), fig. 9.5
    A, B = linear_state_space(p, p, p_dot, v)
    C = sp.Matrix([[1, 0, 0, 0]])  # r = x_1
    return A, B, C


@cache
def ss_fig97() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(9.15), (9.16): state ``x = [r, ṙ, M_0 g θ, M_0 g θ̇]'`` (9.14); beam ``θ̈ = v``."""
    p = [r, rd, th, thd]
    p_dot = [rd, M0 * g * th, thd, v]  # (9.3) and fig. 9.7
    A, B = linear_state_space([r, rd, M0 * g * th, M0 * g * thd], p, p_dot, v)
    return A, B, sp.Matrix([[1, 0, 0, 0]])


@cache
def observer_gain() -> sp.Matrix:
    """Exercise 9.3: ``K`` with ``eig(A_b - K C_b) = {-μ_1, -μ_1}`` for (9.22)."""
    k1, k2 = sp.symbols("k_1 k_2")
    Ab = sp.Matrix([[0, 1], [0, 0]])
    Cb = sp.Matrix([[1, 0]])
    K = sp.Matrix([k1, k2])
    char = sp.Poly((s * sp.eye(2) - (Ab - K * Cb)).det(), s).all_coeffs()
    want = sp.Poly(sp.expand((s + mu1) ** 2), s).all_coeffs()
    sol = sp.solve([a - b for a, b in zip(char, want, strict=True)], [k1, k2], dict=True)[0]
    return K.subs(sol)


# ------------------------------------------------------------------------------------------
# exercises
# ------------------------------------------------------------------------------------------

_BALL = specs("M_0", "g", "T", domain="positive")


def abc_parts(ss: Callable[[], tuple[sp.Matrix, sp.Matrix, sp.Matrix]], symbols: Any,
              appendix: tuple[str, str, str], names: tuple[str, str, str] = ("A", "B", "C"),
              tex: tuple[str, str, str] = ("A", "B", "C")) -> tuple[Part, ...]:
    """Parts ``A``, ``B``, ``C`` of a state-equation exercise (matrix answers)."""
    out = []
    for i, (pid, tx, app) in enumerate(zip(names, tex, appendix, strict=True)):
        out.append(Part(
            pid, t(f"行列 ${tx}$", f"the matrix ${tx}$"),
            MatrixAnswer(symbols=symbols),
            cached_key(lambda i=i: ss()[i]), appendix=app))
    return tuple(out)


EX9_1 = Exercise(
    9, 1, t("状態方程式 (9.9), (9.10)", "State equations (9.9), (9.10)"),
    t("図 9.6 の系で、状態を (9.8) 式 $x = [r\\ \\dot r\\ \\theta\\ u_1]^T$ と選ぶと、"
      "状態方程式は (9.9), (9.10) 式 $\\dot x = Ax + Bv$, $r = Cx$ で表されることを示せ。"
      "$A, B, C$ を $M_0, g, T$ で答えよ。",
      "For the system of fig. 9.6 with the state (9.8) $x = [r\\ \\dot r\\ \\theta\\ u_1]^T$, "
      "show that the state equations are (9.9), (9.10): $\\dot x = Ax + Bv$, $r = Cx$. "
      "Give $A, B, C$ in terms of $M_0, g, T$."),
    abc_parts(ss_fig96, _BALL, (
        "[[0,1,0,0],[0,0,M0g,0],[0,0,-2/T,1],[0,0,-1/T^2,0]]", "[0;0;0;1/T^2]", "[1 0 0 0]")),
    "ch. 9.4, exercise 1; A.9", scenarios=("fig9.11", "fig9.13"))

EX9_2 = Exercise(
    9, 2, t("状態方程式 (9.15), (9.16)", "State equations (9.15), (9.16)"),
    t("図 9.7 の系で、状態を (9.14) 式 $x = [r\\ \\dot r\\ M_0g\\theta\\ M_0g\\dot\\theta]'$ と"
      "選ぶと、状態方程式は (9.15), (9.16) 式で表されることを示せ。$A, B, C$ を答えよ。",
      "For the system of fig. 9.7 with the state (9.14) "
      "$x = [r\\ \\dot r\\ M_0g\\theta\\ M_0g\\dot\\theta]'$, show that the state equations "
      "are (9.15), (9.16). Give $A, B, C$."),
    abc_parts(ss_fig97, _BALL, (
        "[[0,1,0,0],[0,0,1,0],[0,0,0,1],[0,0,0,0]]", "[0;0;0;M0g]", "[1 0 0 0]")),
    "ch. 9.4, exercise 2; A.9", scenarios=("fig9.15", "fig9.17"))

EX9_3 = Exercise(
    9, 3, t("オブザーバゲイン", "Observer gain"),
    t("(9.22) 式の系に対するオブザーバ (9.23) 式において、$A_b - KC_b$ の固有値を "
      "$\\{-\\mu_1, -\\mu_1\\}$, $\\mu_1 > 0$ に配置するオブザーバゲイン $K$ を求めよ。",
      "For the observer (9.23) of the system (9.22), find the observer gain $K$ that places "
      "the eigenvalues of $A_b - KC_b$ at $\\{-\\mu_1, -\\mu_1\\}$, $\\mu_1 > 0$."),
    (Part("K", t("$K$ ($2\\times 1$)", "$K$ ($2\\times 1$)"),
          MatrixAnswer(symbols=specs("mu_1", domain="positive")), cached_key(observer_gain),
          appendix="k_1 = 2μ_1, k_2 = μ_1²"),),
    "ch. 9.4, exercise 3; A.9",
    equations=cite("9.22", "9.23"), scenarios=("fig9.11", "fig9.13", "fig9.15", "fig9.17"))

EXERCISES: tuple[Exercise, ...] = (EX9_1, EX9_2, EX9_3)
