"""Exercises on seed 000 (並列回転型倒立振子の製作と安定化制御, Nanzan Univ.): the
controllability of two pendulums on one arm (sec. 5.1, fig. 10) and the motor constants
of (10).

Keys come from the paper's model as :mod:`sims.plants.parallel_rotary` implements it
(:class:`~sims.plants.parallel_rotary.ParallelParams`, its ``r_1 … r_11``, ``t_a``, ``t_b``,
the linearization (14)) and :func:`sims.design.parallel_rotary.smallest_singular_value`
of the controllability matrix (30): nothing is typed in.

- ``ex-parallel.1``: the natural frequencies ``ω_k = √(r_7/r_9)``, ``√(r_8/r_10)`` of two
  uniform rods, whether (14) is controllable without friction (``σ_min(M_c) > 0``), and
  which change of table 5's pendulums makes ``σ_min(M_c)`` vanish (fig. 10: identical rods);
- ``ex-parallel.2``: ``t_a = n²K_T K_E/R_a``, ``t_b = nK_T/R_a`` (10) and the arm's damping
  ``b_a + t_a`` of (11) for a student's motor; the lecture variant is table 5 (gear
  ``n = 5`` for "1 : 5", the assumption of :class:`ParallelParams`).
"""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np

from sims.design.parallel_rotary import smallest_singular_value
from sims.plants.parallel_rotary import TABLE5, ParallelParams

from ..kinds import ChoiceAnswer, NumberAnswer, TrueFalseAnswer
from .base import Exercise, Part, Variant
from .ch09 import t
from .equations import cite_paper

__all__ = ["EXERCISES", "change_params", "natural_frequencies", "rank_deficient", "rods",
           "uncontrollable_changes"]

PAPER = "parallel"
#: σ_min(M_c) below this counts as 0 (fig. 10 plots σ_min itself: the singular cases come
#: out below 1e-10, the controllable ones of these rods above 1e-2; a test checks the gap)
RANK_TOL = 1e-6


def rods(v: Variant, friction: bool = True) -> ParallelParams:
    """Table 5 with the two pendulums uniform rods of the variant (``J = m l²/3`` about the
    centre of mass, ``l`` pivot to the centre); without friction ``b_a = b_p1 = b_p2 = 0``."""
    m1, l1, m2, l2 = (float(v[k]) for k in ("m1", "l1", "m2", "l2"))
    p = dataclasses.replace(TABLE5, m_p1=m1, l_p1=l1, J_p1=m1 * l1**2 / 3,
                            m_p2=m2, l_p2=l2, J_p2=m2 * l2**2 / 3)
    return p if friction else dataclasses.replace(p, b_a=0.0, b_p1=0.0, b_p2=0.0)


def natural_frequencies(params: ParallelParams) -> tuple[float, float]:
    """``√(r_7/r_9)``, ``√(r_8/r_10)``: each pendulum of (8), (9) on an arm held still."""
    r = params.r()
    return float(np.sqrt(r["r7"] / r["r9"])), float(np.sqrt(r["r8"] / r["r10"]))


def rank_deficient(params: ParallelParams) -> bool:
    """``σ_min(M_c)`` of (30) is 0 (below :data:`RANK_TOL`) for the linearization (14)."""
    return smallest_singular_value(params) <= RANK_TOL


def change_params(choice: str) -> ParallelParams:
    """Table 5 with one change (the options of ``ex-parallel.1`` part ``cond``)."""
    p = TABLE5
    if choice == "a":  # pendulum 2 the same rod as pendulum 1 (length, mass, inertia, b)
        return dataclasses.replace(p, m_p2=p.m_p1, l_p2=p.l_p1, J_p2=p.J_p1, b_p2=p.b_p1)
    if choice == "b":  # only the masses equal
        return dataclasses.replace(p, m_p2=p.m_p1)
    if choice == "c":  # the arm twice as long
        return dataclasses.replace(p, l_a=2 * p.l_a)
    if choice == "d":  # the arm's friction removed
        return dataclasses.replace(p, b_a=0.0)
    raise KeyError(choice)


CHANGES = ("a", "b", "c", "d")


@cache
def uncontrollable_changes() -> tuple[str, ...]:
    """The options of :func:`change_params` whose ``M_c`` loses rank."""
    return tuple(c for c in CHANGES if rank_deficient(change_params(c)))


_LENGTHS = (0.075, 0.1, 0.125, 0.15, 0.175)  # m: the 15–35 cm rods, pivot to centre


def _rod_variants(rng: np.random.Generator) -> dict[str, float]:
    l1 = float(rng.choice(_LENGTHS))
    others = [x for x in _LENGTHS if x != l1]
    l2 = l1 if rng.random() < 0.5 else float(rng.choice(others))
    return {"m1": round(float(rng.uniform(0.02, 0.06)), 3), "l1": l1,
            "m2": round(float(rng.uniform(0.02, 0.06)), 3), "l2": l2}


_RODS = t(
    "振子 1: $m_{p1} = {m1}$ kg, $l_{p1} = {l1}$ m、振子 2: $m_{p2} = {m2}$ kg, "
    "$l_{p2} = {l2}$ m",
    "pendulum 1: $m_{p1} = {m1}$ kg, $l_{p1} = {l1}$ m; pendulum 2: $m_{p2} = {m2}$ kg, "
    "$l_{p2} = {l2}$ m")

EX_PARALLEL_1 = Exercise(
    None, 1,
    t("2 本の振子の可制御性 (図 10)", "Controllability of the two pendulums (fig. 10)"),
    t("並列回転型倒立振子の線形化モデル (14) の可制御性行列 $M_c$ (30) の最小特異値 "
      "$\\sigma_{\\min}(M_c)$ は、図 10 のように振子の長さ $l_{p1}, l_{p2}$ で変わる。2 本の振子は"
      "一様な棒とし、重心まわりの慣性モーメントを $J_{pk} = m_{pk} l_{pk}^2/3$ とする "
      "($l_{pk}$ は回転中心から重心まで)。" + _RODS.ja + "、$g = 9.8$ m/s²、アームとモータは"
      "表 5 の値とする。アームを止めた振子 $k$ の固有振動数は (8), (9) から "
      "$\\omega_1 = \\sqrt{r_7/r_9}$, $\\omega_2 = \\sqrt{r_8/r_{10}}$ "
      "($r_7 = g l_{p1} m_{p1}$, $r_9 = J_{p1} + l_{p1}^2 m_{p1}$, "
      "$r_8 = g l_{p2} m_{p2}$, $r_{10} = J_{p2} + l_{p2}^2 m_{p2}$)。",
      "The smallest singular value $\\sigma_{\\min}(M_c)$ of the controllability matrix "
      "$M_c$ (30) of the parallel rotary pendulum's linearization (14) depends on the "
      "pendulums' lengths $l_{p1}, l_{p2}$ (fig. 10). Take both pendulums uniform rods with "
      "inertia $J_{pk} = m_{pk} l_{pk}^2/3$ about the centre of mass ($l_{pk}$ from the pivot "
      "to the centre of mass): " + _RODS.en + ", $g = 9.8$ m/s²; arm and motor as in "
      "table 5. With the arm held still, pendulum $k$ of (8), (9) has the natural frequency "
      "$\\omega_1 = \\sqrt{r_7/r_9}$, $\\omega_2 = \\sqrt{r_8/r_{10}}$ "
      "($r_7 = g l_{p1} m_{p1}$, $r_9 = J_{p1} + l_{p1}^2 m_{p1}$, "
      "$r_8 = g l_{p2} m_{p2}$, $r_{10} = J_{p2} + l_{p2}^2 m_{p2}$)."),
    (Part("w1", t("振子 1 の固有振動数 $\\omega_1$ [rad/s]",
                  "natural frequency $\\omega_1$ of pendulum 1 [rad/s]"),
          NumberAnswer(rel_tol=2e-3, unit="rad/s"),
          lambda v: natural_frequencies(rods(v))[0]),
     Part("w2", t("振子 2 の固有振動数 $\\omega_2$ [rad/s]",
                  "natural frequency $\\omega_2$ of pendulum 2 [rad/s]"),
          NumberAnswer(rel_tol=2e-3, unit="rad/s"),
          lambda v: natural_frequencies(rods(v))[1]),
     Part("ctrb", t("粘性摩擦を無視する ($b_a = b_{p1} = b_{p2} = 0$) とき、(14) は可制御か"
                    "（正/誤）",
                    "without viscous friction ($b_a = b_{p1} = b_{p2} = 0$), is (14) "
                    "controllable? (true/false)"),
          TrueFalseAnswer(), lambda v: not rank_deficient(rods(v, friction=False))),
     Part("cond", t(
         "表 5 の実験機 (摩擦も表 5 のとおり) のどこか 1 か所だけを変える。"
         "$\\sigma_{\\min}(M_c) = 0$ となる (可制御でなくなる) のはどれか: "
         "(a) 振子 2 を振子 1 と同じ棒にする (長さ・質量・慣性モーメント・粘性摩擦が同じ)、"
         "(b) 振子 2 の質量だけを振子 1 と同じにする、(c) アームの長さ $l_a$ を 2 倍にする、"
         "(d) アームの粘性摩擦を $b_a = 0$ にする",
         "Change one thing of table 5's apparatus (friction as in table 5). Which change "
         "makes $\\sigma_{\\min}(M_c) = 0$ (no longer controllable)? (a) pendulum 2 the same "
         "rod as pendulum 1 (same length, mass, inertia and viscous friction), (b) only "
         "pendulum 2's mass equal to pendulum 1's, (c) the arm length $l_a$ doubled, "
         "(d) no viscous friction of the arm, $b_a = 0$"),
         ChoiceAnswer(choices=CHANGES), lambda v: uncontrollable_changes()[0])),
    "paper 000 (parallel rotary pendulum), sec. 5.1, (8), (9), (14), (30), fig. 10",
    variants=_rod_variants,
    lecture_variant={"m1": TABLE5.m_p1, "l1": TABLE5.l_p1, "m2": TABLE5.m_p2,
                     "l2": TABLE5.l_p2},
    equations=cite_paper(PAPER, "30"), scenarios=("parallel-fig10",), paper=PAPER)


def motor(v: Variant) -> ParallelParams:
    """Table 5 with the student's motor and gear."""
    return dataclasses.replace(TABLE5, R_a=float(v["R_a"]), K_T=float(v["K_T"]),
                               K_E=float(v["K_E"]), n=float(v["n"]))


def _motor_variants(rng: np.random.Generator) -> dict[str, float]:
    return {"R_a": round(float(rng.uniform(0.12, 0.4)), 3),
            "K_T": round(float(rng.uniform(0.012, 0.03)), 4),
            "K_E": round(float(rng.uniform(0.06, 0.15)), 4),
            "n": float(rng.choice((3, 4, 5, 6, 8)))}


EX_PARALLEL_2 = Exercise(
    None, 2,
    t("モータの定数 $t_a$, $t_b$ (10)", "Motor constants $t_a$, $t_b$ (10)"),
    t("実験機の直流サーボモータ (10) の定数 $t_a$, $t_b$ を求めよ。電機子抵抗 "
      "$R_a = {R_a}$ Ω、トルク定数 $K_T = {K_T}$ N·m/A、逆起電力定数 $K_E = {K_E}$ V·s/rad、"
      "モータと回転アームのギア比 $n = {n}$ (アームが 1 回転する間にモータが $n$ 回転)、"
      "アームの粘性摩擦係数 $b_a = 5.32 \\times 10^{-2}$ N·m·s/rad (表 5)。",
      "Find the constants $t_a$, $t_b$ of the apparatus' DC servo motor (10): armature "
      "resistance $R_a = {R_a}$ Ω, torque constant $K_T = {K_T}$ N·m/A, back-emf constant "
      "$K_E = {K_E}$ V·s/rad, gear ratio between motor and arm $n = {n}$ (the motor turns "
      "$n$ times per turn of the arm), viscous friction of the arm "
      "$b_a = 5.32 \\times 10^{-2}$ N·m·s/rad (table 5)."),
    (Part("t_a", t("$t_a$ [N·m·s/rad]", "$t_a$ [N·m·s/rad]"), NumberAnswer(rel_tol=2e-3),
          lambda v: motor(v).t_a),
     Part("t_b", t("$t_b$ [N·m/V]", "$t_b$ [N·m/V]"), NumberAnswer(rel_tol=2e-3),
          lambda v: motor(v).t_b),
     Part("damping", t("(11) の $R_1$ で $\\dot\\phi$ にかかる減衰係数 $b_a + t_a$ "
                       "[N·m·s/rad]",
                       "the damping $b_a + t_a$ that multiplies $\\dot\\phi$ in $R_1$ of "
                       "(11) [N·m·s/rad]"),
          NumberAnswer(rel_tol=2e-3), lambda v: motor(v).b_a + motor(v).t_a)),
    "paper 000 (parallel rotary pendulum), sec. 3.1, (10), (11), table 5",
    variants=_motor_variants,
    lecture_variant={"R_a": TABLE5.R_a, "K_T": TABLE5.K_T, "K_E": TABLE5.K_E,
                     "n": TABLE5.n},
    equations=cite_paper(PAPER, "10"), paper=PAPER)

EXERCISES: tuple[Exercise, ...] = (EX_PARALLEL_1, EX_PARALLEL_2)
