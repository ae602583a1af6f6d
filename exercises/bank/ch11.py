"""Exercises of ch. 11 (ball and beam (3)): a coordinate transform and two forced responses.

Keys: ``Ā = SAS^{-1}``, ``B̄ = SB`` with sympy; the forced responses by sympy's inverse
Laplace transform of ``G(s) u(s)`` (zero initial state), ``t ≥ 0`` (the Heaviside factor
is 1 there and is dropped).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from ..kinds import FunctionOfTAnswer, MatrixAnswer, specs
from .base import Exercise, Part
from .ch09 import M0, T, cached_key, g, s, t

__all__ = ["EXERCISES", "forced_response"]

tt = sp.Symbol("t", nonnegative=True, real=True)


def forced_response(G: sp.Expr, u_of_s: sp.Expr) -> sp.Expr:
    """Forced response ``L^{-1}[G(s) u(s)]`` for ``t ≥ 0`` (zero initial state).

    Parameters
    ----------
    G : sympy expression
        Transfer function in ``s``.
    u_of_s : sympy expression
        Laplace transform of the input.

    Returns
    -------
    sympy expression in ``t``
    """
    tp = sp.Symbol("t", positive=True)
    parts = sp.apart(sp.cancel(G * u_of_s), s)
    y = sp.inverse_laplace_transform(parts, s, tp)
    y = y.subs(sp.Heaviside(tp), 1).xreplace({tp: tt})
    return sp.simplify(y)


@cache
def ex11_1() -> tuple[sp.Matrix, sp.Matrix]:
    """``(SAS^{-1}, SB)`` for the double integrator and ``S = [[1, 1], [0, 1]]``."""
    A = sp.Matrix([[0, 1], [0, 0]])
    B = sp.Matrix([0, 1])
    S = sp.Matrix([[1, 1], [0, 1]])
    return S * A * S.inv(), S * B


@cache
def ex11_2() -> sp.Expr:
    """``r(t)`` for ``r/θ = M_0 g/s^2`` (9.4) and ``θ(t) = e^{-t/T}``."""
    theta_s = sp.laplace_transform(sp.exp(-sp.Symbol("t", positive=True) / T),
                                   sp.Symbol("t", positive=True), s, noconds=True)
    return forced_response(M0 * g / s**2, theta_s)


@cache
def ex11_3() -> sp.Expr:
    """Step response of ``1/(Ts+1)^2`` (9.6)."""
    return forced_response(1 / (T * s + 1) ** 2, 1 / s)


EX11_1 = Exercise(
    11, 1, t("座標変換", "Coordinate transform"),
    t("状態方程式 $\\dot x(t) = \\begin{bmatrix} 0 & 1 \\\\ 0 & 0 \\end{bmatrix} x(t) + "
      "\\begin{bmatrix} 0 \\\\ 1 \\end{bmatrix} v(t)$ を座標変換 "
      "$z = \\begin{bmatrix} 1 & 1 \\\\ 0 & 1 \\end{bmatrix} x$ によって変換せよ。"
      "$\\dot z = \\bar A z + \\bar B v$ の $\\bar A, \\bar B$ を答えよ。",
      "Transform the state equation $\\dot x(t) = \\begin{bmatrix} 0 & 1 \\\\ 0 & 0 "
      "\\end{bmatrix} x(t) + \\begin{bmatrix} 0 \\\\ 1 \\end{bmatrix} v(t)$ by "
      "$z = \\begin{bmatrix} 1 & 1 \\\\ 0 & 1 \\end{bmatrix} x$. Give $\\bar A, \\bar B$ of "
      "$\\dot z = \\bar A z + \\bar B v$."),
    (Part("Abar", t("$\\bar A$", "$\\bar A$"), MatrixAnswer(),
          cached_key(lambda: ex11_1()[0]), appendix="[[0,1],[0,0]]"),
     Part("Bbar", t("$\\bar B$", "$\\bar B$"), MatrixAnswer(),
          cached_key(lambda: ex11_1()[1]), appendix="[1; 1]")),
    "ch. 11.4, exercise 1; A.11")

EX11_2 = Exercise(
    11, 2, t("強制応答 $r(t)$", "Forced response $r(t)$"),
    t("次の伝達関数を持つ系の強制応答（初期状態を 0 とした入力のみによる応答）$r(t)$ を求めよ。"
      "ただし、$\\theta(t) = e^{-\\frac{1}{T}t}$, $t \\geq 0$ であり、$T$ は正の定数である。"
      "$\\frac{r(s)}{\\theta(s)} = \\frac{M_0 g}{s^2}$",
      "Find the forced response (the response to the input alone, zero initial state) "
      "$r(t)$ of the system $\\frac{r(s)}{\\theta(s)} = \\frac{M_0 g}{s^2}$ for "
      "$\\theta(t) = e^{-\\frac{1}{T}t}$, $t \\geq 0$, $T$ a positive constant."),
    (Part("r", t("$r(t)$, $t \\geq 0$", "$r(t)$, $t \\geq 0$"),
          FunctionOfTAnswer(symbols=specs("M_0", "g", "T", "t", domain="positive")),
          cached_key(ex11_2),
          appendix="M0gT(-T + t + T e^{-t/T})"),),
    "ch. 11.4, exercise 2; A.11")

EX11_3 = Exercise(
    11, 3, t("ステップ応答 $\\theta(t)$", "Step response $\\theta(t)$"),
    t("次の伝達関数を持つ系のステップ応答（$v(t) = 1$, $t \\geq 0$ に対する強制応答）"
      "$\\theta(t)$ を求めよ。$T$ は正の定数である。"
      "$\\frac{\\theta(s)}{v(s)} = \\frac{1}{(Ts + 1)^2}$",
      "Find the step response (forced response to $v(t) = 1$, $t \\geq 0$) $\\theta(t)$ of "
      "$\\frac{\\theta(s)}{v(s)} = \\frac{1}{(Ts + 1)^2}$, $T$ a positive constant."),
    (Part("theta", t("$\\theta(t)$, $t \\geq 0$", "$\\theta(t)$, $t \\geq 0$"),
          FunctionOfTAnswer(symbols=specs("T", "t", domain="positive")), cached_key(ex11_3),
          appendix="1 - e^{-t/T} - (t/T) e^{-t/T}"),),
    "ch. 11.4, exercise 3; A.11")

EXERCISES: tuple[Exercise, ...] = (EX11_1, EX11_2, EX11_3)
