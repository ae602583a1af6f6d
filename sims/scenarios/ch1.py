"""Lecture ch. 1: step responses of the RC circuits (figs. 1.2, 1.4, 1.5).

* fig. 1.2: first-order circuit (fig. 1.1), nominal ``1/(RCs+1)`` (1.1) with
  ``R = 2`` kΩ, ``C = 1000`` µF, against the fitted ``0.986/(2.2s+1)`` (1.2);
* fig. 1.4: second-order circuit (fig. 1.3), nominal ``T_1, T_2`` from (1.5)–(1.8) against
  the fitted ``0.983/((2.21s+1)(2.13s+1))`` (1.9);
* fig. 1.5: (1.9) with the dead time ``L = 1`` s (1.10), ``Δt = 0.1`` s (``N = 10``): the
  true delay against the 1st-order Padé (1.11) the lecture simulates with; (1.12) optional.

The input is the step ``e_i = 1`` V. The circuit is simulated from its node equations, so
the realism settings (component deviations, the Arduino's input resistance, the ADC) act
on the components the lecture lists.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import feedforward
from ..design import calibration as cal
from ..design.result import Design, tf_dict
from ..engine import SimResult, simulate
from ..labels import DEAD_TIME_CHOICES, IDENTIFICATION_NOTE_KEYS, design, relabel
from ..messages import design_notes, from_english
from ..params import Param, Text
from ..plants import rc
from ..plants.delay import DEAD_TIME_MODELS, delay_samples, pade_tf
from ..references import ReferenceSpec, times
from .base import Criterion, Fact, Scenario, Setup, Signal, float_param

DT = rc.DT  # 0.1 s: stated for fig. 1.5 (ch. 1.3); assumed for figs. 1.2 and 1.4
DURATION = 20.0
#: "ほぼ重なる" (fig. 1.5): the curves differ by less than about a line width of the figure
OVERLAP_FRACTION = 0.02


def open_loop_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, u: np.ndarray,
                       dt: float, in_delay: int = 0) -> np.ndarray:
    """Output of ``(A, B, C)`` for the sampled input ``u`` (ZOH), through the engine."""
    sim = simulate(rc.state_space_plant(A, B, C), feedforward.controller(), u, dt,
                   in_delay=in_delay)
    return sim.y[:, 0]


def _step_spec(values: dict[str, Any]) -> ReferenceSpec:
    return ReferenceSpec("constant", values["e_i"])


def _step_input(values: dict[str, Any], duration: float, dt: float) -> np.ndarray:
    return _step_spec(values).samples(times(duration, dt))


def _circuit_signals(fit: np.ndarray):
    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        n = len(sim.t)
        return {"e_i": sim.ref[:, 0], "e_o": sim.y[:, 0], "e_o_meas": sim.y_meas[:, 0],
                "e_o_fit": fit[:n]}

    return signals


def _step_voltage_param() -> Param:
    return float_param("e_i", 1.0, 0.05, 3.3, "V", "入力電圧 e_i (ステップ)",
                       "input voltage e_i (step)", "ch. 1.1")


_CIRCUIT_PANELS = {"main": Text("出力電圧 e_o", "output voltage e_o"),
                   "input": Text("入力電圧 e_i", "input voltage e_i")}

_CIRCUIT_SIGNALS = (
    Signal("e_o", Text("出力 e_o (公称値の回路 + 実機条件)",
                       "output e_o (nominal circuit + realism)"), "V", "main"),
    Signal("e_o_fit", Text("出力 e_o (同定した伝達関数)", "output e_o (fitted transfer "
                           "function)"), "V", "main", "dashed"),
    Signal("e_o_meas", Text("計測値 (AD 変換後)", "measured (after the ADC)"), "V", "main",
           "dotted"),
    Signal("e_i", Text("入力 e_i", "input e_i"), "V", "input"),
)


# ---------------------------------------------------------------------- fig. 1.2


def _build_1_2(values: dict[str, Any], plant_values: dict[str, Any], dt: float,
               duration: float) -> Setup:
    R = rc.deviated(values["R"], plant_values["R_dev_pct"])
    C = rc.deviated(values["C"], plant_values["C1_dev_pct"])
    model = rc.circuit((R,), (C,), rc.load_resistance(plant_values["R_in"]))
    u = _step_input(values, duration, dt)
    k_fit, T_fit = values["k_fit"], values["T_fit"]
    fit = open_loop_response(np.array([[-1 / T_fit]]), np.array([[k_fit / T_fit]]),
                             np.array([[1.0]]), u, dt)  # (1.2)
    T = rc.first_order_time_constant(values["R"], values["C"])  # (1.1)
    # the simulated circuit's own k/(Ts+1): the truth the identification is compared with
    A, B, Cm = rc.circuit_state_space((R,), (C,), rc.load_resistance(plant_values["R_in"]))
    design = Design(gains={"T": T, "k": 1.0, "k_fit": k_fit, "T_fit": T_fit},
                    extra={"nominal": tf_dict([1.0], [T, 1.0]),
                           "fitted": tf_dict([k_fit], [T_fit, 1.0]),
                           "k_true": float(-(Cm @ np.linalg.solve(A, B))[0, 0]),
                           "T_true": float(-1.0 / A[0, 0])})
    q = plant_values["quantization"]

    def identify(sim: SimResult) -> dict[str, Any]:
        # the lecture's reading of (1.2) off the recorded response: final value and the
        # 63 % time, from the ADC samples (each count taken at the middle of its step)
        y = cal.floor_adc_midpoint(sim.y_meas[:, 0], q)
        step = cal.step_fit(sim.t, y, values["e_i"], y_before=0.0)
        out: dict[str, Any] = {"k_identified": step.k, "T_identified": step.T}
        if step.notes:
            out.update(design_notes("identification_notes", {
                k: from_english(why, "identification") for k, why in step.notes.items()}))
        return out

    return Setup(model, feedforward.controller(), u, design, _circuit_signals(fit),
                 rc.sensor(plant_values), derived=identify, reference_spec=_step_spec(values))


FIG_1_2 = Scenario(
    id="fig1.2", figures=("1.2",), chapter=1, plant="rc1", method="step_response",
    title=Text("RC 回路系 (1 次遅れ系) のステップ応答", "Step response of the RC circuit "
               "(first order)"),
    description=Text(
        "図 1.1 の RC 回路 (E_o/E_i = 1/(Ts+1), T = RC (1.1)) に e_i = 1 V のステップを加える。"
        "実線は R = 2 kΩ, C = 1000 µF の公称値 (T = 2 s) の回路、破線は試行錯誤で求めた "
        "0.986/(2.2s+1) (1.2)。本文の図では実線が実験、破線が公称モデルのシミュレーション。"
        "仮定: Δt = 0.1 s (図 1.2 には記載なし、1.3 節の値)。「実機条件」プリセットは Arduino "
        "の入力抵抗 R_in ≈ 141 kΩ (ゲイン 0.986 を説明) と C の +11.6 % の誤差 (T = 2.2 s、"
        "±20 % 以内) と 12 bit AD を加え、公称回路を (1.2) に一致させる (一つの説明例)。"
        "設計値の表の「応答から読んだゲイン」「応答から読んだ時定数」は、この応答の AD 変換後の"
        "記録から本文の読み方で求めた値: 最終値 (最後の 2 % の平均) と 63 % に達する時間。仮定: "
        "AD は切り捨て"
        "なので各カウントをその幅の中央 (+1/2 LSB) の電圧とみなす。",
        "The RC circuit of fig. 1.1 (E_o/E_i = 1/(Ts+1), T = RC (1.1)) under the step "
        "e_i = 1 V. Solid: the circuit with the nominal R = 2 kΩ, C = 1000 µF (T = 2 s); "
        "dashed: the fitted 0.986/(2.2s+1) (1.2). (In the lecture's figure the solid line is "
        "the experiment, the dashed one the nominal model.) Assumed: Δt = 0.1 s (not given "
        "for fig. 1.2; the value of section 1.3). The 'apparatus' preset adds an Arduino "
        "input resistance R_in ≈ 141 kΩ (explains the gain 0.986), a capacitor 11.6 % above "
        "nominal (T = 2.2 s, within ±20 %) and the 12-bit ADC, which turns the nominal "
        "circuit into (1.2) — one possible explanation. The design table's 'gain/time "
        "constant read off the response' are read off that response's ADC record the way the text "
        "reads (1.2): the final "
        "value (mean of the last 2 %) and the time to 63 % of it. Assumed: the ADC "
        "truncates, so each count is taken at the middle of its step (+1/2 LSB)."),
    params=(
        float_param("R", rc.R_NOMINAL, 0.1, 100.0, "kΩ", "抵抗 R", "resistance R", "ch. 1.1",
                    log=True),
        float_param("C", rc.C_NOMINAL, 1.0, 10000.0, "µF", "静電容量 C", "capacitance C",
                    "ch. 1.1", log=True),
        float_param("k_fit", rc.K_FIT1, 0.1, 2.0, "", "同定ゲイン", "fitted gain", "(1.2)"),
        float_param("T_fit", rc.T_FIT1, 0.05, 50.0, "s", "同定時定数", "fitted time constant",
                    "(1.2)", log=True),
        _step_voltage_param(),
    ),
    plant_params=rc.CIRCUIT_REALISM, signals=_CIRCUIT_SIGNALS, dt=DT, duration=DURATION,
    build=_build_1_2,
    facts=(
        Fact("T", Text("時定数の公称値 T = RC = 2 s", "nominal time constant T = RC = 2 s"),
             "(1.1), ch. 1.1", "design.T", "2", "s", 1e-12),  # (1.1), exact
        Fact("k_fit", Text("ステップ応答の最終値 0.986 (実機条件の応答から読む)",
                           "final value of the step response 0.986 (read off the "
                           "'apparatus' response)"), "(1.2)",
             "design.k_identified@apparatus", "0.986", "", truth="design.k_true"),
        Fact("T_fit", Text("回路系の時定数 2.2 s (実機条件の応答の 63 % 時間)",
                           "time constant of the circuit 2.2 s (63 % time of the "
                           "'apparatus' response)"), "(1.2)",
             "design.T_identified@apparatus", "2.2", "s", truth="design.T_true"),
    ),
    presets={"apparatus": rc.apparatus_preset_first_order},
    output_signal="e_o", reference_signal="e_i", input_signal="e_i",
    design_keys=("T", "k", "k_fit", "T_fit", "nominal", "fitted", "k_identified",
                 "T_identified", "k_true", "T_true", *IDENTIFICATION_NOTE_KEYS),
    identifies=("k_identified", "T_identified"),
    design_labels={
        "T": relabel("T", "時定数の公称値 T = RC (1.1)", "nominal time constant T = RC (1.1)"),
        "k": relabel("k", "公称値のゲイン (1.1)", "nominal gain (1.1)", unit=""),
        "k_fit": design("同定した伝達関数のゲイン (1.2)", "gain of the fitted transfer "
                        "function (1.2)"),
        "T_fit": design("同定した伝達関数の時定数 (1.2)", "time constant of the fitted "
                        "transfer function (1.2)", "s"),
        "nominal": design("公称値の伝達関数 E_o/E_i = 1/(Ts + 1) (1.1)", "nominal transfer "
                          "function E_o/E_i = 1/(Ts + 1) (1.1)", "",
                          "\\frac{E_o(s)}{E_i(s)}", "transfer_function"),
        "fitted": design("同定した伝達関数 (1.2)", "fitted transfer function (1.2)", "",
                         "\\frac{E_o(s)}{E_i(s)}", "transfer_function"),
        "k_identified": relabel("k_identified", "応答から読んだゲイン (最終値、AD 変換後の記録)",
                                "gain read off the response (final value, ADC record)",
                                unit="", tex=""),
        "T_identified": design("応答から読んだ時定数 (最終値の 63 % に達する時間)",
                               "time constant read off the response (time to 63 % of the "
                               "final value)", "s", simulated=True),
        "k_true": design("シミュレーションの回路の真のゲイン R_in/(R + R_in)",
                         "true gain of the simulated circuit, R_in/(R + R_in)"),
        "T_true": design("シミュレーションの回路の真の時定数 R C R_in/(R + R_in)",
                         "true time constant of the simulated circuit, R C R_in/(R + R_in)",
                         "s"),
    },
    panel_labels=_CIRCUIT_PANELS,
)


# ---------------------------------------------------------------------- fig. 1.4


def design_second_order(values: dict[str, Any]) -> Design:
    """Nominal ``T_1, T_2`` of the circuit by (1.5)–(1.8), and the fitted (1.9)."""
    R1, R2, C1, C2 = values["R1"], values["R2"], values["C1"], values["C2"]
    T11, T22, T12 = R1 * C1 * 1e-3, R2 * C2 * 1e-3, R1 * C2 * 1e-3
    a_plus, a_minus = rc.alpha_roots(T11, T22, T12)
    T1, T2, alpha = rc.second_order_time_constants(R1, R2, C1, C2, "+")
    k, T1f, T2f = values["k_fit"], values["T1_fit"], values["T2_fit"]
    return Design(
        gains={"T1": T1, "T2": T2, "alpha": alpha, "alpha_minus": a_minus,
               "T11": T11, "T22": T22, "T12": T12,
               "D": (T11 - T22) ** 2 + T12 * (T12 + 2 * (T11 + T22))},  # (1.8)
        extra={"nominal": tf_dict([1.0], [T11 * T22, T11 + T22 + T12, 1.0]),  # (1.3)
               "fitted": tf_dict([k], np.polymul([T1f, 1.0], [T2f, 1.0]).tolist())},
    )


def _build_1_4(values: dict[str, Any], plant_values: dict[str, Any], dt: float,
               duration: float) -> Setup:
    f = 1.0 + plant_values["R_dev_pct"] / 100.0
    R = (values["R1"] * f, values["R2"] * f)
    C = (rc.deviated(values["C1"], plant_values["C1_dev_pct"]),
         rc.deviated(values["C2"], plant_values["C2_dev_pct"]))
    model = rc.circuit(R, C, rc.load_resistance(plant_values["R_in"]))
    u = _step_input(values, duration, dt)
    A, B, Cm = rc.lag2_state_space(values["k_fit"], values["T1_fit"], values["T2_fit"])
    fit = open_loop_response(A, B, Cm, u, dt)  # (1.9)
    design = design_second_order(values)
    # the simulated circuit's own gain and time constants: what an identification should find
    Ac, Bc, Cc = rc.circuit_state_space(R, C, rc.load_resistance(plant_values["R_in"]))
    lags = np.sort(-1.0 / np.linalg.eigvals(Ac).real)[::-1]
    design.extra.update({"k_true": float(-(Cc @ np.linalg.solve(Ac, Bc))[0, 0]),
                         "T1_true": float(lags[0]), "T2_true": float(lags[1])})
    q = plant_values["quantization"]

    def identify(sim: SimResult) -> dict[str, Any]:
        # (1.9) "by trial and error until the simulation lies on the experiment": least
        # squares on the ADC record (each count at the middle of its step), ASSUMED
        y = cal.floor_adc_midpoint(sim.y_meas[:, 0], q)
        fit2 = cal.lag2_step_fit(sim.t, y, values["e_i"])
        out: dict[str, Any] = {"k_identified": fit2.k, "T1_identified": fit2.T1,
                               "T2_identified": fit2.T2}
        if fit2.notes:
            out.update(design_notes("identification_notes", {
                f"{k}_identified": from_english(why, "identification")
                for k, why in fit2.notes.items()}))
        return out

    return Setup(model, feedforward.controller(), u, design, _circuit_signals(fit),
                 rc.sensor(plant_values), derived=identify, reference_spec=_step_spec(values))


#: why fig. 1.4's twin does not reproduce (1.9)'s fit to the experiment
_LAG2_GAP = Text(
    "講義の (1.9) は実験の応答に試行錯誤で合わせた伝達関数で、T_1/T_2 = 2.21/2.13 ≈ 1.04 と"
    "ゲイン 0.983 を持つ。双子の回路は T_12/T_22 = R_1/R_2 = 0.01 のため部品誤差 (±5 %/±20 %)"
    "の範囲では T_1/T_2 が約 1.2 より小さくならず、入力抵抗でゲインを 0.983 にするには "
    "約 12 MΩ が要り、図 1.2 の約 141 kΩ と両立しない。「実機条件」(AD 変換のみ) の記録を"
    "最小二乗で合わせると公称値の回路の 1.0/((2.21s+1)(1.81s+1)) に戻る。",
    "The lecture's (1.9) is the transfer function fitted by trial and error to its "
    "experiment, with T_1/T_2 = 2.21/2.13 ≈ 1.04 and the gain 0.983. The twin's circuit has "
    "T_12/T_22 = R_1/R_2 = 0.01, so within the component tolerances (±5 %/±20 %) T_1/T_2 "
    "stays above about 1.2, and an input resistance giving the gain 0.983 would be about "
    "12 MΩ, which does not fit fig. 1.2's 141 kΩ. Least squares on the 'apparatus' record "
    "(the ADC only) returns the nominal circuit's 1.0/((2.21s+1)(1.81s+1)).")


def _preset_adc() -> dict[str, float]:
    return {"quantization": rc.ADC_LSB}


FIG_1_4 = Scenario(
    id="fig1.4", figures=("1.4",), chapter=1, plant="rc2", method="step_response",
    title=Text("RC 回路系 (2 次遅れ系) のステップ応答", "Step response of the RC circuit "
               "(second order)"),
    description=Text(
        "図 1.3 の RC 回路 (1.3) に e_i = 1 V のステップを加える。R_1 = 2 kΩ, R_2 = 200 kΩ, "
        "C_1 = 1000 µF, C_2 = 10 µF から (1.5)–(1.8) で T_1 = 2.21 s, T_2 = 1.81 s "
        "((1.7) の + の根 α = 1.105; − の根 0.905 は T_1 と T_2 を入れ替えるだけ)。実線は公称値"
        "の回路、破線は同定した 0.983/((2.21s+1)(2.13s+1)) (1.9)。仮定: Δt = 0.1 s (図 1.4 "
        "には記載なし)。注: T_12/T_11 ≒ R_1/R_2 = 0.01 のため、この回路の T_1/T_2 は ±5 %/±20 % "
        "の誤差の範囲では約 1.2 より小さくならず、(1.9) の 2.21/2.13 は部品誤差だけでは再現"
        "できない。設計値の表の「記録に最小二乗で合わせた」ゲインと時定数は、本文の「試行錯誤"
        "で合わせる」をこの応答の AD 変換後の記録への最小二乗とした値 (仮定)。",
        "The RC circuit of fig. 1.3 (1.3) under the step e_i = 1 V. From R_1 = 2 kΩ, "
        "R_2 = 200 kΩ, C_1 = 1000 µF, C_2 = 10 µF, (1.5)–(1.8) give T_1 = 2.21 s, "
        "T_2 = 1.81 s (the + root of (1.7), α = 1.105; the − root 0.905 only swaps T_1 and "
        "T_2). Solid: the nominal circuit; dashed: the fitted 0.983/((2.21s+1)(2.13s+1)) "
        "(1.9). Assumed: Δt = 0.1 s (not given for fig. 1.4). Note: with T_12/T_22 = "
        "R_1/R_2 = 0.01 the circuit's T_1/T_2 cannot drop much below 1.2 within the ±5 %/±20 "
        "% tolerances, so the fitted 2.21/2.13 of (1.9) is not reachable by component errors "
        "alone. The design table's gain and time constants 'fitted to the record' read the "
        "text's trial-and-error matching as least squares on this response's ADC record "
        "(assumed)."),
    params=(
        float_param("R1", rc.R1_NOMINAL, 0.1, 1000.0, "kΩ", "抵抗 R_1", "resistance R_1",
                    "ch. 1.2", log=True),
        float_param("R2", rc.R2_NOMINAL, 0.1, 1000.0, "kΩ", "抵抗 R_2", "resistance R_2",
                    "ch. 1.2", log=True),
        float_param("C1", rc.C1_NOMINAL, 1.0, 10000.0, "µF", "静電容量 C_1", "capacitance C_1",
                    "ch. 1.2", log=True),
        float_param("C2", rc.C2_NOMINAL, 0.1, 10000.0, "µF", "静電容量 C_2",
                    "capacitance C_2", "ch. 1.2", log=True),
        float_param("k_fit", rc.K_FIT2, 0.1, 2.0, "", "同定ゲイン k", "fitted gain k", "(1.9)"),
        float_param("T1_fit", rc.T1_FIT2, 0.05, 50.0, "s", "同定時定数 T_1",
                    "fitted time constant T_1", "(1.9)", log=True),
        float_param("T2_fit", rc.T2_FIT2, 0.05, 50.0, "s", "同定時定数 T_2",
                    "fitted time constant T_2", "(1.9)", log=True),
        _step_voltage_param(),
    ),
    plant_params=rc.CIRCUIT_REALISM, signals=_CIRCUIT_SIGNALS, dt=DT, duration=DURATION,
    build=_build_1_4,
    facts=(
        Fact("T1", Text("時定数の公称値 T_1 = 2.21 s", "nominal time constant T_1 = 2.21 s"),
             "(1.5)–(1.8), ch. 1.2", "design.T1", "2.21", "s"),
        Fact("T2", Text("時定数の公称値 T_2 = 1.81 s", "nominal time constant T_2 = 1.81 s"),
             "(1.5)–(1.8), ch. 1.2", "design.T2", "1.81", "s"),
        Fact("k_fit", Text("実験に合わせたゲイン 0.983 (実機条件の記録に最小二乗で合わせる)",
                           "gain fitted to the experiment 0.983 (least squares on the "
                           "'apparatus' record)"), "(1.9)",
             "design.k_identified@apparatus", "0.983", "", truth="design.k_true",
             known_gap=_LAG2_GAP),
        Fact("T1_fit", Text("実験に合わせた時定数 T_1 = 2.21 s", "time constant fitted to the "
                            "experiment T_1 = 2.21 s"), "(1.9)",
             "design.T1_identified@apparatus", "2.21", "s", truth="design.T1_true"),
        Fact("T2_fit", Text("実験に合わせた時定数 T_2 = 2.13 s", "time constant fitted to the "
                            "experiment T_2 = 2.13 s"), "(1.9)",
             "design.T2_identified@apparatus", "2.13", "s", truth="design.T2_true",
             known_gap=_LAG2_GAP),
    ),
    presets={"apparatus": _preset_adc},
    output_signal="e_o", reference_signal="e_i", input_signal="e_i",
    design_keys=("T1", "T2", "alpha", "alpha_minus", "T11", "T22", "T12", "D", "nominal",
                 "fitted", "k_identified", "T1_identified", "T2_identified", "k_true",
                 "T1_true", "T2_true", *IDENTIFICATION_NOTE_KEYS),
    identifies=("k_identified", "T1_identified", "T2_identified"),
    design_labels={
        "T1": design("時定数の公称値 T_1 = T_11 α (1.5)", "nominal time constant "
                     "T_1 = T_11 α (1.5)", "s", "T_1"),
        "T2": design("時定数の公称値 T_2 = T_22/α (1.5)", "nominal time constant "
                     "T_2 = T_22/α (1.5)", "s", "T_2"),
        "alpha": design("(1.7) の根 α (+ の根)", "root α of (1.7) (the + root)", "",
                        "\\alpha"),
        "alpha_minus": design("(1.7) のもう一つの根 (− の根、T_1 と T_2 が入れ替わる)",
                              "the other root of (1.7) (the − root: swaps T_1 and T_2)", "",
                              "\\alpha"),
        "T11": design("T_11 = R_1 C_1 (1.3)", "T_11 = R_1 C_1 (1.3)", "s", "T_{11}"),
        "k_identified": relabel("k_identified", "記録に最小二乗で合わせた (1.9) のゲイン",
                                "gain of (1.9) fitted by least squares to the record",
                                unit="", tex=""),
        "T1_identified": design("記録に最小二乗で合わせた (1.9) の時定数 T_1",
                                "time constant T_1 of (1.9) fitted to the record", "s",
                                "T_1", simulated=True),
        "T2_identified": design("記録に最小二乗で合わせた (1.9) の時定数 T_2",
                                "time constant T_2 of (1.9) fitted to the record", "s",
                                "T_2", simulated=True),
        "k_true": design("シミュレーションの回路の真のゲイン", "true gain of the simulated "
                         "circuit"),
        "T1_true": design("シミュレーションの回路の真の時定数 T_1", "true time constant T_1 "
                          "of the simulated circuit", "s", "T_1"),
        "T2_true": design("シミュレーションの回路の真の時定数 T_2", "true time constant T_2 "
                          "of the simulated circuit", "s", "T_2"),
        "T22": design("T_22 = R_2 C_2 (1.3)", "T_22 = R_2 C_2 (1.3)", "s", "T_{22}"),
        "T12": design("T_12 = R_1 C_2 (1.3)", "T_12 = R_1 C_2 (1.3)", "s", "T_{12}"),
        "D": design("(1.7) の判別式 D (1.8)", "discriminant D of (1.7) (1.8)", "s²", "D"),
        "nominal": design("公称値の伝達関数 (1.3)", "nominal transfer function (1.3)", "",
                          "\\frac{E_o(s)}{E_i(s)}", "transfer_function"),
        "fitted": design("同定した伝達関数 (1.9)", "fitted transfer function (1.9)", "",
                         "\\frac{E_o(s)}{E_i(s)}", "transfer_function"),
    },
    panel_labels=_CIRCUIT_PANELS,
)


# ---------------------------------------------------------------------- fig. 1.5


def _build_1_5(values: dict[str, Any], plant_values: dict[str, Any], dt: float,
               duration: float) -> Setup:
    k, T1, T2, L = values["k"], values["T1"], values["T2"], values["L0"]
    model, n_delay, _ideal = rc.plant(k, T1, T2, L, values["dead_time"], dt,
                                      plant_values["u_max"])
    spec = ReferenceSpec("constant", values["u0"])
    u = spec.samples(times(duration, dt))
    A, B, C = rc.lag2_state_space(k, T1, T2)
    y_pade = open_loop_response(*rc.with_dead_time(A, B, C, L, "pade1"), u, dt)  # (1.11)
    n_true = delay_samples(L, dt)
    design = Design(gains={"N": n_true, "L0": L, "dt": dt, "k": k, "T1": T1, "T2": T2},
                    extra={"pade1": tf_dict(*pade_tf(L, 1)), "pade2": tf_dict(*pade_tf(L, 2)),
                           "L_realized": n_true * dt})

    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        n = len(sim.t)
        return {"u": sim.ref[:, 0], "y": sim.y[:, 0], "y_meas": sim.y_meas[:, 0],
                "y_pade1": y_pade[:n]}

    def compare(sim: SimResult) -> dict[str, float]:
        # how far the selected dead time is from the lecture's Padé curve, per volt of step
        n = len(sim.t)
        gap = float(np.max(np.abs(sim.y[:, 0] - y_pade[:n])))
        return {"max_gap_pade1": gap / abs(values["u0"])}

    return Setup(model, feedforward.controller(), u, design, signals,
                 rc.sensor(plant_values), in_delay=n_delay, derived=compare,
                 reference_spec=spec)


FIG_1_5 = Scenario(
    id="fig1.5", figures=("1.5",), chapter=1, plant="rc2_delay", method="step_response",
    title=Text("むだ時間のある RC 回路系 (2 次遅れ系) のステップ応答",
               "Step response of the RC circuit (second order) with dead time"),
    description=Text(
        "(1.9) の RC 回路系に u = 1 V を L = 1 s 遅らせて入力する (1.10)。Δt = 0.1 s, N = 10 "
        "(1.3 節)。実線はシミュレーションするむだ時間 (既定: Arduino と同じ N サンプルの真の遅延、"
        "1 次/2 次パデ近似 (1.11)/(1.12) も選べる)、破線は本文のシミュレーションと同じ 1 次パデ"
        "近似。両者はほぼ重なる。L_0 が Δt の整数倍でないとき真の遅延は L_0/Δt を四捨五入したサン"
        "プル数。"
        "「実機条件」は 12 bit AD と出力範囲 0〜3.3 V (仮定)。",
        "The RC circuit (1.9) with the input u = 1 V delayed by L = 1 s (1.10); Δt = 0.1 s, "
        "N = 10 (section 1.3). Solid: the simulated dead time (default: the true N-sample "
        "delay of the Arduino program; 1st/2nd-order Padé (1.11)/(1.12) selectable); "
        "dashed: the 1st-order Padé the lecture simulates with. The two almost coincide. "
        "When L_0 is not a multiple of Δt the true delay is round(L_0/Δt) samples. The "
        "'apparatus' preset adds the 12-bit ADC and an output range of 0–3.3 V (assumed)."),
    params=(
        float_param("k", rc.K_FIT2, 0.1, 5.0, "", "ゲイン k", "gain k", "(1.9), (1.10)"),
        float_param("T1", rc.T1_FIT2, 0.05, 20.0, "s", "時定数 T_1", "time constant T_1",
                    "(1.9), (1.10)", log=True),
        float_param("T2", rc.T2_FIT2, 0.01, 20.0, "s", "時定数 T_2", "time constant T_2",
                    "(1.9), (1.10)", log=True),
        float_param("L0", rc.L0, 0.1, 10.0, "s", "むだ時間 L", "dead time L", "ch. 1.3"),
        Param("dead_time", "true", kind="choice", choices=DEAD_TIME_MODELS,
              label=Text("シミュレーションするむだ時間: 真の遅延 / 1 次・2 次パデ近似",
                         "simulated dead time: true delay / 1st- or 2nd-order Padé"),
              source="(1.11), (1.12), ch. 1.3", choice_labels=DEAD_TIME_CHOICES),
        float_param("u0", 1.0, 0.05, 3.3, "V", "入力電圧 u (ステップ)", "input voltage u (step)",
                    "ch. 1.3"),
    ),
    plant_params=rc.LOOP_REALISM,
    signals=(
        Signal("y", Text("出力 y = e_o (選択したむだ時間)", "output y = e_o (selected dead "
                         "time)"), "V", "main"),
        Signal("y_pade1", Text("出力 y (1 次パデ近似 (1.11))", "output y (1st-order Padé "
                               "(1.11))"), "V", "main", "dashed"),
        Signal("y_meas", Text("計測値 (AD 変換後)", "measured (after the ADC)"), "V", "main",
               "dotted"),
        Signal("u", Text("入力 u (遅延前)", "input u (before the delay)"), "V", "input"),
    ),
    dt=DT, duration=DURATION, build=_build_1_5,
    facts=(
        Fact("N", Text("L = NΔt, Δt = 0.1 s より N = 10", "L = NΔt with Δt = 0.1 s: N = 10"),
             "ch. 1.3", "design.N", "10", "", 0.0),
        Fact("overlap", Text("真の遅延と 1 次パデ近似の応答はほぼ重なる",
                             "the true delay and the 1st-order Padé responses almost "
                             "coincide"), "fig. 1.5", "design.max_gap_pade1", unit="",
             criterion=Criterion("<=", OVERLAP_FRACTION, Text(
                 f"基準: 2 つの応答の差の最大値/ステップの大きさ ≤ {OVERLAP_FRACTION:g} "
                 f"({100 * OVERLAP_FRACTION:g} %)",
                 f"criterion: largest difference of the two responses/step size ≤ "
                 f"{OVERLAP_FRACTION:g} ({100 * OVERLAP_FRACTION:g} %)"))),
    ),
    presets={"apparatus": rc.apparatus_preset_loop},
    output_signal="y", reference_signal="u", input_signal="u",
    design_keys=("N", "L0", "dt", "k", "T1", "T2", "pade1", "pade2", "L_realized",
                 "max_gap_pade1"),
    design_labels={
        "N": relabel("N", "むだ時間のサンプル数 N (L = NΔt)", "dead time in samples N "
                     "(L = NΔt)"),
        "L0": design("むだ時間 L", "dead time L", "s", "L"),
        "dt": design("サンプリング周期 Δt", "sampling period Δt", "s", "\\Delta t"),
        "k": relabel("k", "ゲイン k (1.9)", "gain k (1.9)"),
        "T1": design("時定数 T_1 (1.9)", "time constant T_1 (1.9)", "s", "T_1"),
        "T2": design("時定数 T_2 (1.9)", "time constant T_2 (1.9)", "s", "T_2"),
        "pade1": design("むだ時間の 1 次パデ近似 (1.11)", "1st-order Padé approximation of "
                        "the dead time (1.11)", "", "e^{-Ls}", "transfer_function"),
        "pade2": design("むだ時間の 2 次パデ近似 (1.12)", "2nd-order Padé approximation of "
                        "the dead time (1.12)", "", "e^{-Ls}", "transfer_function"),
        "L_realized": design("実現されるむだ時間 NΔt", "realized dead time NΔt", "s",
                             "N\\Delta t"),
        "max_gap_pade1": design("真の遅延と 1 次パデ近似の応答の差の最大値 (ステップの大きさ"
                                "あたり)", "largest difference between the true-delay and "
                                "1st-order Padé responses (per unit step)", "",
                                simulated=True),
    },
    panel_labels={"main": Text("出力 y = e_o", "output y = e_o"),
                  "input": Text("入力 u", "input u")},
)

SCENARIOS = (FIG_1_2, FIG_1_4, FIG_1_5)
