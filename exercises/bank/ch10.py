"""Exercises of ch. 10 (ball and beam (2)): the mode-decomposition transform (10.5)/(10.6).

Keys are computed with sympy from the plant (10.2), (10.3) (= (9.9), (9.10), built in
:mod:`.ch09` from the component models) and the transform ``S`` of (10.6), which is part of
the exercise statement: ``S^{-1}``, ``Ā = SAS^{-1}``, ``B̄ = SB``, ``C̄ = CS^{-1}`` (10.7),
(10.8), ``Ḡ_1``, ``Ḡ_2`` (10.14), (10.15) and their sum (10.13).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from ..kinds import MatrixAnswer, RationalFunctionAnswer, specs
from .base import Exercise, Part
from .ch09 import M0, T, cached_key, g, s, ss_fig96, t
from .equations import cite

__all__ = ["EXERCISES", "S_matrix", "transformed", "g_bar"]


def S_matrix() -> sp.Matrix:
    """The transform ``S`` of (10.6) (given in the text)."""
    return sp.Matrix([
        [1 / (M0 * g), (1 + 2 * T) / (M0 * g), T**2, T**2],
        [0, 1 / (M0 * g), 0, T**2],
        [0, 0, 1, 0],
        [0, 0, 0, 1],
    ])


@cache
def S_inverse() -> sp.Matrix:
    """Exercise 10.1: ``S^{-1}``."""
    return sp.simplify(S_matrix().inv())


@cache
def transformed() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """``(Ā, B̄, C̄) = (SAS^{-1}, SB, CS^{-1})`` of (10.7), (10.8)."""
    A, B, C = ss_fig96()
    S, Si = S_matrix(), S_inverse()
    return sp.simplify(S * A * Si), sp.simplify(S * B), sp.simplify(C * Si)


@cache
def g_bar() -> tuple[sp.Expr, sp.Expr]:
    """``Ḡ_1 = C̄_1(sI_2 - A_11)^{-1}B̄_1`` (10.14), ``Ḡ_2 = C̄_2(sI_2 - A_22)^{-1}B̄_2`` (10.15)."""
    Ab, Bb, Cb = transformed()
    out = []
    for sl in (slice(0, 2), slice(2, 4)):
        Aii = Ab[sl, sl]
        Gi = (Cb[:, sl] * (s * sp.eye(2) - Aii).inv() * Bb[sl, :])[0, 0]
        out.append(sp.factor(sp.cancel(Gi)))
    return out[0], out[1]


_MAT = specs("M_0", "g", "T", domain="positive")
_TF = RationalFunctionAnswer(symbols=specs("M_0", "g", "T", "s", domain="positive"))

EX10_1 = Exercise(
    10, 1, t("$S$ の逆行列", "Inverse of $S$"),
    t("(10.6) 式の行列 $S$ の逆行列を求めよ。（ヒント）$|X| \\neq 0$ のとき "
      "$\\begin{bmatrix} X & Y \\\\ 0 & I \\end{bmatrix}^{-1} = "
      "\\begin{bmatrix} X^{-1} & -X^{-1}Y \\\\ 0 & I \\end{bmatrix}$",
      "Find the inverse of the matrix $S$ of (10.6). (Hint) for $|X| \\neq 0$, "
      "$\\begin{bmatrix} X & Y \\\\ 0 & I \\end{bmatrix}^{-1} = "
      "\\begin{bmatrix} X^{-1} & -X^{-1}Y \\\\ 0 & I \\end{bmatrix}$."),
    (Part("Sinv", t("$S^{-1}$", "$S^{-1}$"), MatrixAnswer(symbols=_MAT),
          cached_key(S_inverse),
          appendix="[[M0g, -M0g(1+2T), -M0gT^2, 2M0gT^3], [0, M0g, 0, -M0gT^2], "
                   "[0,0,1,0], [0,0,0,1]]"),),
    "ch. 10.4, exercise 1; A.10",
    equations=cite("10.6"))

EX10_2 = Exercise(
    10, 2, t("座標変換 (10.5)", "The transform (10.5)"),
    t("(10.5) 式の座標変換 $z = Sx$ によって、(10.2), (10.3) 式の $A, B, C$ が (10.7), (10.8) "
      "式の $\\bar A, \\bar B, \\bar C$ に変換されることを示せ。（ヒント）$SAS^{-1} = \\bar A$"
      "（または $SA = \\bar AS$）, $SB = \\bar B$, $CS^{-1} = \\bar C$ を確認すればよい。"
      "$\\bar A, \\bar B, \\bar C$ を計算して答えよ。",
      "Show that the transform (10.5) $z = Sx$ takes $A, B, C$ of (10.2), (10.3) to "
      "$\\bar A, \\bar B, \\bar C$ of (10.7), (10.8). (Hint) check $SAS^{-1} = \\bar A$ "
      "(or $SA = \\bar AS$), $SB = \\bar B$, $CS^{-1} = \\bar C$. Compute and give "
      "$\\bar A, \\bar B, \\bar C$."),
    tuple(Part(pid, t(f"${tx}$", f"${tx}$"), MatrixAnswer(symbols=_MAT),
               cached_key(lambda i=i: transformed()[i]), appendix=app)
          for i, (pid, tx, app) in enumerate((
              ("Abar", "\\bar A = SAS^{-1}", "blockdiag(A11, A22)"),
              ("Bbar", "\\bar B = SB", "[1; 1; 0; 1/T^2]"),
              ("Cbar", "\\bar C = CS^{-1}", "[M0g, -M0g(1+2T), -M0gT^2, 2M0gT^3]")))),
    "ch. 10.4, exercise 2; A.10",
    equations=cite("10.2", "10.3", "10.5", "10.6"))

EX10_3 = Exercise(
    10, 3, t("$\\bar G_1(s), \\bar G_2(s)$", "$\\bar G_1(s), \\bar G_2(s)$"),
    t("(10.14), (10.15) 式の $\\bar G_1(s) = \\bar C_1(sI_2 - A_{11})^{-1}\\bar B_1$, "
      "$\\bar G_2(s) = \\bar C_2(sI_2 - A_{22})^{-1}\\bar B_2$ を計算せよ。",
      "Compute $\\bar G_1(s) = \\bar C_1(sI_2 - A_{11})^{-1}\\bar B_1$ and "
      "$\\bar G_2(s) = \\bar C_2(sI_2 - A_{22})^{-1}\\bar B_2$ of (10.14), (10.15)."),
    (Part("G1bar", t("$\\bar G_1(s)$", "$\\bar G_1(s)$"), _TF,
          cached_key(lambda: g_bar()[0]), appendix="M0g(1-2Ts)/s^2"),
     Part("G2bar", t("$\\bar G_2(s)$", "$\\bar G_2(s)$"), _TF,
          cached_key(lambda: g_bar()[1]), appendix="M0gT^2(2Ts+3)/(Ts+1)^2")),
    "ch. 10.4, exercise 3; A.10",
    equations=cite("10.2", "10.3", "10.7", "10.8"))

EX10_4 = Exercise(
    10, 4, t("(10.13) 式の確認", "Checking (10.13)"),
    t("(10.13) 式 $G(s) = G_1(s)G_2(s) = \\bar G_1(s) + \\bar G_2(s)$ を確認せよ。"
      "$\\bar G_1(s) + \\bar G_2(s)$ を通分・整理した結果を答えよ。",
      "Check (10.13): $G(s) = G_1(s)G_2(s) = \\bar G_1(s) + \\bar G_2(s)$. Give "
      "$\\bar G_1(s) + \\bar G_2(s)$ over a common denominator, simplified."),
    (Part("sum", t("$\\bar G_1(s) + \\bar G_2(s)$", "$\\bar G_1(s) + \\bar G_2(s)$"), _TF,
          cached_key(lambda: sp.factor(sp.cancel(g_bar()[0] + g_bar()[1]))),
          appendix="M0g/(s^2(Ts+1)^2) = G(s)"),),
    "ch. 10.4, exercise 4; A.10")

EXERCISES: tuple[Exercise, ...] = (EX10_1, EX10_2, EX10_3, EX10_4)
