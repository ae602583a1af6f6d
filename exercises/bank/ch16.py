"""Exercises of ch. 16 (two-wheeled inverted pendulum): equations of motion, the variable
``q`` (16.14)/(16.15), ``k_0`` (16.24), the observability determinant (16.46),
controllability/observability of (16.20)/(16.21), ``G_F(s)`` and its Nyquist plot.

Keys are computed with sympy/numpy: (16.7), (16.8) by Lagrange's equations from (16.1)–(16.6);
(16.15) by linearizing them, eliminating ``τ`` and choosing ``L_1`` so that ``r̈`` drops out;
``k_0 = -C(A - BF)^{-1}B``; ``F`` of (16.22) by matching the characteristic polynomial;
rank tests by determinants; ``G_F(s) = F(sI - A)^{-1}B`` in the original coordinates; the
Nyquist numbers (``G_F(0)``, encirclements of ``-1``) numerically.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import sympy as sp

from ..kinds import (
    EquationAnswer,
    ExpressionAnswer,
    MatrixAnswer,
    NumberAnswer,
    RationalFunctionAnswer,
    SelfCheckAnswer,
    TrueFalseAnswer,
    specs,
)
from ..parser import SymbolSpec
from .base import Exercise, Part, Variant
from .ch09 import cached_key, psym, rsym, s, t
from .ch15 import lagrange_equations, tt
from .equations import cite

__all__ = ["EXERCISES", "G_F", "k0_general", "pendulum_eom", "place_poles", "ss_1620"]

m, M, L, R, I, J, g = psym("m M L R I J g")
tau = rsym("tau")
omega_n, T, eps, L_0, L_1 = psym("omega_n T epsilon L_0 L_1")
f1, f2, f3 = rsym("f_1 f_2 f_3")


@cache
def pendulum_eom() -> tuple[sp.Eq, sp.Eq]:
    """(16.7), (16.8) from (16.1)–(16.6): ``θ`` equation ``= -τ``, ``φ`` equation ``= τ``."""
    th, ph = sp.Function("theta")(tt), sp.Function("phi")(tt)
    r = R * ph
    x = r + L * sp.sin(th)  # (16.1)
    y = L * sp.cos(th)
    Tk = (M * sp.diff(r, tt) ** 2 / 2 + J * sp.diff(ph, tt) ** 2 / 2
          + m * (sp.diff(x, tt) ** 2 + sp.diff(y, tt) ** 2) / 2 + I * sp.diff(th, tt) ** 2 / 2)
    V = m * g * y  # (16.4)
    names = {"theta": "theta", "phi": "phi"}
    return (sp.Eq(lagrange_equations(Tk, V, th, names), -tau),
            sp.Eq(lagrange_equations(Tk, V, ph, names), tau))


@cache
def q_relation() -> dict[str, sp.Expr]:
    """(16.11)–(16.15): ``L_1`` that removes ``r̈`` from ``q̈ = r̈ + L_1 θ̈``, and ``q̈``.

    The linearized (16.9) + (16.10) eliminates ``τ``; ``φ̈ = r̈/R``. ``I`` and ``J`` are
    then eliminated in favour of ``L_0`` (16.12) and ``L_1`` (16.13).
    """
    th, thdd, phdd, rdd, q, r, L1s = rsym("theta theta_dd phi_dd r_dd q r L1s")
    e7, e8 = pendulum_eom()
    lin = {sp.sin(sp.Symbol("theta", real=True)): th, sp.cos(sp.Symbol("theta", real=True)): 1,
           sp.Symbol("theta_d", real=True): 0}
    s7 = (e7.lhs - e7.rhs).subs(lin).subs({sp.Symbol("theta_dd", real=True): thdd,
                                           sp.Symbol("phi_dd", real=True): phdd})
    s8 = (e8.lhs - e8.rhs).subs(lin).subs({sp.Symbol("theta_dd", real=True): thdd,
                                           sp.Symbol("phi_dd", real=True): phdd})
    no_tau = sp.expand(s7 + s8).subs(phdd, rdd / R)  # (16.9) + (16.10), r = Rφ
    theta_dd = sp.solve(no_tau, thdd)[0]
    qdd = sp.expand(rdd + L1s * theta_dd)
    L1_expr = sp.simplify(sp.solve(qdd.coeff(rdd), L1s)[0])
    coeff = sp.simplify(sp.expand(qdd.subs(L1s, L1_expr)).coeff(th))  # q̈ = coeff θ
    L0_expr = L + I / (m * L) + R  # (16.12)
    I_of = sp.solve(sp.Eq(L_0, L0_expr), I)[0]
    J_of = sp.solve(sp.Eq(L_1, L1_expr.subs(I, I_of)), J)[0]
    c = sp.simplify(coeff.subs(I, I_of).subs(J, J_of))
    return {"L1": L1_expr, "qdd_theta": c * th,
            "qdd_qr": sp.simplify(c * (q - r) / L_1)}  # θ = (q - r)/L_1 (16.14)


def ss_1620() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(16.20), (16.21) (stated in the text; built from (16.17), (16.18) in the test)."""
    A = sp.Matrix([[0, 1, 0], [omega_n**2, 0, -(omega_n**2)], [0, 0, -1 / T]])
    return A, sp.Matrix([0, 0, 1 / T]), sp.Matrix([[1, 0, 0]])


def k0_general() -> sp.Expr:
    """(16.24) ``k_0 = -C(A - BF)^{-1}B`` for ``F = [f_1 f_2 f_3]``."""
    A, B, C = ss_1620()
    F = sp.Matrix([[f1, f2, f3]])
    return sp.simplify(-(C * (A - B * F).inv() * B)[0, 0])


@cache
def place_poles() -> sp.Matrix:
    """``F`` placing the poles of ``A - BF`` at ``{-1/T, -ω_n, -ε}`` (16.22)."""
    A, B, _ = ss_1620()
    F = sp.Matrix([[f1, f2, f3]])
    have = sp.Poly((s * sp.eye(3) - (A - B * F)).det(), s).all_coeffs()
    want = sp.Poly(sp.expand((s + 1 / T) * (s + omega_n) * (s + eps)), s).all_coeffs()
    sol = sp.solve([a - b for a, b in zip(have, want, strict=True)], [f1, f2, f3], dict=True)
    return sp.simplify(F.subs(sol[0]))


@cache
def k0_placed() -> sp.Expr:
    F = place_poles()
    return sp.simplify(k0_general().subs({f1: F[0], f2: F[1], f3: F[2]}))


@cache
def G_F() -> sp.Expr:
    """``G_F(s) = F(sI_3 - A)^{-1}B`` for ``F`` of (16.22) (exercise 16.6)."""
    A, B, _ = ss_1620()
    return sp.factor(sp.simplify((place_poles() * (s * sp.eye(3) - A).inv() * B)[0, 0]))


@cache
def obsv_det_1646() -> sp.Expr:
    """Determinant of ``[C; CA]`` of (16.44)–(16.46)."""
    A = sp.Matrix([[0, 1, 0, 0], [omega_n**2, 0, -(omega_n**2), 0], [0, 0, 0, 1],
                   [0, 0, 0, 0]])
    C = sp.Matrix([[-1 / L_1, 0, 1 / R + 1 / L_1, 0], [0, 1 / L_1, 0, -1 / L_1]])
    return sp.factor(sp.simplify(C.col_join(C * A).det()))


@cache
def ctrb_obsv() -> tuple[sp.Matrix, sp.Matrix]:
    """Controllability ``[B, AB, A²B]`` and observability ``[C; CA; CA²]`` of (16.20), (16.21)."""
    A, B, C = ss_1620()
    Mc = B.row_join(A * B).row_join(A * A * B)
    Mo = C.col_join(C * A).col_join(C * A * A)
    return sp.simplify(Mc), sp.simplify(Mo)


def _full_rank(Mx: sp.Matrix) -> bool:
    d = sp.simplify(Mx.det())
    return bool(d != 0 and d.is_zero is False)


# ------------------------------------------------------------------------------ exercises

_RS = {"domain": "real"}
_EOM = EquationAnswer(symbols=(
    *specs("m", "M", "L", "R", "I", "J", "g", domain="positive"),
    SymbolSpec("tau", **_RS),  # type: ignore[arg-type]
    SymbolSpec("theta", domain="real", sample=(-1.2, 1.2)),
    SymbolSpec("theta_d", aliases=("dtheta", "thetadot"), **_RS),  # type: ignore[arg-type]
    SymbolSpec("theta_dd", aliases=("ddtheta", "thetaddot"), **_RS),  # type: ignore[arg-type]
    SymbolSpec("phi_d", aliases=("dphi", "phidot"), **_RS),  # type: ignore[arg-type]
    SymbolSpec("phi_dd", aliases=("ddphi", "phiddot"), **_RS),  # type: ignore[arg-type]
))

EX16_1 = Exercise(
    16, 1, t("二輪倒立振り子系の運動方程式", "Equations of motion of the two-wheeled pendulum"),
    t("(16.7) 式及び (16.8) 式を導出せよ（(16.1)–(16.6) 式を用いる）。時間微分は "
      "$\\dot\\theta$ → `theta_d`, $\\ddot\\theta$ → `theta_dd`, $\\ddot\\varphi$ → `phi_dd` と"
      "書く。",
      "Derive (16.7) and (16.8) (from (16.1)–(16.6)). Write time derivatives as "
      "$\\dot\\theta$ → `theta_d`, $\\ddot\\theta$ → `theta_dd`, $\\ddot\\varphi$ → `phi_dd`."),
    (Part("theta", t("$\\theta$ の式 (16.7)（右辺 $-\\tau$）",
                     "equation of $\\theta$ (16.7) (right side $-\\tau$)"),
          _EOM, cached_key(lambda: pendulum_eom()[0]), appendix="省略 (text: (16.7))"),
     Part("phi", t("$\\varphi$ の式 (16.8)（右辺 $\\tau$）",
                   "equation of $\\varphi$ (16.8) (right side $\\tau$)"),
          _EOM, cached_key(lambda: pendulum_eom()[1]), appendix="省略 (text: (16.8))")),
    "ch. 16.5, exercise 1; A.16 (省略)",
    equations=cite("16.1", "16.2", "16.3", "16.4", "16.5", "16.6"))

EX16_2 = Exercise(
    16, 2, t("(16.15) 式の確認", "Checking (16.15)"),
    t("(16.15) 式 $\\ddot q = \\ddot r + L_1\\ddot\\theta = \\frac{L_1}{L_0}g\\theta = "
      "\\frac{g}{L_0}(q - r)$ を確認せよ。(16.9), (16.10) 式から $\\tau$ を消去し、"
      "$q = r + L_1\\theta$ (16.14) の $\\ddot q$ から $\\ddot r$ が消えるように $L_1$ を選ぶ。",
      "Check (16.15) $\\ddot q = \\ddot r + L_1\\ddot\\theta = \\frac{L_1}{L_0}g\\theta = "
      "\\frac{g}{L_0}(q - r)$: eliminate $\\tau$ from (16.9), (16.10) and choose $L_1$ so that "
      "$\\ddot r$ drops out of $\\ddot q$ for $q = r + L_1\\theta$ (16.14)."),
    (Part("L1", t("$L_1$（$m, M, L, R, I, J$ で）", "$L_1$ (in $m, M, L, R, I, J$)"),
          ExpressionAnswer(symbols=specs("m", "M", "L", "R", "I", "J", domain="positive")),
          cached_key(lambda: q_relation()["L1"]), appendix="省略 (text: (16.13))"),
     Part("qdd_theta", t("$\\ddot q$ を $\\theta$ で（$g, L_0, L_1$ を使ってよい）",
                         "$\\ddot q$ in terms of $\\theta$ ($g, L_0, L_1$ allowed)"),
          ExpressionAnswer(symbols=(*specs("g", "L_0", "L_1", domain="positive"),
                                    SymbolSpec("theta", domain="real"))),
          cached_key(lambda: q_relation()["qdd_theta"]), appendix="省略 (text: L_1 g θ/L_0)"),
     Part("qdd_qr", t("$\\ddot q$ を $q, r$ で", "$\\ddot q$ in terms of $q, r$"),
          ExpressionAnswer(symbols=(*specs("g", "L_0", domain="positive"),
                                    SymbolSpec("q", domain="real"),
                                    SymbolSpec("r", domain="real"))),
          cached_key(lambda: q_relation()["qdd_qr"]), appendix="省略 (text: g(q - r)/L_0)")),
    "ch. 16.5, exercise 2; A.16 (省略)",
    equations=cite("16.9", "16.10"))

_K0 = ExpressionAnswer(symbols=(*specs("omega_n", "T", "epsilon", domain="positive"),
                                *(SymbolSpec(n, domain="real") for n in ("f_1", "f_2", "f_3"))))

EX16_3 = Exercise(
    16, 3, t("$k_0$ の明示的表現", "Explicit $k_0$"),
    t("(16.24) 式、すなわち $k_0 = -C(A - BF)^{-1}B$ を計算して、$k_0$ の明示的表現を求めよ"
      "（$F = [f_1\\ f_2\\ f_3]$）。さらに、$F$ を閉ループ極 (16.22) "
      "$\\{-\\frac1T, -\\omega_n, -\\epsilon\\}$ に配置したときの $k_0$ を求めよ。",
      "Compute (16.24) $k_0 = -C(A - BF)^{-1}B$ and give $k_0$ explicitly "
      "($F = [f_1\\ f_2\\ f_3]$). Then give $k_0$ for the $F$ that places the closed-loop "
      "poles at (16.22) $\\{-\\frac1T, -\\omega_n, -\\epsilon\\}$."),
    (Part("k0", t("$k_0$（$f_1, f_2, f_3$ で）", "$k_0$ (in $f_1, f_2, f_3$)"), _K0,
          cached_key(k0_general), appendix="1/(1 + f_1 + f_3)"),
     Part("k0_placed", t("(16.22) の極配置での $k_0$（$\\omega_n, \\epsilon, T$ で）",
                         "$k_0$ for the poles (16.22) (in $\\omega_n, \\epsilon, T$)"), _K0,
          cached_key(k0_placed), appendix="(text: k_0 = -5 for ε = 0.2 ω_n)"),
     Part("k0_value", t("$\\epsilon = 0.2\\omega_n$ のときの $k_0$ の値",
                        "value of $k_0$ for $\\epsilon = 0.2\\omega_n$"),
          NumberAnswer(), cached_key(lambda: k0_placed().subs(eps, omega_n / 5)),
          appendix="-5 (ch. 16.3)")),
    "ch. 16.5, exercise 3; A.16",
    equations=cite("16.20", "16.21"))

EX16_4 = Exercise(
    16, 4, t("(16.46) 式の行列式", "Determinant of (16.46)"),
    t("(16.46) 式の行列式、すなわち $\\begin{vmatrix} C \\\\ CA \\end{vmatrix}$ を計算せよ"
      "（$C$, $A$ は (16.44), (16.45) 式）。",
      "Compute the determinant of (16.46), $\\begin{vmatrix} C \\\\ CA \\end{vmatrix}$ "
      "($C$, $A$ of (16.44), (16.45))."),
    (Part("det", t("行列式", "the determinant"),
          ExpressionAnswer(symbols=specs("omega_n", "L_1", "R", domain="positive")),
          cached_key(obsv_det_1646),
          appendix="ω_n²/(L_1² R²)"),),
    "ch. 16.5, exercise 4; A.16",
    equations=cite("16.44", "16.45"))

_MN = MatrixAnswer(symbols=specs("omega_n", "T", domain="positive"))

EX16_5 = Exercise(
    16, 5, t("可制御性・可観測性", "Controllability and observability"),
    t("(16.20), (16.21) 式の系の可制御性、可観測性を判定せよ。",
      "Decide whether the system (16.20), (16.21) is controllable and observable."),
    (Part("Mc", t("可制御性行列 $M_C = [B\\ AB\\ A^2B]$", "controllability matrix "
                  "$M_C = [B\\ AB\\ A^2B]$"), _MN, cached_key(lambda: ctrb_obsv()[0]),
          appendix="[[0,0,-ω_n²/T],[0,-ω_n²/T,ω_n²/T²],[1/T,-1/T²,1/T³]]"),
     Part("controllable", t("可制御か（正/誤）", "controllable? (true/false)"),
          TrueFalseAnswer(), cached_key(lambda: _full_rank(ctrb_obsv()[0])),
          appendix="rank M_C = 3: 可制御"),
     Part("Mo", t("可観測性行列 $M_O = [C;\\ CA;\\ CA^2]$", "observability matrix "
                  "$M_O = [C;\\ CA;\\ CA^2]$"), _MN, cached_key(lambda: ctrb_obsv()[1]),
          appendix="[[1,0,0],[0,1,0],[ω_n²,0,-ω_n²]]"),
     Part("observable", t("可観測か（正/誤）", "observable? (true/false)"),
          TrueFalseAnswer(), cached_key(lambda: _full_rank(ctrb_obsv()[1])),
          appendix="rank M_O = 3: 可観測")),
    "ch. 16.5, exercise 5; A.16",
    equations=cite("16.20", "16.21"))

EX16_6 = Exercise(
    16, 6, t("開ループ伝達関数 $G_F(s)$", "Open-loop transfer function $G_F(s)$"),
    t("(16.20) 式の系に対して、状態フィードバック $v = -Fx$ によって閉ループ極を "
      "$\\{-\\frac{1}{T}, -\\omega_n, -\\epsilon\\}$ に配置した。このとき、以下を利用して、"
      "$G_F(s) = F(sI_3 - A)^{-1}B$（ナイキストの安定判別法における開ループ伝達関数）を求めよ。"
      "$(A, B)$ は座標変換によって $\\tilde A = \\begin{bmatrix} \\omega_n & 0 & 0 \\\\ 0 & "
      "-\\omega_n & 1 \\\\ 0 & 0 & -\\frac1T \\end{bmatrix}$, $\\tilde B = [1\\ 0\\ 1]'$ と変換"
      "でき、この座標系における $F$ は $\\tilde F = [\\omega_n + \\epsilon\\ 0\\ 0]$。"
      "$G_F(s) = \\tilde F(sI_3 - \\tilde A)^{-1}\\tilde B$。",
      "For (16.20), the state feedback $v = -Fx$ places the closed-loop poles at "
      "$\\{-\\frac{1}{T}, -\\omega_n, -\\epsilon\\}$. Find $G_F(s) = F(sI_3 - A)^{-1}B$ (the "
      "open-loop transfer function of the Nyquist test) using: a coordinate transform takes "
      "$(A, B)$ to $\\tilde A = \\begin{bmatrix} \\omega_n & 0 & 0 \\\\ 0 & -\\omega_n & 1 \\\\ "
      "0 & 0 & -\\frac1T \\end{bmatrix}$, $\\tilde B = [1\\ 0\\ 1]'$, where "
      "$\\tilde F = [\\omega_n + \\epsilon\\ 0\\ 0]$, and "
      "$G_F(s) = \\tilde F(sI_3 - \\tilde A)^{-1}\\tilde B$."),
    (Part("GF", t("$G_F(s)$", "$G_F(s)$"),
          RationalFunctionAnswer(symbols=specs("omega_n", "epsilon", "T", "s",
                                               domain="positive")),
          cached_key(G_F), appendix="(ω_n + ε)/(s − ω) [sic: ω = ω_n]"),),
    "ch. 16.5, exercise 6; A.16",
    equations=cite("16.20", "16.21"))

# ------------------------------------------------------------------------------ ex16.7


@cache
def nyquist_numbers(c: float, wn: float = 5.67) -> dict[str, float]:
    """Nyquist numbers of ``G_F(s)`` for ``ε = c ω_n``, ``T = 1/ω_n`` (16.22).

    Returns
    -------
    dict
        ``G0`` = ``G_F(0)``; ``N`` = counterclockwise encirclements of ``-1`` by
        ``G_F(jω)``, ``-∞ < ω < ∞`` (winding number of ``1 + G_F``); ``P`` = unstable
        open-loop poles (eigenvalues of ``A``); ``Z = P - N`` closed-loop unstable poles;
        ``margin`` = smallest distance of the plot to ``-1``.
    """
    expr = G_F().subs({omega_n: wn, eps: c * wn, T: 1 / wn})
    num, den = (np.array([complex(k) for k in sp.Poly(p, s).all_coeffs()])
                for p in sp.fraction(sp.cancel(expr)))
    w = np.tan(np.linspace(-math.pi / 2 + 1e-6, math.pi / 2 - 1e-6, 200001)) * wn
    Gw = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    ang = np.unwrap(np.angle(1.0 + Gw))
    N = int(round((ang[-1] - ang[0]) / (2 * math.pi)))
    A, _, _ = ss_1620()
    eig = np.linalg.eigvals(np.array(A.subs({omega_n: wn, T: 1 / wn}), dtype=float))
    P = int(np.sum(eig.real > 0))
    return {"G0": float(np.real(np.polyval(num, 0) / np.polyval(den, 0))), "N": N, "P": P,
            "Z": P - N, "margin": float(np.min(np.abs(Gw + 1.0)))}


def _ny_variants(rng: np.random.Generator) -> dict[str, float]:
    return {"eps1": round(float(rng.uniform(0.1, 0.5)), 2),
            "eps2": round(float(rng.uniform(0.005, 0.05)), 3)}


def _ny_model(v: Variant) -> str:
    a, b = nyquist_numbers(float(v["eps1"])), nyquist_numbers(float(v["eps2"]))
    return (f"G_F(jω) = (ω_n+ε)/(jω−ω_n) is a circle through G_F(0) and 0 (ω → ±∞), centre "
            f"G_F(0)/2 on the real axis. ε = {v['eps1']:g}ω_n: G_F(0) = {a['G0']:.4g}, "
            f"distance to −1 = {a['margin']:.3g}; ε = {v['eps2']:g}ω_n: G_F(0) = "
            f"{b['G0']:.4g}, distance to −1 = {b['margin']:.3g}. Counterclockwise "
            f"encirclements of −1: N = {a['N']} and {b['N']}; P = {a['P']}, so Z = P − N = "
            f"{a['Z']} and {b['Z']}" + (": stable, but the margin shrinks with ε."
                                        if a["Z"] == b["Z"] == 0 else "."))


EX16_7 = Exercise(
    16, 7, t("ナイキスト線図", "Nyquist plot"),
    t("$\\omega_n = 5.67$ [rad/s], $T = \\frac{1}{\\omega_n}$ [s] とする。Scilab を用いて、"
      "複素平面に、以下の $\\epsilon$ に対する $G_F(j\\omega)$, $-\\infty < \\omega < \\infty$ "
      "のグラフ（ナイキスト線図）を描け。$\\epsilon = {eps1}\\omega_n, {eps2}\\omega_n$",
      "Let $\\omega_n = 5.67$ rad/s, $T = \\frac{1}{\\omega_n}$ s. Plot (with Scilab or any "
      "tool) $G_F(j\\omega)$, $-\\infty < \\omega < \\infty$ (the Nyquist plot) in the complex "
      "plane for $\\epsilon = {eps1}\\omega_n, {eps2}\\omega_n$."),
    (Part("G0_1", t("$\\epsilon = {eps1}\\omega_n$ のときの $G_F(0)$",
                    "$G_F(0)$ for $\\epsilon = {eps1}\\omega_n$"), NumberAnswer(rel_tol=1e-3),
          lambda v: nyquist_numbers(float(v["eps1"]))["G0"], appendix=""),
     Part("G0_2", t("$\\epsilon = {eps2}\\omega_n$ のときの $G_F(0)$",
                    "$G_F(0)$ for $\\epsilon = {eps2}\\omega_n$"), NumberAnswer(rel_tol=1e-4),
          lambda v: nyquist_numbers(float(v["eps2"]))["G0"], appendix=""),
     Part("N", t("$-1$ を反時計回りに囲む回数（$\\epsilon = {eps2}\\omega_n$）",
                 "counterclockwise encirclements of $-1$ ($\\epsilon = {eps2}\\omega_n$)"),
          NumberAnswer(abs_tol=1e-6), lambda v: nyquist_numbers(float(v["eps2"]))["N"],
          appendix=""),
     Part("Z", t("閉ループ系の不安定極の数", "number of unstable closed-loop poles"),
          NumberAnswer(abs_tol=1e-6), lambda v: nyquist_numbers(float(v["eps2"]))["Z"],
          appendix=""),
     Part("plot", t("ナイキスト線図（自己採点）", "Nyquist plot (self-check)"),
          SelfCheckAnswer(), _ny_model,
          model_answer=t("$G_F(j\\omega)$ は実軸上の $G_F(0) = -(1+\\epsilon/\\omega_n)$ と原点を"
                         "直径とする円。$-1$ を反時計回りに 1 回囲み（$P = 1$）、閉ループは安定。"
                         "$\\epsilon$ が小さいと円が $-1$ のすぐ外側を通り、安定余裕が"
                         "小さい（図 A.5）。",
                         "$G_F(j\\omega)$ is the circle with diameter from "
                         "$G_F(0) = -(1+\\epsilon/\\omega_n)$ to the origin. It encircles $-1$ "
                         "once counterclockwise ($P = 1$): the closed loop is stable. For "
                         "small $\\epsilon$ the circle passes just outside $-1$: a small "
                         "stability margin (fig. A.5)."))),
    "ch. 16.5, exercise 7; A.16",
    variants=_ny_variants, lecture_variant={"eps1": 0.2, "eps2": 0.01})

EXERCISES: tuple[Exercise, ...] = (EX16_1, EX16_2, EX16_3, EX16_4, EX16_5, EX16_6, EX16_7)
