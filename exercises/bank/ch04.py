"""Chapter 4 exercises (velocity feedback of the cart drive, 4.3 演習問題; answers A.4).

(4.11)/(4.13) are solved by sympy from the block equations (4.8)–(4.10); :math:`K_a` (4.15)
follows from (4.13); the encoder resolution is computed from the tyre circumference and the
counts per tyre revolution; the disturbance-observer transfer functions are solved from its
block equations.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import sympy as sp

from sims.params import Text

from ..kinds import (
    ExpressionAnswer,
    NumberAnswer,
    RationalFunctionAnswer,
    SelfCheckAnswer,
    specs,
)
from .base import Exercise, KnownSlip, Part, Variant

__all__ = ["EXERCISES", "disturbance_observer", "encoder_resolution_mm", "gain_Ka",
           "velocity_loop"]

s = sp.Symbol("s")
F_v, k, T = sp.symbols("F_v k T", positive=True)
G = sp.Symbol("G")

COUNTS_PER_REV = 2000
"""Counter change per encoder revolution (A/B phases of 500 P/R, both edges: 4 × 500)."""


@functools.cache
def velocity_loop(plant: sp.Expr | None = None) -> sp.Expr:
    """:math:`y/v_1` of fig. 4.8 from (4.8)–(4.10), solved by sympy.

    Parameters
    ----------
    plant : sympy.Expr, optional
        :math:`G(s)`; the symbol ``G`` if None (gives (4.11)); ``k/s`` gives (4.13).
    """
    Gp = G if plant is None else plant
    y, u, e, v1 = sp.symbols("y u e v_1")
    sol = sp.solve([sp.Eq(y, Gp * u), sp.Eq(u, F_v * e), sp.Eq(e, v1 - s * y)], [y, u, e],
                   dict=True)[0]
    return sp.factor(sp.cancel(sol[y] / v1))


@functools.cache
def gain_Ka() -> sp.Expr:
    """:math:`K_a` of (4.15): :math:`y/v_1 = K_a/s` for :math:`G = k/s`, i.e. ``s·(4.13)``."""
    Ka = sp.cancel(s * velocity_loop(k / s))
    if Ka.has(s):
        raise ArithmeticError("(4.13) is not K_a/s")
    return sp.factor(Ka)


def encoder_resolution_mm(diameter_mm: float, gear_reduction: float,
                          counts_per_rev: int = COUNTS_PER_REV) -> float:
    """Cart displacement per count [mm] (exercise 4.3).

    Parameters
    ----------
    diameter_mm : float
        Tyre diameter.
    gear_reduction : float
        Motor revolutions per tyre revolution (gear ratio :math:`1/N` → ``N``).
    counts_per_rev : int
        Counter change per motor (encoder) revolution.

    Returns
    -------
    float
        :math:`\\pi D / (N \\cdot \\text{counts})`.
    """
    return math.pi * diameter_mm / (gear_reduction * counts_per_rev)


@functools.cache
def disturbance_observer() -> dict[str, sp.Expr]:
    """Transfer functions of the disturbance observer of fig. 4.17, solved by sympy.

    Block equations (plant input :math:`u_p + d`, estimate fed back to the input)::

        r = P (u_p + d),   u_p = u - d_hat,   d_hat = Q (P^{-1} r - u_p)

    with :math:`P = k/s` (no model error) and the low-pass filter :math:`Q = 1/(Ts+1)`.

    Returns
    -------
    dict
        ``"r_u"`` (:math:`r/u`), ``"r_d"`` (:math:`r/d`), ``"pre"`` (:math:`u_p` per
        :math:`u`: :math:`1/(1-Q)`, a PI compensator) and ``"fb"`` (:math:`u_p` per
        :math:`-r`: :math:`Q/((1-Q)P)`).
    """
    P = k / s
    Q = 1 / (T * s + 1)
    r, up, dh, u, d = sp.symbols("r u_p dhat u d")
    sol = sp.solve([sp.Eq(r, P * (up + d)), sp.Eq(up, u - dh), sp.Eq(dh, Q * (r / P - up))],
                   [r, up, dh], dict=True)[0]
    r_of = sp.expand(sp.cancel(sol[r]))
    up_open = sp.solve(sp.Eq(up, u - Q * (r / P - up)), up)[0]  # u_p from u and measured r
    return {
        "r_u": sp.factor(sp.cancel(sp.diff(r_of, u))),
        "r_d": sp.factor(sp.cancel(sp.diff(r_of, d))),
        "pre": sp.factor(sp.cancel(sp.diff(up_open, u))),
        "fb": sp.factor(sp.cancel(-sp.diff(up_open, r))),
    }


def _dob_model_answer(v: Variant) -> str:
    t = disturbance_observer()
    return (
        r"\hat d = Q(s)\{P(s)^{-1}r - u_p\},\ u_p = u - \hat d \ \Rightarrow\ "
        r"u_p = \frac{1}{1-Q(s)}u - \frac{Q(s)}{1-Q(s)}P(s)^{-1}r;\ "
        r"Q = \frac{1}{Ts+1},\ P = \frac{k}{s}:\ \frac{1}{1-Q} = " + sp.latex(t["pre"])
        + r" = 1 + \frac{1}{Ts}\ (\mathrm{PI}),\ \frac{Q}{1-Q}P^{-1} = " + sp.latex(t["fb"])
        + r";\ \frac{r}{u} = " + sp.latex(t["r_u"]) + r",\ \frac{r}{d} = "
        + sp.latex(t["r_d"]))


def _ex42_variants(rng: np.random.Generator) -> dict[str, float]:
    return {"F_v": float(rng.integers(20, 61)), "k": round(float(rng.uniform(0.05, 0.15)), 3)}


PRINTED_4_13 = KnownSlip(
    id="printed_typo",
    # (4.13) exactly as the lecture prints it; substituting (4.4) into (4.11) does not give
    # it (see sims.plants.cart.velocity_loop_gain): this is the wrong form, never a key
    form=lambda v: F_v * k / (1 + F_v * k * s),
    feedback=Text(
        "これは講義ノートに印刷されている (4.13) 式そのものですが, 印刷された (4.13) 式には"
        "誤植があります. この形は $s = 0$ に極を持ちませんが, $G(s) = \\frac{k}{s}$ の積分特性は"
        "閉ループにも残るはずです ($F_v$ が大きいとき $\\frac{1}{s}$ に近づく: (4.12) 式). "
        "(4.4) 式を (4.11) 式に自分で代入し直してください.",
        "This is (4.13) exactly as printed in the lecture notes, and the printed (4.13) has a "
        "known typo. It has no pole at $s = 0$, yet the integrator of "
        "$G(s) = \\frac{k}{s}$ must survive in the closed loop (for a large $F_v$ it tends "
        "to $\\frac{1}{s}$, see (4.12)). Substitute (4.4) into (4.11) yourself again."),
)
"""The lecture's printed (4.13), ``F_v k/(1 + F_v k s)``: a known typo (the right form,
from (4.4) in (4.11), is what (4.15) uses)."""


def _ex43_variants(rng: np.random.Generator) -> dict[str, float]:
    return {"D": float(rng.integers(80, 161)) / 2,
            "N": float(rng.choice((19, 30, 50, 71, 100)))}


EX4_1 = Exercise(
    chapter=4, number=1,
    title=Text("速度フィードバック補償の伝達関数 (4.11)", "Velocity-feedback loop (4.11)"),
    statement=Text(
        "(4.11) 式を導出せよ. ただし図 4.8 より $y(s) = G(s)u(s)$ (4.8), "
        "$u(s) = F_v e(s)$ (4.9), $e(s) = v_1(s) - sy(s)$ (4.10) である.",
        "Derive (4.11) from the block equations of fig. 4.8: $y(s) = G(s)u(s)$ (4.8), "
        "$u(s) = F_v e(s)$ (4.9), $e(s) = v_1(s) - sy(s)$ (4.10)."),
    parts=(
        Part("a", Text("$\\frac{y(s)}{v_1(s)}$ を $F_v, G, s$ で答えよ（$G(s)$ は $G$ と書く）.",
                       "Give $\\frac{y(s)}{v_1(s)}$ in $F_v, G, s$ (write $G$ for $G(s)$)."),
             RationalFunctionAnswer(symbols=specs("F_v", "G", "s", F_v="real", G="complex")),
             key=lambda v: velocity_loop(),
             appendix="省略 — text (4.11): F_v G/(1 + s F_v G)"),
        Part("b", Text("$G(s) = \\frac{k}{s}$ (4.4) のときの $\\frac{y(s)}{v_1(s)}$ (4.13) を"
                       "答えよ.",
                       "Give $\\frac{y(s)}{v_1(s)}$ (4.13) for $G(s) = \\frac{k}{s}$ (4.4)."),
             RationalFunctionAnswer(symbols=specs("F_v", "k", "s", domain="positive", F_v="real")),
             key=lambda v: velocity_loop(k / s),
             appendix="text (4.13), (4.15): F_v k/((1 + F_v k) s)",
             known_slips=(PRINTED_4_13,)),
    ),
    source="ch. 4.3, exercise 1; A.4",
    scenarios=("fig4.12", "fig4.16"),
)

EX4_2 = Exercise(
    chapter=4, number=2,
    title=Text("補償後のゲイン $K_a$ (4.15)", "Gain $K_a$ after compensation (4.15)"),
    statement=Text(
        "(4.15) 式を導出せよ. $k = {k}$ [m/s/V], $F_v = {F_v}$ とする.",
        "Derive (4.15), with $k = {k}$ m/s/V and $F_v = {F_v}$."),
    parts=(
        Part("a", Text("$\\frac{y(s)}{v_1(s)} = \\frac{K_a}{s}$ の $K_a$ を $F_v, k$ で答えよ.",
                       "Give $K_a$ of $\\frac{y(s)}{v_1(s)} = \\frac{K_a}{s}$ in $F_v, k$."),
             ExpressionAnswer(symbols=specs("F_v", "k", domain="positive", F_v="real")),
             key=lambda v: gain_Ka(),
             appendix="省略 — text (4.15): F_v k/(1 + F_v k)"),
        Part("b", Text("$K_a$ の値を答えよ.", "Give the value of $K_a$."),
             NumberAnswer(rel_tol=2e-3),
             key=lambda v: float(gain_Ka().subs({F_v: v["F_v"], k: v["k"]})),
             appendix="省略 — text (4.15): K_a = 0.744"),
    ),
    source="ch. 4.3, exercise 2; A.4",
    variants=_ex42_variants,
    lecture_variant={"F_v": 35.0, "k": 0.083},
    scenarios=("fig4.12", "fig4.14"),
)

EX4_3 = Exercise(
    chapter=4, number=3,
    title=Text("エンコーダによる変位計測の分解能", "Resolution of the encoder displacement"),
    statement=Text(
        "実験で使用したロータリーエンコーダ (A, B 相, 500P/R) は, 1 回転するとカウンタ値が "
        "2000 カウント変化する. モータのギヤ比は $1/{N}$ であり, タイヤの直径は ${D}$ [mm] "
        "である. 1 カウント当たりの台車の変位を計算せよ (これが台車変位計測の分解能となる).",
        "The rotary encoder (A/B phases, 500 P/R) changes the counter by 2000 counts per "
        "revolution. The motor's gear ratio is $1/{N}$ and the tyre diameter is ${D}$ mm. "
        "Compute the cart displacement per count (the resolution of the displacement "
        "measurement)."),
    parts=(
        Part("1", Text("1 カウント当たりの変位 [mm]", "Displacement per count [mm]"),
             NumberAnswer(rel_tol=5e-3, unit="mm"),
             key=lambda v: encoder_resolution_mm(v["D"], v["N"]),
             appendix="0.00171 mm"),
    ),
    source="ch. 4.3, exercise 3; A.4",
    variants=_ex43_variants,
    lecture_variant={"D": 54.5, "N": 50.0},
    scenarios=("fig4.14",),
)

EX4_4 = Exercise(
    chapter=4, number=4,
    title=Text("外乱オブザーバの等価変換", "Equivalent block diagram of the disturbance observer"),
    statement=Text(
        "図 4.17 は, 駆動系 $P(s)$ の入力側に入る外乱 $d$ を逆システム $P(s)^{-1}$ と"
        "ローパスフィルタ (外乱オブザーバ) を用いて推定した $\\hat d$ を入力側に戻して外乱を"
        "除去する機構である [10]. 図 4.17 は図 4.18 へ等価変換できることを示せ.",
        "Fig. 4.17 removes a disturbance $d$ entering at the input of the drive $P(s)$: "
        "the estimate $\\hat d$, obtained with the inverse system $P(s)^{-1}$ and a low-pass "
        "filter (disturbance observer), is fed back to the input [10]. Show that fig. 4.17 "
        "is equivalent to fig. 4.18."),
    parts=(
        Part("a", Text("等価変換を示せ（自己採点）.", "Show the equivalence (self-check)."),
             SelfCheckAnswer(), key=_dob_model_answer,
             appendix="図 A.1 を経て図 4.18 を得る (diagram only)",
             model_answer=Text(
                 "入力を $u_p = u - \\hat d$, 推定を $\\hat d = Q(s)\\{P(s)^{-1}r - u_p\\}$ と"
                 "書き, $u_p$ について解くと $u_p = \\frac{1}{1-Q}u - \\frac{Q}{1-Q}P^{-1}r$. "
                 "$Q = \\frac{1}{Ts+1}$ では $\\frac{1}{1-Q} = 1 + \\frac{1}{Ts}$ (PI 補償器) と"
                 "なり, 外乱オブザーバは PI 補償器による高ゲインフィードバック系 (図 4.18) と"
                 "等価である.",
                 "Write the plant input $u_p = u - \\hat d$ and the estimate "
                 "$\\hat d = Q(s)\\{P(s)^{-1}r - u_p\\}$; solving for $u_p$ gives "
                 "$u_p = \\frac{1}{1-Q}u - \\frac{Q}{1-Q}P^{-1}r$. With $Q = \\frac{1}{Ts+1}$, "
                 "$\\frac{1}{1-Q} = 1 + \\frac{1}{Ts}$ is a PI compensator: the observer is a "
                 "high-gain feedback loop with a PI compensator (fig. 4.18).")),
        Part("b", Text(
            "$P(s) = \\frac{k}{s}$ (モデル誤差なし), ローパスフィルタ $Q(s) = \\frac{1}{Ts+1}$ "
            "のとき, $d$ から $r$ までの伝達関数 $\\frac{r(s)}{d(s)}$ を答えよ.",
            "With $P(s) = \\frac{k}{s}$ (no model error) and the low-pass filter "
            "$Q(s) = \\frac{1}{Ts+1}$, give the transfer function $\\frac{r(s)}{d(s)}$ from "
            "$d$ to $r$."),
             RationalFunctionAnswer(symbols=specs("k", "T", "s", domain="positive")),
             key=lambda v: disturbance_observer()["r_d"],
             appendix="(not in A.4; P(1-Q) = kT/(Ts+1))"),
    ),
    source="ch. 4.3, exercise 4; A.4",
)

EXERCISES: tuple[Exercise, ...] = (EX4_1, EX4_2, EX4_3, EX4_4)
