"""Lecture ch. 14: level control of the leaky tank with input dead time and saturation.

Plant: ``G_1 = k/(Ts+1)`` (14.2) with ``k = 0.2267`` m/V, ``T = 230`` s (14.28), in deviation
variables around ``u = 0.8`` V, ``y(∞) = 0.07`` m; dead time ``L = 50`` s, ``Δt = 1`` s.
The same controllers as ch. 13 (from :mod:`sims.scenarios.tank_loops`); the
simulated tank may also be the Torricelli orifice model behind (12.5), exercise 12.1.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..controllers import feedforward
from ..design import calibration as cal
from ..design.result import Design
from ..engine import SimResult, simulate
from ..labels import IDENTIFICATION_NOTE_KEYS, design, relabel
from ..messages import Message, design_notes, from_english, message
from ..params import Param, Text
from ..plants import tank, tank_fit
from ..plants.base import NOISE_SEED, PlantModel
from ..references import ReferenceSpec, times
from .base import (
    Criterion,
    Fact,
    PresetNote,
    Scenario,
    Setup,
    Signal,
    converges,
    float_param,
    no_overshoot,
    saturates,
    small_overshoot,
)
from .tank_loops import (
    IMC_CMP_SIGNALS,
    IMC_SIGNALS,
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
)

DT = 1.0  # s (ch. 14.3)
P = tank.P

MODEL = Param("model", "linear", kind="choice", choices=("linear", "torricelli"),
              label=Text("シミュレーションの水槽モデル (線形 (14.1) / トリチェリ (12.5))",
                         "simulated tank model (linear (14.1) / Torricelli (12.5))"),
              choice_labels={"linear": Text("線形モデル k/(Ts + 1) (14.1)",
                                            "linear model k/(Ts + 1) (14.1)"),
                             "torricelli": Text("流出孔のトリチェリモデル (12.5)",
                                                "Torricelli orifice model (12.5)")})
F_COEFF = Param("f", P.f, 0.2, 1.0, "", Text("流量係数 f (トリチェリモデル)",
                                             "flow coefficient f (Torricelli model)"),
                source="exercise 12.1")

PLANT_PARAMS: tuple[Param, ...] = (
    MODEL, F_COEFF,
    Param("k_true", 0.0, 0.0, 5.0, "m/V",
          Text("実際のゲイン k (線形モデル, 0 で設計値)", "actual gain k (linear, 0 = design)")),
    Param("T_true", 0.0, 0.0, 5000.0, "s",
          Text("実際の時定数 T (線形モデル, 0 で設計値)",
               "actual time constant T (linear, 0 = design)")),
    tank.LEVEL_LIMITS, tank.HEIGHT, tank.NOISE_M, tank.QUANT_M, NOISE_SEED,
)


def _g1(values: dict[str, Any]):
    T, k = values["T"], values["k"]
    return np.array([[-1.0 / T]]), np.array([[1.0 / T]]), np.array([[k]])  # (14.7), (14.8)


def _plant(values: dict[str, Any], plant: dict[str, Any], dead_time) -> PlantModel:
    common = {"h_op": P.h_op, "height": plant["height"], "limits": plant["level_limits"],
              "dead_time": dead_time, "substeps": 4}
    if plant["model"] == "torricelli":
        return tank.tank(tank.MODE_TORRICELLI, values["k"], u_op=P.u_op, f=plant["f"],
                         **common)
    return tank.tank(tank.MODE_LAG, plant["k_true"] or values["k"],
                     T=plant["T_true"] or values["T"], **common)


LEAKY_TANK = TankLoop(g1=_g1, g1_tf=lambda v: ([v["k"]], [v["T"], 1.0]),
                      simc_lag=lambda v: v["T"], plant=_plant)

T_D = 800.0  # s; ASSUMED disturbance time of figs. 14.8/14.13 (after the step settles)
#: s; ASSUMED duration of the pour: the text says only that the poured water raised the level
#: by about 2 cm (ch. 14.3); by default one sample, quick next to L = 50 s and T = 230 s
T_POUR = DT
DURATION = 1000.0
DIST_DURATION = 1600.0
#: "修正 IMC よりもアンダーシュートが少し大きく": "a little" read as at most 1.5 times
A_LITTLE_RATIO = 1.5


def _params(d_size: float, tail: tuple[Param, ...]) -> tuple[Param, ...]:
    T = float_param("T", P.T_leaky, 10.0, 2000.0, "s", "時定数 T (設計モデル)",
                    "time constant T (design model)", "(14.28)", log=True)
    pour = float_param("t_pour", T_POUR, DT, 300.0, "s",
                       "注水にかかる時間 (仮定: 本文にない、既定は 1 サンプル)",
                       "duration of the pour (assumed: not in the text; default one sample)",
                       "figs. 14.8 / 14.13")
    return tail + common_params(P.k_leaky, 50.0, 0.02, 0.2, d_size, T_D, "m/V", "(14.28)",
                                200.0, 5000.0, extra=(T,)) + (pour,)


_NOTE = Text(
    " 制御対象: 漏れる水槽 k/(Ts+1) (k = 0.2267 m/V, T = 230 s, (14.28)) の入力に L = 50 s の"
    "むだ時間 (既定で真の N = L/Δt サンプル遅延、設計は 2 次パデ近似)、Δt = 1 s。y, v は "
    "u = 0.8 V、y(∞) = 0.07 m からの偏差。水槽モデルを「トリチェリ」にすると流出孔の"
    "非線形モデル (図 14.5 参照) で閉ループを試せる。注水外乱は注水時間 (既定 1 s = 1 "
    "サンプル、仮定) の間の一様な流入で、その量が水位上昇。"
    "「実機条件」は水位計測のノイズ (σ = 1.5 mm) と量子化 0.6 mm。",
    " Plant: the leaky tank k/(Ts+1) (k = 0.2267 m/V, T = 230 s, (14.28)) with L = 50 s of "
    "input dead time (by default the true N = L/Δt-sample delay; the design uses the "
    "2nd-order Padé approximation), Δt = 1 s. y and v are deviations from u = 0.8 V, "
    "y(∞) = 0.07 m. The tank model 'torricelli' runs the loop on the nonlinear orifice "
    "model (see fig. 14.5). The water injection is an even inflow over the pour's "
    "duration (by default 1 s = one sample, assumed) whose volume is the level rise. The "
    "'apparatus' preset adds level noise (σ = 1.5 mm) and 0.6 mm quantization.")


def _desc(ja: str, en: str) -> Text:
    return Text(ja + _NOTE.ja, en + _NOTE.en)


_PRESETS = {"apparatus": tank.apparatus_preset_loop}


# ------------------------------------------------------------------ fig. 14.5


def _build_14_5(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                ) -> Setup:
    f, u0, du = values["f"], values["u_before"], values["du"]
    # the apparatus's own flow coefficient (its preset: fitted to T = 230 s,
    # sims.plants.tank_fit); 0: exercise 12.1's f. The pump fits both equilibria for it.
    f_app = plant["f_true"] or f
    k_p, u_d = tank.torricelli_pump_fit(f_app)
    c = tank.orifice_coefficient(f_app)
    def equilibrium(u: float) -> float:  # of the orifice model: k_p (u − u_d) = c √h
        return (k_p * max(u - u_d, 0.0) / c) ** 2

    h_start = equilibrium(u0)
    model = tank.tank(tank.MODE_TORRICELLI, values["k"], h_op=0.0, x0=h_start, u_op=0.0,
                      f=f_app, height=plant["height"], limits=plant["level_limits"])
    t = times(duration, dt)
    spec = ReferenceSpec("constant", u0 + du)  # the step from the equilibrium at u0
    ref = np.column_stack([spec.samples(t), np.zeros(len(t))])
    ctrl = feedforward.controller()
    sim = simulate(model, ctrl, ref, dt)

    notes: dict[str, Message] = {}  # why a design entry is null (the pump's and the record's)

    def identify(s: SimResult) -> dict[str, Any]:
        # (14.28) from a record (simulated, or a device's): k = Δy(∞)/Δu with y(∞) the last
        # sample, T read as the time to 63 % of Δy(∞) (ASSUMED: the text does not say how)
        step = cal.step_fit(s.t - s.t[0], s.y_meas[:, 0], du, tail=0.0)
        out: dict[str, Any] = {"k": step.k, "T": step.T, "T_63": step.T,
                               "h_end": float(s.y_meas[-1, 0])}
        out = {name: None if isinstance(v, float) and math.isnan(v) else v
               for name, v in out.items()}  # what cannot be identified: null, with why
        why = {name: from_english(text, "identification") for name, text in step.notes.items()}
        if "T" in why:
            why["T_63"] = why["T"]
        if why or notes:
            out.update(design_notes("identification_notes", {**notes, **why}))
        return out

    T_local = 2 * P.area * math.sqrt(h_start) / c if h_start > 0 else math.nan
    if math.isnan(T_local):
        notes["T_local"] = notes["f_for_T"] = message("identification.pump_in_dead_zone")
    extra: dict[str, Any] = {
        "T_orifice": tank.orifice_time_constant(values["h0_ex"], f=f),  # ex. 12.1
        "T_local": T_local, "k_pump": k_p, "u_d": u_d,
        "k_pump_per_area": k_p / P.area, "h_start": h_start,
        # f for which the orifice model's T at h_start equals the linear model's T
        "f_for_T": f_app * T_local / values["T"], "f_apparatus": f_app,
        # the apparatus's true static gain: between its two equilibria (14.28)
        "k_true": (equilibrium(u0 + du) - h_start) / du if du else math.nan}
    for name, v in extra.items():  # what cannot be computed is null, with its reason
        if isinstance(v, float) and math.isnan(v):
            extra[name] = None
    design = Design(gains={}, extra=extra)
    identified = identify(sim)
    k_lin, T_lin = values["k"], values["T"]

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        return {"y": s.y[:, 0],
                "y_lin": h_start + k_lin * du * (1.0 - np.exp(-s.t / T_lin)),  # (14.1)
                "u": s.u_applied[:, 0]}

    return Setup(model, ctrl, ref, design, signals, sim=sim, reference_spec=spec,
                 derived=lambda s: identified if s is sim else identify(s))


FIG_14_5 = Scenario(
    id="fig14.5", figures=("14.5",), chapter=14, plant="tank_leaky", method="identification",
    title=Text("漏れる水槽のステップ応答 (0.8 V → 0.95 V): トリチェリモデルと線形モデル",
               "Leaky-tank step 0.8 V → 0.95 V: Torricelli model vs linear model"),
    description=Text(
        "u = 0.8 V の平衡水位 0.07 m から u = 0.95 V を与えると 0.104 m に落ち着く。"
        "k = (0.104 − 0.07)/0.15 = 0.2267 m/V, T = 230 s (14.28)。実線は流出孔のトリチェリ"
        "モデル A ḣ = k_p(u − u_d) − f a √(2gh) (a: 穴径 1.6 mm、f = 0.9、g = 9.8、"
        "線形化は (12.5)/(12.6))、破線は同定した線形モデル k/(Ts+1)。k_p と u_d は本文の"
        "2 つの平衡水位に合うように決めた (仮定; k_p/A ≈ 0.00124 m/(V·s) は 12 章の k に近く、"
        "u_d ≈ 0.115 V はポンプの不感帯程度)。設計値の表の k と T はシミュレーションの水位から"
        " (14.28) の読み方で同定した値 (T: 変化の 63 % に達する時間。仮定: 本文は T の読み方を"
        "書いていないので 1 次遅れの標準的な読み方とした)、「演習 12.1 の時定数」は h_0 = "
        "0.12 m, f = 0.9 の T = CR = 216.2 s、「線形化した時定数」は 0.07 m での線形化。"
        "演習 12.1 の f = 0.9 の水槽 (「理想」) では T ≈ 190 s と講義の 230 s より速い。「実機"
        "条件」は装置の流量係数を、同じ読み方で T = 230 s になる値 (リポジトリのスクリプトで"
        "一度だけ合わせて結果を保存した f ≈ 0.74) にする。k_p と u_d は 2 つの"
        "平衡水位に合わせているので、k と 0.104 m はどちらの条件でもモデルの予測ではなく"
        "その合わせ込みとシミュレーションの整定の確認である。",
        "From the 0.07 m equilibrium at u = 0.8 V, u = 0.95 V settles at 0.104 m: "
        "k = (0.104 − 0.07)/0.15 = 0.2267 m/V, T = 230 s (14.28). Solid: the Torricelli "
        "orifice model A ḣ = k_p(u − u_d) − f a √(2gh) (a: 1.6 mm hole, f = 0.9, g = 9.8; "
        "its linearization is (12.5)/(12.6)); dashed: the identified linear model k/(Ts+1). "
        "k_p and u_d are chosen to match the text's two equilibrium levels (assumption; "
        "k_p/A ≈ 0.00124 m/(V·s) is close to ch. 12's k, u_d ≈ 0.115 V is about the pump dead "
        "zone). In the design table, k and T are identified from the simulated level the "
        "way (14.28) reads them (T: the time to cover 63 % of the change; assumed: the text "
        "does not say how it read T, so the standard first-order reading); the 'time "
        "constant of exercise 12.1' is T = CR = 216.2 s for h_0 = 0.12 m, f = 0.9; the "
        "'linearized time constant' is the linearization at 0.07 m. With exercise 12.1's "
        "f = 0.9 (the 'ideal' tank) T ≈ 190 s, faster than the lecture's 230 s. The "
        "'apparatus' preset gives the tank the flow coefficient for which the same reading "
        "gives T = 230 s (fitted once by sims/plants/tank_fit.py, committed: f ≈ 0.74). As "
        "k_p and u_d are fitted to the two equilibrium levels, k and the 0.104 m check that "
        "fit and the simulation's settling under either preset, not a prediction."),
    params=(
        float_param("u_before", P.u_op, 0.2, 2.0, "V", "ステップ前の入力", "input before the step",
                    "fig. 14.5"),
        float_param("du", 0.15, -0.5, 0.5, "V", "ステップの大きさ Δu", "step size Δu",
                    "fig. 14.5"),
        float_param("k", P.k_leaky, 0.01, 2.0, "m/V", "線形モデルのゲイン k",
                    "gain k of the linear model", "(14.28)", log=True),
        float_param("T", P.T_leaky, 10.0, 2000.0, "s", "線形モデルの時定数 T",
                    "time constant T of the linear model", "(14.28)", log=True),
        float_param("f", P.f, 0.2, 1.0, "", "流量係数 f", "flow coefficient f",
                    "exercise 12.1"),
        float_param("h0_ex", 0.12, 0.005, 0.2, "m", "演習 12.1 の平衡水位 h_0",
                    "equilibrium level h_0 of exercise 12.1", "exercise 12.1"),
    ),
    plant_params=(tank.LEVEL_LIMITS, tank.HEIGHT, Param(
        "f_true", 0.0, 0.0, 1.0, "", Text("装置の流量係数 f (0 でパラメータの f)",
                                          "apparatus flow coefficient f (0 = the parameter f)"),
        source="(14.28)")),
    presets={"apparatus": tank_fit.apparatus_preset_orifice},
    signals=(
        Signal("y", Text("水位 (トリチェリモデル)", "level (Torricelli model)"), "m", "main"),
        Signal("y_lin", Text("講義が同定した線形モデル k/(Ts+1) (14.28)",
                             "the lecture's identified linear model k/(Ts+1) (14.28)"), "m",
               "main", "dashed"),
        Signal("u", Text("入力電圧 u", "input voltage u"), "V", "input"),
    ),
    dt=DT, duration=2000.0, build=_build_14_5, max_duration=10000.0,
    facts=(
        Fact("k", Text("k = (0.104 − 0.07)/0.15 = 0.2267 m/V", "k = (0.104 − 0.07)/0.15 = "
                       "0.2267 m/V"), "(14.28)", "design.k", "0.2267", "m/V",
             truth="design.k_true"),
        Fact("T", Text("T = 230 s (「実機条件」の双子の応答が 63 % に達する時間。講義の実験は"
                       " 230 s、f = 0.9 の「理想」の双子は約 190 s)",
                       "T = 230 s (the time the 'apparatus' twin's response takes to reach "
                       "63 %; the lecture's experiment shows 230 s, the 'ideal' twin with "
                       "f = 0.9 about 190 s)"),
             "(14.28)", "design.T@apparatus", "230", "s"),
        Fact("T_ex12_1", Text("演習 12.1: h_0 = 0.12 m, f = 0.9 で T = 216.2 s",
                              "exercise 12.1: T = 216.2 s for h_0 = 0.12 m, f = 0.9"),
             "(12.5), (12.6), A.12", "design.T_orifice", "216.2", "s"),
        Fact("h_end", Text("0.95 V の平衡水位は 0.104 m", "the equilibrium at 0.95 V is "
                           "0.104 m"), "fig. 14.5", "design.h_end", "0.104", "m"),
    ),
    preset_notes={"apparatus": PresetNote(Text(
        "「実機条件」の水槽は T = 230 s と遅いので、k = Δy(∞)/Δu を読む 2000 s の時点でまだ"
        "整定しきらず、k は 0.2266 (講義の 0.2267 の丸めの外) になる。講義の k は実験の 2 つの"
        "平衡水位 (0.104 − 0.07)/0.15 から求めた値で、実験時間を 3000 s にすると双子も "
        "0.2267 になる。どちらも正しい: 差は記録の長さである。",
        "The 'apparatus' tank is slower (T = 230 s), so at 2000 s, where k = Δy(∞)/Δu is "
        "read, it has not quite settled: k = 0.2266, outside the rounding of the lecture's "
        "0.2267. The lecture's k comes from the experiment's two equilibrium levels, "
        "(0.104 − 0.07)/0.15; with a 3000 s record the twin gives 0.2267 too. Both are "
        "right: the difference is the length of the record."), ("k",))},
    output_signal="y", reference_signal="y_lin", input_signal="u",
    design_keys=("k", "T", "f_apparatus", "T_orifice", "T_local", "T_63", "k_pump", "u_d",
                 "k_pump_per_area", "h_start", "h_end", "f_for_T", "k_true",
                 *IDENTIFICATION_NOTE_KEYS),
    identifies=("k", "T", "T_63", "h_end"),
    design_labels={
        "k": relabel("k", "同定したゲイン k = Δy(∞)/Δu (14.28)",
                     "identified gain k = Δy(∞)/Δu (14.28)", simulated=True),
        "T": relabel("T", "同定した時定数 T (変化の 63 % に達する時間、(14.28))",
                     "identified time constant T (time to cover 63 % of the change, (14.28))",
                     simulated=True),
        "f_apparatus": design("装置の流量係数 f (「実機条件」: T = 230 s に合わせた値)",
                              "apparatus flow coefficient f ('apparatus': fitted to "
                              "T = 230 s)", "", "f"),
        "T_orifice": design("演習 12.1 の時定数 T = CR (h_0 = 0.12 m、(12.5), (12.6))",
                            "time constant T = CR of exercise 12.1 (h_0 = 0.12 m, (12.5), "
                            "(12.6))", "s", "T"),
        "T_local": design("ステップ前の平衡水位で線形化した時定数 (12.6)",
                          "time constant linearized at the level before the step (12.6)",
                          "s"),
        "T_63": design("シミュレーションの水位が変化の 63 % に達する時間",
                       "time the simulated level takes to cover 63 % of its change", "s",
                       simulated=True),
        "k_pump": design("ポンプのゲイン k_p (2 つの平衡水位に合わせた値)",
                         "pump gain k_p (fitted to the two equilibrium levels)", "m³/(V·s)",
                         "k_p"),
        "u_d": design("ポンプの不感帯 u_d", "pump dead zone u_d", "V", "u_d"),
        "k_pump_per_area": design("k_p/A (12 章の水槽ゲイン k に当たる)",
                                  "k_p/A (the tank gain k of ch. 12)", "m/(V·s)", "k_p/A"),
        "h_start": design("ステップ前の平衡水位", "equilibrium level before the step", "m"),
        "k_true": design("双子の水槽の真の静的ゲイン (2 つの平衡水位の差 / Δu)",
                         "true static gain of the twin tank (difference of its two "
                         "equilibria / Δu)", "m/V", "k"),
        "h_end": design("最後の水位 (ステップ後の平衡水位)", "final level (equilibrium after "
                        "the step)", "m", simulated=True),
        "f_for_T": design("T = 230 s に合う流量係数 f (線形化の時定数で見積もり)",
                          "flow coefficient f matching T = 230 s (estimated from the "
                          "linearization)", "", "f"),
    },
    panel_labels={"main": Text("水位", "level"), "input": Text("入力電圧 u", "input voltage u")},
)


# ------------------------------------------------------------------ figs. 14.6–14.14

_IMC_DESC_JA = ("モード分解: X = [X_1 X_2], X_1 = (12T/L²) X_2, X_2 = 12L/(12T² − 6TL + L²) "
                "(14.11)、F_1 = (1 + T p_1)/(1 + T X_2) (14.16)、v_0 = r_f/T_{y,v0}(0) (14.22)、"
                "修正 IMC (図 14.4、飽和 0.005 m)、C_0 = 1/(T_f s+1)。r_f = 0.02 m, "
                "v_max = 0.2 V, p_1 = −0.015, T_f = 5 s (14.29)。")
_IMC_DESC_EN = ("Mode decomposition: X = [X_1 X_2], X_1 = (12T/L²) X_2, "
                "X_2 = 12L/(12T² − 6TL + L²) (14.11), F_1 = (1 + T p_1)/(1 + T X_2) (14.16), "
                "v_0 = r_f/T_{y,v0}(0) (14.22), modified IMC (fig. 14.4, saturation 0.005 m), "
                "C_0 = 1/(T_f s+1). r_f = 0.02 m, v_max = 0.2 V, p_1 = −0.015, T_f = 5 s "
                "(14.29).")

FIG_14_6 = Scenario(
    id="fig14.6", figures=("14.6", "14.7"), chapter=14, plant="tank_leaky", method="mode_imc",
    title=Text("漏れる水槽: モード分解法 + 修正 IMC の目標値応答",
               "Leaky tank: reference response of mode decomposition + modified IMC"),
    description=_desc(
        _IMC_DESC_JA + "入力 v が飽和してもオーバーシュートなく目標値に収束する。",
        _IMC_DESC_EN + " Although v saturates, y converges without overshoot."),
    params=_params(0.0, imc_params(-0.015, 5.0, 0.005)),
    plant_params=PLANT_PARAMS, signals=IMC_SIGNALS, dt=DT, duration=DURATION,
    build=build_mode_imc(LEAKY_TANK, compare_plain=False), max_duration=10000.0,
    **scenario_labels(14, "mode"),
    preset_notes={"apparatus": level_sensor_note(
        ("no_overshoot", "converges"), "オーバーシュートなく、ほぼ目標値に収束する",
        "no overshoot, converges to the target",
        "水位が r_f より約 0.3〜0.6 mm 上にとどまる。r_f = 0.02 m ではこれが 1.5〜3 % に"
        "あたり、オーバーシュート ≤ 0.5 % と最後の偏差 ≤ r_f の 1 % の基準を超える",
        "the level stays about 0.3–0.6 mm above r_f, which at r_f = 0.02 m is 1.5–3 %, "
        "beyond the criteria overshoot ≤ 0.5 % and final error ≤ 1 % of r_f")},
    facts=(
        Fact("no_overshoot", Text("v が飽和してもオーバーシュートしない",
                                  "no overshoot although v saturates"), "fig. 14.6",
             "metrics.overshoot_pct", unit="%", criterion=no_overshoot()),
        Fact("converges", Text("ほぼ目標値に収束する", "converges to the target"), "fig. 14.6",
             "abs(metrics.steady_state_error/params.r_f)", criterion=converges()),
        Fact("saturates", Text("入力 v は飽和している", "the input v saturates"), "fig. 14.7",
             "metrics.saturated_fraction", criterion=saturates()),
        Fact("X", Text("X は (14.11) の閉じた式に一致", "X matches the closed form (14.11)"),
             "(14.11)", "design.X"),
        Fact("F1", Text("F_1 = (1 + T p_1)/(1 + T X_2)", "F_1 = (1 + T p_1)/(1 + T X_2)"),
             "(14.16)", "design.F_1"),
    ),
    presets=_PRESETS, input_signal="v",
)

FIG_14_8 = Scenario(
    id="fig14.8", figures=("14.8", "14.9"), chapter=14, plant="tank_leaky", method="mode_imc",
    title=Text("漏れる水槽: 注水外乱に対する修正 IMC (実線) と IMC (破線)",
               "Leaky tank under a water injection: modified IMC (solid) vs IMC (dashed)"),
    description=_desc(
        "図 14.6 の制御系が整定した後 (t = 800 s、仮定) に水位を約 2 cm 上げる注水外乱。"
        "比較のため通常の IMC を同じ条件で計算して破線で示す。修正 IMC では"
        "アンダーシュートのピークが抑えられる (設計値の表のアンダーシュートが修正 IMC < IMC)。"
        + _IMC_DESC_JA,
        "After the loop of fig. 14.6 has settled (t = 800 s, assumed) water is poured in, "
        "raising the level by about 2 cm. For comparison the plain IMC under the same "
        "conditions is drawn dashed; the modified IMC keeps the undershoot peak smaller "
        "(in the design table the modified IMC's undershoot is below the IMC's). "
        + _IMC_DESC_EN),
    params=_params(0.02, imc_params(-0.015, 5.0, 0.005)),
    plant_params=PLANT_PARAMS, signals=IMC_CMP_SIGNALS, dt=DT, duration=DIST_DURATION,
    build=build_mode_imc(LEAKY_TANK, compare_plain=True), max_duration=10000.0,
    **scenario_labels(14, "mode", "plain"),
    facts=(
        Fact("smaller_undershoot", Text("修正 IMC ではアンダーシュートのピークが抑制される",
                                        "the modified IMC keeps the undershoot peak smaller"),
             "figs. 14.8, 14.9", "design.undershoot_modified/design.undershoot_imc",
             criterion=smaller_undershoot()),
    ),
    presets=_PRESETS, input_signal="v",
)

_PI_JA = ("SIMC 法 (14.31): K_P = T/(k(T_c + L)), T_I = min{T, 4(T_c + L)}, T_c = L、"
          "自動整合によるアンチワインドアップ T_t = 40 (14.32)。r_f と v_max は図 14.6 と同じ。"
          "ボード線図・余裕は設計モデル (2 次パデ) の開ループ。")
_PI_EN = ("SIMC (14.31): K_P = T/(k(T_c + L)), T_I = min{T, 4(T_c + L)}, T_c = L, "
          "back-calculation anti-windup T_t = 40 (14.32); r_f and v_max as in fig. 14.6. "
          "Bode data and margins are those of the design-model (2nd-order Padé) open loop.")

FIG_14_11 = Scenario(
    id="fig14.11", figures=("14.11", "14.12"), chapter=14, plant="tank_leaky", method="pi",
    title=Text("漏れる水槽: アンチワインドアップ付き PI (SIMC) の目標値応答",
               "Leaky tank: reference response of the SIMC PI with anti-windup"),
    description=_desc(_PI_JA + "オーバーシュートが小さく、ほぼ目標値に収束する。",
                      _PI_EN + " Small overshoot; y converges to the target."),
    params=_params(0.0, pi_params(50.0, 40.0)),
    plant_params=PLANT_PARAMS, signals=PI_SIGNALS, dt=DT, duration=DURATION,
    build=build_pi(LEAKY_TANK, None), max_duration=10000.0,
    **scenario_labels(14, "pi"),
    preset_notes={"apparatus": level_sensor_note(
        ("converges",), "ほぼ目標値に収束する", "converges to the target",
        "最後の水位が r_f より約 0.4 mm 上にあり、r_f = 0.02 m の約 2 % で、最後の偏差 ≤ "
        "r_f の 1 % の基準を超える",
        "the final level is about 0.4 mm above r_f, about 2 % of r_f = 0.02 m, beyond the "
        "criterion final error ≤ 1 % of r_f")},
    facts=(
        # (14.31) prints the formulas, not their values: shown, not compared
        Fact("K_P", Text("K_P = T/(k(T_c + L)), T_c = L", "K_P = T/(k(T_c + L)), T_c = L"),
             "(14.31)", "design.K_P"),
        Fact("T_I", Text("T_I = min{T, 4(T_c + L)}", "T_I = min{T, 4(T_c + L)}"), "(14.31)",
             "design.T_I"),
        Fact("small_overshoot", Text("オーバーシュートが小さい", "small overshoot"),
             "fig. 14.11", "metrics.overshoot_pct", unit="%", criterion=small_overshoot()),
        Fact("converges", Text("ほぼ目標値に収束する", "converges to the target"), "fig. 14.11",
             "abs(metrics.steady_state_error/params.r_f)", criterion=converges()),
    ),
    presets=_PRESETS, input_signal="v",
)

#: why "a little larger" cannot be met (numbers: tests/test_sims_lecture_ch14.py)
_LITTLE_GAP = Text(
    "講義の実験では PI のアンダーシュートは修正 IMC より「少し」大きいだけだが、双子では"
    "約 2 倍になる: 約 2 cm の注水で PI 5.5 mm、修正 IMC 2.8 mm (比 1.97)。比を決めるのは"
    "注水の大きさである。PI は注水の後も入力が飽和しない (v ≥ −0.11 V) ので線形に応答し、"
    "アンダーシュートは注水に比例する (水位上昇の約 27 %)。修正 IMC は飽和要素"
    " (0.005 m) が IMC のフィードバックを絞るので、注水 1〜2.5 cm で落ち込みは 2.4〜2.9 mm に"
    "とどまる。比は注水が大きいほど大きく、1.5 以下になるのは注水が約 1.4 cm 以下 (トリチェリ"
    "モデルで約 1.5 cm 以下) か飽和要素が約 0.007 m 以上のときで、本文の「約 2 cm」と "
    "0.005 m に合わない。本文にない条件を変えても埋まらない: 注水に 30 s かけて 1.91、"
    "図 14.5 に合わせた流量係数 f = 0.744 のトリチェリモデルで 1.89、水位計測のノイズ "
    "(σ = 1.5 mm) と量子化 0.6 mm で 2.43、外乱の時刻 400〜1200 s で 1.95〜2.05、"
    "T_t が 10 s〜無限大で 1.94〜1.98。",
    "In the lecture's experiment the PI undershoots only 'a little' more than the modified "
    "IMC; in the twin it is about twice as much: for the ≈2 cm injection the PI dips "
    "5.5 mm, the modified IMC 2.8 mm (ratio 1.97). The ratio is set by the injection's "
    "size. The PI's input does not saturate after the injection (v ≥ −0.11 V), so it "
    "responds linearly and its undershoot is proportional to the injection (about 27 % of "
    "the level rise). "
    "The modified IMC's saturation (0.005 m) throttles the IMC feedback, so for injections "
    "of 1–2.5 cm its dip stays at 2.4–2.9 mm. The ratio grows with the injection and is "
    "≤ 1.5 only for an injection of about 1.4 cm or less (about 1.5 cm on the Torricelli "
    "model) or a saturation of about 0.007 m or more, not the text's 'about 2 cm' and "
    "0.005 m. What the text leaves open does not close the gap: pouring over 30 s gives "
    "1.91, the Torricelli tank with fig. 14.5's fitted flow coefficient f = 0.744 1.89, the "
    "level noise (σ = 1.5 mm) and 0.6 mm quantization 2.43, a disturbance at 400–1200 s 1.95–2.05, "
    "T_t from 10 s to infinity 1.94–1.98.")

FIG_14_13 = Scenario(
    id="fig14.13", figures=("14.13", "14.14"), chapter=14, plant="tank_leaky", method="pi",
    title=Text("漏れる水槽: 注水外乱に対する PI (自動整合あり, 実線) と修正 IMC (破線)",
               "Leaky tank under a water injection: PI with anti-windup (solid) vs modified "
               "IMC (dashed)"),
    description=_desc(
        "図 14.11 の PI 制御系に t = 800 s (仮定) で約 2 cm の注水外乱。修正 IMC (図 14.8) を"
        "比較のため同じ条件で計算して破線で示す。本文: PI のアンダーシュートは"
        "修正 IMC より少し大きい (設計値の表のアンダーシュートが PI > 修正 IMC)。" + _PI_JA
        + "修正 IMC の設計値 p_1 = −0.015, T_f = 5 s, 飽和 0.005 m も変更できる。",
        "The PI loop of fig. 14.11 gets the ≈2 cm water injection at t = 800 s (assumed). The "
        "modified IMC (fig. 14.8) under the same conditions is drawn dashed for comparison. "
        "The text: the PI undershoots a little more than the modified IMC "
        "(in the design table the PI's undershoot is above the modified IMC's). " + _PI_EN
        + " The modified IMC's p_1 = −0.015, T_f = 5 s, saturation 0.005 m are tunable too."),
    params=_params(0.02, pi_params(50.0, 40.0) + imc_params(-0.015, 5.0, 0.005)),
    plant_params=PLANT_PARAMS,
    signals=(
        Signal("r", Text("目標値 r_f", "reference r_f"), "m", "main", "dotted"),
        Signal("y", Text("水位 y (PI, 自動整合あり)", "level y (PI, anti-windup)"), "m",
               "main"),
        Signal("y_imc", Text("水位 y (修正 IMC)", "level y (modified IMC)"), "m", "main",
               "dashed"),
        Signal("v", Text("入力 v (PI)", "input v (PI)"), "V", "input"),
        Signal("v_imc", Text("入力 v (修正 IMC)", "input v (modified IMC)"), "V", "input",
               "dashed"),
    ),
    dt=DT, duration=DIST_DURATION, build=build_pi(LEAKY_TANK, "imc"), max_duration=10000.0,
    **scenario_labels(14, "pi", "imc"),
    facts=(
        Fact("pi_undershoot", Text("修正 IMC よりアンダーシュートが大きい",
                                   "the undershoot is larger than the modified IMC's"),
             "figs. 14.13, 14.14", "design.undershoot_main/design.undershoot_imc",
             criterion=Criterion(">", 1.0, Text(
                 "基準: アンダーシュートの比 (PI/修正 IMC) > 1",
                 "criterion: undershoot ratio (PI/modified IMC) > 1"))),
        Fact("pi_undershoot_little", Text("その差は少しである",
                                          "only a little larger"),
             "figs. 14.13, 14.14", "design.undershoot_main/design.undershoot_imc",
             criterion=Criterion("<=", A_LITTLE_RATIO, Text(
                 f"基準: アンダーシュートの比 (PI/修正 IMC) ≤ {A_LITTLE_RATIO:g}",
                 f"criterion: undershoot ratio (PI/modified IMC) ≤ {A_LITTLE_RATIO:g}")),
             known_gap=_LITTLE_GAP),
    ),
    presets=_PRESETS, input_signal="v",
)

SCENARIOS = (FIG_14_5, FIG_14_6, FIG_14_8, FIG_14_11, FIG_14_13)
