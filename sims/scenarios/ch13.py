"""Lecture ch. 13: level control of the closed tank with input dead time and saturation.

Plant: ``G = G_1 G_2`` (13.1), ``G_1 = k/s`` (13.2), the dead time ``L = 10`` s in the
design as the 2nd-order Padé ``G_2`` (13.2) and in the simulation, by default, as the true
``N``-sample delay of the Arduino program (``L = NΔt``). Controllers: mode decomposition
(13.16)–(13.23) inside the (modified) IMC of figs. 13.3/13.4, and the SIMC PI (13.30),
(13.31) with back-calculation anti-windup (fig. 13.9).

What the two tank chapters share is in :mod:`sims.scenarios.tank_loops`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..params import Param, Text
from ..plants import tank
from ..plants.base import PlantModel
from .base import (
    Fact,
    Scenario,
    converges,
    no_overshoot,
    saturates,
    visible_overshoot,
)
from .tank_loops import (
    DT,
    IMC_CMP_SIGNALS,
    IMC_SIGNALS,
    PI_NOAW_SIGNALS,
    PI_SIGNALS,
    TankLoop,
    build_mode_imc,
    build_pi,
    common_params,
    imc_params,
    level_sensor_note,
    pi_params,
    scenario_labels,
    smaller_undershoot,
    undershoot_occurs,
)

# ----------------------------------------------------------------- the closed tank


def _g1(values: dict[str, Any]):
    return np.zeros((1, 1)), np.ones((1, 1)), np.array([[values["k"]]])  # (13.7), (13.8)


def _plant(values: dict[str, Any], plant: dict[str, Any], dead_time) -> PlantModel:
    return tank.tank(tank.MODE_INTEGRATOR, plant["k_true"] or values["k"],
                     h_op=plant["h_init"], height=plant["height"], limits=plant["level_limits"],
                     dead_zone_V=plant["dead_zone"], compensation_V=plant["dz_compensation"],
                     dead_time=dead_time, substeps=2)


CLOSED_TANK = TankLoop(g1=_g1, g1_tf=lambda v: ([v["k"]], [1.0, 0.0]),
                       simc_lag=lambda v: None, plant=_plant)

H_INIT = 0.05  # m; ASSUMED absolute initial level (the text measures y from it: y(0) = 0)
PLANT_PARAMS = tank.closed_tank_realism(H_INIT)
T_D = 250.0  # s; disturbance time of figs. 13.7/13.12 (ASSUMED: after the step settles)
DURATION = 300.0
DIST_DURATION = 500.0


def _params(d_size: float, t_d: float, tail: tuple[Param, ...]) -> tuple[Param, ...]:
    return tail + common_params(0.0012, 10.0, 0.06, 0.8, d_size, t_d, "m/(V·s)", "(13.28)",
                                60.0, 2000.0)


_NOTE = Text(
    " 制御対象: 水槽 k/s (k = 0.0012 m/(V·s), (13.28)) の入力に L = 10 s のむだ時間 "
    "(シミュレーションは既定で真の N = L/Δt サンプル遅延、設計は 2 次パデ近似 (13.2))、"
    "Δt = 0.1 s。水位 y は初期水位 (仮定 0.05 m) から測る。水槽の高さ 0.20 m は仮定値で、"
    "「水位の物理的制限」を入れたときのみ効く。注水外乱は 1 サンプルの流入パルス "
    "(ポンプとむだ時間の外)。「実機条件」は水位計測のノイズ (σ = 1.5 mm) と量子化 0.6 mm。",
    " Plant: the tank k/s (k = 0.0012 m/(V·s), (13.28)) with L = 10 s of input dead time "
    "(simulated by default as the true N = L/Δt-sample delay, designed with the 2nd-order "
    "Padé approximation (13.2)), Δt = 0.1 s. The level y is measured from the initial level "
    "(assumed 0.05 m). The tank height 0.20 m is assumed and only matters with the physical "
    "level limits on. The water injection is a one-sample inflow pulse outside the pump "
    "and the dead time. The 'apparatus' preset adds level noise (σ = 1.5 mm) and 0.6 mm "
    "quantization.")


def _desc(ja: str, en: str) -> Text:
    return Text(ja + _NOTE.ja, en + _NOTE.en)


_PRESETS = {"apparatus": tank.apparatus_preset_loop}

FIG_13_5 = Scenario(
    id="fig13.5", figures=("13.5", "13.6"), chapter=13, plant="tank", method="mode_imc",
    title=Text("モード分解法 + 修正 IMC による水位の目標値応答",
               "Level reference response: mode decomposition + modified IMC"),
    description=_desc(
        "座標変換 z = Sx, X = [12/L, 0] (13.11) で (13.9) をブロック対角化し、z_1 の極を "
        "p_1 に置く F_1 = p_1 (13.16)。v = sat(F_1 ẑ_1 + v_0, v_max) (13.17)(13.21)、"
        "v_0 = r_f/T_{y,v0}(0) (13.22)、低次元オブザーバ (13.19)。これを修正 IMC (図 13.4、"
        "飽和 0.015 m) で囲み C_0 = 1/(T_f s+1) (13.26)。r_f = 0.06 m, v_max = 0.8 V, "
        "p_1 = −0.05, T_f = 0.4 s (13.29)。v が飽和してもオーバーシュートなく目標値に収束する。",
        "The transform z = Sx with X = [12/L, 0] (13.11) block-diagonalizes (13.9); "
        "F_1 = p_1 (13.16) puts the z_1 pole at p_1. v = sat(F_1 ẑ_1 + v_0, v_max) "
        "(13.17)(13.21), v_0 = r_f/T_{y,v0}(0) (13.22), reduced observer (13.19); the loop "
        "sits inside the modified IMC (fig. 13.4, saturation 0.015 m) with "
        "C_0 = 1/(T_f s+1) (13.26). r_f = 0.06 m, v_max = 0.8 V, p_1 = −0.05, T_f = 0.4 s "
        "(13.29). Although v saturates, y converges without overshoot."),
    params=_params(0.0, T_D, imc_params(-0.05, 0.4, 0.015)),
    plant_params=PLANT_PARAMS, signals=IMC_SIGNALS, dt=DT, duration=DURATION,
    build=build_mode_imc(CLOSED_TANK, compare_plain=False),
    **scenario_labels(13, "mode"),
    preset_notes={"apparatus": level_sensor_note(
        ("no_overshoot",), "v が飽和してもオーバーシュートしない",
        "no overshoot although v saturates",
        "目標値に着いた後の水位が r_f を最大約 0.6 mm (r_f = 0.06 m の 1 %) 上回り、"
        "オーバーシュート ≤ 0.5 % の基準を超える",
        "after it arrives the level goes up to about 0.6 mm (1 % of r_f = 0.06 m) above "
        "r_f, beyond the criterion overshoot ≤ 0.5 %")},
    facts=(
        # X_1 = 12/L is a formula (13.11), not a printed number: shown, checked by the
        # chapter tests against the Sylvester solution; the 0 of X_2 is printed
        Fact("X1", Text("X = [12/L, 0] の第 1 要素 12/L", "first element 12/L of "
                        "X = [12/L, 0]"), "(13.11)", "design.X1"),
        Fact("X2", Text("X の第 2 要素は 0", "second element of X is 0"), "(13.11)",
             "design.X2", "0", "", 1e-9),
        # (13.16) F_1 = p_1 with p_1 = −0.05 of (13.29); the design solves it from the matrices
        Fact("F1", Text("F_1 = p_1 = −0.05", "F_1 = p_1 = −0.05"), "(13.16), (13.29)",
             "design.F_1", "−0.05", "", 1e-9),
        Fact("no_overshoot", Text("v が飽和してもオーバーシュートしない",
                                  "no overshoot although v saturates"), "fig. 13.5",
             "metrics.overshoot_pct", unit="%", criterion=no_overshoot()),
        Fact("converges", Text("ほぼ目標値に収束する", "converges to the target"), "fig. 13.5",
             "abs(metrics.steady_state_error/params.r_f)", criterion=converges()),
        Fact("saturates", Text("入力 v は飽和している", "the input v saturates"), "fig. 13.6",
             "metrics.saturated_fraction", criterion=saturates()),
        Fact("poles", Text("z_1 の極は p_1、パデ近似の極は動かない",
                           "the z_1 pole lands at p_1, the Padé poles stay"), "(13.16)",
             "design.closed_loop_poles"),
    ),
    presets=_PRESETS, input_signal="v",
)

FIG_13_7 = Scenario(
    id="fig13.7", figures=("13.7", "13.8"), chapter=13, plant="tank", method="mode_imc",
    title=Text("注水外乱に対する応答: 修正 IMC (実線) と IMC (破線)",
               "Response to a water injection: modified IMC (solid) vs IMC (dashed)"),
    description=_desc(
        "図 13.5 の制御系が r_f = 0.06 m に整定した後 (t = 250 s、仮定) に水を注入して水位を "
        "4 cm 上げる。外乱は内部モデル P_M に入らないためアンダーシュートが生じるが、修正 IMC "
        "(飽和 0.015 m) ではそのピークが抑えられる。比較のため通常の IMC の応答を同じ条件で"
        "計算して破線で示す。設計値の表の修正 IMC と IMC の「アンダーシュート」が外乱後の"
        "目標値からの最大の落ち込み [m]。",
        "After the loop of fig. 13.5 has settled at r_f = 0.06 m (t = 250 s, assumed), water "
        "is poured in, raising the level by 4 cm. The disturbance does not enter the internal "
        "model P_M, so the level undershoots; the modified IMC (saturation 0.015 m) keeps "
        "the peak smaller. For comparison the plain IMC under the same conditions is drawn "
        "dashed. The design table's 'undershoot' of the modified IMC and of the IMC are the "
        "deepest dips below r_f after the disturbance [m]."),
    params=_params(0.04, T_D, imc_params(-0.05, 0.4, 0.015)),
    plant_params=PLANT_PARAMS, signals=IMC_CMP_SIGNALS, dt=DT, duration=DIST_DURATION,
    build=build_mode_imc(CLOSED_TANK, compare_plain=True),
    **scenario_labels(13, "mode", "plain"),
    facts=(
        Fact("smaller_undershoot", Text("修正 IMC ではアンダーシュートのピークが抑制される",
                                        "the modified IMC keeps the undershoot peak smaller"),
             "figs. 13.7, 13.8", "design.undershoot_modified/design.undershoot_imc",
             criterion=smaller_undershoot()),
        Fact("undershoot", Text("外乱が P_M に入らないためアンダーシュートが発生する",
                                "the disturbance does not enter P_M: the level undershoots"),
             "fig. 13.7", "design.undershoot_imc/params.d_size",
             criterion=undershoot_occurs()),
    ),
    presets=_PRESETS, input_signal="v", max_duration=3000.0,
)

_PI_NOTE_JA = ("SIMC 法: K_P = 1/(k(T_c + L)), T_I = 4(T_c + L), T_c = L (13.31)。"
               "アンチワインドアップは飽和要素の入出力差 (v − u_l) を 1/T_t 倍して積分器の前に"
               "戻す自動整合 (図 13.9、脚注 3)、T_t = 18 (13.32)。開ループ C G_1 G_2 の"
               "ボード線図・ナイキスト線図と余裕は設計モデル (2 次パデ) で計算。")
_PI_NOTE_EN = ("SIMC: K_P = 1/(k(T_c + L)), T_I = 4(T_c + L), T_c = L (13.31). The "
               "anti-windup feeds the saturation's output minus input (v − u_l), times 1/T_t, "
               "back before the integrator (back-calculation, fig. 13.9, note 3), T_t = 18 "
               "(13.32). Bode/Nyquist data and margins of the open loop C G_1 G_2 use the "
               "design model (2nd-order Padé).")

FIG_13_10 = Scenario(
    id="fig13.10", figures=("13.10", "13.11"), chapter=13, plant="tank", method="pi",
    title=Text("アンチワインドアップ付き PI 制御 (SIMC) の目標値応答",
               "Reference response of the SIMC PI with anti-windup"),
    description=_desc(
        "PI 補償器 C(s) = K_P(1 + 1/(T_I s)) (13.30)。" + _PI_NOTE_JA +
        " r_f = 0.06 m, v_max = 0.8 V。オーバーシュートがなく、リセットワインドアップが回避"
        "される。「自動整合」を外すとワインドアップでオーバーシュートする。",
        "PI compensator C(s) = K_P(1 + 1/(T_I s)) (13.30). " + _PI_NOTE_EN +
        " r_f = 0.06 m, v_max = 0.8 V. No overshoot: the reset windup is avoided; turning the "
        "anti-windup off makes it overshoot."),
    params=_params(0.0, T_D, pi_params(10.0, 18.0)),
    plant_params=PLANT_PARAMS, signals=PI_SIGNALS, dt=DT, duration=DURATION,
    build=build_pi(CLOSED_TANK, None),
    **scenario_labels(13, "pi"),
    preset_notes={"apparatus": level_sensor_note(
        ("no_overshoot",), "オーバーシュートがない", "no overshoot",
        "目標値に着いた後の水位が r_f を最大約 0.3 mm (r_f = 0.06 m の 0.5 %) 上回り、"
        "オーバーシュート ≤ 0.5 % の基準をわずかに超える",
        "after it arrives the level goes up to about 0.3 mm (0.5 % of r_f = 0.06 m) "
        "above r_f, just beyond the criterion overshoot ≤ 0.5 %")},
    facts=(
        # (13.31) prints the formulas, not their values: shown, not compared
        Fact("K_P", Text("K_P = 1/(k(T_c + L)), T_c = L", "K_P = 1/(k(T_c + L)), T_c = L"),
             "(13.31)", "design.K_P"),
        Fact("T_I", Text("T_I = 4(T_c + L)", "T_I = 4(T_c + L)"), "(13.31)", "design.T_I"),
        Fact("no_overshoot", Text("オーバーシュートがない (ワインドアップ回避)",
                                  "no overshoot (windup avoided)"), "fig. 13.10",
             "metrics.overshoot_pct", unit="%", criterion=no_overshoot()),
        Fact("converges", Text("ほぼ目標値に収束する", "converges to the target"), "fig. 13.10",
             "abs(metrics.steady_state_error/params.r_f)", criterion=converges()),
    ),
    presets=_PRESETS, input_signal="v",
)

FIG_13_12 = Scenario(
    id="fig13.12", figures=("13.12", "13.13"), chapter=13, plant="tank", method="pi",
    title=Text("注水外乱に対する PI 制御: 自動整合あり (実線) となし (破線)",
               "PI under a water injection: with (solid) and without (dashed) anti-windup"),
    description=_desc(
        "図 13.10 の PI 制御系で目標値応答の後 (t = 250 s、仮定) に水位を 4 cm 上げる注水外乱"
        "を与える。比較のためアンチワインドアップなしの PI を同じ条件で計算して破線で"
        "示す。なしの場合は目標値応答でワインドアップによるオーバーシュートが現れ、外乱後も"
        "大きく落ち込む。設計値の表に自動整合あり/なしの PI のオーバーシュート [%] と"
        "アンダーシュート [m] を示す。" + _PI_NOTE_JA,
        "The PI loop of fig. 13.10, after its reference response, gets the 4 cm water "
        "injection (t = 250 s, assumed). For comparison the PI without anti-windup under the "
        "same conditions is drawn dashed: it overshoots from windup after the reference "
        "step and dips deeper after the disturbance. The design table gives the overshoot [%] "
        "and undershoot [m] of the PI with and without anti-windup. " + _PI_NOTE_EN),
    params=_params(0.04, T_D, pi_params(10.0, 18.0)),
    plant_params=PLANT_PARAMS, signals=PI_NOAW_SIGNALS, dt=DT, duration=DIST_DURATION,
    build=build_pi(CLOSED_TANK, "noaw"),
    **scenario_labels(13, "pi", "noaw"),
    facts=(
        Fact("aw_no_overshoot", Text("自動整合ありではオーバーシュートがない",
                                     "with anti-windup there is no overshoot"),
             "figs. 13.10, 13.12", "design.overshoot_aw", unit="%", criterion=no_overshoot()),
        Fact("windup", Text("自動整合なしではワインドアップでオーバーシュートする",
                            "without anti-windup the PI overshoots from windup"),
             "figs. 13.12, 13.13", "design.overshoot_noaw", unit="%",
             criterion=visible_overshoot()),
    ),
    presets=_PRESETS, input_signal="v", max_duration=3000.0,
)

SCENARIOS = (FIG_13_5, FIG_13_7, FIG_13_10, FIG_13_12)
