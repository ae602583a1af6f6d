"""Exercises of ch. 14 (leaky tank): first-order lag + 2nd-order Padé dead time.

As ch. 13 with ``G_1(s) = k/(Ts+1)`` (14.2), realized as (14.7) ``ẋ_1 = (u - x_1)/T``:
(14.9), (14.10) by :func:`.ch13.tank_with_pade`, ``X`` (14.11) by solving the Sylvester
equation (14.33), and (14.12)–(14.15) by ``S = [[1, X], [0, I_2]]``.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from ..kinds import MatrixAnswer, specs
from .base import Exercise, Part
from .ch09 import abc_parts, cached_key, t
from .ch13 import T, decoupled, sylvester_X, tank_with_pade
from .equations import cite

__all__ = ["EXERCISES", "ss14", "ss14_tilde"]


@cache
def ss14() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(14.9), (14.10)."""
    return tank_with_pade(-1 / T, 1 / T)


@cache
def ss14_tilde() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(14.12)–(14.15) with ``X`` of (14.11)."""
    return decoupled(*ss14())


_SYM = specs("T", "L", "k", domain="positive")
_X_TEX = ("$X = [X_1\\ X_2]$, $X_1 = \\frac{12T}{L^2}X_2$, "
          "$X_2 = \\frac{12L}{12T^2 - 6TL + L^2}$")

EX14_1 = Exercise(
    14, 1, t("状態方程式 (14.9), (14.10)", "State equations (14.9), (14.10)"),
    t("(14.1) 式の $G(s) = G_1(s)G_2(s)$, $G_1(s) = \\frac{k}{Ts+1}$, "
      "$G_2(s) = \\frac{L^2s^2 - 6Ls + 12}{L^2s^2 + 6Ls + 12}$ に対応する状態方程式が "
      "(14.9), (14.10) 式となることを示せ。状態 $x = [x_1\\ x_2']'$ に対する $A, B, C$ を"
      "答えよ。",
      "Show that the state equations of $G(s) = G_1(s)G_2(s)$ (14.1), "
      "$G_1(s) = \\frac{k}{Ts+1}$, $G_2(s) = \\frac{L^2s^2 - 6Ls + 12}{L^2s^2 + 6Ls + 12}$, "
      "are (14.9), (14.10). Give $A, B, C$ for the state $x = [x_1\\ x_2']'$."),
    abc_parts(ss14, _SYM, ("[[-1/T,0,-12/(TL)],[0,0,1],[0,-12/L^2,-6/L]]", "[1/T;0;1]",
                           "[k 0 0]")),
    "ch. 14.4, exercise 1; A.14")

EX14_2 = Exercise(
    14, 2, t("座標変換 (14.11)", "The transform (14.11)"),
    t("座標変換 (14.11) $z = Sx$, $S = \\begin{bmatrix} 1 & X \\\\ 0 & I_2 \\end{bmatrix}$, "
      + _X_TEX + " によって、状態方程式 (14.9), (14.10) が (14.12), (14.13) に変換される"
      "ことを示せ。$\\tilde A, \\tilde B, \\tilde C$ を $T, L, k$ で答えよ。",
      "Show that the transform (14.11) $z = Sx$, "
      "$S = \\begin{bmatrix} 1 & X \\\\ 0 & I_2 \\end{bmatrix}$, " + _X_TEX + ", takes "
      "(14.9), (14.10) to (14.12), (14.13). Give $\\tilde A, \\tilde B, \\tilde C$ in "
      "terms of $T, L, k$."),
    abc_parts(ss14_tilde, _SYM,
              ("[[-1/T,0,0],[0,0,1],[0,-12/L^2,-6/L]]", "[1/T + X_2; 0; 1]",
               "[k, -kX_1, -kX_2]"),
              names=("Atilde", "Btilde", "Ctilde"),
              tex=("\\tilde A", "\\tilde B", "\\tilde C")),
    "ch. 14.4, exercise 2; A.14",
    equations=cite("14.9", "14.10"))

EX14_3 = Exercise(
    14, 3, t("シルベスター方程式 (14.33)", "Sylvester equation (14.33)"),
    t("シルベスター方程式 $-A_{11}X + XA_{22} + A_{12} = 0$ (14.33) を解くことによって、"
      "(14.11) 式の $X$ を $T, L$ で求めよ。",
      "Find $X$ of (14.11) in terms of $T, L$ by solving the Sylvester equation "
      "$-A_{11}X + XA_{22} + A_{12} = 0$ (14.33)."),
    (Part("X", t("$X$ ($1\\times 2$)", "$X$ ($1\\times 2$)"),
          MatrixAnswer(symbols=specs("T", "L", domain="positive")),
          cached_key(lambda: sylvester_X(ss14()[0])),
          appendix="[144T/(L(12T^2-6TL+L^2)), 12L/(12T^2-6TL+L^2)]"),),
    "ch. 14.4, exercise 3; A.14",
    equations=cite("14.9"))

EXERCISES: tuple[Exercise, ...] = (EX14_1, EX14_2, EX14_3)
