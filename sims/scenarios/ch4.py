"""Lecture ch. 4: identifying the cart drive and compensating it with velocity feedback."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..controllers import feedforward
from ..design import calibration as cal
from ..design import cart as cart_design
from ..design import sine_sweep
from ..design.result import Design
from ..engine import SimResult, simulate
from ..labels import IDENTIFICATION_NOTE_KEYS, design, relabel
from ..messages import Message, design_notes, message
from ..params import ParamError, Text
from ..plants import cart, positioning_fit
from ..plants.base import Sensor
from ..references import ReferenceSpec, sine, sweep_rate, times
from .base import Criterion, Experiment, Fact, FrequencyData, Scenario, Setup, Signal, float_param

DT = cart.CartParams.dt  # 1 ms (4.6)
# fig. 4.16 defaults: the bandwidth of the constant F_v, ω_b = F_v k (text under (4.14))
OMEGA_B = cart_design.velocity_feedback(cart.CartParams.F_v, cart.CartParams.k).gains["omega_b"]
SINE_DURATION = 4 * math.pi / 0.3  # two periods of 0.3 rad/s (4.5), (4.20)
#: samples (20 ms) the position must stand still on either side to count as stopped
STOP_WINDOW = 20


def _difference_velocity(y: np.ndarray, dt: float) -> np.ndarray:
    """ẏ(t) ≈ (y(t) − y(t − Δt))/Δt of (4.6), from the measured position."""
    v = np.empty_like(y)
    v[0] = 0.0
    v[1:] = np.diff(y) / dt
    return v


def _sensor(plant: dict[str, Any], ny: int) -> Sensor:
    z = np.zeros(ny)
    offset, quant, noise = z.copy(), z.copy(), z.copy()
    offset[0], quant[0], noise[0] = plant["sensor_offset"], plant["quantization"], \
        plant["noise_std"]
    return Sensor(offset, quant, noise, int(plant["noise_seed"]))


def _k_true(values: dict[str, Any], plant: dict[str, Any]) -> float:
    return plant["k_true"] or values["k"]


# ------------------------------------------------------------------ fig. 4.7


def _build_4_7(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
               ) -> Setup:
    model = cart.drive(_k_true(values, plant), plant["dead_zone"],
                       plant["running_friction"], plant["stribeck_speed"])
    t = times(duration, dt)
    spec = ReferenceSpec("sine", values["a0"], values["omega"])
    u = spec.samples(t)  # (4.5)
    k = values["k"]

    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        # y: the measured position the difference (4.6) is taken of (a cart board records it)
        return {"u": sim.u_applied[:, 0],
                "ydot": _difference_velocity(sim.y_meas[:, 0], dt),
                "ku": k * sim.u_applied[:, 0], "y": sim.y_meas[:, 0]}

    def identify(sim: SimResult) -> dict[str, float]:
        # the text's identification from the recorded data: k so that k u lies on the
        # difference-quotient ẏ (4.6), (4.7) (least squares), and the |u| below which the
        # measured position stands still (fig. 4.7)
        u_rec = sim.u_applied[:, 0]
        ydot = _difference_velocity(sim.y_meas[:, 0], dt)
        out: dict[str, Any] = {
            "k_identified": cal.least_squares_gain(u_rec, ydot),
            "dead_zone_identified": cal.stop_voltage_from_stops(u_rec, sim.y_meas[:, 0],
                                                                STOP_WINDOW)}
        notes: dict[str, Message] = {}
        if math.isnan(out["k_identified"]):
            notes["k_identified"] = message("identification.no_input")
        if math.isnan(out["dead_zone_identified"]):
            notes["dead_zone_identified"] = message("identification.too_short_for_stop",
                                                    n=2 * STOP_WINDOW)
        if notes:
            out.update(design_notes("identification_notes", notes))
        return out

    # the simulated drive's own gain and dead zone: what the identification should find
    friction = (plant["dead_zone"], plant["running_friction"], plant["stribeck_speed"])
    truth = {"k_true": _k_true(values, plant),
             "stop_voltage_true": cart.open_loop_stop_voltage(*friction, _k_true(values, plant))
             if friction[2] > 0.0 and friction[1] < friction[0] else plant["dead_zone"]}
    return Setup(model, feedforward.controller(), u,
                 Design(gains={"k": k}, extra=truth),
                 signals, _sensor(plant, 1), derived=identify, reference_spec=spec)


#: the fitted cart apparatus the texts quote (sims/plants/positioning_fit.json)
_FIT = positioning_fit.fitted()

FIG_4_7 = Scenario(
    id="fig4.7", figures=("4.7",), chapter=4, plant="cart_drive", method="identification",
    title=Text("u(t) = 0.4 sin 0.3t に対する ẏ(t)", "ẏ(t) for u(t) = 0.4 sin 0.3t"),
    description=Text(
        "駆動系 ẏ = k u (4.1) に u = 0.4 sin 0.3t (4.5) を与え、差分近似 (4.6) の ẏ と k u を"
        "比べて k = 0.083 m/s/V (4.7) を同定する。「実機条件」は第 5 章と同じ装置: 駆動系の"
        f"摩擦は静止摩擦 d ≈ {_FIT['dead_zone_V']:.3f} "
        "V から動き出すと 0 に下がるストライベック摩擦 (開ループの"
        "モータは約 0.1 V で止まる、図 4.7)、走っているときのゲインはその記録に最小"
        "二乗で合わせた k が講義の 0.083 になる値 (約 "
        f"{_FIT['k_true_m_per_s_V']:.4f})、エンコーダの分解能。これらは"
        "リポジトリのスクリプトで一度だけ合わせて結果を保存した (図 5.3 の 1.3 mm の偏差も"
        "同時に満たす)。モータの慣性は時定数 5 ms (仮定) の遅れとし、止まっている状態と"
        "走っている状態の履歴を持たせる。設計値の表の「記録から最小二乗で同定した k」は記録"
        "した u と差分の ẏ に k u を最小二乗で合わせた k (仮定: 本文の「グラフを合わせる」を"
        "最小二乗とした)、「記録から読んだモータが止まる電圧」は走っていたモータの位置の記録"
        "が前後 20 ms 変わらなくなった (止まった) ときの |u| (仮定)。",
        "Drive ẏ = k u (4.1) under u = 0.4 sin 0.3t (4.5): compare ẏ from the difference "
        "(4.6) with k u to identify k = 0.083 m/s/V (4.7). The 'apparatus' preset is ch. 5's "
        f"apparatus: Stribeck friction of the drive, the breakaway d ≈ {_FIT['dead_zone_V']:.3f} V "
        "falling to 0 "
        "once the cart moves (the open-loop motor stops near 0.1 V, fig. 4.7); the running "
        "gain k_true for which least squares on its record gives the lecture's 0.083 (about "
        f"{_FIT['k_true_m_per_s_V']:.4f}); the encoder resolution. "
        "They are fitted once by a script in the repo, "
        "output committed (fig. 5.3's 1.3 mm offset holds with them too). The motor's inertia "
        "is a 5 ms lag (assumed), which gives the drive its stick/run history. The design "
        "table's 'k fitted by least squares' is the least-squares k of k u against the "
        "recorded u and difference ẏ (assumed: the text's 'match the graphs' read as least "
        "squares); its 'voltage at which the motor stops, read off the record' is |u| when "
        "the running motor's recorded position stops changing for 20 ms on either side "
        "(assumed)."),
    params=(
        float_param("a0", 0.4, 0.01, 3.3, "V", "入力の振幅", "input amplitude", "(4.5)"),
        float_param("omega", 0.3, 0.01, 10.0, "rad/s", "入力の角周波数 ω", "input frequency ω",
                    "(4.5)", log=True),
        float_param("k", 0.083, 0.001, 1.0, "m/(s·V)", "駆動系ゲイン k", "drive gain k", "(4.7)",
                    log=True),
    ),
    plant_params=cart.POSITIONING_REALISM,
    signals=(
        Signal("ydot", Text("ẏ (差分近似 (4.6))", "ẏ (difference (4.6))"), "m/s", "main"),
        Signal("ku", Text("k u(t)", "k u(t)"), "m/s", "main", "dashed"),
        Signal("u", Text("ドライバ電圧 u", "driver voltage u"), "V", "input"),
        Signal("y", Text("台車の変位 y (エンコーダ)", "cart position y (encoder)"), "m",
               "position"),
    ),
    dt=DT, duration=SINE_DURATION, build=_build_4_7,
    facts=(
        Fact("k", Text("k = 0.083 m/s/V (実機条件の記録から最小二乗で同定)",
                       "k = 0.083 m/s/V (least squares on the 'apparatus' record)"), "(4.7)",
             "design.k_identified@apparatus", "0.083", "m/(s·V)", truth="design.k_true"),
        Fact("dead_zone", Text("|u| < 0.1 V でモータが止まる (不感帯、実機条件の記録から)",
                               "the motor stops for |u| < 0.1 V (dead zone, read off the "
                               "'apparatus' record)"), "fig. 4.7",
             "design.dead_zone_identified@apparatus", "0.1", "V",
             truth="design.stop_voltage_true"),
    ),
    presets={"apparatus": positioning_fit.apparatus_preset},
    output_signal="ydot", reference_signal="ku", input_signal="u",
    design_keys=("k", "k_identified", "dead_zone_identified", "k_true", "stop_voltage_true",
                 *IDENTIFICATION_NOTE_KEYS),
    identifies=("k_identified", "dead_zone_identified"),
    design_labels={
        "k": relabel("k", "駆動系ゲイン k (4.7)", "drive gain k (4.7)"),
        "k_identified": relabel("k_identified", "記録から最小二乗で同定した k ((4.6), (4.7))",
                                "k fitted by least squares to the record ((4.6), (4.7))"),
        "dead_zone_identified": design(
            "記録から読んだモータが止まる電圧 (走っていた台車が止まったときの |u|)",
            "voltage at which the motor stops, read off the record (|u| when the running "
            "cart comes to rest)", "V", simulated=True),
        "k_true": design("シミュレーションの駆動系の真のゲイン (走っているとき)",
                         "true gain of the simulated drive (running)", "m/(s·V)", "k"),
        "stop_voltage_true": design(
            "シミュレーションの駆動系が止まる真の電圧 (静的な釣り合い)",
            "true voltage at which the simulated drive stops (static balance)", "V"),
    },
    panel_labels={"main": Text("速度 ẏ", "velocity ẏ"),
                  "input": Text("ドライバ電圧 u", "driver voltage u")},
)


# ------------------------------------------------------------ figs. 4.12–4.14


def _loop_model(values: dict[str, Any], plant: dict[str, Any]):
    return cart.velocity_loop(values["F_v"], values["k"], plant["k_true"] or None,
                              plant["dead_zone"], plant["running_friction"],
                              plant["stribeck_speed"])


def _build_4_12(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                ) -> Setup:
    model = _loop_model(values, plant)
    t = times(duration, dt)
    spec = ReferenceSpec("sine", values["a0"], values["omega"])
    v0 = spec.samples(t)  # (4.20)
    u_open = sine(t, 0.4, values["omega"])  # fig. 4.7's input, for fig. 4.13
    # fig. 4.13 compares with fig. 4.7's drive, uncompensated, on the same apparatus
    drive = cart.drive(_k_true(values, plant), plant["dead_zone"], plant["running_friction"],
                       plant["stribeck_speed"])
    open_run = simulate(drive, feedforward.controller(), u_open, dt, sensor=_sensor(plant, 1))
    design = cart_design.velocity_feedback(values["F_v"], values["k"])
    design.extra["stopped_fraction_open"] = cal.stopped_fraction(open_run.y_meas[:, 0],
                                                                 STOP_WINDOW)

    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        n = len(sim.t)
        # y and the signed u: what an apparatus run records (the encoder, the driver)
        return {"v0": sim.u_applied[:, 0],
                "ydot": _difference_velocity(sim.y_meas[:, 0], dt),
                "abs_u": np.abs(sim.y[:, 2]),
                "abs_u_open": np.abs(u_open[:n]),
                "y": sim.y_meas[:, 0], "u": sim.y[:, 2]}  # u = F_v (v_1 − ẏ) (4.9)

    def stops(sim: SimResult) -> dict[str, float]:
        # "モータが止まる時間が短くなっている" (fig. 4.13): the time the encoder stands still
        return {"stopped_fraction": cal.stopped_fraction(sim.y_meas[:, 0], STOP_WINDOW)}

    return Setup(model, feedforward.controller(), v0, design, signals, _sensor(plant, 3),
                 derived=stops, reference_spec=spec)


def _build_4_14(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                ) -> Setup:
    model = _loop_model(values, plant)
    t = times(duration, dt)
    spec = ReferenceSpec("constant", values["v0"])
    v0 = spec.samples(t)  # (4.21)

    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        return {"y": sim.y[:, 0], "y_int": sim.t * values["v0"], "v0": sim.u_applied[:, 0],
                "u": sim.y[:, 2]}

    return Setup(model, feedforward.controller(), v0,
                 cart_design.velocity_feedback(values["F_v"], values["k"]), signals,
                 _sensor(plant, 3), reference_spec=spec)


_LOOP_PARAMS = (
    float_param("F_v", 35.0, 0.1, 200.0, "", "速度フィードバックゲイン F_v",
                "velocity feedback gain F_v", "(4.14)", log=True),
    float_param("k", 0.083, 0.001, 1.0, "m/(s·V)", "駆動系ゲイン k", "drive gain k", "(4.7)",
                log=True),
)

_LOOP_KEYS = ("K_a", "F_v", "k", "omega_b")
_LOOP_LABELS = {"k": relabel("k", "駆動系ゲイン k (4.7)", "drive gain k (4.7)"),
                "omega_b": relabel("omega_b", "バンド幅 ω_b = F_v k (4.23)",
                                   "bandwidth ω_b = F_v k (4.23)")}

_K_A_FACT = Fact("K_a", Text("K_a = F_v k/(1 + F_v k) = 0.744", "K_a = F_v k/(1 + F_v k) = 0.744"),
                 "(4.15)", "design.K_a", "0.744", "")

FIG_4_12 = Scenario(
    id="fig4.12", figures=("4.12", "4.13"), chapter=4, plant="cart_velocity_loop",
    method="velocity_feedback",
    title=Text("速度フィードバック補償: v_0 = 0.035 sin 0.3t に対する ẏ と |u|",
               "Velocity feedback: ẏ and |u| for v_0 = 0.035 sin 0.3t"),
    description=Text(
        "図 4.11 の速度フィードバック補償 (F_v = 35 (4.14)) とゲイン補償 1/K_a (4.16)。"
        "(4.13) は誤植で、(4.4) を (4.11) に代入すると F_v k/((1 + F_v k) s) となり (4.15) に"
        "一致する。図 4.13 は補償あり/なし (図 4.7) の |u|。「実機条件」は図 4.7 と同じ装置 "
        "(静止摩擦、動き出すと下がる摩擦、エンコーダ。一度だけ合わせた値): 設計値の表に、"
        "エンコーダの記録が前後 20 ms 変わらない (止まっている) 時間の割合を補償あり/なし"
        "で示す (補償なしは同じ装置に図 4.7 の入力を与えた記録)。",
        "Velocity feedback of fig. 4.11 (F_v = 35 (4.14)) with gain compensation 1/K_a "
        "(4.16). (4.13) as printed is a typo: substituting (4.4) into (4.11) gives "
        "F_v k/((1 + F_v k) s), which (4.15) uses. Fig. 4.13 compares |u| with and without "
        "(fig. 4.7) compensation. The 'apparatus' preset is fig. 4.7's apparatus (static "
        "friction, friction falling once moving, the encoder; fitted once): the design table "
        "gives the fraction of time the encoder stands still for 20 ms on either side, with "
        "and without compensation (without: the same apparatus under fig. 4.7's input)."),
    params=(
        float_param("a0", 0.035, 0.001, 0.3, "m/s", "v_0 の振幅", "v_0 amplitude", "(4.20)"),
        float_param("omega", 0.3, 0.01, 10.0, "rad/s", "v_0 の角周波数 ω", "v_0 frequency ω",
                    "(4.20)", log=True),
        *_LOOP_PARAMS,
    ),
    plant_params=cart.POSITIONING_REALISM,
    signals=(
        Signal("ydot", Text("ẏ (差分近似 (4.6))", "ẏ (difference (4.6))"), "m/s", "main"),
        Signal("v0", Text("v_0(t)", "v_0(t)"), "m/s", "main", "dashed"),
        Signal("abs_u", Text("|u| 補償あり", "|u| with compensation"), "V", "voltage"),
        Signal("abs_u_open", Text("|u| 補償なし (図 4.7)", "|u| without (fig. 4.7)"), "V",
               "voltage", "dashed"),
        Signal("y", Text("台車の変位 y (エンコーダ)", "cart position y (encoder)"), "m",
               "position"),
        Signal("u", Text("ドライバ電圧 u", "driver voltage u"), "V", "drive"),
    ),
    dt=DT, duration=SINE_DURATION, build=_build_4_12, facts=(
        _K_A_FACT,
        Fact("shorter_stops", Text(
            "速度フィードバック補償によりモータが止まる時間が短くなる (実機条件の記録から)",
            "with velocity feedback the motor stands still for a shorter time (read off the "
            "'apparatus' records)"), "fig. 4.13",
            "design.stopped_fraction/design.stopped_fraction_open@apparatus",
            criterion=Criterion("<", 1.0, Text(
                "基準: 補償ありで止まっている時間の割合が補償なし (図 4.7) より小さい (比 < 1)",
                "criterion: the fraction of time stood still is smaller than the "
                "uncompensated drive's (fig. 4.7) (ratio < 1)")))),
    design_keys=(*_LOOP_KEYS, "stopped_fraction", "stopped_fraction_open"),
    design_labels={**_LOOP_LABELS, "stopped_fraction": design(
        "補償ありでモータが止まっている時間の割合 (エンコーダの記録)",
        "fraction of the time the motor stands still with compensation (encoder record)", "",
        simulated=True), "stopped_fraction_open": design(
        "補償なし (図 4.7 の入力) でモータが止まっている時間の割合",
        "fraction of the time the motor stands still without compensation (fig. 4.7's "
        "input)", "", simulated=True)},
    panel_labels={"main": Text("速度 ẏ と速度指令 v_0", "velocity ẏ and command v_0"),
                  "voltage": Text("ドライバ電圧の大きさ |u|", "driver voltage magnitude |u|"),
                  "drive": Text("ドライバ電圧 u", "driver voltage u")},
    presets={"apparatus": positioning_fit.apparatus_preset},
    output_signal="ydot", reference_signal="v0", input_signal="abs_u",
)

FIG_4_14 = Scenario(
    id="fig4.14", figures=("4.14",), chapter=4, plant="cart_velocity_loop",
    method="velocity_feedback",
    title=Text("v_0 = 0.03 m/s に対する y(t)", "y(t) for v_0 = 0.03 m/s"),
    description=Text(
        "補償後の台車 y/v_0 = 1/s (4.17) に一定の v_0 = 0.03 m/s (4.21) を与えると "
        "y(t) ≈ 0.03t。",
        "The compensated cart y/v_0 = 1/s (4.17) under constant v_0 = 0.03 m/s (4.21) "
        "gives y(t) ≈ 0.03t."),
    params=(
        float_param("v0", 0.03, -0.2, 0.2, "m/s", "一定の速度指令 v_0", "constant command v_0",
                    "(4.21)"),
        *_LOOP_PARAMS,
    ),
    plant_params=cart.POSITIONING_REALISM,
    signals=(
        Signal("y", Text("台車の変位 y", "cart position y"), "m", "main"),
        Signal("y_int", Text("∫v_0 dτ = 0.03t", "∫v_0 dτ = 0.03t"), "m", "main", "dashed"),
        Signal("v0", Text("v_0", "v_0"), "m/s", "input"),
        Signal("u", Text("ドライバ電圧 u", "driver voltage u"), "V", "voltage"),
    ),
    dt=DT, duration=10.0, build=_build_4_14, facts=(_K_A_FACT,),
    design_keys=_LOOP_KEYS, design_labels=_LOOP_LABELS,
    panel_labels={"main": Text("台車の変位 y", "cart position y"),
                  "input": Text("速度指令 v_0", "velocity command v_0"),
                  "voltage": Text("ドライバ電圧 u", "driver voltage u")},
    presets={"apparatus": positioning_fit.apparatus_preset},
    output_signal="y", reference_signal="y_int", input_signal="u",
)


# ------------------------------------------------------------------ fig. 4.16


def _build_4_16(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float):

    k = values["k"]
    design = cart_design.pi_lpf_compensator(values["omega_b"], values["T_1"], values["T_2"], k)
    g = design.gains
    omega = np.logspace(-2, 3, 400)
    pi_lpf = cart_design.pi_lpf_open_loop_gain(omega, g["K_p"], g["T_1"], g["T_2"], k)
    constant_gain = values["F_v"] * k / omega  # |F_v k/(jω)| with constant F_v (4.14)
    crossing = np.flatnonzero(np.diff(np.sign(pi_lpf - 1.0)))
    w_c = float(omega[crossing[0]]) if len(crossing) else math.nan
    return FrequencyData(
        omega=omega, magnitude={"F_v(s)k/s": pi_lpf, "F_v k/s (F_v const)": constant_gain},
        design=design,
        metrics={"w_gain_crossover": w_c,
                 "condition_4_23": bool(1 / g["T_1"] <= g["omega_b"] <= 1 / g["T_2"])},
    )


def _build_4_16_sweep(values: dict[str, Any], plant: dict[str, Any], dt: float,
                      duration: float) -> Setup:
    """The sweep experiment: v_0 = a_0 sin((ω_s/d)(e^{dt} − 1)) into fig. 4.11's
    compensated cart (the loop the firmware runs: constant F_v, 1/K_a (4.16))."""
    w_s, w_e = values["omega_start"], values["omega_end"]
    if not w_e > w_s:
        raise ParamError([{
            "loc": ["params", "omega_end"], "field": "omega_end", "value": w_e,
            "msg": f"params.omega_end: {w_e!r} rad/s must be above omega_start ({w_s!r} "
                   "rad/s): the sweep rises",
            "allowed": {"min": w_s, "max": 300.0, "unit": "rad/s", "exclusive_min": True}}])
    model = _loop_model(values, plant)
    rate = sweep_rate(w_s, w_e, duration)
    spec = ReferenceSpec("sweep", values["a0"], values["omega_start"], rate)
    v0 = spec.samples(times(duration, dt))

    def signals(sim: SimResult) -> dict[str, np.ndarray]:
        return {"y": sim.y_meas[:, 0], "v0": sim.u_applied[:, 0], "u": sim.y[:, 2]}

    return Setup(model, feedforward.controller(), v0,
                 cart_design.velocity_feedback(values["F_v"], values["k"]), signals,
                 _sensor(plant, 3), reference_spec=spec)


def _sweep_gain(spec: ReferenceSpec, t: np.ndarray, v0: np.ndarray, y: np.ndarray
                ) -> dict[str, Any]:
    """|y/v_0| and ∠(y/v_0) read off a sweep record, beside the 1/s that (4.17) promises."""
    h = sine_sweep.sweep_response(t, v0, y, spec.b, spec.d)
    with np.errstate(divide="ignore"):
        ideal = -20.0 * np.log10(h.omega)  # |1/(jω)| (4.17)
    return {"omega": h.omega.tolist(),
            "magnitude_db": {"y_v0": h.magnitude_db.tolist(), "ideal": ideal.tolist()},
            "phase_deg": {"y_v0": h.phase_deg.tolist(),
                          "ideal": np.full(len(h.omega), -90.0).tolist()}}


SWEEP_DURATION = 100.0  # s: ≥ 2 cycles an octave from 0.75 rad/s at 0.5 → 30 rad/s

FIG_4_16_SWEEP = Experiment(
    build=_build_4_16_sweep,
    description=Text(
        "図 4.11 の補償 (定数 F_v、1/K_a (4.16)) をした台車に正弦掃引 "
        "v_0 = a_0 sin((ω_s/d)(e^{dt} − 1)) (角周波数 ω_s e^{dt} が ω_s から ω_e まで上がる) "
        "を与え、記録した y と v_0 から |y/v_0| を推定して (4.17) の 1/s と比べる。"
        "講義は 0 ≤ ω < ω_b で y/v_0 ≈ 1/s とする (4.23 の下)。講義にこの実験はなく、"
        "装置が実行できるのはファームウェアの定数 F_v のループである。掃引が速いほど推定は"
        "ずれる (1/s では位相が約 d/ω rad 遅れて見える。既定の最低周波数で約 3°) が、"
        "シミュレーションも同じ方法で推定するので両者は比べられる。",
        "A sine sweep v_0 = a_0 sin((ω_s/d)(e^{dt} − 1)) (its angular frequency ω_s e^{dt} "
        "rises from ω_s to ω_e) into the cart compensated as in fig. 4.11 (constant F_v, "
        "1/K_a (4.16)); |y/v_0| estimated from the recorded y and v_0 is compared with the "
        "1/s of (4.17), which the lecture says holds for 0 ≤ ω < ω_b (below (4.23)). The "
        "lecture has no such experiment; the apparatus runs the firmware's constant-F_v "
        "loop. A faster sweep biases the estimate (for 1/s the phase appears about d/ω rad "
        "late, some 3° at the default's lowest frequency); the simulation is read the same "
        "way, so the two compare."),
    params=(
        *_LOOP_PARAMS,
        # (4.20)'s amplitude: 0.035 m/s, chosen there to match fig. 4.7's ẏ
        float_param("a0", 0.035, 0.001, 0.2, "m/s", "掃引の振幅 a_0", "sweep amplitude a_0",
                    "(4.20)"),
        float_param("omega_start", 0.5, 0.05, 10.0, "rad/s", "掃引の開始角周波数 ω_s",
                    "sweep start frequency ω_s", "", log=True),
        float_param("omega_end", 30.0, 0.5, 300.0, "rad/s", "掃引の終了角周波数 ω_e",
                    "sweep end frequency ω_e", "", log=True),
    ),
    plant_params=cart.POSITIONING_REALISM,
    presets={"apparatus": positioning_fit.apparatus_preset},
    signals=(
        Signal("y", Text("台車の変位 y", "cart position y"), "m", "main"),
        Signal("v0", Text("速度指令 v_0 (正弦掃引)", "velocity command v_0 (sine sweep)"),
               "m/s", "input"),
        Signal("u", Text("ドライバ電圧 u", "driver voltage u"), "V", "drive"),
    ),
    duration=SWEEP_DURATION, max_duration=600.0,
    analyse=_sweep_gain,
    curves={"y_v0": Text("|y/v_0| (正弦掃引から推定)", "|y/v_0| (estimated from the sweep)"),
            "ideal": Text("1/s (4.17)", "1/s (4.17)")},
    model_curves=("ideal",),
    output_signal="y", reference_signal="v0", input_signal="u",
    panel_labels={"main": Text("台車の変位 y", "cart position y"),
                  "input": Text("速度指令 v_0", "velocity command v_0"),
                  "drive": Text("ドライバ電圧 u", "driver voltage u")},
    design_keys=_LOOP_KEYS, design_labels=_LOOP_LABELS,
)

FIG_4_16 = Scenario(
    id="fig4.16", figures=("4.16",), chapter=4, plant="cart_velocity_loop",
    method="pi_lpf_compensator",
    title=Text("F_v(s) k/s のボード線図 (ゲイン特性)", "Bode gain of F_v(s) k/s"),
    description=Text(
        "ローパスフィルタ付き PI 補償器 (4.22)、K_p k = ω_b、1/T_1 ≤ ω_b ≤ 1/T_2 (4.23)。"
        "講義は数値を与えないので、既定値は ω_b = F_v k (定数 F_v = 35 と同じバンド幅)、"
        "T_1 = 10/ω_b、T_2 = 1/(10 ω_b) とした。",
        "PI compensator with low-pass filter (4.22), K_p k = ω_b, 1/T_1 ≤ ω_b ≤ 1/T_2 (4.23). "
        "The lecture gives no numbers; the defaults take ω_b = F_v k (the bandwidth of the "
        "constant F_v = 35), T_1 = 10/ω_b and T_2 = 1/(10 ω_b)."),
    params=(
        float_param("omega_b", OMEGA_B, 0.01, 100.0, "rad/s", "バンド幅 ω_b",
                    "bandwidth ω_b", "(4.23)", log=True),
        float_param("T_1", 10.0 / OMEGA_B, 0.001, 100.0, "s", "PI の時定数 T_1",
                    "PI time constant T_1", "(4.22)", log=True),
        float_param("T_2", 1.0 / (10.0 * OMEGA_B), 0.0001, 10.0, "s",
                    "ローパスフィルタ時定数 T_2", "low-pass time constant T_2", "(4.22)",
                    log=True),
        *_LOOP_PARAMS,
    ),
    plant_params=(),
    signals=(), dt=DT, duration=0.0, build=_build_4_16,
    facts=(
        Fact("bandwidth", Text("0 ≤ ω < ω_b で y/v_0 ≈ 1/s", "y/v_0 ≈ 1/s for 0 ≤ ω < ω_b"),
             "(4.23)", "metrics.w_gain_crossover"),
    ),
    kind="frequency",
    metric_keys=("w_gain_crossover", "condition_4_23", "stable"),
    frequency_labels={
        "F_v(s)k/s": Text("ローパスフィルタ付き PI 補償 F_v(s) k/s (4.22)",
                          "PI with low-pass filter F_v(s) k/s (4.22)"),
        "F_v k/s (F_v const)": Text("定数 F_v = 35 の F_v k/s (4.14)",
                                    "constant F_v = 35: F_v k/s (4.14)"),
    },
    design_keys=("K_p", "T_1", "T_2", "omega_b", "k"),
    design_labels={
        "K_p": design("PI 補償器のゲイン K_p (K_p k = ω_b) (4.22)",
                      "PI compensator gain K_p (K_p k = ω_b) (4.22)", "", "K_p"),
        "T_1": design("PI 補償器の時定数 T_1 (4.22)", "PI time constant T_1 (4.22)", "s",
                      "T_1"),
        "T_2": design("ローパスフィルタの時定数 T_2 (4.22)", "low-pass time constant T_2 (4.22)",
                      "s", "T_2"),
        "omega_b": relabel("omega_b", "バンド幅 ω_b (4.23)", "bandwidth ω_b (4.23)"),
        "k": relabel("k", "駆動系ゲイン k (4.7)", "drive gain k (4.7)"),
    },
    experiment=FIG_4_16_SWEEP,
)

SCENARIOS = (FIG_4_7, FIG_4_12, FIG_4_14, FIG_4_16)
