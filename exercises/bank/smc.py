"""Exercises on seed 001 (スライディングモード制御による倒立振子のロバスト制御, Kushiro NCT):
the optimal switching hyperplane (11)–(18) of sec. 7, the disturbance bound and the
smoothed law (26), (29), and the filter of Fig. 6.

Keys come from the paper's model and design as :mod:`sims` implements them: the
integral-augmented model of sec. 7 (:func:`sims.design.sliding_mode.augmented_model`, the
linearization (3)–(6) with the printed physical parameters), the hyperplane
:func:`~sims.design.sliding_mode.sliding_mode_design` (which reproduces the printed
``S`` for ``Q = diag{0.05, 0.25, 4.00, 0.00, 1.00}``), the bound ``ρ = (R/(K_g K_m))κ`` of
sec. 5.1 (:func:`~sims.design.sliding_mode.disturbance_bound`) and the filter's response
:func:`sims.scenarios.smc.filter_response`.

- ``ex-smc.1``: ``S`` of (18) for a student's ``Q`` and the poles of the sliding motion;
- ``ex-smc.2``: the smallest ``ρ̄`` of (26) for ``|w| ≤ κ``, whether a given ``ρ̄``
  suffices, and the smoothed switching term of (26) with (29);
- ``ex-smc.3``: the corner frequencies, the mid-band gain and the peak gain of the filter
  of Fig. 6 (``T_lp1 = T_lp2``).
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy.optimize import minimize_scalar

from sims.design import sliding_mode as sm
from sims.scenarios.smc import LPF, Q_PAPER, filter_response

from ..kinds import MatrixAnswer, NumberAnswer, NumberSetAnswer, TrueFalseAnswer
from .base import Exercise, Part, Variant
from .ch09 import t
from .equations import cite_paper

__all__ = ["EXERCISES", "PRINTED_S", "filter_numbers", "hyperplane"]

PAPER = "smc"
#: the hyperplane sec. 7 prints for Q_PAPER (a test checks the key against it)
PRINTED_S = (-0.224, -0.680, 10.456, -0.474, 1.000)

_Q_NAMES = ("q1", "q2", "q3", "q4", "q5")


def _q(v: Variant) -> np.ndarray:
    return np.diag([float(v[k]) for k in _Q_NAMES])


@cache
def _design(q: tuple[float, ...]) -> tuple[np.ndarray, tuple[complex, ...]]:
    d = sm.sliding_mode_design(np.diag(q))
    return np.asarray(d.gains["S"], float).reshape(1, -1), d.closed_loop_poles


def hyperplane(v: Variant) -> tuple[np.ndarray, tuple[complex, ...]]:
    """``S`` (1 × 5, over ``z``) of (18) for the variant's ``Q``, and the poles of the
    motion on ``σ = 0``: the eigenvalues of ``Ā_11 − Ā_12 S_2⁻¹S_1`` (from (17))."""
    return _design(tuple(float(v[k]) for k in _Q_NAMES))


def _matrix_tex(M: np.ndarray) -> str:
    rows = [" & ".join(f"{x:.5g}" if x != 0 else "0" for x in row) for row in M]
    return "\\begin{bmatrix} " + " \\\\ ".join(rows) + " \\end{bmatrix}"


_A_HAT, _B_HAT, _ = sm.augmented_model()
_MODEL_TEX = (f"$\\hat A = {_matrix_tex(_A_HAT)}$, "
              f"$\\hat B_1 = {_matrix_tex(_B_HAT)}$")


def _q_variants(rng: np.random.Generator) -> dict[str, float]:
    return {"q1": round(float(rng.uniform(0.02, 0.2)), 2),
            "q2": round(float(rng.uniform(0.1, 1.0)), 2),
            "q3": round(float(rng.uniform(1.0, 8.0)), 1),
            "q4": 0.0,
            "q5": float(rng.choice((0.5, 1.0, 2.0)))}


EX_SMC_1 = Exercise(
    None, 1,
    t("最適な切換超平面 $S$ (18)", "Optimal switching hyperplane $S$ (18)"),
    t("7 節のアーム角の積分 $\\zeta$ (30) を加えた回転型倒立振子のモデル "
      "$\\dot{\\hat x} = \\hat A\\hat x + \\hat B_1 u$, "
      "$\\hat x = [\\zeta\\ \\phi\\ \\theta\\ \\dot\\phi\\ \\dot\\theta]^T$ は、"
      "論文の物理パラメータ ($m = 0.174$, $l = 0.5$, $L = 0.17$, $R = 2.6$, $J = 0.014$, "
      "$I = 0.0145$, $K_m = 0.00767$, $K_g = 70$, $g = 9.8$) で " + _MODEL_TEX
      + " (有効数字 5 桁) となる。"
      "変換 (8) ($E_3$ を $E_4$ とする) で正準形 (10) にし、評価関数 (11) の重み "
      "$Q = \\mathrm{diag}\\{{q1}, {q2}, {q3}, {q4}, {q5}\\}$ について、(14), (15) の最適制御問題"
      "のリカッチ方程式の解 $P$ から切換超平面 $S$ (18) を求めよ。",
      "The rotary pendulum of sec. 7 with the arm angle's integral $\\zeta$ (30), "
      "$\\dot{\\hat x} = \\hat A\\hat x + \\hat B_1 u$, "
      "$\\hat x = [\\zeta\\ \\phi\\ \\theta\\ \\dot\\phi\\ \\dot\\theta]^T$, has with the paper's "
      "physical parameters ($m = 0.174$, $l = 0.5$, $L = 0.17$, $R = 2.6$, $J = 0.014$, "
      "$I = 0.0145$, $K_m = 0.00767$, $K_g = 70$, $g = 9.8$) " + _MODEL_TEX + " (five "
      "significant digits). Bring it to the regular form (10) by the transformation (8) "
      "(with $E_4$ for $E_3$) and, for the weight "
      "$Q = \\mathrm{diag}\\{{q1}, {q2}, {q3}, {q4}, {q5}\\}$ of the cost (11), find the "
      "switching hyperplane $S$ (18) from the solution $P$ of the Riccati equation of the "
      "optimal control problem (14), (15)."),
    (Part("S", t("$S$ (1 行 5 列、$z$ の座標で)", "$S$ (a 1 × 5 row, in the coordinates $z$)"),
          MatrixAnswer(rel_tol=2e-3, abs_tol=1e-3), lambda v: hyperplane(v)[0],
          appendix="sec. 7: S = [-0.224, -0.680, 10.456, -0.474, 1.000]"),
     Part("poles", t("スライディングモード ($\\sigma = Sz = 0$) での $z_1$ の運動 "
                     "$\\dot z_1 = (\\bar A_{11} - \\bar A_{12}S_2^{-1}S_1)z_1$ (17) の 4 つの極",
                     "the four poles of the motion of $z_1$ in the sliding mode "
                     "($\\sigma = Sz = 0$), "
                     "$\\dot z_1 = (\\bar A_{11} - \\bar A_{12}S_2^{-1}S_1)z_1$ (17)"),
          NumberSetAnswer(rel_tol=5e-3, abs_tol=1e-3), lambda v: list(hyperplane(v)[1]))),
    "paper 001 (sliding-mode control), sec. 4.1, (8)–(18), sec. 7",
    variants=_q_variants,
    lecture_variant=dict(zip(_Q_NAMES, Q_PAPER, strict=True)),
    equations=cite_paper(PAPER, "8", "14", "15", "18"), scenarios=("smc-fig2",), paper=PAPER)


def _bound(v: Variant) -> float:
    return sm.disturbance_bound(float(v["kappa"]))


def _switching_term(v: Variant) -> float:
    """The second term of (26) with (29): ``−ρ̄ σ/(|σ| + δ)``."""
    sigma, delta = float(v["sigma"]), float(v["delta"])
    return -float(v["rhobar"]) * sigma / (abs(sigma) + delta)


def _law_variants(rng: np.random.Generator) -> dict[str, float]:
    while True:
        kappa = round(float(rng.uniform(0.3, 2.0)), 2)
        rhobar = float(rng.choice((3.0, 4.0, 5.0, 6.0, 8.0)))
        # keep ρ̄ clear of the bound: the true/false part must not hinge on rounding
        if abs(rhobar - sm.disturbance_bound(kappa)) > 0.05 * rhobar:
            break
    sigma = round(float(rng.uniform(0.02, 0.5)), 3) * float(rng.choice((-1.0, 1.0)))
    return {"kappa": kappa, "rhobar": rhobar, "sigma": sigma,
            "delta": float(rng.choice((0.05, 0.1, 0.2, 0.5)))}


EX_SMC_2 = Exercise(
    None, 2,
    t("外乱抑制型制御則 (26) と平滑化 (29)", "The disturbance-rejecting law (26) and its "
      "smoothing (29)"),
    t("外乱トルク $w$ がモータに加わるとき、(6) はマッチング条件を満たし "
      "$\\dot x = Ax + B_1\\{u + h(t)\\}$ (25), $h = \\frac{R}{K_g K_m} w$ となる。"
      "$|w(t)| \\le \\kappa = {kappa}$ N·m とし、$R = 2.6$ Ω, $K_m = 0.00767$, $K_g = 70$ とする。"
      "制御則 (26) は $(\\bar\\rho - \\rho(t))S\\bar B_1 > 0$ ならば $\\dot V < 0$ を与える (28)。"
      "実装では切換項を (29) で平滑化する。",
      "With a disturbance torque $w$ at the motor, (6) satisfies the matching condition: "
      "$\\dot x = Ax + B_1\\{u + h(t)\\}$ (25), $h = \\frac{R}{K_g K_m} w$. Let "
      "$|w(t)| \\le \\kappa = {kappa}$ N·m and $R = 2.6$ Ω, $K_m = 0.00767$, $K_g = 70$. The "
      "law (26) gives $\\dot V < 0$ if $(\\bar\\rho - \\rho(t))S\\bar B_1 > 0$ (28). In practice "
      "the switching term is smoothed by (29)."),
    (Part("rho", t("$|h(t)| \\le \\rho$ となる上界 $\\rho = \\frac{R}{K_g K_m}\\kappa$ "
                   "($\\bar\\rho$ はこれより大きくとる) [V]",
                   "the bound $\\rho = \\frac{R}{K_g K_m}\\kappa$ with $|h(t)| \\le \\rho$ "
                   "($\\bar\\rho$ must exceed it) [V]"),
          NumberAnswer(rel_tol=2e-3, unit="V"), _bound),
     Part("enough", t("$\\bar\\rho = {rhobar}$ で $\\dot V < 0$ が保証されるか（正/誤）",
                      "does $\\bar\\rho = {rhobar}$ guarantee $\\dot V < 0$? (true/false)"),
          TrueFalseAnswer(), lambda v: float(v["rhobar"]) > _bound(v)),
     Part("term", t("$\\bar\\rho = {rhobar}$, $\\delta = {delta}$, $\\sigma = {sigma}$ のとき、"
                    "(29) で平滑化した (26) の第 2 項 "
                    "$-\\bar\\rho\\frac{\\sigma}{\\|\\sigma\\| + \\delta}$ の値 [V]",
                    "the second term of (26) smoothed by (29), "
                    "$-\\bar\\rho\\frac{\\sigma}{\\|\\sigma\\| + \\delta}$, for "
                    "$\\bar\\rho = {rhobar}$, $\\delta = {delta}$, $\\sigma = {sigma}$ [V]"),
          NumberAnswer(rel_tol=2e-3, unit="V"), _switching_term)),
    "paper 001 (sliding-mode control), sec. 5, (25)–(29), sec. 7.1",
    variants=_law_variants,
    # the paper's numbers: κ = 0.5 (the disturbance 0.5 sin(2πt/5)), ρ̄ = 5, δ = 0.1
    # (sec. 7.1); σ = 0.1 is ASSUMED (the paper prints no value of σ)
    lecture_variant={"kappa": 0.5, "rhobar": 5.0, "sigma": 0.1, "delta": 0.1},
    equations=cite_paper(PAPER, "26", "29"), scenarios=("smc-fig2", "smc-fig4"),
    paper=PAPER)


@cache
def filter_numbers(a: float, k: float, T: float) -> dict[str, object]:
    """Fig. 6's filter for ``a_lp = a``, ``k_lp = k``, ``T_lp1 = T_lp2 = T``.

    ``corners``: ``|roots|`` of the denominator ``(aTs + 1)(Ts + 1)``; ``asymptote``: the
    mid-band gain, the numerator ``a k T s`` over the dominant terms ``1 · Ts`` of the
    denominator between the corners; ``peak``: ``max |F(jω)|`` (numerically, over
    ``log ω``) and its frequency.
    """
    den = np.polymul([a * T, 1.0], [T, 1.0])
    corners = tuple(sorted(float(abs(r)) for r in np.roots(den)))
    res = minimize_scalar(lambda lw: -abs(filter_response(np.array([10.0**lw]), a, k, T, T)[0]),
                          bounds=(np.log10(corners[0]) - 2, np.log10(corners[1]) + 2),
                          method="bounded", options={"xatol": 1e-10})
    return {"corners": corners, "asymptote": a * k * T / T, "peak": float(-res.fun),
            "peak_omega": float(10.0**res.x)}


def _filter(v: Variant) -> dict[str, object]:
    return filter_numbers(float(v["a_lp"]), float(v["k_lp"]), float(v["T_lp"]))


def _filter_variants(rng: np.random.Generator) -> dict[str, float]:
    return {"a_lp": float(rng.choice((0.05, 0.1, 0.2))),
            "k_lp": float(rng.choice((5.0, 8.0, 10.0, 15.0, 20.0))),
            "T_lp": float(rng.choice((0.5, 1.0, 2.0)))}


EX_SMC_3 = Exercise(
    None, 3,
    t("角速度のためのフィルタ (図 6)", "The velocity filter (fig. 6)"),
    t("実験では角度の数値微分につぎのフィルタを挿入した: "
      "$F(s) = \\frac{a_{lp}k_{lp}(sT_{lp1})}{(a_{lp}T_{lp1}s+1)(T_{lp2}s+1)}$、"
      "$a_{lp} = {a_lp}$, $k_{lp} = {k_lp}$, $T_{lp1} = T_{lp2} = {T_lp}$ s。"
      "ボード線図 (図 6) の数値を求めよ。",
      "The experiment inserted this filter after the angles' numerical derivatives: "
      "$F(s) = \\frac{a_{lp}k_{lp}(sT_{lp1})}{(a_{lp}T_{lp1}s+1)(T_{lp2}s+1)}$, "
      "$a_{lp} = {a_lp}$, $k_{lp} = {k_lp}$, $T_{lp1} = T_{lp2} = {T_lp}$ s. Find the numbers "
      "of its Bode plot (fig. 6)."),
    (Part("corners", t("2 つの折点周波数 [rad/s]", "the two corner frequencies [rad/s]"),
          NumberSetAnswer(rel_tol=2e-3, item_en="corner frequency", item_ja="折点周波数"),
          lambda v: list(_filter(v)["corners"])),  # type: ignore[arg-type]
     Part("mid", t("2 つの折点の間の漸近利得 (倍率)",
                   "the asymptotic gain between the two corners (a ratio)"),
          NumberAnswer(rel_tol=2e-3), lambda v: _filter(v)["asymptote"]),
     Part("peak", t("$|F(j\\omega)|$ の最大値 (倍率)", "the largest $|F(j\\omega)|$ (a ratio)"),
          NumberAnswer(rel_tol=2e-3), lambda v: _filter(v)["peak"])),
    "paper 001 (sliding-mode control), sec. 7.2, fig. 6",
    variants=_filter_variants,
    lecture_variant={"a_lp": LPF["a_lp"], "k_lp": LPF["k_lp"], "T_lp": LPF["T_lp1"]},
    scenarios=("smc-fig6",), paper=PAPER)

EXERCISES: tuple[Exercise, ...] = (EX_SMC_1, EX_SMC_2, EX_SMC_3)
