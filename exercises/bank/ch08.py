"""Chapter 8 exercises (IP-type and IMC servo for the pendulum, 8.4 演習問題; answers A.8).

The determinant (8.14) is computed from :math:`A, B, C` of (7.11) (built in
:mod:`.ch07`); the block diagram of (8.4) is a self-check with the state equations as the
model answer; :math:`r_f(t)` and :math:`\\dot r_f(t)` are the inverse Laplace transform
(partial fractions, simple poles) of :math:`\\frac{1}{T_0 s + 1}\\cdot\\frac{2a_0}{s}` (8.15).
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from sims.params import Text

from ..kinds import ExpressionAnswer, FunctionOfTAnswer, SelfCheckAnswer, specs
from .base import Exercise, Part, Variant
from .ch07 import pendulum_state_space, s
from .equations import cite

__all__ = ["EXERCISES", "augmented_system", "inverse_laplace_simple", "servo_determinant",
           "step_response"]

t = sp.Symbol("t", nonnegative=True)


@functools.cache
def servo_determinant() -> sp.Expr:
    """:math:`\\begin{vmatrix} A & B \\\\ -C & 0 \\end{vmatrix}` of (8.14) for (7.11)."""
    A, B, C = pendulum_state_space()
    M = sp.BlockMatrix([[A, B], [-C, sp.zeros(1, 1)]]).as_explicit()
    return sp.factor(M.det())


@functools.cache
def augmented_system() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]:
    """:math:`A_a, B_a, B_r, C_a` of (8.4)(8.5) from (7.11) and the integrator (8.2)."""
    A, B, C = pendulum_state_space()
    Aa = sp.BlockMatrix([[A, sp.zeros(4, 1)], [-C, sp.zeros(1, 1)]]).as_explicit()
    Ba = B.col_join(sp.zeros(1, 1))
    Br = sp.zeros(4, 1).col_join(sp.ones(1, 1))
    Ca = C.row_join(sp.zeros(1, 1))
    return Aa, Ba, Br, Ca


def _block_diagram_answer(v: Variant) -> str:
    """TeX of the scalar state equations of (8.4), one integrator per state."""
    Aa, Ba, Br, _ = augmented_system()
    x1, x2, x3, x4, xi, vv, rf = sp.symbols("x_1 x_2 x_3 x_4 x_i v r_f")
    xa = sp.Matrix([x1, x2, x3, x4, xi])
    rhs = Aa * xa + Ba * vv + Br * rf
    lines = [rf"\dot {sp.latex(xk)} = {sp.latex(e)}" for xk, e in zip(xa, rhs,
                                                                                 strict=True)]
    return r",\quad ".join(lines) + (
        r"\quad(\text{five integrators } \tfrac{1}{s}\text{ with outputs } x_1 = q, x_2 = "
        r"\dot q, x_3 = r, x_4 = u_1, x_i)")


def inverse_laplace_simple(F: sp.Expr) -> sp.Expr:
    """Inverse Laplace transform of a strictly proper rational :math:`F(s)` with simple poles.

    Each partial fraction :math:`c/(s - p)` becomes :math:`c e^{pt}` (:math:`t \\ge 0`).
    """
    out = sp.Integer(0)
    for term in sp.Add.make_args(sp.apart(sp.cancel(F), s)):
        num, den = sp.fraction(sp.factor(term))
        pd = sp.Poly(den, s)
        if pd.degree() != 1 or num.has(s):
            raise ValueError("only simple poles are supported")
        p = -pd.coeff_monomial(1) / pd.LC()
        out += num / pd.LC() * sp.exp(p * t)
    return out


def _exact(x: float) -> sp.Rational:
    return sp.Rational(round(x * 10_000), 10_000)


@functools.cache
def step_response(T0: float, a0: float) -> tuple[sp.Expr, sp.Expr]:
    """:math:`r_f(t)` and :math:`\\dot r_f(t)` for :math:`r_0(t) = 2a_0` through (8.15)."""
    r_f = inverse_laplace_simple(1 / (_exact(T0) * s + 1) * 2 * _exact(a0) / s)
    return sp.expand(r_f), sp.expand(sp.diff(r_f, t))


def _ex83_variants(rng: np.random.Generator) -> dict[str, float]:
    return {"T_0": float(rng.choice((0.1, 0.2, 0.25, 0.4, 0.5))),
            "a_0": float(rng.choice((0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5)))}


EX8_1 = Exercise(
    chapter=8, number=1,
    title=Text("原点に零点を持たない条件 (8.14)", "No zero at the origin: condition (8.14)"),
    statement=Text(
        "(8.1) 式の $G(s) = -\\frac{\\omega_n^2}{(Ts+1)^2(s^2-\\omega_n^2)}$ は原点に零点を"
        "持たない. $G(s)$ の状態方程式を $\\dot x(t) = Ax(t) + Bv(t),\\ q(t) = Cx(t)$ とすると, "
        "$G(s)$ が原点に零点を持たない条件は $\\begin{vmatrix} A & B \\\\ -C & 0 "
        "\\end{vmatrix} \\neq 0$ (8.14) に等しいことが知られている [20]. (8.14) 式を確認せよ.",
        "$G(s) = -\\frac{\\omega_n^2}{(Ts+1)^2(s^2-\\omega_n^2)}$ of (8.1) has no zero at the "
        "origin. With its state equations $\\dot x = Ax + Bv$, $q = Cx$ ((7.11)), this is known "
        "to be equivalent to $\\begin{vmatrix} A & B \\\\ -C & 0 \\end{vmatrix} \\neq 0$ (8.14) "
        "[20]. Check (8.14)."),
    parts=(
        Part("1", Text("行列式の値を $\\omega_n, T$ で答えよ.",
                       "Give the value of the determinant in $\\omega_n, T$."),
             ExpressionAnswer(symbols=specs("omega_n", "T", domain="positive")),
             key=lambda v: servo_determinant(),
             appendix="omega_n^2/T^2"),
    ),
    source="ch. 8.4, exercise 1; A.8",
)

EX8_2 = Exercise(
    chapter=8, number=2,
    title=Text("(8.4) 式のブロック線図", "Block diagram of (8.4)"),
    statement=Text(
        "(8.4) 式の状態方程式に対応するブロック線図を描け.",
        "Draw the block diagram of the state equation (8.4)."),
    parts=(
        Part("1", Text("ブロック線図を描き, 模範解答と比べよ（自己採点）.",
                       "Draw the diagram and compare it with the model answer (self-check)."),
             SelfCheckAnswer(), key=_block_diagram_answer,
             appendix="図 A.2 (diagram only)",
             model_answer=Text(
                 "積分器 $\\frac{1}{s}$ を 5 個並べ, 出力を $x_1 = q, x_2 = \\dot q, x_3 = r, "
                 "x_4 = u_1, x_i$ とする. 入力側を $\\dot x_1 = x_2$, "
                 "$\\dot x_2 = \\omega_n^2(x_1 - x_3)$, $\\dot x_3 = -\\frac{2}{T}x_3 + x_4$, "
                 "$\\dot x_4 = \\frac{1}{T^2}(v - x_3)$, $\\dot x_i = r_f - x_1$ となるように"
                 "加え合わせ点とゲインで結ぶ (図 A.2).",
                 "Five integrators $\\frac{1}{s}$ with outputs $x_1 = q, x_2 = \\dot q, "
                 "x_3 = r, x_4 = u_1, x_i$; connect their inputs with summing points and gains "
                 "so that $\\dot x_1 = x_2$, $\\dot x_2 = \\omega_n^2(x_1 - x_3)$, "
                 "$\\dot x_3 = -\\frac{2}{T}x_3 + x_4$, $\\dot x_4 = \\frac{1}{T^2}(v - x_3)$, "
                 "$\\dot x_i = r_f - x_1$ (fig. A.2).")),
    ),
    source="ch. 8.4, exercise 2; A.8",
    equations=cite("8.3", "8.4", "8.5"),
)

EX8_3 = Exercise(
    chapter=8, number=3,
    title=Text("目標値生成系のステップ応答", "Step response of the reference generator"),
    statement=Text(
        "図 8.6 のブロック線図において, $N = 1$ (飽和要素がない) のときの伝達関数は "
        "$\\frac{r_f(s)}{r_0(s)} = \\frac{1}{T_0 s + 1}$ (8.15) である. ステップ入力 "
        "$r_0(t) = 2a_0,\\ t \\geq 0$ に対するこの系の応答 $r_f(t)$ とその時間微分 "
        "$\\dot r_f(t)$ を求めよ. ただし, $T_0 = {T_0}$ [s], $a_0 = {a_0}$ [m] とする.",
        "In fig. 8.6 with $N = 1$ (no saturation) the transfer function is "
        "$\\frac{r_f(s)}{r_0(s)} = \\frac{1}{T_0 s + 1}$ (8.15). Find the response $r_f(t)$ to "
        "the step $r_0(t) = 2a_0,\\ t \\geq 0$ and its derivative $\\dot r_f(t)$, for "
        "$T_0 = {T_0}$ s and $a_0 = {a_0}$ m."),
    parts=(
        Part("a", Text("$r_f(t)$ [m] を $t$ の式で答えよ.", "Give $r_f(t)$ [m] in $t$."),
             FunctionOfTAnswer(symbols=specs("t"), rel_tol=1e-4, abs_tol=1e-9),
             key=lambda v: step_response(v["T_0"], v["a_0"])[0],
             appendix="0.6 (1 - e^{-5t})"),
        Part("b", Text("$\\dot r_f(t)$ [m/s] を $t$ の式で答えよ.",
                       "Give $\\dot r_f(t)$ [m/s] in $t$."),
             FunctionOfTAnswer(symbols=specs("t"), rel_tol=1e-4, abs_tol=1e-9),
             key=lambda v: step_response(v["T_0"], v["a_0"])[1],
             appendix="3 e^{-5t}"),
    ),
    source="ch. 8.4, exercise 3; A.8",
    variants=_ex83_variants,
    lecture_variant={"T_0": 0.2, "a_0": 0.3},
)

EXERCISES: tuple[Exercise, ...] = (EX8_1, EX8_2, EX8_3)
