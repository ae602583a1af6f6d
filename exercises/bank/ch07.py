"""Chapter 7 exercises (inverted pendulum, two-stage design, 7.4 演習問題; answers A.7).

Everything is solved by sympy from the lecture's equations: :math:`G_2(s)` from the IP loop
of fig. 7.3 (compensated cart :math:`\\dot r = v_0`, IP law with (5.15)); :math:`A, B, C` of
(7.11)(7.12) from the linearized pendulum (7.3)–(7.6) and the loop of fig. 7.3 in the state
(7.10); :math:`F_\\rho` (7.18) from the Riccati equation (7.19) (positive-definite root);
the observer gain :math:`K` from the characteristic polynomial of :math:`A_u - KC_u`.
"""

from __future__ import annotations

import functools

import sympy as sp

from sims.params import Text

from ..kinds import MatrixAnswer, RationalFunctionAnswer, specs
from .base import Exercise, Part

__all__ = ["EXERCISES", "compensated_cart", "lqr_gain", "observer_gain", "pendulum_plant",
           "pendulum_state_space"]

s = sp.Symbol("s")
omega_n, T, rho = sp.symbols("omega_n T rho", positive=True)

A_u = sp.Matrix([[0, 1], [omega_n**2, 0]])
B_u = sp.Matrix([[0], [-omega_n**2]])
C_u = sp.Matrix([[1, 0]])
"""The :math:`G_1(s)` subsystem (7.16)(7.17)."""


@functools.cache
def compensated_cart() -> sp.Expr:
    """:math:`G_2(s) = r/v` of fig. 7.3 (gives (7.8)).

    Block equations: cart after velocity feedback and gain compensation :math:`r = v_0/s`
    (5.1); IP controller :math:`v_0 = -F_1 r + u_1`, :math:`u_1 = \\frac{F_0}{s}(v - r)`
    (5.13) with :math:`F_0 = 1/T^2`, :math:`F_1 = 2/T` (5.15).
    """
    r, v0, u1, v = sp.symbols("r v_0 u_1 v")
    F0, F1 = 1 / T**2, 2 / T
    sol = sp.solve([sp.Eq(r, v0 / s), sp.Eq(v0, -F1 * r + u1), sp.Eq(u1, F0 / s * (v - r))],
                   [r, v0, u1], dict=True)[0]
    return sp.factor(sp.cancel(sol[r] / v))


@functools.cache
def pendulum_state_space() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """:math:`A, B, C` of (7.11)(7.12) for :math:`x = [q, \\dot q, r, u_1]'` (7.10).

    :math:`\\ddot q = \\ddot r + L\\ddot\\theta` with the linearized (7.3)
    :math:`\\ddot\\theta = \\frac{g}{L}\\theta - \\frac{1}{L}\\ddot r`,
    :math:`\\theta = (q - r)/L` (7.4) and :math:`g = \\omega_n^2 L` (7.5); the cart loop of
    fig. 7.3 in time domain: :math:`\\dot r = u_1 - \\frac{2}{T}r`,
    :math:`\\dot u_1 = \\frac{1}{T^2}(v - r)`.
    """
    q, qd, r, u1, v, rdd, Lp = sp.symbols("q qdot r u_1 v rddot L_p")
    g = omega_n**2 * Lp
    theta = (q - r) / Lp
    thetadd = g / Lp * theta - rdd / Lp  # (7.3)
    qdd = sp.simplify(rdd + Lp * thetadd)  # (7.6): r'' cancels
    if qdd.has(rdd) or qdd.has(Lp):
        raise ArithmeticError("(7.6) did not reduce to omega_n^2 (q - r)")
    rhs = [qd, qdd, u1 - 2 / T * r, (v - r) / T**2]
    xs = [q, qd, r, u1]
    A, _ = sp.linear_eq_to_matrix([sp.expand(e.subs(v, 0)) for e in rhs], xs)
    B = sp.Matrix([[sp.diff(e, v)] for e in rhs])
    C, _ = sp.linear_eq_to_matrix([q], xs)
    return A, B, C


@functools.cache
def pendulum_plant() -> sp.Expr:
    """:math:`q/v = C(sI - A)^{-1}B` of (7.11)(7.12) (equals (7.9))."""
    A, B, C = pendulum_state_space()
    return sp.factor(sp.cancel((C * (s * sp.eye(4) - A).inv() * B)[0, 0]))


def _positive_root(roots: list[sp.Expr]) -> sp.Expr:
    """The root that is positive (checked at a sample point of the positive symbols)."""
    pt = {omega_n: sp.Rational(13, 10), rho: sp.Rational(7, 10)}
    pos = [r for r in roots if r.subs(pt).is_positive]
    if len(pos) != 1:
        raise ArithmeticError(f"expected one positive root, got {roots}")
    return pos[0]


@functools.cache
def riccati_solution() -> sp.Matrix:
    """Positive-definite solution :math:`P` of (7.19) for (7.16)(7.17) and :math:`\\rho`."""
    p11, p12, p22 = sp.symbols("p_11 p_12 p_22", real=True)
    P = sp.Matrix([[p11, p12], [p12, p22]])
    ric = A_u.T * P + P * A_u + rho * C_u.T * C_u - P * B_u * B_u.T * P
    v12 = _positive_root(sp.solve(ric[0, 0], p12))  # ① (p12 > 0)
    v22 = _positive_root(sp.solve(ric[1, 1].subs(p12, v12), p22))  # ② (p22 > 0)
    v11 = sp.solve(ric[0, 1].subs({p12: v12, p22: v22}), p11)[0]  # ③
    return sp.simplify(P.subs({p11: v11, p12: v12, p22: v22}))


@functools.cache
def lqr_gain() -> sp.Matrix:
    """:math:`F_\\rho = B_u' P` of (7.18)."""
    return sp.simplify(B_u.T * riccati_solution())


@functools.cache
def lqr_gain_limit() -> sp.Matrix:
    """:math:`F_0 = \\lim_{\\rho\\to 0} F_\\rho` (7.20)."""
    return lqr_gain().applyfunc(lambda e: sp.limit(e, rho, 0))


@functools.cache
def observer_gain() -> sp.Matrix:
    """:math:`K = [k_1; k_2]` with :math:`|sI - (A_u - KC_u)| = (s + \\omega_n)^2` (A.7 4)."""
    k1, k2 = sp.symbols("k_1 k_2")
    K = sp.Matrix([[k1], [k2]])
    char = sp.Poly((s * sp.eye(2) - (A_u - K * C_u)).det(), s)
    want = sp.Poly((s + omega_n) ** 2, s)
    sol = sp.solve([a - b for a, b in zip(char.all_coeffs(), want.all_coeffs(), strict=True)],
                   [k1, k2], dict=True)[0]
    return K.subs(sol)


def _mat(*names: str, oriented: bool = False) -> MatrixAnswer:
    return MatrixAnswer(symbols=specs(*names, domain="positive"), orientation_matters=oriented)


EX7_1 = Exercise(
    chapter=7, number=1,
    title=Text("台車系の伝達関数 $G_2(s)$ (図 7.3)", "Cart transfer function $G_2(s)$ (fig. 7.3)"),
    statement=Text(
        "図 7.3 のブロック線図を等価変換して $v$ から $r$ までの伝達関数 "
        "$G_2(s) = \\frac{r(s)}{v(s)}$ を求めよ.",
        "Reduce the block diagram of fig. 7.3 to find the transfer function "
        "$G_2(s) = \\frac{r(s)}{v(s)}$ from $v$ to $r$."),
    parts=(
        Part("1", Text("$G_2(s)$ を $T, s$ で答えよ.", "Give $G_2(s)$ in $T, s$."),
             RationalFunctionAnswer(symbols=specs("T", "s", domain="positive")),
             key=lambda v: compensated_cart(),
             appendix="省略 — text (7.8): 1/(Ts + 1)^2"),
    ),
    source="ch. 7.4, exercise 1; A.7",
)

EX7_2 = Exercise(
    chapter=7, number=2,
    title=Text("倒立振子系の状態方程式 (7.11)", "State equations of the pendulum (7.11)"),
    statement=Text(
        "図 7.4 のブロック線図を状態方程式で表せ. ただし, 状態は次式とする. "
        "$x = \\begin{bmatrix} q & \\dot q & r & u_1 \\end{bmatrix}'$",
        "Write the block diagram of fig. 7.4 as state equations $\\dot x = Ax + Bv$, "
        "$q = Cx$ with the state $x = \\begin{bmatrix} q & \\dot q & r & u_1 \\end{bmatrix}'$."),
    parts=(
        Part("a", Text("$A$ ($4\\times 4$) を $\\omega_n, T$ で答えよ.",
                       "Give $A$ ($4\\times 4$) in $\\omega_n, T$."),
             _mat("omega_n", "T"), key=lambda v: pendulum_state_space()[0],
             appendix="[[0,1,0,0],[wn^2,0,-wn^2,0],[0,0,-2/T,1],[0,0,-1/T^2,0]]"),
        Part("b", Text("$B$ (列ベクトル) を答えよ.", "Give $B$ (a column vector)."),
             _mat("omega_n", "T", oriented=True), key=lambda v: pendulum_state_space()[1],
             appendix="[0; 0; 0; 1/T^2]"),
        Part("c", Text("$C$ (行ベクトル) を答えよ.", "Give $C$ (a row vector)."),
             _mat("omega_n", "T", oriented=True), key=lambda v: pendulum_state_space()[2],
             appendix="(7.11): [1, 0, 0, 0]"),
    ),
    source="ch. 7.4, exercise 2; A.7",
)

EX7_3 = Exercise(
    chapter=7, number=3,
    title=Text("最適レギュレータのゲイン $F_\\rho$ (7.18)", "LQ gain $F_\\rho$ (7.18)"),
    statement=Text(
        "(7.18) 式の $F_\\rho$ を導出せよ. ($F_\\rho = B_u'P$, $P$ はリカッチ方程式 (7.19) "
        "$A_u'P + PA_u + \\rho C_u'C_u - PB_uB_u'P = 0$ の正定行列解, "
        "$A_u = \\begin{bmatrix} 0 & 1 \\\\ \\omega_n^2 & 0 \\end{bmatrix}$, "
        "$B_u = \\begin{bmatrix} 0 \\\\ -\\omega_n^2 \\end{bmatrix}$, "
        "$C_u = \\begin{bmatrix} 1 & 0 \\end{bmatrix}$)",
        "Derive $F_\\rho$ of (7.18): $F_\\rho = B_u'P$ with $P$ the positive-definite solution "
        "of the Riccati equation (7.19) $A_u'P + PA_u + \\rho C_u'C_u - PB_uB_u'P = 0$, "
        "$A_u = \\begin{bmatrix} 0 & 1 \\\\ \\omega_n^2 & 0 \\end{bmatrix}$, "
        "$B_u = \\begin{bmatrix} 0 \\\\ -\\omega_n^2 \\end{bmatrix}$, "
        "$C_u = \\begin{bmatrix} 1 & 0 \\end{bmatrix}$."),
    parts=(
        Part("a", Text("$F_\\rho$ (行ベクトル) を $\\omega_n, \\rho$ で答えよ.",
                       "Give $F_\\rho$ (a row vector) in $\\omega_n, \\rho$."),
             _mat("omega_n", "rho"), key=lambda v: lqr_gain(),
             appendix="-[1 + sqrt(1+rho), sqrt(2 + 2 sqrt(1+rho))/omega_n]"),
        Part("b", Text("$\\rho \\to 0$ のときの $F_0$ (7.20) を答えよ.",
                       "Give $F_0$ (7.20), the limit $\\rho \\to 0$."),
             _mat("omega_n"), key=lambda v: lqr_gain_limit(),
             appendix="text (7.20): -[2, 2/omega_n]"),
    ),
    source="ch. 7.4, exercise 3; A.7",
)

EX7_4 = Exercise(
    chapter=7, number=4,
    title=Text("オブザーバゲイン $K$", "Observer gain $K$"),
    statement=Text(
        "$A_u - KC_u$ の固有値を $\\{-\\omega_n, -\\omega_n\\}$ に配置するオブザーバゲイン "
        "$K$ を求めよ.",
        "Find the observer gain $K$ that places the eigenvalues of $A_u - KC_u$ at "
        "$\\{-\\omega_n, -\\omega_n\\}$."),
    parts=(
        Part("1", Text("$K$ ($2\\times 1$) を $\\omega_n$ で答えよ.",
                       "Give $K$ ($2\\times 1$) in $\\omega_n$."),
             _mat("omega_n"), key=lambda v: observer_gain(),
             appendix="K = [2 omega_n; 2 omega_n^2]"),
    ),
    source="ch. 7.4, exercise 4; A.7",
)

EX7_5 = Exercise(
    chapter=7, number=5,
    title=Text("台車系の伝達関数 $G_2(s)$ (図 7.10)",
               "Cart transfer function $G_2(s)$ (fig. 7.10)"),
    statement=Text(
        "図 7.10 のブロック線図を等価変換して $v$ から $r$ までの伝達関数 "
        "$G_2(s) = \\frac{r(s)}{v(s)}$ を求めよ.",
        "Reduce the block diagram of fig. 7.10 to find the transfer function "
        "$G_2(s) = \\frac{r(s)}{v(s)}$ from $v$ to $r$."),
    parts=(
        Part("1", Text("$G_2(s)$ を $T, s$ で答えよ.", "Give $G_2(s)$ in $T, s$."),
             RationalFunctionAnswer(symbols=specs("T", "s", domain="positive")),
             key=lambda v: compensated_cart(),
             appendix="省略 (fig. 7.10 compensates the cart to the second-order lag (7.8))"),
    ),
    source="ch. 7.4, exercise 5; A.7",
)

EXERCISES: tuple[Exercise, ...] = (EX7_1, EX7_2, EX7_3, EX7_4, EX7_5)
