"""Exercises of ch. 12 (water tank (1)): the time constant of a tank with an orifice, and
terms.

Exercise 12.1 derives the formula the text uses: the Torricelli outflow
``q = f a √(2 g h)`` linearized at the equilibrium level ``h_0`` gives
``1/R = dq/dh|_{h_0}``, i.e. ``R = √(2h_0/g)/(f a)`` (12.5), and ``T = CR`` (12.6). The
apparatus numbers are ch. 12.1's: ``C = 0.0025`` m², hole diameter ``d = 1.6`` mm,
``a = π d²/4``; ``g = 9.8`` m/s² as in A.12 (it reproduces 216.2 s; 9.81 gives 216.1 s).
Each student gets own ``h_0`` and ``f``; the key is recomputed for them.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import sympy as sp

from ..kinds import FreeTextAnswer, NumberAnswer
from .base import Exercise, Part, Variant
from .ch09 import t

__all__ = ["EXERCISES", "tank_time_constant"]

AREA = 0.0025  # m², tank cross-section C (ch. 12.1)
HOLE_D = 0.0016  # m, orifice diameter (ch. 12.1)
G = 9.8  # m/s² (A.12)


@cache
def _time_constant_formula() -> sp.Expr:
    """``T = C R`` with ``1/R = d(f a √(2 g h))/dh`` at ``h = h_0`` (12.5), (12.6)."""
    h, h0, f, a, g, C = sp.symbols("h h_0 f a g C", positive=True)
    q_out = f * a * sp.sqrt(2 * g * h)  # Torricelli outflow through the orifice
    R = 1 / sp.diff(q_out, h).subs(h, h0)
    return sp.simplify(C * R)


def tank_time_constant(h0: float, f: float, C: float = AREA, d: float = HOLE_D,
                       g: float = G) -> float:
    """Time constant ``T = CR = (C/(f a)) √(2 h_0/g)`` [s] of (12.6).

    Parameters
    ----------
    h0 : float
        Equilibrium level [m].
    f : float
        Flow coefficient of the orifice.
    C, d, g : float
        Tank cross-section [m²], orifice diameter [m], gravity [m/s²].

    Returns
    -------
    float

    Examples
    --------
    >>> round(tank_time_constant(0.12, 0.9), 1)  # exercise 12.1, A.12
    216.2
    """
    expr = _time_constant_formula()
    vals = {"h_0": h0, "f": f, "a": math.pi * d**2 / 4, "g": g, "C": C}
    return float(expr.subs({sym: vals[sym.name] for sym in expr.free_symbols}))


def _variants(rng: np.random.Generator) -> dict[str, float]:
    return {"h0": round(float(rng.uniform(0.06, 0.18)), 3),
            "f": round(float(rng.uniform(0.60, 0.95)), 2)}


def _key_T(variant: Variant) -> float:
    return tank_time_constant(float(variant["h0"]), float(variant["f"]))


EX12_1 = Exercise(
    12, 1, t("水槽系の時定数", "Time constant of the tank"),
    t("流出孔を持つ断面積一定の水槽系に一定流量 $q_0$ [m$^3$/s] を与えたとき、平衡水位が "
      "$h_0$ [m] となった。$h_0, q_0$ からの水位と流量の偏差をそれぞれ $x$ [m], $u$ [m$^3$/s] "
      "とすると、水槽系の線形化微分方程式は次式で表される。"
      "$C\\dot{x}(t) = -\\frac{1}{R}x(t) + u(t)$, $R = \\frac{1}{fa}\\sqrt{\\frac{2h_0}{g}}$ "
      "(12.5)。ただし、$C$ [m$^2$] は水槽の断面積、$a$ [m$^2$] は流出孔の断面積、"
      "$f$ は流量係数、$g$ [m/s$^2$] は重力加速度である。上式を伝達関数表現すると "
      "$\\frac{x(s)}{u(s)} = \\frac{R}{Ts + 1}$, $T = CR$ (12.6) を得る。"
      "$h_0 = {h0}$ [m], $f = {f}$ として、本実験装置の水槽系（断面積 0.0025 m$^2$、"
      "流出孔の穴径 1.6 mm、$g = 9.8$ m/s$^2$）に対する時定数 $T$ [s] を計算せよ"
      "（有効数字 4 桁）。",
      "A tank of constant cross-section with an outflow hole is fed a constant flow $q_0$ "
      "[m$^3$/s] and settles at the level $h_0$ [m]. With the deviations $x$ [m], $u$ "
      "[m$^3$/s] of level and flow from $h_0, q_0$, the linearized equation is "
      "$C\\dot{x}(t) = -\\frac{1}{R}x(t) + u(t)$, $R = \\frac{1}{fa}\\sqrt{\\frac{2h_0}{g}}$ "
      "(12.5), where $C$ [m$^2$] is the tank cross-section, $a$ [m$^2$] the hole's "
      "cross-section, $f$ the flow coefficient and $g$ [m/s$^2$] gravity; as a transfer "
      "function $\\frac{x(s)}{u(s)} = \\frac{R}{Ts + 1}$, $T = CR$ (12.6). For $h_0 = {h0}$ "
      "[m] and $f = {f}$, compute the time constant $T$ [s] of the apparatus' tank "
      "(cross-section 0.0025 m$^2$, hole diameter 1.6 mm, $g = 9.8$ m/s$^2$), 4 significant "
      "digits."),
    (Part("T", t("時定数 $T$ [s]", "time constant $T$ [s]"),
          NumberAnswer(rel_tol=2e-3, unit="s"), _key_T, appendix="216.2 s"),),
    "ch. 12.2, exercise 1; A.12",
    variants=_variants, lecture_variant={"h0": 0.12, "f": 0.9},
    scenarios=("fig12.6",))

_TERMS = (
    ("1", "ギヤポンプ", "gear pump",
     "かみ合った一組の歯車（平歯車）を密閉容器に入れ、容器に流入・流出のためのパイプを取り付けた"
     "もので、歯車の回転を利用して液体を圧送するポンプ。歯車の回転数にほぼ比例した流量を流す"
     "ことができる。",
     "A pair of meshing (spur) gears in a sealed housing with inlet and outlet pipes; the "
     "rotating gears carry the liquid from inlet to outlet. The flow is nearly proportional "
     "to the gears' speed."),
    ("2", "オリフィス", "orifice",
     "比較的薄い板にあけた幾何学的に規則正しい穴で、そこから流体が噴出するもの。",
     "A geometrically regular hole in a comparatively thin plate through which the fluid "
     "jets out."),
    ("3", "流量係数", "flow coefficient",
     "トリチェリの定理から求まる流出口の流速 $v$ と断面積 $a$ から流量は $av$ と計算されるが、"
     "摩擦や噴流の縮流のため実際の流量 $q$ はこれより少なく $q = fav$, $0 < f < 1$ となる。"
     "この係数 $f$ を（オリフィスの）流量係数という。",
     "Torricelli's theorem gives the outflow velocity $v$, so the flow through the opening "
     "$a$ would be $av$; friction and the contraction of the jet make the real flow smaller, "
     "$q = fav$, $0 < f < 1$. The factor $f$ is the (orifice) flow coefficient."),
    ("4", "RC フィルタ", "RC filter",
     "RC 回路により高周波の信号を減衰させるもの（本装置では $R = 10$ kΩ, $C = 1$ μF, "
     "時定数 0.01 s で水位センサのノイズを除去）。",
     "An RC circuit that attenuates high-frequency signals (here $R = 10$ kΩ, $C = 1$ μF, "
     "time constant 0.01 s, removing noise of the level sensor)."),
)

EX12_2 = Exercise(
    12, 2, t("用語の説明", "Terms"),
    t("以下の用語を説明せよ。(1) ギヤポンプ (2) オリフィス (3) 流量係数 (4) RC フィルタ",
      "Explain the terms: (1) gear pump (2) orifice (3) flow coefficient (4) RC filter."),
    tuple(Part(pid, t(f"({pid}) {ja}", f"({pid}) {en}"), FreeTextAnswer(),
               lambda v: None, appendix=mja, model_answer=t(mja, men))
          for pid, ja, en, mja, men in _TERMS),
    "ch. 12.2, exercise 2; A.12")

EXERCISES: tuple[Exercise, ...] = (EX12_1, EX12_2)
