"""Lecture ch. 6: the cart with input dead time and an input limit.

Plant: ``G(s) = (k/s) e^{-Ls}`` (6.1) with the dead time made by the Arduino program
(``L = NΔt``, Δt = 0.01 s, text under (6.24)); design with its 1st-order Padé model
(6.2)/(6.7). Without the velocity loop of ch. 4 (the input is delayed), ``k`` is the drive
gain identified in fig. 6.4 (6.24): the designs use the printed ``k ≃ 0.13``; the
'apparatus' preset's cart has the gain its record shows, ``0.518/(10 × 0.4) = 0.1295``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import feedforward, mode_imc, pi_aw
from ..design.frequency import bode_nyquist, margins, series
from ..design.mode_decomposition import mode_decomposition
from ..design.result import Design
from ..design.simc import simc_pi
from ..engine import SimResult
from ..labels import (
    DEAD_TIME_CHOICES,
    IDENTIFICATION_NOTE_KEYS,
    MODE_KEYS,
    PI_KEYS,
    design,
    relabel,
)
from ..messages import design_notes, message
from ..params import Param, ParamError, Text
from ..plants.base import NOISE_SEED, Sensor, realism_param
from ..plants.cart import NOISE_STD, QUANTIZATION, SENSOR_OFFSET, encoder_resolution
from ..plants.delay import DEAD_TIME_MODELS, delay_samples, pade_tf, with_input_pade
from ..plants.lti import lti
from ..references import ReferenceSpec, times
from .base import (
    Fact,
    Scenario,
    Setup,
    Signal,
    converges,
    float_param,
    large_overshoot,
    no_overshoot,
)

DT = 0.01  # s (text under (6.24), note 3)
K_PRINTED = 0.13  # m/(s·V): "k ≃ 0.13" (6.24), the k the designs (6.26), (6.27) use
K_STEP = 0.518 / (10 * 0.4)  # m/(s·V): 0.518 m in 10 s at u = 0.4 V (6.24): the apparatus's

REALISM: tuple[Param, ...] = (
    realism_param("dead_zone", "V", 0.5, "補償後に残る駆動系の不感帯",
                  "drive dead zone left after the +0.12 V compensation", "(6.24) note 2"),
    QUANTIZATION, SENSOR_OFFSET, NOISE_STD, NOISE_SEED,
    Param("k_true", 0.0, 0.0, 1.0, "m/(s·V)",
          Text("装置の駆動系の真のゲイン (0 でパラメータの k)",
               "true drive gain of the apparatus (0 = the parameter k)"),
          source="(6.24), fig. 6.4"),
)


def _apparatus() -> dict[str, float]:
    # the +0.12 V offset cancels the dead zone (note 2); the encoder remains, and the cart's
    # gain is the one fig. 6.4's record shows (0.518 m in 10 s at 0.4 V, (6.24))
    return {"quantization": encoder_resolution(), "k_true": K_STEP}


def _plant_gain(values: dict[str, Any], plant: dict[str, Any]) -> float:
    """The simulated cart's gain: the apparatus's own, else the design's ``k``."""
    return plant["k_true"] or values["k"]


def _sensor(plant: dict[str, Any]) -> Sensor:
    return Sensor(np.array([plant["sensor_offset"]]), np.array([plant["quantization"]]),
                  np.array([plant["noise_std"]]), int(plant["noise_seed"]))


def _design_model(k: float, L: float, order: int = 1):
    """(6.7)/(6.8): ``x = [x_1, x_2]``, ``ẋ_1 = (4/L) x_2 − v``, ``y = k x_1``."""
    return with_input_pade([[0.0]], [[1.0]], [[k]], L, order)


def _cart_plant(k: float, L: float, model: str, dead_zone_V: float, dt: float):
    """The simulated cart: ``k/s`` behind a true delay line or a Padé model."""
    if dead_zone_V > 0:
        from ..plants.cart import drive

        base = drive(k, dead_zone_V)
        if model != "true":
            # the dead zone sits at the drive, after the delay the Arduino program makes
            raise ParamError([{
                "loc": ["plant", "dead_zone"], "field": "dead_zone", "value": dead_zone_V,
                "msg": f"plant.dead_zone: {dead_zone_V!r} needs params.dead_time = 'true' "
                       f"(got {model!r}); with a Padé model set the dead zone to 0",
                "allowed": {"min": 0.0, "max": 0.0, "unit": "V",
                            "when": "dead_time is pade1 or pade2"}}])
        return base, delay_samples(L, dt)
    if model == "true":
        return lti([[0.0]], [[1.0]], [[k]], name="cart_delay", output_names=("y",),
                   input_names=("v",), divergence_limit=100.0), delay_samples(L, dt)
    A, B, C = _design_model(k, L, 1 if model == "pade1" else 2)
    return lti(A, B, C, name="cart_delay", output_names=("y",), input_names=("v",),
               divergence_limit=100.0), 0


def _params(with_imc: bool) -> tuple[Param, ...]:
    ps = [
        float_param("r_f", 0.2, -0.5, 0.5, "m", "目標値 r_f", "reference r_f", "(6.25)"),
        float_param("v_max", 0.2, 0.01, 3.3, "V", "入力の振幅制限 v_max", "input limit v_max",
                    "(6.3), (6.25)", log=True),
        float_param("L", 1.0, 0.05, 5.0, "s", "むだ時間 L", "dead time L", "(6.24)"),
        float_param("k", K_PRINTED, 0.01, 1.0, "m/(s·V)", "駆動系ゲイン k (設計に使う値)",
                    "drive gain k (the design's)", "(6.24)", log=True),
        Param("dead_time", "true", kind="choice", choices=DEAD_TIME_MODELS,
              label=Text("制御対象のむだ時間 (真の遅延は N サンプル)",
                         "plant dead time (true: N-sample delay)"),
              choice_labels=DEAD_TIME_CHOICES),
    ]
    if with_imc:
        ps[2:2] = [
            float_param("p1", -0.6, -10.0, -0.01, "1/s", "指定極 p_1", "pole p_1", "(6.25)"),
            float_param("T_f", 0.2, 0.01, 10.0, "s", "IMC フィルタ時定数 T_f",
                        "IMC filter time constant T_f", "(6.22), (6.25)", log=True),
            Param("imc", True, kind="bool", label=Text("IMC 構造を使う", "use the IMC structure"),
                  source="fig. 6.3"),
        ]
    else:
        ps[2:2] = [
            float_param("T_c", 1.0, 0.05, 20.0, "s", "SIMC の T_c", "SIMC T_c", "(6.27)",
                        log=True),
        ]
    return tuple(ps)


_PANELS = {"main": Text("台車の変位 y", "cart position y"), "input": Text("入力 v", "input v")}

SIGNALS = (
    Signal("r", Text("目標値 r_f", "reference r_f"), "m", "main", "dotted"),
    Signal("y", Text("台車の変位 y", "cart position y"), "m", "main"),
    Signal("v", Text("入力 v", "input v"), "V", "input"),
    Signal("v_delayed", Text("遅延後の入力 v(t − L)", "delayed input v(t − L)"), "V", "input",
           "dashed"),
)


def _named(sim: SimResult) -> dict[str, np.ndarray]:
    return {"r": sim.ref[:, 0], "y": sim.y[:, 0], "v": sim.u[:, 0],
            "v_delayed": sim.u_applied[:, 0]}


# ------------------------------------------------------------------ fig. 6.4


def _build_6_4(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
               ) -> Setup:
    k, u0 = _plant_gain(values, plant), values["u0"]
    model, _ = _cart_plant(k, 1.0, "true", plant["dead_zone"], dt)
    t = times(duration, dt)
    spec = ReferenceSpec("step", u0)
    u = spec.samples(t)

    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        # the straight line the identification assumes: y = k u t
        y_model = np.concatenate([[0.0], np.cumsum(k * sim.u_applied[:-1, 0]) * dt])
        return {"y": sim.y_meas[:, 0], "y_model": y_model, "u": sim.u_applied[:, 0]}

    def identify(sim: SimResult) -> dict[str, Any]:
        # the text's identification: distance in 10 s divided by 10 s × u (6.24)
        i10 = int(np.searchsorted(sim.t, 10.0 - 1e-9))
        if i10 >= len(sim.t):
            return {"k_identified": float("nan"), **design_notes("identification_notes", {
                "k_identified": message("identification.ends_before_10s")})}
        y_10 = float(sim.y_meas[i10, 0] - sim.y_meas[0, 0])
        return {"y_10": y_10, "k_identified": y_10 / (10.0 * u0)}

    return Setup(model, feedforward.controller(), u,
                 Design(gains={"k": values["k"]}, extra={"k_true": k}), signals,
                 _sensor(plant), derived=identify, reference_spec=spec)


FIG_6_4 = Scenario(
    id="fig6.4", figures=("6.4",), chapter=6, plant="cart_drive", method="identification",
    title=Text("台車系のステップ応答: u(t) = 0.4 V", "Cart step response: u(t) = 0.4 V"),
    description=Text(
        "速度フィードバックなしの台車 G_1 = k/s に u = 0.4 V を与える。10 秒で 0.518 m 進むので "
        "k = 0.518/(10 × 0.4) ≃ 0.13 m/(s·V) (6.24)。既定の k は講義の 0.13 (6.5 以降の設計も"
        "この値を使う)。「実機条件」の台車は記録のとおり 10 s で 0.518 m 進むゲイン 0.1295 を"
        "持ち (+0.12 V の補償で不感帯は打ち消され、エンコーダの分解能が残る)、同定はその記録"
        "から 0.1295 を読む (講義の丸めた 0.13 の範囲内)。",
        "The cart without velocity feedback, G_1 = k/s, under u = 0.4 V: it moves 0.518 m "
        "in 10 s, so k = 0.518/(10 × 0.4) ≃ 0.13 m/(s·V) (6.24). The default k is the "
        "lecture's 0.13 (which the designs from fig. 6.5 on use too). The 'apparatus' "
        "cart has the gain its record shows, 0.1295 (0.518 m in 10 s; the +0.12 V offset "
        "cancels the dead zone, the encoder resolution remains), and the identification "
        "reads 0.1295 off that record (within the lecture's rounded 0.13)."),
    params=(
        float_param("u0", 0.4, 0.01, 3.3, "V", "ステップ入力 u", "step input u", "fig. 6.4"),
        float_param("k", K_PRINTED, 0.01, 1.0, "m/(s·V)", "駆動系ゲイン k (講義の値)",
                    "drive gain k (the lecture's)", "(6.24)", log=True),
    ),
    plant_params=REALISM,
    signals=(
        Signal("y", Text("台車の変位 y", "cart position y"), "m", "main"),
        Signal("y_model", Text("k u t", "k u t"), "m", "main", "dashed"),
        Signal("u", Text("入力電圧 u", "input voltage u"), "V", "input"),
    ),
    dt=DT, duration=10.0, build=_build_6_4,
    facts=(Fact("k", Text("k ≃ 0.13 m/(s·V)", "k ≃ 0.13 m/(s·V)"), "(6.24)",
                "design.k_identified", "0.13", "m/(s·V)", truth="design.k_true"),
           Fact("k_apparatus", Text("10 秒で 0.518 m 進む台車の k = 0.1295 ≃ 0.13",
                                    "the cart that moves 0.518 m in 10 s: k = 0.1295 ≃ 0.13"),
                "(6.24)", "design.k_identified@apparatus", "0.13", "m/(s·V)",
                truth="design.k_true"),
           Fact("y_10", Text("10 秒間で 0.518 m 移動した", "it moved 0.518 m in 10 s"),
                "fig. 6.4", "design.y_10@apparatus", "0.518", "m")),
    presets={"apparatus": _apparatus}, output_signal="y", reference_signal="y_model",
    input_signal="u",
    design_keys=("k", "k_true", "y_10", "k_identified", *IDENTIFICATION_NOTE_KEYS),
    identifies=("y_10", "k_identified"),
    design_labels={
        "k": relabel("k", "講義の駆動系ゲイン k (6.24)", "the lecture's drive gain k (6.24)"),
        "k_true": design("シミュレーションの台車の真のゲイン", "true gain of the simulated cart",
                         "m/(s·V)", "k"),
        "y_10": design("10 s 間に進んだ距離 y(10) − y(0)", "distance covered in 10 s, "
                       "y(10) − y(0)", "m", simulated=True),
        "k_identified": relabel("k_identified", "同定した k = y(10)/(10 s × u) (6.24)",
                                "identified k = y(10)/(10 s × u) (6.24)"),
    },
    panel_labels={"main": Text("台車の変位 y", "cart position y"),
                  "input": Text("入力電圧 u", "input voltage u")},
)


# ------------------------------------------------------------ figs. 6.5, 6.6


def _build_6_5(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
               ) -> Setup:
    k, L = values["k"], values["L"]
    A, B, C = _design_model(k, L)  # design always with the 1st-order Padé (6.7)
    md = mode_decomposition(A, B, C, values["p1"])
    F_1, X, T0 = md.gains["F_1"], md.gains["X"], md.extra["T_y_v0_0"]
    T_f = values["T_f"] if values["imc"] else None
    ctrl = mode_imc.controller(A, B, C, X, F_1, T0, values["v_max"], dt, T_f)
    # the design's k; the cart's own gain under the 'apparatus' preset (fig. 6.4's record)
    model, n_delay = _cart_plant(_plant_gain(values, plant), L, values["dead_time"],
                                 plant["dead_zone"], dt)
    ideal = lti(A, B, C, output_names=("y",), input_names=("v",))
    t = times(duration, dt)
    design = Design(
        gains={**md.gains, "v_0": values["r_f"] / T0, "T_y_v0_0": T0, "T_f": T_f,
               "N": delay_samples(L, dt)},
        closed_loop_poles=md.closed_loop_poles + ((complex(-1 / T_f),) if T_f else ()),
        extra={"A_tilde": md.extra["A_tilde"], "B_tilde": md.extra["B_tilde"],
               "C_tilde": md.extra["C_tilde"]},
    )
    spec = ReferenceSpec("step", values["r_f"])
    return Setup(model, ctrl, spec.samples(t), design, _named, _sensor(plant),
                 in_delay=n_delay, saturation_limit=values["v_max"],
                 stability_pair=(ideal, ctrl), reference_spec=spec)


FIG_6_5 = Scenario(
    id="fig6.5", figures=("6.5", "6.6"), chapter=6, plant="cart_delay", method="mode_imc",
    title=Text("むだ時間と入力制限のある台車: モード分解 + IMC",
               "Cart with dead time and input limit: mode decomposition + IMC"),
    description=Text(
        "積分器 + むだ時間 (1 次パデ近似) (6.7) に座標変換 S (6.9) を施し、z_1 の極を p_1 に置く "
        "F_1 = p_1 (6.12)、v = sat(F_1 ẑ_1 + v_0, v_max) (6.13)(6.17)、v_0 = r_f/T(0) (6.18)。"
        "図 6.3 の IMC (C_0 = 1/(T_f s + 1) (6.22)) で積分特性を持たせる。実機と同じく制御対象の"
        "むだ時間は N = L/Δt サンプルの遅延。",
        "Integrator + dead time (1st-order Padé) (6.7), transform S (6.9), z_1 pole at p_1 by "
        "F_1 = p_1 (6.12), v = sat(F_1 ẑ_1 + v_0, v_max) (6.13)(6.17), v_0 = r_f/T(0) (6.18); "
        "the IMC of fig. 6.3 (C_0 = 1/(T_f s + 1) (6.22)) adds integral action. As on the "
        "apparatus the plant's dead time is an N = L/Δt sample delay."),
    params=_params(with_imc=True), plant_params=REALISM, signals=SIGNALS, dt=DT,
    duration=30.0, build=_build_6_5,
    facts=(
        # (6.12) F_1 = p_1 with p_1 = −0.6 of (6.25); the design solves it from the matrices
        Fact("F_1", Text("F_1 = p_1 = −0.6", "F_1 = p_1 = −0.6"), "(6.12), (6.25)",
             "design.F_1", "−0.6", "1/s", 1e-9),
        Fact("no_overshoot", Text("v が飽和してもオーバーシュートなく目標値に収束する",
                                  "no overshoot although v saturates"), "fig. 6.5",
             "metrics.overshoot_pct", unit="%", criterion=no_overshoot()),
        Fact("offset", Text("定常偏差は 1 mm 以下", "offset of 1 mm or less"), "fig. 6.5",
             "abs(metrics.steady_state_error@apparatus)", "1", "m", relation="<=",
             printed_unit="mm"),
    ),
    presets={"apparatus": _apparatus}, input_signal="v",
    design_keys=(*MODE_KEYS, "v_0", "T_f", "N"),
    design_labels={
        "F_1": relabel("F_1", "状態フィードバックゲイン F_1 = p_1 (6.12)",
                       "state-feedback gain F_1 = p_1 (6.12)", unit="1/s"),
        "X": relabel("X", "座標変換 (6.9) の X", "X of the transform (6.9)"),
        "S": relabel("S", "座標変換行列 S (6.9)", "transform matrix S (6.9)"),
        "p1": relabel("p1", "指定極 p_1 (6.12)", "assigned pole p_1 (6.12)"),
        "A_tilde": relabel("A_tilde", "座標変換後の係数行列 Ã (6.10)",
                           "transformed matrix Ã (6.10)"),
        "B_tilde": relabel("B_tilde", "座標変換後の入力行列 B̃ (6.10)",
                           "transformed input matrix B̃ (6.10)"),
        "C_tilde": relabel("C_tilde", "座標変換後の出力行列 C̃ (6.11)",
                           "transformed output matrix C̃ (6.11)"),
        "T_y_v0_0": relabel("T_y_v0_0", "v_0 から y への直流ゲイン T_{y,v_0}(0) (6.18)",
                            "DC gain from v_0 to y, T_{y,v_0}(0) (6.18)"),
        "v_0": relabel("v_0", "目標値に応じた入力 v_0 = r_f/T_{y,v_0}(0) (6.18)",
                       "input for the reference v_0 = r_f/T_{y,v_0}(0) (6.18)"),
        "T_f": relabel("T_f", "IMC フィルタの時定数 T_f (6.22)",
                       "IMC filter time constant T_f (6.22)"),
    },
    panel_labels=_PANELS,
)


# ------------------------------------------------------------ figs. 6.8, 6.9


def _build_6_8(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
               ) -> Setup:
    k, L = values["k"], values["L"]
    simc = simc_pi(k, None, L, values["T_c"])  # (6.27), integrating plant
    K_P, T_I = simc.gains["K_P"], simc.gains["T_I"]
    ctrl = pi_aw.controller(K_P, T_I, dt, values["v_max"])
    # the design's k; the cart's own gain under the 'apparatus' preset (fig. 6.4's record)
    model, n_delay = _cart_plant(_plant_gain(values, plant), L, values["dead_time"],
                                 plant["dead_zone"], dt)
    A, B, C = _design_model(k, L)
    ideal = lti(A, B, C, output_names=("y",), input_names=("v",))
    t = times(duration, dt)
    # open loop L(s) = C(s) (k/s) Padé_1(L) and its closed loop 1 + L(s) = 0
    num, den = series(([K_P * T_I, K_P], [T_I, 0.0]), ([k], [1.0, 0.0]), pade_tf(L, 1))
    poles = tuple(complex(p) for p in np.roots(np.polyadd(den, num)))
    marg = margins(num, den)
    design = Design(gains={**simc.gains, "N": delay_samples(L, dt)}, closed_loop_poles=poles,
                    extra={**simc.extra, "margins": marg})
    spec = ReferenceSpec("step", values["r_f"])
    return Setup(model, ctrl, spec.samples(t), design, _named, _sensor(plant),
                 in_delay=n_delay, saturation_limit=values["v_max"],
                 stability_pair=(ideal, ctrl),
                 frequency={**bode_nyquist(num, den), "margins": marg}, reference_spec=spec)


FIG_6_8 = Scenario(
    id="fig6.8", figures=("6.8", "6.9"), chapter=6, plant="cart_delay", method="simc_pi",
    title=Text("むだ時間と入力制限のある台車: SIMC 法の PI 制御",
               "Cart with dead time and input limit: SIMC PI control"),
    description=Text(
        "図 6.7 の PI 制御、K_P = 1/(k(T_c + L))、T_I = 4(T_c + L)、T_c = L (6.26)(6.27)。"
        "入力飽和と積分器の組み合わせでリセットワインドアップによる大きなオーバーシュートが出る。",
        "PI control of fig. 6.7, K_P = 1/(k(T_c + L)), T_I = 4(T_c + L), T_c = L "
        "(6.26)(6.27). Input saturation with the integrator gives a large windup overshoot."),
    params=_params(with_imc=False), plant_params=REALISM, signals=SIGNALS, dt=DT,
    duration=60.0, build=_build_6_8,
    facts=(
        Fact("K_P", Text("K_P = 1/(k(T_c + L))、T_I = 4(T_c + L)",
                         "K_P = 1/(k(T_c + L)), T_I = 4(T_c + L)"), "(6.27)", "design.K_P"),
        Fact("converges", Text("積分作用によってほぼ目標値に収束する",
                               "integral action brings y close to the target"), "fig. 6.8",
             "abs(metrics.steady_state_error/params.r_f)", criterion=converges()),
        Fact("windup", Text("リセットワインドアップによる大きなオーバーシュート",
                            "large overshoot from reset windup"), "fig. 6.8",
             "metrics.overshoot_pct", unit="%", criterion=large_overshoot()),
    ),
    presets={"apparatus": _apparatus}, input_signal="v",
    design_keys=(*PI_KEYS, "N"),
    design_labels={
        "K_P": relabel("K_P", "比例ゲイン K_P = 1/(k(T_c + L)) (6.27)",
                       "proportional gain K_P = 1/(k(T_c + L)) (6.27)", unit="V/m"),
        "T_I": relabel("T_I", "積分時間 T_I = 4(T_c + L) (6.27)",
                       "integral time T_I = 4(T_c + L) (6.27)"),
        "T_c": relabel("T_c", "SIMC 法の閉ループ時定数 T_c (6.27)",
                       "SIMC closed-loop time constant T_c (6.27)"),
        "controller": relabel("controller", "PI コントローラ C(s) = K_P(1 + 1/(T_I s)) (6.26)",
                              "PI controller C(s) = K_P(1 + 1/(T_I s)) (6.26)"),
        "closed_loop_poles": relabel("closed_loop_poles",
                                     "閉ループ極 (1 次パデ近似の設計モデル (6.2))",
                                     "closed-loop poles (design model with the 1st-order "
                                     "Padé (6.2))"),
        "margins": relabel("margins", "安定余裕 (開ループ C(s)G_1(s)G_2(s), (6.2))",
                           "stability margins (open loop C(s)G_1(s)G_2(s), (6.2))"),
    },
    panel_labels=_PANELS,
)

SCENARIOS = (FIG_6_4, FIG_6_5, FIG_6_8)
