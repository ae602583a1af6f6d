"""Chapter 5 exercises (P, PI, IP and IMC control of the cart, 5.5 演習問題; answers A.5).

The closed loops (5.3), (5.9), (5.14) are solved by sympy from the block equations of
figs 5.2, 5.5, 5.7 (compensated cart :math:`y = v_0/s` (5.1)); (5.12), (5.16) follow by the
pole-placement gains (5.11)/(5.15), themselves solved from (5.10).
"""

from __future__ import annotations

import functools

import sympy as sp

from sims.params import Text

from ..kinds import FreeTextAnswer, RationalFunctionAnswer, specs
from .base import Exercise, Part
from .equations import cite

__all__ = ["EXERCISES", "closed_loop", "double_pole_gains"]

s = sp.Symbol("s")
F_0, F_1, T = sp.symbols("F_0 F_1 T", positive=True)


@functools.cache
def closed_loop(structure: str) -> sp.Expr:
    """:math:`y/r_f` of the P (fig. 5.2), PI (fig. 5.5) or IP (fig. 5.7) loop.

    Parameters
    ----------
    structure : {"P", "PI", "IP"}
        ``P``: :math:`v_0 = F_1(r_f - y)` (5.2); ``PI``: :math:`v_0 = F_1 e + F_0\\int e`
        (5.8); ``IP``: :math:`v_0 = -F_1 y + F_0\\int e` (5.13); plant :math:`y = v_0/s`.
    """
    y, v0, e, rf = sp.symbols("y v_0 e r_f")
    law = {"P": F_1 * e, "PI": F_1 * e + F_0 / s * e, "IP": -F_1 * y + F_0 / s * e}[structure]
    sol = sp.solve([sp.Eq(y, v0 / s), sp.Eq(v0, law), sp.Eq(e, rf - y)], [y, v0, e],
                   dict=True)[0]
    return sp.factor(sp.cancel(sol[y] / rf))


@functools.cache
def double_pole_gains() -> dict[sp.Symbol, sp.Expr]:
    """:math:`F_0, F_1` placing the poles of (5.9)/(5.14) at :math:`\\{-1/T, -1/T\\}` (5.10)."""
    lhs = sp.Poly(s**2 + F_1 * s + F_0, s)
    rhs = sp.Poly(sp.expand((s + 1 / T) ** 2), s)
    return sp.solve([a - b for a, b in zip(lhs.all_coeffs(), rhs.all_coeffs(), strict=True)],
                    [F_0, F_1], dict=True)[0]


def _with_gains(structure: str) -> sp.Expr:
    return sp.factor(sp.cancel(closed_loop(structure).subs(double_pole_gains())))


def _p_with_T() -> sp.Expr:
    """(5.3) with :math:`T = 1/F_1` (5.4)."""
    return sp.factor(sp.cancel(closed_loop("P").subs(F_1, 1 / T)))


def _rf(*names: str) -> RationalFunctionAnswer:
    return RationalFunctionAnswer(symbols=specs(*names, "s",
                                                domain="positive", F_0="real", F_1="real"))


EX5_1 = Exercise(
    chapter=5, number=1,
    title=Text("P 制御系の伝達関数 (5.3)", "Transfer function of the P loop (5.3)"),
    statement=Text(
        "図 5.2 のブロック線図から (5.3) 式の伝達関数を導出せよ. "
        "($\\frac{y(s)}{v_0(s)} = \\frac{1}{s}$, $v_0 = F_1(r_f - y)$)",
        "Derive the transfer function (5.3) from the block diagram of fig. 5.2 "
        "($\\frac{y(s)}{v_0(s)} = \\frac{1}{s}$, $v_0 = F_1(r_f - y)$)."),
    parts=(
        Part("a", Text("$\\frac{y(s)}{r_f(s)}$ を $F_1, s$ で答えよ.",
                       "Give $\\frac{y(s)}{r_f(s)}$ in $F_1, s$."),
             _rf("F_1"), key=lambda v: closed_loop("P"),
             appendix="省略 — text (5.3): F1/(s + F1)"),
        Part("b", Text("$T = \\frac{1}{F_1}$ (5.4) とおいて $T, s$ で答えよ.",
                       "With $T = \\frac{1}{F_1}$ (5.4), give it in $T, s$."),
             _rf("T"), key=lambda v: _p_with_T(), appendix="text (5.3): 1/(Ts + 1)"),
    ),
    source="ch. 5.5, exercise 1; A.5",
    scenarios=("fig5.3", "fig5.12"),
)

EX5_2 = Exercise(
    chapter=5, number=2,
    title=Text("PI 制御系の伝達関数 (5.9)", "Transfer function of the PI loop (5.9)"),
    statement=Text(
        "図 5.5 のブロック線図から (5.9) 式の伝達関数を導出せよ. "
        "($v_0(t) = F_1 e(t) + F_0\\int_0^t e(\\tau)d\\tau$ (5.8), $e = r_f - y$)",
        "Derive the transfer function (5.9) from the block diagram of fig. 5.5 "
        "($v_0(t) = F_1 e(t) + F_0\\int_0^t e(\\tau)d\\tau$ (5.8), $e = r_f - y$)."),
    parts=(
        Part("a", Text("$\\frac{y(s)}{r_f(s)}$ を $F_0, F_1, s$ で答えよ.",
                       "Give $\\frac{y(s)}{r_f(s)}$ in $F_0, F_1, s$."),
             _rf("F_0", "F_1"), key=lambda v: closed_loop("PI"),
             appendix="省略 — text (5.9): (F1 s + F0)/(s^2 + F1 s + F0)"),
        Part("b", Text("極を $\\{-\\frac{1}{T}, -\\frac{1}{T}\\}$ に配置したとき (5.11) の"
                       "伝達関数を $T, s$ で答えよ.",
                       "With the poles placed at $\\{-\\frac{1}{T}, -\\frac{1}{T}\\}$ (5.11), "
                       "give it in $T, s$."),
             _rf("T"), key=lambda v: _with_gains("PI"),
             appendix="text (5.12): (2Ts + 1)/(Ts + 1)^2"),
    ),
    source="ch. 5.5, exercise 2; A.5",
    scenarios=("fig5.6",),
)

EX5_3 = Exercise(
    chapter=5, number=3,
    title=Text("IP 制御系の伝達関数 (5.14)", "Transfer function of the IP loop (5.14)"),
    statement=Text(
        "図 5.7 のブロック線図から (5.14) 式の伝達関数を導出せよ. "
        "($v_0(t) = -F_1 y(t) + F_0\\int_0^t e(\\tau)d\\tau$ (5.13), $e = r_f - y$)",
        "Derive the transfer function (5.14) from the block diagram of fig. 5.7 "
        "($v_0(t) = -F_1 y(t) + F_0\\int_0^t e(\\tau)d\\tau$ (5.13), $e = r_f - y$)."),
    parts=(
        Part("a", Text("$\\frac{y(s)}{r_f(s)}$ を $F_0, F_1, s$ で答えよ.",
                       "Give $\\frac{y(s)}{r_f(s)}$ in $F_0, F_1, s$."),
             _rf("F_0", "F_1"), key=lambda v: closed_loop("IP"),
             appendix="省略 — text (5.14): F0/(s^2 + F1 s + F0)"),
        Part("b", Text("(5.15) の $F_0, F_1$ のときの伝達関数を $T, s$ で答えよ.",
                       "With $F_0, F_1$ of (5.15), give it in $T, s$."),
             _rf("T"), key=lambda v: _with_gains("IP"), appendix="text (5.16): 1/(Ts + 1)^2"),
    ),
    source="ch. 5.5, exercise 3; A.5",
    equations=cite("5.15"),
    scenarios=("fig5.8", "fig5.10"),
)

_TERMS: tuple[tuple[str, str, str, str, str], ...] = (
    ("1", "P 制御", "P control",
     "偏差 $e = r_f - y$ に比例した入力 $v_0 = F_1(r_f - y)$ を与えるフィードバック制御 (5.2). "
     "台車 ($1/s$) では閉ループは $\\frac{1}{Ts+1}$, $T = 1/F_1$ となる. 摩擦 (不感帯) があると"
     "定常偏差が残る.",
     "Feedback proportional to the error, $v_0 = F_1(r_f - y)$ (5.2); for the cart ($1/s$) "
     "the loop is $\\frac{1}{Ts+1}$ with $T = 1/F_1$. With friction (dead zone) a steady-state "
     "error remains."),
    ("2", "PI 制御", "PI control",
     "偏差とその時間積分をフィードバックする制御 $v_0 = F_1 e + F_0\\int e\\,d\\tau$ (5.8). "
     "積分動作で定常偏差を 0 にするが, 閉ループに零点 $-F_0/F_1$ が現れオーバーシュートしやすい.",
     "Feedback of the error and its time integral, $v_0 = F_1 e + F_0\\int e\\,d\\tau$ (5.8). "
     "The integral action removes the steady-state error; the loop gets a zero $-F_0/F_1$ "
     "and tends to overshoot."),
    ("3", "IP 制御", "IP control",
     "比例動作を出力 $y$ に, 積分動作を偏差に施す制御 $v_0 = -F_1 y + F_0\\int e\\,d\\tau$ "
     "(5.13). PI と同じ分母で零点を持たず, $v_0$ の急変とオーバーシュートを避けられる.",
     "Proportional action on the output, integral action on the error: "
     "$v_0 = -F_1 y + F_0\\int e\\,d\\tau$ (5.13). Same denominator as PI but no zero: no "
     "jump of $v_0$, less overshoot."),
    ("4", "内部モデル制御", "internal model control (IMC)",
     "制御対象のモデル $P_M$ を制御器内に持ち, 対象の出力とモデルの出力の差をフィードバック"
     "する構造 (図 5.13). モデルが一致すれば開ループ制御と同じ応答になり, $C_0(0) = 1$ の"
     "フィルタで制御器 $C = C_0/(1 - C_0 P_M)$ が積分特性を持つ.",
     "The controller contains a model $P_M$ of the plant and feeds back the difference "
     "between plant and model outputs (fig. 5.13). With an exact model the response is the "
     "open-loop one; a filter with $C_0(0) = 1$ makes $C = C_0/(1 - C_0P_M)$ integrating."),
    ("5", "リセットウィンドアップ", "reset windup",
     "積分器を持つ制御器の出力が入力制限で飽和すると, 積分器が偏差を積分し続けて (巻き上がり) "
     "修正動作が遅れ, 大きなオーバーシュートや振動, 場合によっては不安定を生じる現象.",
     "When the output of a controller with an integrator saturates, the integrator keeps "
     "integrating the error (winds up); the corrective action comes late, giving large "
     "overshoot, oscillation or even instability."),
)

EX5_4 = Exercise(
    chapter=5, number=4,
    title=Text("用語の説明", "Terms"),
    statement=Text(
        "次の用語を説明せよ. (1) P 制御 (2) PI 制御 (3) IP 制御 (4) 内部モデル制御 "
        "(5) リセットウィンドアップ",
        "Explain the terms: (1) P control (2) PI control (3) IP control (4) internal model "
        "control (5) reset windup."),
    parts=tuple(
        Part(pid, Text(f"({pid}) {ja}", f"({pid}) {en}"), FreeTextAnswer(),
             key=lambda v: None, appendix="省略 — 本文参照",
             model_answer=Text(mja, men))
        for pid, ja, en, mja, men in _TERMS),
    source="ch. 5.5, exercise 4; A.5",
)

EXERCISES: tuple[Exercise, ...] = (EX5_1, EX5_2, EX5_3, EX5_4)
