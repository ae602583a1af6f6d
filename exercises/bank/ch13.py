"""Exercises of ch. 13 (water tank (2)): integrator + 2nd-order Padé dead time, mode
decomposition.

Keys are computed with sympy from (13.1), (13.2): ``G_2`` is split as (13.4)
``(b_1 s + b_0)/(s^2 + a_1 s + a_0) + d`` (polynomial division), realized as (13.5),
(13.6), and combined with ``G_1`` (13.7), (13.8) into (13.9), (13.10); ``X`` solves the
Sylvester equation (13.33), and ``Ã = SAS^{-1}``, ``B̃ = SB``, ``C̃ = CS^{-1}`` with ``S`` of
(13.11). :func:`tank_with_pade` is shared with ch. 14 (a first-order lag for ``G_1``).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from ..kinds import MatrixAnswer, specs
from .base import Exercise, Part
from .ch09 import abc_parts, cached_key, psym, s, t
from .equations import cite

__all__ = ["EXERCISES", "decoupled", "pade2", "sylvester_X", "tank_with_pade"]

L, k, T = psym("L k T")


def pade2() -> sp.Expr:
    """The 2nd-order Padé approximation ``G_2(s)`` of (13.2), (14.2)."""
    return (L**2 * s**2 - 6 * L * s + 12) / (L**2 * s**2 + 6 * L * s + 12)


def split_proper(G: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """``G = (b_1 s + b_0)/(s^2 + a_1 s + a_0) + d`` (13.4): returns ``(b1, b0, a1, a0, d)``."""
    d = sp.limit(G, s, sp.oo)
    num, den = sp.fraction(sp.cancel(G - d))
    den_c = sp.Poly(den, s).all_coeffs()
    num_c = sp.Poly(num, s).all_coeffs()
    if len(den_c) != 3 or len(num_c) > 2:
        raise ValueError("G must be a proper 2nd-order transfer function")
    lead = den_c[0]
    _, a1, a0 = (sp.simplify(c / lead) for c in den_c)
    b1, b0 = (sp.simplify(c / lead) for c in ([0] * (2 - len(num_c)) + num_c))
    return b1, b0, a1, a0, d


def tank_with_pade(alpha: sp.Expr, beta: sp.Expr
                   ) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """State equations of ``G_1 G_2`` with ``ẋ_1 = α x_1 + β u``, ``y = k x_1`` and ``G_2`` Padé.

    ``G_2``: ``ẋ_2 = [[0, 1], [-a_0, -a_1]] x_2 + [0; 1] v``, ``u = [b_0 b_1] x_2 + d v``
    (13.5), (13.6). Integrator (13.7): ``α = 0, β = 1``; lag (14.7): ``α = -1/T``, ``β = 1/T``.

    Returns
    -------
    (A, B, C) : sympy Matrix
        (13.9)/(13.10) or (14.9)/(14.10), ``x = [x_1; x_2]``.
    """
    b1, b0, a1, a0, d = split_proper(pade2())
    A22 = sp.Matrix([[0, 1], [-a0, -a1]])
    B2 = sp.Matrix([0, 1])
    C2 = sp.Matrix([[b0, b1]])
    A = sp.zeros(3, 3)
    A[0, 0] = alpha
    A[0, 1:] = beta * C2
    A[1:, 1:] = A22
    B = sp.Matrix([beta * d, B2[0], B2[1]])
    C = sp.Matrix([[k, 0, 0]])
    return sp.simplify(A), sp.simplify(B), C


def sylvester_X(A: sp.Matrix) -> sp.Matrix:
    """Solve ``-A_11 X + X A_22 + A_12 = 0`` (13.33) for ``X`` (1×2), ``A`` block-triangular."""
    X1, X2 = sp.symbols("X_1 X_2")
    X = sp.Matrix([[X1, X2]])
    eq = -A[0:1, 0:1] * X + X * A[1:, 1:] + A[0:1, 1:]
    sol = sp.solve(list(eq), [X1, X2], dict=True)[0]
    return sp.simplify(X.subs(sol))


def decoupled(A: sp.Matrix, B: sp.Matrix, C: sp.Matrix
              ) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """``(SAS^{-1}, SB, CS^{-1})`` with ``S = [[1, X], [0, I_2]]`` (13.11), (14.11)."""
    X = sylvester_X(A)
    S = sp.eye(3)
    S[0, 1:] = X
    Si = S.inv()
    return sp.simplify(S * A * Si), sp.simplify(S * B), sp.simplify(C * Si)


@cache
def ss13() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(13.9), (13.10)."""
    return tank_with_pade(sp.Integer(0), sp.Integer(1))


@cache
def ss13_tilde() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(13.12)–(13.15)."""
    return decoupled(*ss13())


_SYM = specs("L", "k", domain="positive")

EX13_1 = Exercise(
    13, 1, t("状態方程式 (13.9), (13.10)", "State equations (13.9), (13.10)"),
    t("(13.1) 式の $G(s) = G_1(s)G_2(s)$, $G_1(s) = \\frac{k}{s}$, "
      "$G_2(s) = \\frac{L^2s^2 - 6Ls + 12}{L^2s^2 + 6Ls + 12}$ に対応する状態方程式が "
      "(13.9), (13.10) 式となることを示せ。状態 $x = [x_1\\ x_2']'$（$x_1$: $G_1$ の状態、"
      "$x_2$: (13.5) の $G_2$ の状態）に対する $A, B, C$ を答えよ。",
      "Show that the state equations of $G(s) = G_1(s)G_2(s)$ (13.1), "
      "$G_1(s) = \\frac{k}{s}$, $G_2(s) = \\frac{L^2s^2 - 6Ls + 12}{L^2s^2 + 6Ls + 12}$, are "
      "(13.9), (13.10). Give $A, B, C$ for the state $x = [x_1\\ x_2']'$ ($x_1$: state of "
      "$G_1$, $x_2$: state of $G_2$ as in (13.5))."),
    abc_parts(ss13, _SYM, ("[[0,0,-12/L],[0,0,1],[0,-12/L^2,-6/L]]", "[1;0;1]", "[k 0 0]")),
    "ch. 13.4, exercise 1; A.13",
    equations=cite("13.4", "13.5", "13.6"))

EX13_2 = Exercise(
    13, 2, t("座標変換 (13.11)", "The transform (13.11)"),
    t("座標変換 (13.11) $z = Sx$, $S = \\begin{bmatrix} 1 & X \\\\ 0 & I_2 \\end{bmatrix}$, "
      "$X = [\\frac{12}{L}\\ 0]$ によって、状態方程式 (13.9), (13.10) が (13.12), (13.13) に"
      "変換されることを示せ。$\\tilde A, \\tilde B, \\tilde C$ を答えよ。",
      "Show that the transform (13.11) $z = Sx$, "
      "$S = \\begin{bmatrix} 1 & X \\\\ 0 & I_2 \\end{bmatrix}$, $X = [\\frac{12}{L}\\ 0]$, "
      "takes (13.9), (13.10) to (13.12), (13.13). Give $\\tilde A, \\tilde B, \\tilde C$."),
    abc_parts(ss13_tilde, _SYM,
              ("[[0,0,0],[0,0,1],[0,-12/L^2,-6/L]]", "[1;0;1]", "[k, -12k/L, 0]"),
              names=("Atilde", "Btilde", "Ctilde"),
              tex=("\\tilde A", "\\tilde B", "\\tilde C")),
    "ch. 13.4, exercise 2; A.13",
    equations=cite("13.9", "13.10"))

EX13_3 = Exercise(
    13, 3, t("シルベスター方程式 (13.33)", "Sylvester equation (13.33)"),
    t("一般に、$A_{11}$ と $A_{22}$ が共通の固有値を持たないブロック上三角行列 "
      "$A = \\begin{bmatrix} A_{11} & A_{12} \\\\ 0 & A_{22} \\end{bmatrix}$ をブロック対角行列 "
      "$\\tilde A = \\begin{bmatrix} A_{11} & 0 \\\\ 0 & A_{22} \\end{bmatrix}$ に変換する座標変換"
      "行列 $S$ は $S = \\begin{bmatrix} I & X \\\\ 0 & I \\end{bmatrix}$ と表され、$X$ は次の"
      "シルベスター方程式の解として求まる。$-A_{11}X + XA_{22} + A_{12} = 0$ (13.33)。"
      "(13.33) 式を解くことによって、(13.11) 式の $X$ を求めよ。",
      "In general, the transform $S = \\begin{bmatrix} I & X \\\\ 0 & I \\end{bmatrix}$ that "
      "takes a block upper-triangular $A = \\begin{bmatrix} A_{11} & A_{12} \\\\ 0 & A_{22} "
      "\\end{bmatrix}$ ($A_{11}$, $A_{22}$ without common eigenvalues) to the block-diagonal "
      "$\\tilde A = \\begin{bmatrix} A_{11} & 0 \\\\ 0 & A_{22} \\end{bmatrix}$ has $X$ solving "
      "the Sylvester equation $-A_{11}X + XA_{22} + A_{12} = 0$ (13.33). Find $X$ of (13.11) "
      "by solving (13.33)."),
    (Part("X", t("$X$ ($1\\times 2$)", "$X$ ($1\\times 2$)"),
          MatrixAnswer(symbols=specs("L", domain="positive")),
          cached_key(lambda: sylvester_X(ss13()[0])),
          appendix="[12/L, 0]"),),
    "ch. 13.4, exercise 3; A.13",
    equations=cite("13.9"))

EXERCISES: tuple[Exercise, ...] = (EX13_1, EX13_2, EX13_3)
