"""Lecture ch. 2: mode decomposition + IMC for the RC circuit with dead time (figs. 2.4, 2.5).

Plant (2.20): ``k e^{-L_0 s}/((T_1 s+1)(T_2 s+1))``, ``k = 0.983``, ``T_1 = 2.21`` s,
``T_2 = 2.13`` s, ``L_0 = 1`` s (1.9). Design model (2.21): the half rule (2.22) gives
``k e^{-Ls}/(Ts+1)`` with ``T = 3.275`` s, ``L = 2.065`` s, and the dead time is replaced
by its 1st-order Padé (2.1), state form (2.5)/(2.6). Mode decomposition (2.7)–(2.10) moves
only the pole ``−1/T`` to ``p_1``; the reduced observer (2.11)–(2.13) estimates ``z_1``;
``u_0 = r_f/T_{y,u_0}(0)`` (2.15), (2.16); the IMC of fig. 2.3 with
``C_0 = 1/(T_f s+1)`` (2.18) adds integral action.

What ch. 2 and ch. 3 share is in :mod:`sims.scenarios.rc_loops`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import mode_imc
from ..design.mode_decomposition import first_order_closed_forms, mode_decomposition
from ..design.result import Design
from ..engine import SimResult
from ..labels import MODE_KEYS, design, hidden, relabel
from ..params import Text
from ..plants import rc
from ..references import ReferenceSpec, times
from .base import (
    Criterion,
    Fact,
    Scenario,
    Setup,
    Signal,
    converges,
    float_param,
    number_text,
    small_overshoot,
)
from .rc_loops import (
    DT,
    LOOP_PANELS,
    LOOP_SIGNALS,
    POLE_KEPT,
    applied_input,
    check_design_model,
    half_rule_model,
    loop_plant,
    plant_params,
    saturation_limit,
)

# ------------------------------------------------------------------- figs. 2.4, 2.5


def design_mode_imc(values: dict[str, Any]) -> tuple[Design, tuple[np.ndarray, ...]]:
    """The ch. 2 design: half rule (2.22), (2.5)/(2.6), mode decomposition, u_0 (2.15)."""
    k, T, L = half_rule_model(values)
    check_design_model(T, L)
    A, B, C = rc.design_model(k, T, L)  # (2.5), (2.6)
    md = mode_decomposition(A, B, C, values["p1"])  # (2.7)–(2.10), (2.16)
    T0 = md.extra["T_y_v0_0"]
    closed = first_order_closed_forms(k, T, L, values["p1"])
    poles = (*md.closed_loop_poles, complex(-1.0 / values["T_f"]))
    # the state feedback in the plant's own coordinates: u = F_1 z_1 = F_1 (x_1 + X x_2)
    # (2.7), (2.10); its closed loop A + B F_x and the open-loop Padé pole eig(A_22) (2.5)
    F_x = md.gains["F_1"] * np.array(md.gains["S"])[:1, :]
    state_feedback = np.linalg.eigvals(A + B @ F_x)
    pade_open = np.linalg.eigvals(A[1:, 1:])
    shift = max(float(np.min(np.abs(state_feedback - p))) for p in pade_open)
    design = Design(
        gains={**md.gains, "u_0": values["r_f"] / T0, "T_f": values["T_f"]},  # (2.15)
        closed_loop_poles=poles,
        extra={**md.extra, "T_y_u0_0": T0, "T": T, "L": L, "k": k,
               "state_feedback_poles": [complex(p) for p in state_feedback],
               "pade_pole_open_loop": float(pade_open[0].real),
               "pade_pole_shift": shift,
               "X_closed_form": closed["X"], "F_1_closed_form": closed["F_1"]},
    )
    return design, (A, B, C)


def _build_2_4(values: dict[str, Any], plant_values: dict[str, Any], dt: float,
               duration: float) -> Setup:
    design, (A, B, C) = design_mode_imc(values)
    g = design.gains
    ctrl = mode_imc.controller(A, B, C, g["X"], g["F_1"], design.extra["T_y_v0_0"], None, dt,
                               T_f=values["T_f"])  # figs. 2.2, 2.3
    model, n_delay, ideal = loop_plant(values, plant_values, dt)
    t = times(duration, dt)
    spec = ReferenceSpec("constant", values["r_f"])
    ref = spec.samples(t)

    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        out = {"r": sim.ref[:, 0], "y": sim.y[:, 0], "y_meas": sim.y_meas[:, 0],
               "u": applied_input(sim, plant_values)}
        for name in ("x_f", "y_m", "z1_hat"):
            out[name] = sim.log[:, sim.log_names.index(name)]
        return out

    return Setup(model, ctrl, ref, design, signals, rc.sensor(plant_values),
                 in_delay=n_delay, saturation_limit=saturation_limit(plant_values),
                 stability_pair=(ideal, ctrl), reference_spec=spec)


FIG_2_4 = Scenario(
    id="fig2.4", figures=("2.4", "2.5"), chapter=2, plant="rc2_delay", method="mode_imc",
    title=Text("モード分解法 + IMC による RC 回路系の出力 y(t) と入力 u(t)",
               "RC circuit under mode decomposition + IMC: output y(t) and input u(t)"),
    description=Text(
        "むだ時間のある 2 次遅れ系 (2.20) (k = 0.983, T_1 = 2.21 s, T_2 = 2.13 s, L_0 = 1 s) を"
        "ハーフルール (2.22) で 1 次遅れ + むだ時間 (T = 3.275 s, L = 2.065 s) に近似し、"
        "むだ時間を 1 次パデ近似した (2.5), (2.6) に対してモード分解法 (2.7)–(2.10) で z_1 の極"
        "だけを p_1 = −0.4 に移し (パデ近似の極 −2/L は不変)、低次元オブザーバ (2.12), (2.13) "
        "と u_0 = r_f/T_{y,u_0}(0) (2.15) で P を構成、図 2.3 の IMC (C_0 = 1/(T_f s + 1), "
        "T_f = 0.2 s (2.18)) で積分特性を持たせる。r_f = 1 V。図 2.4 が y、図 2.5 が u。"
        "仮定: Δt = 0.1 s (1.3 節の Arduino の設定、2 章には記載なし)。シミュレーションする"
        "制御対象のむだ時間は既定で真の N = L_0/Δt = 10 サンプル遅延 (Arduino の実現法)、"
        "パデ近似も選べる。設計は常に 1 次パデ近似。「実機条件」は Arduino Due の 12 bit AD "
        "(3.3/4096 V) と出力範囲 0〜3.3 V (本文には記載なし、仮定)。",
        "The second-order lag with dead time (2.20) (k = 0.983, T_1 = 2.21 s, T_2 = 2.13 s, "
        "L_0 = 1 s) is approximated by the half rule (2.22) as first order plus dead time "
        "(T = 3.275 s, L = 2.065 s); with the 1st-order Padé of the dead time, (2.5)/(2.6), "
        "mode decomposition (2.7)–(2.10) moves only the z_1 pole to p_1 = −0.4 (the Padé "
        "pole −2/L stays); the reduced observer (2.12)/(2.13) and u_0 = r_f/T_{y,u_0}(0) "
        "(2.15) make the loop P, and the IMC of fig. 2.3 with C_0 = 1/(T_f s + 1), "
        "T_f = 0.2 s (2.18) gives it integral action. r_f = 1 V. Fig. 2.4 is y, fig. 2.5 "
        "u. Assumed: Δt = 0.1 s (the Arduino setting of section 1.3; ch. 2 does not "
        "restate it). The simulated plant's dead time is by default the true "
        "N = L_0/Δt = 10-sample delay (how the Arduino realizes it), Padé models "
        "selectable; the design always uses the 1st-order Padé. The 'apparatus' preset adds "
        "the Arduino Due's 12-bit ADC (3.3/4096 V) and an output range of 0–3.3 V (not in "
        "the text: an assumption)."),
    params=(
        float_param("p1", -0.4, -5.0, -0.01, "1/s", "指定極 p_1", "assigned pole p_1",
                    "(2.10), ch. 2.3"),
        float_param("T_f", 0.2, 0.01, 10.0, "s", "IMC フィルタ時定数 T_f",
                    "IMC filter time constant T_f", "(2.18), ch. 2.3", log=True),
        float_param("r_f", 1.0, 0.05, 3.0, "V", "目標値 r_f", "reference r_f", "ch. 2.3"),
        *plant_params(),
    ),
    plant_params=rc.LOOP_REALISM,
    signals=LOOP_SIGNALS + (
        Signal("x_f", Text("IMC 出力 x_f (P の目標値)", "IMC output x_f (reference of P)"),
               "V", "main", "dashed"),
        Signal("y_m", Text("モデル出力 y_M", "model output y_M"), "V", "main", "dashed"),
        Signal("z1_hat", Text("推定値 ẑ_1 (2.13)", "estimate ẑ_1 (2.13)"), "", "state"),
    ),
    dt=DT, duration=30.0, build=_build_2_4,
    facts=(
        Fact("T", Text("ハーフルール T = T_1 + T_2/2 = 3.275 s",
                       "half rule T = T_1 + T_2/2 = 3.275 s"), "(2.22)", "design.T", "3.275",
             "s", 1e-9),  # exact: (2.22) is arithmetic on the printed T_1, T_2
        Fact("L", Text("ハーフルール L = L_0 + T_2/2 = 2.065 s",
                       "half rule L = L_0 + T_2/2 = 2.065 s"), "(2.22)", "design.L", "2.065",
             "s", 1e-9),
        Fact("p1", Text("状態フィードバック A + BF の固有値に p_1 = −0.4 が含まれる "
                        "(z_1 部分系の極を p_1 に配置)",
                        "the eigenvalues of the state feedback A + BF contain p_1 = −0.4 "
                        "(the z_1 subsystem pole is placed at p_1)"), "(2.10)",
             "design.state_feedback_poles", "−0.4", "1/s", 1e-9, relation="∋"),
        Fact("pade_pole", Text("パデ近似の極 −2/L は移動しない (A + BF の固有値に開ループの"
                               "パデ近似の極が残る)",
                               "the Padé pole −2/L is not moved (the eigenvalues of A + BF "
                               "keep the open-loop Padé pole)"), "(2.5), ch. 2.1",
             "design.pade_pole_shift", unit="1/s",
             criterion=Criterion("<=", POLE_KEPT, Text(
                 f"基準: 開ループのパデ近似の極と A + BF の最も近い固有値の差 ≤ "
                 f"{number_text(POLE_KEPT)}",
                 f"criterion: the eigenvalue of A + BF nearest the open-loop Padé pole is "
                 f"within {number_text(POLE_KEPT)} of it"))),
        Fact("converges", Text("出力は目標値に収束する", "the output converges to the "
                               "reference"), "fig. 2.4",
             "abs(metrics.steady_state_error/params.r_f)", criterion=converges()),
        Fact("small_overshoot", Text("オーバーシュートが小さく抑えられる",
                                     "overshoot is kept small"), "fig. 2.4",
             "metrics.overshoot_pct", unit="%", criterion=small_overshoot()),
        Fact("integral", Text("C_0(0) P_M(0) = 1 なので C(s) は 0 に極を持つ (積分特性)",
                              "C_0(0) P_M(0) = 1, so C(s) has a pole at 0 (integral action)"),
             "(2.19)"),
    ),
    presets={"apparatus": rc.apparatus_preset_loop},
    design_keys=(*MODE_KEYS, "u_0", "T_f", "T_y_u0_0", "T", "L", "k", "state_feedback_poles",
                 "pade_pole_open_loop", "pade_pole_shift", "X_closed_form", "F_1_closed_form"),
    design_labels={
        "F_1": relabel("F_1", "状態フィードバックゲイン F_1 (2.10)",
                       "state-feedback gain F_1 (2.10)"),
        "X": relabel("X", "座標変換 (2.7) の X", "X of the transform (2.7)"),
        "S": relabel("S", "座標変換行列 S (2.7)", "transform matrix S (2.7)"),
        "p1": relabel("p1", "指定極 p_1 (2.10)", "assigned pole p_1 (2.10)"),
        "closed_loop_poles": relabel(
            "closed_loop_poles", "閉ループ極 (p_1、パデ近似の極 −2/L、IMC フィルタの −1/T_f)",
            "closed-loop poles (p_1, the Padé pole −2/L, the IMC filter's −1/T_f)"),
        "T_y_v0_0": relabel("T_y_v0_0", **hidden(
            "T_{y,u_0}(0) と同じ値 (2 章では入力を u_0 と書く)",
            "the same value as T_{y,u_0}(0) (ch. 2 calls the input u_0)", ("T_y_u0_0",))),
        "T_y_u0_0": design("u_0 から y への直流ゲイン T_{y,u_0}(0) (2.16)",
                           "DC gain from u_0 to y, T_{y,u_0}(0) (2.16)", "", "T_{y,u_0}(0)"),
        "u_0": design("目標値に応じた入力 u_0 = r_f/T_{y,u_0}(0) (2.15)",
                      "input for the reference u_0 = r_f/T_{y,u_0}(0) (2.15)", "V", "u_0"),
        "T_f": relabel("T_f", "IMC フィルタの時定数 T_f (2.18)",
                       "IMC filter time constant T_f (2.18)"),
        "T": relabel("T", "ハーフルールの時定数 T = T_1 + T_2/2 (2.22)",
                     "half-rule time constant T = T_1 + T_2/2 (2.22)"),
        "L": relabel("L", "ハーフルールのむだ時間 L = L_0 + T_2/2 (2.22)",
                     "half-rule dead time L = L_0 + T_2/2 (2.22)"),
        "k": relabel("k", "ゲイン k (2.21)", "gain k (2.21)"),
        "state_feedback_poles": design("状態フィードバック系 A + BF の固有値",
                                       "eigenvalues of the state feedback A + BF", "1/s", "",
                                       "complex_list"),
        "pade_pole_open_loop": design("開ループのパデ近似の極 −2/L (2.5)",
                                      "open-loop Padé pole −2/L (2.5)", "1/s"),
        "pade_pole_shift": design("パデ近似の極の移動量 (0 なら動いていない)",
                                  "shift of the Padé pole (0: not moved)", "1/s"),
        "X_closed_form": design("X の閉じた式 4T/(2T − L) (2.13)",
                                "closed form of X, 4T/(2T − L) (2.13)"),
        "F_1_closed_form": design("F_1 の閉じた式 (2T − L)/(2T + L)·(p_1 + 1/T) (2.10)",
                                  "closed form of F_1, (2T − L)/(2T + L)·(p_1 + 1/T) (2.10)"),
    },
    panel_labels={**LOOP_PANELS, "state": Text("推定値 ẑ_1 (2.13)", "estimate ẑ_1 (2.13)")},
)

SCENARIOS = (FIG_2_4,)
