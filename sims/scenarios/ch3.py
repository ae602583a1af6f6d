"""Lecture ch. 3: SIMC PI control of the RC circuit with dead time (figs. 3.4, 3.5, 3.7, 3.8).

Plant (3.14) = (2.20); half rule (3.16): ``T = 3.275`` s, ``L = 2.065`` s. SIMC (3.12) with
``T_c = L`` (3.13): ``K_P = T/(k(T_c+L)) = 0.807``, ``T_I = min(T, 4(T_c+L)) = 3.28`` s
(3.17). Open-loop characteristics (3.18) on ``L(s) = C(s) k/(Ts+1) · Padé_1(L)``
(exercise 3): ``ω_P = 0.242`` rad/s, ``φ_M = 61.9°``, ``ω_Q = 0.969`` rad/s, ``G_M = 4``.
Fig. 3.7/3.8 add a step disturbance ``d`` through ``G_d`` (fig. 3.6): ``G_d = 1`` output
disturbance, ``G_d = G`` input disturbance.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import pi_aw
from ..design.frequency import bode_nyquist
from ..design.result import Design
from ..design.simc import pi_fopdt_margins, pi_fopdt_open_loop, simc_pi
from ..engine import SimResult
from ..labels import PI_KEYS, design, hidden, relabel
from ..params import Param, Text
from ..plants import rc
from ..references import ReferenceSpec, step, times
from .base import Fact, Scenario, Setup, Signal, converges, float_param, small_overshoot
from .rc_loops import (
    DT,
    LOOP_PANELS,
    LOOP_SIGNALS,
    applied_input,
    half_rule_model,
    loop_plant,
    plant_params,
    saturation_limit,
)

T_I_RULES = ("simc", "imc")
T_I_RULE_CHOICES = {
    "simc": Text("SIMC 法: T_I = min{T, 4(T_c + L)} (3.12)", "SIMC: T_I = min{T, 4(T_c + L)} "
                 "(3.12)"),
    "imc": Text("IMC 法: T_I = T (3.11)", "IMC: T_I = T (3.11)"),
}
DISTURBANCE_CHOICES = {
    "output": Text("出力外乱 (G_d = 1)", "output disturbance (G_d = 1)"),
    "input": Text("入力外乱 (G_d = G)", "input disturbance (G_d = G)"),
}


def closed_loop_poles(num: list[float], den: list[float]) -> tuple[complex, ...]:
    """Roots of ``den + num`` (the characteristic polynomial of ``L/(1+L)``)."""
    n = max(len(num), len(den))
    char = np.pad(den, (n - len(den), 0)) + np.pad(num, (n - len(num), 0))
    return tuple(complex(p) for p in np.roots(char))


def design_simc(values: dict[str, Any]) -> Design:
    """SIMC PI (3.11)/(3.12) on the half-rule model, with the margins (3.18)."""
    k, T, L = half_rule_model(values)
    simc = simc_pi(k, T, L, values["T_c"], rule=values["T_I_rule"])
    K_P, T_I = simc.gains["K_P"], simc.gains["T_I"]
    num, den = pi_fopdt_open_loop(K_P, T_I, k, T, L)  # exercise 3.3
    m = pi_fopdt_margins(K_P, T_I, k, T, L)  # (3.18)
    return Design(
        gains={**simc.gains},
        closed_loop_poles=closed_loop_poles(num, den),
        extra={**simc.extra, "T": T, "L": L, "k": k, "margins": m,
               "omega_P": m["w_gain_crossover"], "phi_M_deg": m["phase_margin_deg"],
               "omega_Q": m["w_phase_crossover"], "G_M": m["gain_margin"],
               "open_loop": {"num": num, "den": den}},
    )


def _pi_setup(values: dict[str, Any], plant_values: dict[str, Any], dt: float,
              duration: float, disturbance: bool) -> Setup:
    design = design_simc(values)
    ctrl = pi_aw.controller(design.gains["K_P"], design.gains["T_I"], dt)  # (3.10)
    model, n_delay, ideal = loop_plant(values, plant_values, dt)
    t = times(duration, dt)
    spec = ReferenceSpec("constant", values["r_f"])
    ref = spec.samples(t)
    d_in = d_out = None
    d = np.zeros_like(t)
    if disturbance:
        d = step(t, values["d"], values["t_d"])
        if values["disturbance_type"] == "output":  # G_d = 1
            d_out = np.column_stack([d, np.zeros_like(d)])
        else:  # G_d = G: d enters with u, so it also passes the (true) dead time
            d_in = np.concatenate([np.zeros(n_delay), d])[: len(d)].reshape(-1, 1)
    num, den = design.extra["open_loop"]["num"], design.extra["open_loop"]["den"]
    freq = bode_nyquist(num, den, np.logspace(-2, 1.5, 400))
    freq["margins"] = design.extra["margins"]

    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        n = len(sim.t)
        out = {"r": sim.ref[:, 0], "y": sim.y[:, 0], "y_meas": sim.y_meas[:, 0],
               "u": applied_input(sim, plant_values)}
        for name in ("e", "I"):
            out[name] = sim.log[:, sim.log_names.index(name)]
        if disturbance:
            out["d"] = d[:n]
        return out

    return Setup(model, ctrl, ref, design, signals, rc.sensor(plant_values), d_in=d_in,
                 d_out=d_out, in_delay=n_delay, saturation_limit=saturation_limit(plant_values),
                 stability_pair=(ideal, ctrl), frequency=freq,
                 disturbance_at=values["t_d"] if disturbance else None,
                 reference_spec=spec)


def _build_3_4(values: dict[str, Any], plant_values: dict[str, Any], dt: float,
               duration: float) -> Setup:
    return _pi_setup(values, plant_values, dt, duration, False)


def _build_3_7(values: dict[str, Any], plant_values: dict[str, Any], dt: float,
               duration: float) -> Setup:
    return _pi_setup(values, plant_values, dt, duration, True)


def _params(disturbance: bool) -> tuple[Param, ...]:
    ps = [
        float_param("T_c", 2.065, 0.05, 20.0, "s", "SIMC の設計パラメータ T_c (推奨 T_c = L)",
                    "SIMC tuning parameter T_c (recommended T_c = L)", "(3.13), ch. 3.3",
                    log=True),
        Param("T_I_rule", "simc", kind="choice", choices=T_I_RULES,
              label=Text("積分時間: SIMC T_I = min{T, 4(T_c+L)} / IMC T_I = T",
                         "integral time: SIMC T_I = min{T, 4(T_c+L)} / IMC T_I = T"),
              source="(3.11), (3.12)", choice_labels=T_I_RULE_CHOICES),
        float_param("r_f", 1.0, 0.05, 3.0, "V", "目標値 r_f", "reference r_f", "ch. 3.3"),
    ]
    if disturbance:
        ps += [
            float_param("d", 0.5, -2.0, 2.0, "V", "ステップ外乱 d の大きさ",
                        "step disturbance size d", "ch. 3.3"),
            float_param("t_d", 30.0, 0.0, 600.0, "s", "外乱を加える時刻 t_d",
                        "disturbance onset t_d", "ch. 3.3"),
            Param("disturbance_type", "output", kind="choice", choices=("output", "input"),
                  label=Text("外乱: 出力外乱 (G_d = 1) / 入力外乱 (G_d = G)",
                             "disturbance: output (G_d = 1) / input (G_d = G)"),
                  source="fig. 3.6", choice_labels=DISTURBANCE_CHOICES),
        ]
    return (*ps, *plant_params())


_SIGNALS = LOOP_SIGNALS + (
    Signal("e", Text("偏差 e = r_f − y", "error e = r_f − y"), "V", "error"),
    Signal("I", Text("積分項 I", "integral part I"), "V", "input", "dashed"),
)

_COMMON_JA = (
    "制御対象 (3.14) (k = 0.983, T_1 = 2.21 s, T_2 = 2.13 s, L_0 = 1 s) をハーフルール "
    "(3.16) で T = 3.275 s, L = 2.065 s の 1 次遅れ + むだ時間に近似し、SIMC 法 (3.12) で "
    "T_c = L = 2.065 s (3.13) として PI コントローラ (3.10) K_P = 0.807, T_I = 3.28 s (3.17) "
    "を設計する。r_f = 1 V。開ループ特性値 (3.18) は L(s) = C(s) k/(Ts+1)·(1 次パデ近似) "
    "(演習 3) で計算。仮定: Δt = 0.1 s (1.3 節、3 章には記載なし)、PI の積分は前進オイラー。"
    "シミュレーションする制御対象のむだ時間は既定で真の 10 サンプル遅延 (本文のシミュレー"
    "ションは 1 次パデ近似、選択可)。"
)
_COMMON_EN = (
    "The plant (3.14) (k = 0.983, T_1 = 2.21 s, T_2 = 2.13 s, L_0 = 1 s) is approximated by "
    "the half rule (3.16) as first order plus dead time with T = 3.275 s, L = 2.065 s; SIMC "
    "(3.12) with T_c = L = 2.065 s (3.13) gives the PI controller (3.10) K_P = 0.807, "
    "T_I = 3.28 s (3.17). r_f = 1 V. The open-loop characteristics (3.18) are computed on "
    "L(s) = C(s) k/(Ts+1)·(1st-order Padé) (exercise 3). Assumed: Δt = 0.1 s (section 1.3; "
    "ch. 3 does not restate it), forward-Euler integral. The simulated plant's dead time "
    "is by default the true 10-sample delay (the lecture's simulation uses the 1st-order "
    "Padé, selectable)."
)

_DESIGN_KEYS = (*PI_KEYS, "T", "L", "k", "omega_P", "phi_M_deg", "omega_Q", "G_M",
                "open_loop")
_DESIGN_LABELS = {
    "K_P": relabel("K_P", "比例ゲイン K_P (3.11)/(3.12)", "proportional gain K_P "
                   "(3.11)/(3.12)"),
    "T_I": relabel("T_I", "積分時間 T_I (3.11)/(3.12)", "integral time T_I (3.11)/(3.12)"),
    "T_c": relabel("T_c", "SIMC 法の設計パラメータ T_c (3.13)",
                   "SIMC tuning parameter T_c (3.13)"),
    "closed_loop_poles": relabel("closed_loop_poles", "閉ループ極 (1 次パデ近似の設計モデル)",
                                 "closed-loop poles (design model with the 1st-order Padé)"),
    "controller": relabel("controller", "PI コントローラ C(s) = K_P(1 + 1/(T_I s)) (3.10)",
                          "PI controller C(s) = K_P(1 + 1/(T_I s)) (3.10)"),
    "margins": relabel("margins", **hidden(
        "同じ値を ω_P, φ_M, ω_Q, G_M (3.18) として示す",
        "the same values are shown as ω_P, φ_M, ω_Q, G_M (3.18)",
        ("omega_P", "phi_M_deg", "omega_Q", "G_M"))),
    "T": relabel("T", "ハーフルールの時定数 T = T_1 + T_2/2 (3.16)",
                 "half-rule time constant T = T_1 + T_2/2 (3.16)"),
    "L": relabel("L", "ハーフルールのむだ時間 L = L_0 + T_2/2 (3.16)",
                 "half-rule dead time L = L_0 + T_2/2 (3.16)"),
    "k": relabel("k", "ゲイン k (3.15)", "gain k (3.15)"),
    "omega_P": design("ゲイン交差周波数 ω_P (3.18)", "gain crossover frequency ω_P (3.18)",
                      "rad/s", "\\omega_P"),
    "phi_M_deg": design("位相余裕 φ_M (3.18)", "phase margin φ_M (3.18)", "°", "\\phi_M"),
    "omega_Q": design("位相交差周波数 ω_Q (3.18)", "phase crossover frequency ω_Q (3.18)",
                      "rad/s", "\\omega_Q"),
    "G_M": design("ゲイン余裕 G_M (3.18)", "gain margin G_M (3.18)", "", "G_M"),
    "open_loop": relabel("open_loop", "開ループ伝達関数 L(s) = C(s) k/(Ts + 1)·(1 次パデ近似) "
                         "(演習 3)", "open loop L(s) = C(s) k/(Ts + 1)·(1st-order Padé) "
                         "(exercise 3)"),
}

_GAIN_FACTS = (
    Fact("K_P", Text("K_P = 0.807", "K_P = 0.807"), "(3.17)", "design.K_P", "0.807", ""),
    Fact("T_I", Text("T_I = 3.28 s", "T_I = 3.28 s"), "(3.17)", "design.T_I", "3.28", "s"),
)

FIG_3_4 = Scenario(
    id="fig3.4", figures=("3.4", "3.5"), chapter=3, plant="rc2_delay", method="simc_pi",
    title=Text("SIMC 法による RC 回路系の出力 y(t) と入力 u(t)",
               "RC circuit under SIMC PI control: output y(t) and input u(t)"),
    description=Text(
        _COMMON_JA + "図 3.4 が y、図 3.5 が u。ボード線図・ナイキスト線図に余裕を示す。",
        _COMMON_EN + " Fig. 3.4 is y, fig. 3.5 u; the Bode and Nyquist plots mark the "
        "margins."),
    params=_params(False), plant_params=rc.LOOP_REALISM, signals=_SIGNALS,
    dt=DT, duration=40.0, build=_build_3_4,
    design_keys=_DESIGN_KEYS, design_labels=_DESIGN_LABELS, panel_labels=LOOP_PANELS,
    facts=(
        *_GAIN_FACTS,
        Fact("omega_P", Text("ゲイン交差周波数 ω_P = 0.242 rad/s",
                             "gain crossover ω_P = 0.242 rad/s"), "(3.18)", "design.omega_P",
             "0.242", "rad/s"),
        Fact("phi_M", Text("位相余裕 φ_M = 61.9°", "phase margin φ_M = 61.9°"), "(3.18)",
             "design.phi_M_deg", "61.9", "deg"),
        Fact("omega_Q", Text("位相交差周波数 ω_Q = 0.969 rad/s",
                             "phase crossover ω_Q = 0.969 rad/s"), "(3.18)", "design.omega_Q",
             "0.969", "rad/s"),
        Fact("G_M", Text("ゲイン余裕 G_M = 4", "gain margin G_M = 4"), "(3.18)", "design.G_M",
             "4", ""),
        Fact("converges", Text("出力は目標値に収束する", "the output converges to the "
                               "reference"), "fig. 3.4",
             "abs(metrics.steady_state_error/params.r_f)", criterion=converges()),
        Fact("small_overshoot", Text("オーバーシュートは比較的小さく抑えられる",
                                     "overshoot is kept relatively small"), "fig. 3.4",
             "metrics.overshoot_pct", unit="%", criterion=small_overshoot()),
    ),
    presets={"apparatus": rc.apparatus_preset_loop},
)

FIG_3_7 = Scenario(
    id="fig3.7", figures=("3.7", "3.8"), chapter=3, plant="rc2_delay", method="simc_pi",
    title=Text("SIMC 法: t = 30 s のステップ外乱 d = 0.5 に対する y(t) と u(t)",
               "SIMC PI: y(t) and u(t) with a step disturbance d = 0.5 at t = 30 s"),
    description=Text(
        _COMMON_JA + "t = 30 s からステップ状の出力外乱 d = 0.5 (図 3.6 の G_d = 1) を加える。"
        "入力外乱 (G_d = G: 制御対象の入力に加わり、むだ時間も通る) も選べる。積分特性により"
        "出力は目標値に戻る。図 3.7 が y、図 3.8 が u。ステップ応答の指標は t_d までで測り、"
        "外乱応答はピークと回復時間で測る。",
        _COMMON_EN + " A step output disturbance d = 0.5 (G_d = 1 in fig. 3.6) enters at "
        "t = 30 s; an input disturbance (G_d = G: added to the plant input, so it also "
        "passes the dead time) is selectable. Integral action brings y back to r_f. "
        "Fig. 3.7 is y, fig. 3.8 u. Step metrics end at t_d; the disturbance response is measured "
        "by its peak and recovery time."),
    params=_params(True), plant_params=rc.LOOP_REALISM,
    signals=_SIGNALS + (Signal("d", Text("外乱 d", "disturbance d"), "V", "disturbance",
                               "dotted"),),
    dt=DT, duration=60.0, build=_build_3_7,
    design_keys=_DESIGN_KEYS, design_labels=_DESIGN_LABELS, panel_labels=LOOP_PANELS,
    facts=(
        *_GAIN_FACTS,
        Fact("rejects", Text("積分特性により外乱印加後も出力は目標値に収束する",
                             "thanks to integral action the output returns to the reference "
                             "after the disturbance"), "fig. 3.7",
             "abs(metrics.final_error/params.r_f)", criterion=converges()),
    ),
    presets={"apparatus": rc.apparatus_preset_loop},
)

SCENARIOS = (FIG_3_4, FIG_3_7)
