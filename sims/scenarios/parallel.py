"""Seed 000: the parallel rotary inverted pendulum: controllability (Fig. 10), LQR (Figs. 11–16).

Plant: :mod:`sims.plants.parallel_rotary`, the nonlinear model (11) with table 5's
parameters; the LQR (34) designed on its linearization (14) with
``Q = diag(5, 10, 10, 1, 5, 5)``, ``R = 8`` (35); ``|u| ≤ 15`` V (sec. 5.4); from
``x(0) = [0, 10°, 10°, 0, 0, 0]``. Δt = 1 ms (sec. 5.5).

- ``parallel-fig10``: ``σ_min`` of the controllability matrix (30) over ``(l_p1, l_p2)``,
  under three readings of what else changes with a pendulum's length;
- ``parallel-fig11`` (Figs. 11, 12): the law on the true state;
- ``parallel-fig13`` (Figs. 13–16): the velocities from the observer (40) of the dual LQR,
  ``x̂(0) = 0``. The paper gives no ``Q_o``, ``R_o``: ``Q_o = 100 I``, ``R_o = I`` (ASSUMED)
  make the estimate converge in about a second, as the paper reports.

Either may take the velocities from the pseudo-differentiator (44) of the experiment
instead. Table 5 is ambiguous (see :class:`sims.plants.parallel_rotary.ParallelParams`):
its ``J_p`` are inertias about the pivots (``r_9``, ``r_10``), and pendulum 1 mixes rods
(``J_p1`` of the 25 cm rod, ``l_p1``, ``b_p1`` of the 20 cm one); the rods are a choice.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..controllers import parallel_sf
from ..design import parallel_rotary as pd
from ..design.result import Design
from ..design.state_feedback import DesignError
from ..engine import SimResult
from ..labels import design
from ..params import Param, ParamError, Text
from ..plants import parallel_rotary as pp
from ..references import ReferenceSpec
from .base import Criterion, Fact, Scenario, Setup, Signal, StaticData, float_param
from .ch7 import design_error

DT = 0.001  # s, sec. 5.5, 6
DURATION = 10.0  # s; ASSUMED (the paper draws no time axis here)
Q_PAPER = (5.0, 10.0, 10.0, 1.0, 5.0, 5.0)  # (35)
R_PAPER = 8.0  # (35)
U_MAX = 15.0  # V, sec. 5.4
THETA0 = 10.0 * math.pi / 180.0  # rad, sec. 5.4
Q_O, R_O = (100.0,) * 6, (1.0,) * 3  # ASSUMED (see the module docstring)
OMEGA_C = 62.38  # rad/s, (44): a cut-off of 10 Hz
#: "各状態が原点に収束している": the angles within this at the end of the run (ASSUMED)
CONVERGED_DEG = 0.1
#: the estimate has converged once |θ̇_k − θ̂̇_k| stays below this [rad/s] (ASSUMED)
ESTIMATE_BAND = 0.01
X_ENTRIES = ("φ", "θ_1", "θ_2", "φ̇", "θ̇_1", "θ̇_2")
#: table 4's 20 cm rod: r_9 about its pivot (l_p1 = 0.1 m, b_p1 = 3.48×10⁻⁴ are its values)
R9_20CM = 3.73e-4


def rods(choice: str) -> pp.ParallelParams:
    """Table 5 as printed, or with pendulum 1 made of the 20 cm rod throughout."""
    if choice == "table5":
        return pp.TABLE5
    return pp.with_pivot_inertias(pp.TABLE5, R9_20CM, pp.TABLE5.J_p2 + pp.TABLE5.r()["r2"])


def _params(velocity: str) -> tuple[Param, ...]:
    return (
        float_param("R", R_PAPER, 1e-4, 1e4, "", "入力の重み R", "input weight R", "(35)",
                    log=True),
        Param("Q", list(Q_PAPER), 0.0, 1e4, "", Text(
            "状態の重み Q (対角成分、x = [φ, θ_1, θ_2, φ̇, θ̇_1, θ̇_2])",
            "state weights Q (diagonal, x = [φ, θ_1, θ_2, φ̇, θ̇_1, θ̇_2])"),
            kind="diag", count=6, entries=X_ENTRIES, log=True, log_min=1e-4, source="(35)"),
        Param("velocity", velocity, kind="choice",
              choices=("measured", "observer", "differentiator"),
              label=Text("制御則が使う角速度", "the velocities the law uses"),
              source="sec. 5.4, 5.5, 6.1",
              choice_labels={
                  "measured": Text("真の角速度 (図 11, 12)", "the true velocities (Figs. 11, 12)"),
                  "observer": Text("オブザーバ (40) の推定値 (図 13〜16)",
                                   "the observer's (40) estimates (Figs. 13–16)"),
                  "differentiator": Text("擬似微分器 (44) (実験)",
                                         "the pseudo-differentiator (44) (experiment)")}),
        Param("Q_o", list(Q_O), 1e-6, 1e6, "", Text(
            "オブザーバ設計の重み Q_o (対角成分) (41)",
            "observer design weights Q_o (diagonal) (41)"), kind="diag", count=6,
            entries=X_ENTRIES, log=True, source="assumed: (41)"),
        Param("R_o", list(R_O), 1e-6, 1e6, "", Text(
            "オブザーバ設計の重み R_o (対角成分、φ, θ_1, θ_2 の測定) (41)",
            "observer design weights R_o (diagonal, the measured φ, θ_1, θ_2) (41)"),
            kind="diag", count=3, entries=("φ", "θ_1", "θ_2"), log=True,
            source="assumed: (41)"),
        float_param("omega_c", OMEGA_C, 1.0, 1000.0, "rad/s", "擬似微分器の折点 ω_c (44)",
                    "pseudo-differentiator corner ω_c (44)", "(44)", log=True),
        float_param("u_max", U_MAX, 0.1, 100.0, "V", "入力電圧の飽和", "input voltage limit",
                    "sec. 5.4", log=True),
        float_param("theta1_0", THETA0, -0.5, 0.5, "rad", "振子 1 の初期角 θ_1(0)",
                    "initial angle θ_1(0) of pendulum 1", "sec. 5.4: 10°"),
        float_param("theta2_0", THETA0, -0.5, 0.5, "rad", "振子 2 の初期角 θ_2(0)",
                    "initial angle θ_2(0) of pendulum 2", "sec. 5.4: 10°"),
        Param("rods", "table5", kind="choice", choices=("table5", "rod20"),
              label=Text("振子のパラメータ", "the pendulums' parameters"), source="table 4, 5",
              choice_labels={
                  "table5": Text("表 5 のまま (J_p1 は 25 cm の振子、l_p1, b_p1 は 20 cm)",
                                 "table 5 as printed (J_p1 of the 25 cm rod, l_p1 and b_p1 of "
                                 "the 20 cm rod)"),
                  "rod20": Text("振子 1 を表 4 の 20 cm の振子でそろえる (r_9 = 3.73×10⁻⁴)",
                                "pendulum 1 the 20 cm rod of table 4 throughout "
                                "(r_9 = 3.73×10⁻⁴)")}),
        Param("linear", False, kind="bool",
              label=Text("線形化したモデル (14) で模擬する", "simulate the linearization (14)"),
              source="(14)"),
    )


def derived_values(s: SimResult, has_estimate: bool) -> dict[str, Any]:
    """``angles_final_deg`` (largest ``|φ|, |θ_k|`` over the last second) and, with an
    observer, ``estimate_time`` (when ``|θ̇_k − θ̂̇_k|`` of both pendulums stays within
    :data:`ESTIMATE_BAND`)."""
    t = s.t
    last = t >= t[-1] - 1.0
    out: dict[str, Any] = {
        "angles_final_deg": float(np.abs(s.y[last, :3]).max() * 180 / math.pi)}
    if has_estimate:
        err = np.abs(s.log[:, 1:3] - s.y[:, 4:6]).max(axis=1)
        outside = np.flatnonzero(err > ESTIMATE_BAND)
        out["estimate_time"] = (0.0 if not len(outside) else
                                float(t[outside[-1] + 1]) if outside[-1] + 1 < len(t)
                                else None)
    return out


def _build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
           ) -> Setup:
    params = rods(values["rods"])
    try:
        d = pd.lqr_design(np.diag(values["Q"]), values["R"], params)
    except DesignError as err:
        raise design_error("Q", values["Q"], err) from None
    A, B = d.extra["A"], np.asarray(d.extra["B"]).reshape(6, 1)
    K, u_max, velocity = d.gains["K"], values["u_max"], values["velocity"]
    extra = dict(d.extra)
    x0 = (0.0, values["theta1_0"], values["theta2_0"], 0.0, 0.0, 0.0)
    if velocity == "observer":
        try:
            L, poles = pd.observer_gain(np.diag(values["Q_o"]), np.diag(values["R_o"]), params)
        except DesignError as err:
            raise design_error("Q_o", values["Q_o"], err) from None
        ctrl = parallel_sf.observer_controller(K, L, A, B, dt, u_max)
        extra.update(L=L, observer_poles=[complex(p) for p in poles])
    elif velocity == "differentiator":
        ctrl = parallel_sf.differentiator_controller(K, values["omega_c"], dt, u_max, x0[:3])
    else:
        ctrl = parallel_sf.full_state_controller(K, u_max)
    d = Design(d.gains, d.closed_loop_poles, extra)
    model = pp.parallel_rotary(params, values["linear"], x0)
    spec = ReferenceSpec("constant", 0.0)  # a regulator: the origin

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        n = len(s.t)
        return {"phi": s.y[:, 0], "theta_1": s.y[:, 1], "theta_2": s.y[:, 2],
                "u": s.u[:, 0], "theta_1_dot": s.y[:, 4], "theta_2_dot": s.y[:, 5],
                "theta_1_dot_hat": s.log[:, 1], "theta_2_dot_hat": s.log[:, 2],
                "r": np.zeros(n)}

    linear_plant = pp.parallel_rotary(params, True)
    return Setup(model, ctrl, spec.sampled(duration, dt), d, signals,
                 saturation_limit=u_max, reference_spec=spec,
                 stability_pair=(linear_plant, ctrl),
                 derived=lambda s: derived_values(s, velocity == "observer"))


SIGNALS = (
    Signal("phi", Text("アームの回転角 φ", "arm angle φ"), "rad", "angles"),
    Signal("theta_1", Text("振子 1 の角度 θ_1", "pendulum 1 angle θ_1"), "rad", "angles"),
    Signal("theta_2", Text("振子 2 の角度 θ_2", "pendulum 2 angle θ_2"), "rad", "angles",
           "dashed"),
    Signal("u", Text("入力電圧 u", "input voltage u"), "V", "input"),
    Signal("theta_1_dot", Text("θ̇_1", "θ̇_1"), "rad/s", "rate1"),
    Signal("theta_1_dot_hat", Text("θ̇_1 の推定値", "estimate of θ̇_1"), "rad/s", "rate1",
           "dashed"),
    Signal("theta_2_dot", Text("θ̇_2", "θ̇_2"), "rad/s", "rate2"),
    Signal("theta_2_dot_hat", Text("θ̇_2 の推定値", "estimate of θ̇_2"), "rad/s", "rate2",
           "dashed"),
)
PANELS = {"angles": Text("角度 φ, θ_1, θ_2 (図 11, 13)", "angles φ, θ_1, θ_2 (Figs. 11, 13)"),
          "input": Text("入力電圧 u (図 12, 14)", "input voltage u (Figs. 12, 14)"),
          "rate1": Text("θ̇_1 (図 15)", "θ̇_1 (Fig. 15)"),
          "rate2": Text("θ̇_2 (図 16)", "θ̇_2 (Fig. 16)")}

DESIGN_LABELS = {
    "K": design("最適フィードバックゲイン K (u = −Kx) (34)",
                "optimal feedback gain K (u = −Kx) (34)", "", "K", "vector"),
    "closed_loop_poles": design("閉ループ極 (A − BK の固有値)",
                                "closed-loop poles (eigenvalues of A − BK)", "1/s", "",
                                "complex_list"),
    "A": design("線形化したモデルの A (14)", "A of the linearization (14)", "", "A", "matrix"),
    "B": design("線形化したモデルの B (14)", "B of the linearization (14)", "", "B", "vector"),
    "P": design("リッカチ方程式 (33) の解 P", "solution P of the Riccati equation (33)", "",
                "P", "matrix"),
    "controllability_sv_min": design("可制御性行列 (30) の最小特異値",
                                     "smallest singular value of the controllability matrix "
                                     "(30)", "", "\\sigma_{min}"),
    "L": design("オブザーバゲイン L = K_oᵀ (43)", "observer gain L = K_oᵀ (43)", "", "L",
                "matrix"),
    "observer_poles": design("オブザーバの極 (A − LC の固有値)",
                             "observer poles (eigenvalues of A − LC)", "1/s", "",
                             "complex_list"),
    "angles_final_deg": design("最後の 1 s の |φ|, |θ_1|, |θ_2| の最大値",
                               "largest |φ|, |θ_1|, |θ_2| over the last second", "deg", "",
                               simulated=True),
    "estimate_time": design(f"θ̇_1, θ̇_2 の推定誤差が {ESTIMATE_BAND:g} rad/s 以内に収まる時刻",
                            f"when the estimation errors of θ̇_1, θ̇_2 stay within "
                            f"{ESTIMATE_BAND:g} rad/s", "s", "", simulated=True),
}
KEYS = ("K", "closed_loop_poles", "controllability_sv_min", "A", "B", "P",
        "sampled_closed_loop_poles", "angles_final_deg")
OBSERVER_KEYS = KEYS + ("L", "observer_poles", "estimate_time")


def _natural_frequencies(params: pp.ParallelParams = pp.TABLE5) -> tuple[float, float]:
    """``√(r_7/r_9)``, ``√(r_8/r_10)``: each pendulum's own, on a still arm [rad/s]."""
    r = params.r()
    return math.sqrt(r["r7"] / r["r9"]), math.sqrt(r["r8"] / r["r10"])


_W1, _W2 = _natural_frequencies()
_K_ANGLE = float(np.abs(pd.lqr_design(np.diag(Q_PAPER), R_PAPER).gains["K"][1:3]).max())
_OBSERVER_GAP = Text(
    "双子は表 5 と仮定した Q_o, R_o で 10° から倒れる: 二つの振子の固有振動数 "
    f"({_W1:.2f} rad/s と {_W2:.2f} rad/s) が近いので可制御性が弱く、LQR の角度のゲインが "
    f"{_K_ANGLE:.0f} V/rad にもなり、約 1 s かかるオブザーバの推定誤差に耐えない。真の状態を"
    "使う図 11 の系は 10° から戻り、この系も初期角 2° なら推定が 1.5 s 以内に収束して"
    "原点に戻る。論文は Q_o, R_o を書いていない。",
    "The twin falls from 10° with table 5 and the assumed Q_o, R_o: the pendulums' natural "
    f"frequencies ({_W1:.2f} and {_W2:.2f} rad/s) are close, so controllability is weak, "
    f"the LQR's angle gains reach {_K_ANGLE:.0f} V/rad and do not tolerate the observer's "
    "estimation error, which takes about 1 s to vanish. With the true state "
    "(parallel-fig11) it returns from 10°; with the observer it returns from 2°, the "
    "estimate converging within 1.5 s. The paper gives no Q_o, R_o.")


def _facts(observer: bool) -> tuple[Fact, ...]:
    gap = _OBSERVER_GAP if observer else None
    out = (
        Fact("controllable", Text("二つの振子の固有振動数が異なるので可制御 (σ_min > 0)",
                                  "the pendulums' natural frequencies differ: controllable "
                                  "(σ_min > 0)"), "sec. 5, 5.1.2",
             "design.controllability_sv_min",
             criterion=Criterion(">", 0.0, Text("基準: σ_min(M_c) > 0",
                                                "criterion: σ_min(M_c) > 0"))),
        Fact("converges", Text("倒立状態近傍の初期状態から各状態が原点に収束している",
                               "from near the upright state every state converges to the "
                               "origin"), "sec. 5.4, Figs. 11, 13", "design.angles_final_deg",
             unit="deg", criterion=Criterion("<=", CONVERGED_DEG, Text(
                 f"基準: 最後の 1 s の角度 ≤ {CONVERGED_DEG:g}°",
                 f"criterion: the angles ≤ {CONVERGED_DEG:g}° over the last second")),
             known_gap=gap),
        Fact("input_range", Text("制御入力は実験可能な範囲 (15 V の飽和に達しない)",
                                 "the input stays within what the apparatus can take (it "
                                 "does not reach the 15 V saturation)"),
             "sec. 5.4, Figs. 12, 14", "metrics.max_abs_u", unit="V",
             criterion=Criterion("<", U_MAX, Text("基準: max|u| < 15 V",
                                                  "criterion: max|u| < 15 V")),
             known_gap=gap),
    )
    if observer:
        out += (Fact("estimate_time", Text("角速度を完全に推定するまでに 1 s 程度かかる",
                                           "the velocities are fully estimated after about "
                                           "1 s"), "sec. 5.5.3, Figs. 15, 16",
                     "design.estimate_time", unit="s", criterion=Criterion("<=", 1.5, Text(
                         "基準: 推定の収束 ≤ 1.5 s (Q_o, R_o は仮定)",
                         "criterion: the estimate converged by 1.5 s (Q_o, R_o assumed)")),
                     known_gap=gap),)
    return out


_COMMON = Text(
    "並列回転型倒立振子 (表 5: J_a = 7.03×10⁻³ kgm²、l_a = 0.175 m、m_p1 = 0.03 kg、"
    "l_p1 = 0.1 m、m_p2 = 0.053 kg、l_p2 = 0.175 m、モータ R_a = 0.165 Ω、K_E = 0.1179、"
    "K_T = 19.5×10⁻³、ギア比 1:5 (n = 5 と仮定)) を非線形の運動方程式 (11) で模擬する "
    "(線形化 (14) も選べる)。(14) は非線形モデルから計算する。表 5 の J_p1, J_p2 は支点"
    "まわりの慣性モーメント r_9, r_10 (表 4 の同定値) で、振子 1 は 25 cm の振子の J_p1 と "
    "20 cm の振子の l_p1, b_p1 が混ざっている: どちらの振子にそろえるか選べる。"
    "Q の対角成分 (5、10、10、1、5、5)、R = 8 (35) の最適レギュレータ、入力電圧の飽和 15 V、"
    "初期値 θ_1(0) = θ_2(0) = 10° (ほかの状態は 0)、Δt = 1 ms。記録の長さ 10 s は仮定。",
    "The parallel rotary pendulum (table 5: J_a = 7.03×10⁻³ kgm², l_a = 0.175 m, "
    "m_p1 = 0.03 kg, l_p1 = 0.1 m, m_p2 = 0.053 kg, l_p2 = 0.175 m; motor R_a = 0.165 Ω, "
    "K_E = 0.1179, K_T = 19.5×10⁻³, gear 1:5 (n = 5 assumed)) follows the nonlinear "
    "equations (11) (or the linearization (14), computed from them). Table 5's J_p1, J_p2 "
    "are the inertias about the pivots r_9, r_10 (table 4's identified values), and "
    "pendulum 1 mixes rods (J_p1 of the 25 cm rod, l_p1 and b_p1 of the 20 cm one): which "
    "rod is a choice. The LQR of Q = diag(5, 10, 10, 1, 5, 5), R = 8 (35), the input "
    "saturated at 15 V, x(0) = [0, 10°, 10°, 0, 0, 0], Δt = 1 ms. The 10 s run is assumed.")

_OBSERVER = Text(
    "角速度は角度だけを測るオブザーバ (40) で推定する。ゲインは双対システム (38) の最適"
    "レギュレータ (41)–(43)、x̂(0) = 0。論文は Q_o, R_o を書いていないので、推定が約 1 s "
    "で収束する Q_o = 100I、R_o = I を仮定した。",
    "The velocities are estimated by the observer (40) from the angles alone; its gain is "
    "the LQR of the dual system (38), (41)–(43), x̂(0) = 0. The paper gives no Q_o, R_o: "
    "Q_o = 100I, R_o = I (assumed) make the estimate converge in about 1 s as it reports. ")

PARALLEL_FIG11 = Scenario(
    id="parallel-fig11", figures=("parallel-fig11", "parallel-fig12"), chapter=None,
    plant="parallel_rotary", method="lqr",
    title=Text("並列回転型倒立振子の最適レギュレータ", "Parallel rotary pendulum, LQR"),
    description=Text("制御則は真の状態 x を使う (図 11, 12)。" + _COMMON.ja,
                     "The law uses the true state x (Figs. 11, 12). " + _COMMON.en),
    params=_params("measured"), plant_params=(), signals=SIGNALS, dt=DT, duration=DURATION,
    build=_build, facts=_facts(False), output_signal="theta_1", reference_signal="r",
    input_signal="u", design_keys=OBSERVER_KEYS, design_labels=DESIGN_LABELS,
    panel_labels=PANELS)

PARALLEL_FIG13 = Scenario(
    id="parallel-fig13",
    figures=("parallel-fig13", "parallel-fig14", "parallel-fig15", "parallel-fig16"),
    chapter=None, plant="parallel_rotary", method="lqr",
    title=Text("並列回転型倒立振子の最適レギュレータとオブザーバの併合系",
               "Parallel rotary pendulum, LQR with an observer"),
    description=Text(_OBSERVER.ja + _COMMON.ja, _OBSERVER.en + _COMMON.en),
    params=_params("observer"), plant_params=(), signals=SIGNALS, dt=DT, duration=DURATION,
    build=_build, facts=_facts(True), output_signal="theta_1", reference_signal="r",
    input_signal="u", design_keys=OBSERVER_KEYS, design_labels=DESIGN_LABELS,
    panel_labels=PANELS)

# ------------------------------------------------------------------ Fig. 10

#: the rods of sec. 2: 10 cm to 40 cm long, the centre of mass at half the length
L_P_RANGE = (0.05, 0.20)  # m
MAP_RESOLUTION = 31  # grid points per axis (the diagonal l_p1 = l_p2 is on the grid)
#: "σ の最小成分が 0": zero to the rounding of the linearization, relative to the median
VANISHING_RATIO = 1e-6


def map_summary(lengths: np.ndarray, Z: np.ndarray) -> dict[str, float]:
    """Fig. 10's claims as numbers: ``σ_min`` on and off the diagonal ``l_p1 = l_p2``,
    relative to the map's median (so they do not depend on the scale of ``M_c``)."""
    median = float(np.median(Z))
    diagonal = np.diag(Z)
    off = Z[~np.eye(len(lengths), dtype=bool)]
    return {"sv_min_median": median,
            "diagonal_max_ratio": float(diagonal.max() / median),
            "diagonal_min_ratio": float(diagonal.min() / median),
            "off_diagonal_min_ratio": float(off.min() / median)}


def _off_diagonal(points: np.ndarray) -> np.ndarray:
    return points[np.abs(points[:, 0] - points[:, 1]) > 1e-9]


# the short rods' second zero curve under the default assumption, for the known gap
_SHORT_RODS_CM = 200 * _off_diagonal(pd.shared_root_points(
    np.linspace(*L_P_RANGE, MAP_RESOLUTION), "identical")).max()
_SHORT_RODS_GAP = Text(
    "双子 (長さによらず同じ摩擦の一様な棒) では、全長が約 "
    f"{_SHORT_RODS_CM:.0f} cm より短い振子どうしの異なる長さの組にも、減衰の速い方の特性根"
    "が一致する曲線があり、そこでも σ_min = 0 になる (図の左下の赤い点): 摩擦は同じでも慣性"
    "モーメントが長さとともに急に小さくなるので、短い振子ではこの根が長さについて単調でない。"
    "論文の図はこの隅を分解していないか、振子ごとの摩擦が違う。",
    "In the twin (uniform rods with the same friction at every length) pendulums shorter "
    f"than about {_SHORT_RODS_CM:.0f} cm in total also share their fast-decaying "
    "characteristic root at unequal lengths, so σ_min = 0 on a second curve (the red dots "
    "at the lower left): with the same friction the inertia falls steeply with the length, "
    "and this root is not monotonic in the length of a short pendulum. The paper's figure "
    "either does not resolve this corner or its rods' frictions differ.")


def _build_fig10(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                 ) -> StaticData:
    lo, hi = values["l_min"], values["l_max"]
    if not lo < hi:
        raise ParamError([{
            "loc": ["params", "l_max"], "field": "l_max", "value": hi,
            "msg": f"params.l_max: {hi!r} must exceed params.l_min = {lo!r}",
            "allowed": {"min": lo, "max": 0.5, "unit": "m", "when": "l_min < l_max"}}])
    lengths = np.linspace(lo, hi, values["resolution"])
    Z = pd.controllability_map(lengths, values["assumption"])
    zero = pd.shared_root_points(lengths, values["assumption"])
    return StaticData(Design(gains={}, extra={
        "sv_map": {"x": lengths.tolist(), "y": lengths.tolist(), "z": Z.tolist(),
                   "zero_x": zero[:, 0].tolist(), "zero_y": zero[:, 1].tolist()},
        **map_summary(lengths, Z), "off_diagonal_zero_count": len(_off_diagonal(zero))}))


_ASSUMPTION_LABELS = {
    "identical": Text("同じ材料の一様な棒で摩擦も同じ (l_p1 = l_p2 で同じ振子)",
                      "uniform rods of one material with the same friction (the same "
                      "pendulum at l_p1 = l_p2)"),
    "scaled": Text("一様な棒だが摩擦は表 5 の b_p1, b_p2 のまま",
                   "uniform rods, each keeping its friction b_p1, b_p2 of table 5"),
    "table5": Text("質量と重心まわりの慣性モーメントは表 5 のまま (長さだけ変える)",
                   "table 5's masses and inertias about the centres of mass (only the "
                   "lengths change)"),
}
_SV_FIELDS = {
    "x": design("振子 1 の支点から重心までの長さ l_p1", "pivot to centre of mass of "
                "pendulum 1, l_p1", "m"),
    "y": design("振子 2 の支点から重心までの長さ l_p2", "pivot to centre of mass of "
                "pendulum 2, l_p2", "m"),
    "z": design("可制御性行列 (30) の最小特異値 σ_min", "smallest singular value σ_min of "
                "the controllability matrix (30)", "", "\\sigma_{min}"),
    "zero_x": design("σ_min = 0 となる長さ (二つの振子が特性根を共有する)",
                     "lengths where σ_min = 0 (the pendulums share a characteristic root)",
                     "m"),
    "zero_y": design("σ_min = 0 となる長さ (二つの振子が特性根を共有する)",
                     "lengths where σ_min = 0 (the pendulums share a characteristic root)",
                     "m"),
}

PARALLEL_FIG10 = Scenario(
    id="parallel-fig10", figures=("parallel-fig10",), chapter=None, plant="parallel_rotary",
    method="controllability",
    title=Text("振子の長さと可制御性 (可制御性行列の最小特異値)",
               "Pendulum lengths and controllability (smallest singular value of the "
               "controllability matrix)"),
    description=Text(
        "線形化したモデル (14) の可制御性行列 M_c = [B, AB, …, A⁵B] (30) の最小特異値を、"
        "二つの振子の支点から重心までの長さ l_p1, l_p2 (全長 10〜40 cm の振子) の格子で"
        "求める (色は常用対数)。(14) は長さごとに非線形モデルから計算する。入力はアームに"
        "しか入らないので、σ_min が 0 になるのは、アームを止めたときの二つの振子の特性方程式 "
        "r λ² + b λ − r_7 = 0 が根を共有する長さの組に限る (PBH の判定): 赤い点はその組を"
        "計算したもの。論文は l_p1 = l_p2 で 0 になると述べるが、それは二つの振子が同じ長さで"
        "固有振動数も減衰も等しいときだけ成り立つ。同じ材料の一様な棒で摩擦も同じなら、同じ"
        "長さで同じ振子になり 0 になる (既定)。一様な棒でも摩擦が表 5 の b_p1 ≠ b_p2 のまま"
        "なら、同じ長さで固有振動数は一致するが減衰が違うので、対角線上では下がるが 0 には"
        "ならず、0 になる曲線は対角線の脇にずれる。表 5 の質量と慣性モーメントのまま長さだけ"
        "変えると、同じ長さでも固有振動数が違うので対角線上では下がらず、根が一致する離れた"
        "曲線の上で 0 になる。棒の線密度は表 5 の 20 cm の振子 (0.03 kg) から "
        f"{pp.ROD_DENSITY:.2f} kg/m と"
        "した (仮定)。",
        "The smallest singular value of the controllability matrix M_c = [B, AB, …, A⁵B] "
        "(30) of the linearization (14), on a grid of the pendulums' pivot-to-centre-of-"
        "mass lengths l_p1, l_p2 (rods 10–40 cm long), coloured by its logarithm; (14) is "
        "computed from the nonlinear model at each point. The input drives the arm alone, "
        "so σ_min vanishes exactly where the two pendulums on an arm held still share a "
        "root of their characteristic equations r λ² + b λ − r_7 = 0 (the PBH test): the "
        "red dots are those pairs, computed. The paper says σ_min vanishes at "
        "l_p1 = l_p2; that holds only when equal lengths make the pendulums equal in "
        "natural frequency and in damping. Uniform rods of one material with the same "
        "friction are the same pendulum at equal lengths: σ_min = 0 on the diagonal (the "
        "default). Uniform rods keeping table 5's frictions b_p1 ≠ b_p2 have equal natural "
        "frequencies at equal lengths but different damping: σ_min dips along the diagonal "
        "without vanishing, and the zero curves move beside it. With table 5's masses and "
        "inertias and only the lengths changed, the frequencies differ at equal lengths: "
        "no dip on the diagonal, the zeros lie on curves far from it. The rods' linear "
        f"density is {pp.ROD_DENSITY:.2f} kg/m, from table 5's 20 cm rod (0.03 kg) "
        "(assumed)."),
    params=(
        Param("assumption", "identical", kind="choice", choices=pp.LENGTH_ASSUMPTIONS,
              label=Text("長さとともに変わる振子のパラメータ",
                         "what changes with a pendulum's length"),
              source="sec. 5.1.2, table 5", choice_labels=_ASSUMPTION_LABELS),
        float_param("l_min", L_P_RANGE[0], 0.01, 0.5, "m", "格子の最小の長さ",
                    "shortest length of the grid", "sec. 2"),
        float_param("l_max", L_P_RANGE[1], 0.01, 0.5, "m", "格子の最大の長さ",
                    "longest length of the grid", "sec. 2"),
        Param("resolution", MAP_RESOLUTION, 5, 61, "", Text("各軸の格子点の数",
                                                            "grid points per axis"),
              kind="int", source="assumed"),
    ),
    plant_params=(), signals=(), dt=DT, duration=0.0, build=_build_fig10, kind="static",
    facts=(
        Fact("vanishes_on_diagonal", Text(
            "l_p1 と l_p2 が同じ長さになったとき Σ の最小成分が 0 となる",
            "when l_p1 and l_p2 are equal the smallest entry of Σ is 0"),
            "sec. 5.1.2, Fig. 10", "design.diagonal_max_ratio", criterion=Criterion(
                "<=", VANISHING_RATIO, Text(
                    f"基準: 対角線上の最大の σ_min ≤ 中央値の {VANISHING_RATIO:g} 倍 "
                    "(同じ材料の棒で摩擦も同じとき)",
                    f"criterion: the largest σ_min on the diagonal ≤ {VANISHING_RATIO:g} "
                    "× the median (rods of one material with the same friction)"))),
        Fact("controllable_elsewhere", Text(
            "それ以外では対角成分が非 0 であるため可制御",
            "elsewhere the entries are nonzero: controllable"), "sec. 5.1.2, Fig. 10",
            "design.off_diagonal_zero_count", criterion=Criterion("<=", 0.0, Text(
                "基準: 対角線の外に σ_min = 0 となる長さの組 (特性根の共有) がない",
                "criterion: no pair of lengths off the diagonal where σ_min = 0 (a shared "
                "characteristic root)")), known_gap=_SHORT_RODS_GAP),
    ),
    design_keys=("sv_map", "sv_min_median", "diagonal_max_ratio", "diagonal_min_ratio",
                 "off_diagonal_min_ratio", "off_diagonal_zero_count"),
    design_labels={
        "sv_map": design("可制御性行列 (30) の最小特異値 σ_min (図 10)",
                         "smallest singular value σ_min of the controllability matrix (30) "
                         "(Fig. 10)", "", "", "surface", fields=_SV_FIELDS),
        "sv_min_median": design("格子全体の σ_min の中央値", "median σ_min over the grid",
                                "", ""),
        "diagonal_max_ratio": design("対角線 l_p1 = l_p2 上の最大の σ_min (中央値との比)",
                                     "largest σ_min on the diagonal l_p1 = l_p2 (ratio to "
                                     "the median)", "", ""),
        "diagonal_min_ratio": design("対角線 l_p1 = l_p2 上の最小の σ_min (中央値との比)",
                                     "smallest σ_min on the diagonal l_p1 = l_p2 (ratio to "
                                     "the median)", "", ""),
        "off_diagonal_min_ratio": design("対角線の外の格子点で最小の σ_min (中央値との比)",
                                         "smallest σ_min at the grid points off the "
                                         "diagonal (ratio to the median)", "", ""),
        "off_diagonal_zero_count": design(
            "対角線の外で σ_min = 0 となる点の数 (赤い点、細かい格子で探す)",
            "points off the diagonal where σ_min = 0 (the red dots, sought on a finer grid)",
            "", "", "int"),
    })

SCENARIOS = (PARALLEL_FIG10, PARALLEL_FIG11, PARALLEL_FIG13)
