"""Chapter 2 exercises (mode decomposition for the RC plant, 2.4 演習問題; answers A.2).

The state equations (2.5)(2.6) are built by sympy from :math:`G(s) = G_1(s)G_2(s)` of (2.1)
via the partial-fraction form (2.2); the transform of (2.7) is found as the upper unitriangular
:math:`S` that diagonalizes :math:`A`; (2.8)(2.9) follow as :math:`SAS^{-1}, SB, CS^{-1}`; the
gain (2.10) is solved from the pole condition of the :math:`z_1` subsystem. Chapter 6 reuses
these helpers for the cart with :math:`G_1(s) = k/s`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from sims.params import Text

from ..kinds import ExpressionAnswer, MatrixAnswer, specs
from ..parser import SymbolSpec
from .base import Exercise, Part
from .equations import cite

__all__ = ["EXERCISES", "ModalDesign", "first_order_form", "modal_design", "pade1",
           "series_state_space"]

s = sp.Symbol("s")
T, L, k = sp.symbols("T L k", positive=True)
p_1 = sp.Symbol("p_1", negative=True)

P1_SPEC = SymbolSpec("p_1", domain="real", sample=(-3.0, -0.3))
"""The specified pole :math:`p_1 < 0` (sampled negative)."""


def pade1(Ld: sp.Expr) -> sp.Expr:
    """First-order Padé approximation (1.11) of :math:`e^{-L s}`."""
    return (1 - Ld * s / 2) / (1 + Ld * s / 2)


def first_order_form(G: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Constants of the form (2.2) :math:`G(s) = \\frac{b_0}{s + a_0} + d`.

    Parameters
    ----------
    G : sympy.Expr
        A first-order proper rational function of ``s``.

    Returns
    -------
    (a0, b0, d) : tuple of sympy.Expr
    """
    d = sp.limit(G, s, sp.oo)
    num, den = sp.fraction(sp.cancel(sp.together(G - d)))
    pden = sp.Poly(den, s)
    if pden.degree() != 1 or sp.Poly(num, s).degree() > 0:
        raise ValueError("G must be first order")
    lc = pden.LC()
    return sp.cancel(pden.coeff_monomial(1) / lc), sp.cancel(num / lc), d


def series_state_space(G1: sp.Expr, G2: sp.Expr
                       ) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """State equations of :math:`G_1(s) G_2(s)` with :math:`x = [x_1, x_2]'` as in (2.3)–(2.6).

    :math:`G_2` (input :math:`u`) is realized as (2.3)(2.4) :math:`\\dot x_2 = -a_0 x_2 + u`,
    :math:`y_2 = b_0 x_2 + d u`; :math:`G_1 = b_1/(s + a_1)` (input :math:`y_2`) as
    :math:`\\dot x_1 = -a_1 x_1 + y_2`, :math:`y = b_1 x_1`.

    Returns
    -------
    (A, B, C) : sympy Matrices (2×2, 2×1, 1×2)
    """
    a0, b0, d = first_order_form(G2)
    a1, b1, d1 = first_order_form(G1)
    if d1 != 0:
        raise ValueError("G1 must be strictly proper")
    x1, x2, u = sp.symbols("x_1 x_2 u")
    y2 = b0 * x2 + d * u
    rhs = [-a1 * x1 + y2, -a0 * x2 + u]
    A, _ = sp.linear_eq_to_matrix([sp.expand(r.subs(u, 0)) for r in rhs], [x1, x2])
    B = sp.Matrix([[sp.diff(r, u)] for r in rhs])
    C, _ = sp.linear_eq_to_matrix([b1 * x1], [x1, x2])
    return sp.simplify(A), B, C


@dataclass(frozen=True)
class ModalDesign:
    """Results of the mode decomposition of a 2-state plant (2.5)–(2.10) / (6.7)–(6.12)."""

    A: sp.Matrix
    B: sp.Matrix
    C: sp.Matrix
    S_mat: sp.Matrix
    S_inv: sp.Matrix
    At: sp.Matrix
    Bt: sp.Matrix
    Ct: sp.Matrix
    F1: sp.Expr


def modal_design(G1: sp.Expr, G2: sp.Expr) -> ModalDesign:
    """State equations, diagonalizing transform and :math:`z_1` pole-placement gain.

    :math:`S = \\begin{bmatrix}1 & \\sigma\\\\ 0 & 1\\end{bmatrix}` with :math:`\\sigma` solved
    from :math:`(SAS^{-1})_{12} = 0` (this is (2.7) / (6.9)); :math:`F_1` from
    :math:`\\tilde A_{11} + \\tilde B_1 F_1 = p_1` (the closed :math:`z_1` loop of (2.10)/(6.12)).
    """
    A, B, C = series_state_space(G1, G2)
    sigma = sp.Symbol("sigma")
    Sg = sp.Matrix([[1, sigma], [0, 1]])
    cond = sp.simplify((Sg * A * Sg.inv())[0, 1])
    sig = sp.solve(cond, sigma)
    if len(sig) != 1:
        raise ValueError("no unique diagonalizing transform")
    Sm = sp.simplify(Sg.subs(sigma, sig[0]))
    Si = sp.simplify(Sm.inv())
    At = sp.simplify(Sm * A * Si)
    Bt = sp.simplify(Sm * B)
    Ct = sp.simplify(C * Si)
    F = sp.Symbol("F_1")
    F1 = sp.solve(sp.Eq(At[0, 0] + Bt[0, 0] * F, p_1), F)[0]
    return ModalDesign(A, B, C, Sm, Si, At, Bt, Ct, sp.factor(F1))


@functools.cache
def design() -> ModalDesign:
    """Chapter 2: :math:`G_1 = k/(Ts+1)`, :math:`G_2` = (1.11) with delay :math:`L`."""
    return modal_design(k / (T * s + 1), pade1(L))


def _mat(symbols: tuple[str, ...] = ("T", "L", "k"), oriented: bool = False) -> MatrixAnswer:
    return MatrixAnswer(symbols=specs(*symbols, domain="positive"), orientation_matters=oriented)


EX2_1 = Exercise(
    chapter=2, number=1,
    title=Text("状態方程式 (2.5), (2.6)", "State equations (2.5), (2.6)"),
    statement=Text(
        "(2.1) 式の $G(s) = G_1(s)G_2(s)$, $G_1(s) = \\frac{k}{Ts+1}$, "
        "$G_2(s) = \\frac{1-\\frac{1}{2}Ls}{1+\\frac{1}{2}Ls}$ に対応する状態方程式が (2.5), (2.6) "
        "式となることを示せ. ただし $x = [x_1\\ x_2]'$ で, $x_1$ は $G_1(s)$ の状態, $x_2$ は "
        "$G_2(s)$ の状態 ((2.3), (2.4) 式) とする.",
        "Show that the state equations of $G(s) = G_1(s)G_2(s)$ in (2.1), "
        "$G_1(s) = \\frac{k}{Ts+1}$, $G_2(s) = \\frac{1-\\frac{1}{2}Ls}{1+\\frac{1}{2}Ls}$, are "
        "(2.5), (2.6), with $x = [x_1\\ x_2]'$: $x_1$ the state of $G_1(s)$, $x_2$ that of "
        "$G_2(s)$ as in (2.3), (2.4)."),
    parts=(
        Part("a", Text("$\\dot x = Ax + Bu$ の $A$ を答えよ.", "Give $A$ of $\\dot x = Ax + Bu$."),
             _mat(), key=lambda v: design().A,
             appendix="A = [[-1/T, 4/L], [0, -2/L]] (A.2 prints 4/T in the x1 row: typo)"),
        Part("b", Text("$B$ を（列ベクトルで）答えよ.", "Give $B$ (a column vector)."),
             _mat(oriented=True), key=lambda v: design().B, appendix="B = [-1; 1]"),
        Part("c", Text("$y = Cx$ の $C$ を（行ベクトルで）答えよ.",
                       "Give $C$ of $y = Cx$ (a row vector)."),
             _mat(oriented=True), key=lambda v: design().C, appendix="C = [k/T, 0]"),
    ),
    source="ch. 2.4, exercise 1; A.2",
    equations=cite("2.2", "2.3", "2.4"),
)

EX2_2 = Exercise(
    chapter=2, number=2,
    title=Text("座標変換 (2.7) による対角化", "Diagonalization by the transform (2.7)"),
    statement=Text(
        "(2.7) 式の座標変換 $z = Sx$, $S = \\begin{bmatrix} 1 & \\frac{4T}{2T-L} \\\\ 0 & 1 "
        "\\end{bmatrix}$ によって, 状態方程式 (2.5), (2.6) 式が (2.8), (2.9) 式に変換される"
        "ことを示せ.",
        "Show that the transform (2.7) $z = Sx$, $S = \\begin{bmatrix} 1 & \\frac{4T}{2T-L} "
        "\\\\ 0 & 1 \\end{bmatrix}$ turns the state equations (2.5), (2.6) into (2.8), (2.9)."),
    parts=(
        Part("a", Text("$S^{-1}$ を答えよ.", "Give $S^{-1}$."), _mat(),
             key=lambda v: design().S_inv, appendix="S^-1 = [[1, -4T/(2T-L)], [0, 1]]"),
        Part("b", Text("$\\tilde A = SAS^{-1}$ を答えよ.", "Give $\\tilde A = SAS^{-1}$."),
             _mat(), key=lambda v: design().At, appendix="[[-1/T, 0], [0, -2/L]]"),
        Part("c", Text("$\\tilde B = SB$ を答えよ.", "Give $\\tilde B = SB$."),
             _mat(oriented=True), key=lambda v: design().Bt,
             appendix="[(2T+L)/(2T-L); 1]"),
        Part("d", Text("$\\tilde C = CS^{-1}$ を答えよ.", "Give $\\tilde C = CS^{-1}$."),
             _mat(oriented=True), key=lambda v: design().Ct,
             appendix="[k/T, -4k/(2T-L)]"),
    ),
    source="ch. 2.4, exercise 2; A.2",
    equations=cite("2.5", "2.6"),
)

EX2_3 = Exercise(
    chapter=2, number=3,
    title=Text("$z_1$ 部分系の極配置 (2.10)", "Pole placement of the $z_1$ subsystem (2.10)"),
    statement=Text(
        "$z_1$ 部分系の極を指定極 $p_1$ に配置する状態フィードバック制御が (2.10) 式となる"
        "ことを示せ. ($u = F_1 z_1$)",
        "Show that the state feedback $u = F_1 z_1$ placing the pole of the $z_1$ subsystem "
        "at the specified pole $p_1$ is (2.10)."),
    parts=(
        Part("1", Text("$F_1$ を $T, L, p_1$ で答えよ.", "Give $F_1$ in $T, L, p_1$."),
             ExpressionAnswer(symbols=specs("T", "L", P1_SPEC, domain="positive")),
             key=lambda v: design().F1, appendix="F1 = (2T-L)/(2T+L) (p1 + 1/T)"),
    ),
    source="ch. 2.4, exercise 3; A.2",
    equations=cite("2.8"),
)

EXERCISES: tuple[Exercise, ...] = (EX2_1, EX2_2, EX2_3)
