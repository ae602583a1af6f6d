"""Chapter 6 exercises (mode decomposition for the cart with input delay, 6.4 演習問題; A.6).

Same construction as chapter 2 (:func:`exercises.bank.ch02.modal_design`) with
:math:`G_1(s) = k/s` (6.2): (6.7)(6.8) from :math:`G(s)`, the transform (6.9) as the
unitriangular diagonalizing :math:`S`, (6.10)(6.11), and :math:`F_1 = p_1` (6.12).
"""

from __future__ import annotations

import functools

import sympy as sp

from sims.params import Text

from ..kinds import ExpressionAnswer, MatrixAnswer, specs
from .base import Exercise, Part
from .ch02 import P1_SPEC, L, ModalDesign, k, modal_design, pade1, s
from .equations import cite

__all__ = ["EXERCISES", "design"]


@functools.cache
def design() -> ModalDesign:
    """Chapter 6: :math:`G_1 = k/s`, :math:`G_2` = first-order Padé of :math:`e^{-Ls}` (6.2)."""
    return modal_design(k / s, pade1(L))


def _mat(oriented: bool = False) -> MatrixAnswer:
    return MatrixAnswer(symbols=specs("L", "k", domain="positive"), orientation_matters=oriented)


EX6_1 = Exercise(
    chapter=6, number=1,
    title=Text("状態方程式 (6.7), (6.8)", "State equations (6.7), (6.8)"),
    statement=Text(
        "(6.1) 式の $G(s) = G_1(s)G_2(s)$, $G_1(s) = \\frac{k}{s}$, "
        "$G_2(s) = \\frac{1-\\frac{1}{2}Ls}{1+\\frac{1}{2}Ls}$ に対応する状態方程式が (6.7), "
        "(6.8) 式となることを示せ. ただし $x = [x_1\\ x_2]'$ で, $x_1$ は $G_1(s)$ の状態, "
        "$x_2$ は $G_2(s)$ の状態 ((6.5), (6.6) 式), 入力は $v$ とする.",
        "Show that the state equations of $G(s) = G_1(s)G_2(s)$ in (6.1), "
        "$G_1(s) = \\frac{k}{s}$, $G_2(s) = \\frac{1-\\frac{1}{2}Ls}{1+\\frac{1}{2}Ls}$, are "
        "(6.7), (6.8), with $x = [x_1\\ x_2]'$ ($x_1$: state of $G_1$, $x_2$: state of $G_2$ "
        "as in (6.5), (6.6)) and input $v$."),
    parts=(
        Part("a", Text("$\\dot x = Ax + Bv$ の $A$ を答えよ.", "Give $A$ of $\\dot x = Ax + Bv$."),
             _mat(), key=lambda v: design().A, appendix="[[0, 4/L], [0, -2/L]]"),
        Part("b", Text("$B$ を（列ベクトルで）答えよ.", "Give $B$ (a column vector)."),
             _mat(True), key=lambda v: design().B, appendix="[-1; 1]"),
        Part("c", Text("$y = Cx$ の $C$ を（行ベクトルで）答えよ.",
                       "Give $C$ of $y = Cx$ (a row vector)."),
             _mat(True), key=lambda v: design().C, appendix="[k, 0]"),
    ),
    source="ch. 6.4, exercise 1; A.6",
    equations=cite("6.4", "6.5", "6.6"),
    scenarios=("fig6.4", "fig6.5"),
)

EX6_2 = Exercise(
    chapter=6, number=2,
    title=Text("座標変換 (6.9) による対角化", "Diagonalization by the transform (6.9)"),
    statement=Text(
        "座標変換 (6.9) $z = Sx$, $S = \\begin{bmatrix} 1 & 2 \\\\ 0 & 1 \\end{bmatrix}$ に"
        "よって, 状態方程式 (6.7), (6.8) が (6.10), (6.11) に変換されることを示せ.",
        "Show that the transform (6.9) $z = Sx$, $S = \\begin{bmatrix} 1 & 2 \\\\ 0 & 1 "
        "\\end{bmatrix}$ turns the state equations (6.7), (6.8) into (6.10), (6.11)."),
    parts=(
        Part("a", Text("$S^{-1}$ を答えよ.", "Give $S^{-1}$."),
             _mat(), key=lambda v: design().S_inv, appendix="S^-1 = [[1, -2], [0, 1]]"),
        Part("b", Text("$\\tilde A = SAS^{-1}$ を答えよ.", "Give $\\tilde A = SAS^{-1}$."),
             _mat(), key=lambda v: design().At, appendix="(6.10): [[0, 0], [0, -2/L]]"),
        Part("c", Text("$\\tilde B = SB$ を答えよ.", "Give $\\tilde B = SB$."),
             _mat(True), key=lambda v: design().Bt, appendix="(6.10): [1; 1]"),
        Part("d", Text("$\\tilde C = CS^{-1}$ を答えよ.", "Give $\\tilde C = CS^{-1}$."),
             _mat(True), key=lambda v: design().Ct, appendix="(6.11): [k, -2k]"),
    ),
    source="ch. 6.4, exercise 2; A.6",
    equations=cite("6.7", "6.8"),
    scenarios=("fig6.5",),
)

EX6_3 = Exercise(
    chapter=6, number=3,
    title=Text("$z_1$ 部分系の極配置 (6.12)", "Pole placement of the $z_1$ subsystem (6.12)"),
    statement=Text(
        "$z_1$ 部分系の極を指定極 $p_1$ に配置する状態フィードバック制御が (6.12) 式となる"
        "ことを示せ. ($v_l = F_1 z_1$)",
        "Show that the state feedback $v_l = F_1 z_1$ placing the pole of the $z_1$ subsystem "
        "at the specified pole $p_1$ is (6.12)."),
    parts=(
        Part("1", Text("$F_1$ を答えよ.", "Give $F_1$."),
             ExpressionAnswer(symbols=specs("L", "k", P1_SPEC, domain="positive")),
             key=lambda v: sp.simplify(design().F1), appendix="F1 = p1"),
    ),
    source="ch. 6.4, exercise 3; A.6",
    equations=cite("6.10"),
    scenarios=("fig6.5",),
)

EXERCISES: tuple[Exercise, ...] = (EX6_1, EX6_2, EX6_3)
