"""Lecture ch. 5: positioning the compensated cart with P, PI, IP and IMC.

Plant: the cart inside the velocity loop of fig. 4.11, which is ``y/v_0 = 1/s`` (5.1)
when the drive is ideal. Reference: ``r_f = a_0 sgn(sin ωt)`` (5.6)/(5.19).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import imc as imc_ctrl
from ..controllers import pid
from ..design import cart as cart_design
from ..engine import SimResult
from ..labels import DesignLabel, design, relabel
from ..params import Param, Text
from ..plants import cart, positioning_fit
from ..plants.base import Sensor
from ..references import ReferenceSpec
from .base import (
    Fact,
    PresetNote,
    Scenario,
    Setup,
    Signal,
    converges,
    does_not_converge,
    float_param,
    no_overshoot,
    visible_overshoot,
)

DT = cart.CartParams.dt  # 1 ms, (4.6)
DURATION = 50.3  # s: four periods at ω = 0.5 (fig. 5.3), two at ω = 0.25 (fig. 5.10)


def _params(omega: float, saturate: bool, with_T_f: bool = False) -> tuple[Param, ...]:
    ps = [
        float_param("T", 0.5, 1e-4, 10.0, "s", "閉ループ時定数 T (F_1 = 1/T)",
                    "closed-loop time constant T (F_1 = 1/T)", "(5.4), (5.11), (5.15)",
                    log=True),
        float_param("a0", 0.02, 0.001, 0.3, "m", "目標値の振幅 a_0", "reference amplitude a_0",
                    "(5.6)"),
        float_param("omega", omega, 0.01, 10.0, "rad/s", "矩形波目標値の角周波数 ω",
                    "square-wave reference frequency ω", "(5.6), (5.19)", log=True),
        Param("saturate", saturate, kind="bool",
              label=Text("v_0 の飽和 (5.17) を入れる", "saturate v_0 (5.17)"), source="(5.17)"),
        float_param("v_max", 0.015, 1e-4, 1.0, "m/s", "最大速度 v_max", "maximum speed v_max",
                    "(5.17), fig. 5.10", log=True),
    ]
    if with_T_f:
        ps.append(float_param("T_f", 0.5, 0.01, 10.0, "s", "IMC フィルタ時定数 T_f",
                              "IMC filter time constant T_f", "(5.24)", log=True))
    ps += [
        float_param("F_v", 35.0, 0.1, 200.0, "", "速度フィードバックゲイン F_v",
                    "velocity feedback gain F_v", "(4.14)", log=True),
        float_param("k", 0.083, 0.001, 1.0, "m/(s·V)", "駆動系ゲイン k (設計モデル)",
                    "drive gain k (design model)", "(4.7)", log=True),
    ]
    return tuple(ps)


SIGNALS = (
    Signal("r", Text("目標値 r_f", "reference r_f"), "m", "main", "dotted"),
    Signal("y", Text("台車の変位 y", "cart position y"), "m", "main"),
    Signal("v", Text("速度指令 v_0", "velocity command v_0"), "m/s", "input"),
    Signal("u", Text("ドライバ電圧 u", "driver voltage u"), "V", "voltage"),
)
IMC_SIGNALS = SIGNALS + (
    Signal("x_f", Text("IMC 出力 x_f", "IMC output x_f"), "m", "main", "dashed"),
    Signal("y_m", Text("モデル出力 y_M", "model output y_M"), "m", "main", "dashed"),
)


def _plant(values: dict[str, Any], plant: dict[str, Any]):
    k_true = plant.get("k_true") or None
    model = cart.velocity_loop(values["F_v"], values["k"], k_true, plant["dead_zone"],
                               plant["running_friction"], plant["stribeck_speed"])
    ideal = cart.velocity_loop(values["F_v"], values["k"])
    sensor = Sensor(
        offset=np.array([plant["sensor_offset"], 0.0, 0.0]),
        quantization=np.array([plant["quantization"], 0.0, 0.0]),
        noise_std=np.array([plant["noise_std"], 0.0, 0.0]),
        noise_seed=int(plant["noise_seed"]),
    )
    return model, ideal, sensor


def _v_max(values: dict[str, Any]) -> float | None:
    return values["v_max"] if values["saturate"] else None


def _named(sim: SimResult) -> dict[str, np.ndarray]:
    out = {"r": sim.ref[:, 0], "y": sim.y[:, 0], "v": sim.u_applied[:, 0], "u": sim.y[:, 2]}
    for name in ("x_f", "y_m"):
        if name in sim.log_names:
            out[name] = sim.log[:, sim.log_names.index(name)]
    return out


def _design_with_loop(design, values: dict[str, Any]):
    vf = cart_design.velocity_feedback(values["F_v"], values["k"])
    return type(design)(gains={**design.gains, "K_a": vf.gains["K_a"]},
                        closed_loop_poles=design.closed_loop_poles, extra=design.extra)


def _build_pid(kind: str):
    def build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
              ) -> Setup:
        design = {"p": cart_design.p_control, "pi": cart_design.pi_control,
                  "ip": cart_design.ip_control}[kind](values["T"])
        g = design.gains
        ctrl = pid.controller(kind, g["F_1"], g.get("F_0", 0.0), _v_max(values), dt)
        model, ideal, sensor = _plant(values, plant)
        spec = ReferenceSpec("square", values["a0"], values["omega"])  # (5.6)
        return Setup(model, ctrl, spec.sampled(duration, dt), _design_with_loop(design, values),
                     _named,
                     sensor, saturation_limit=_v_max(values), stability_pair=(ideal, ctrl),
                     reference_spec=spec)

    return build


def _build_imc(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
               ) -> Setup:
    design = cart_design.imc_p_loop(values["T"], values["T_f"])
    ctrl = imc_ctrl.controller(design.gains["F_1"], values["T_f"], _v_max(values), dt)
    model, ideal, sensor = _plant(values, plant)
    spec = ReferenceSpec("square", values["a0"], values["omega"])  # (5.19)
    return Setup(model, ctrl, spec.sampled(duration, dt), _design_with_loop(design, values),
                 _named,
                 sensor, saturation_limit=_v_max(values), stability_pair=(ideal, ctrl),
                 reference_spec=spec)


def _preset() -> dict[str, float]:
    return positioning_fit.apparatus_preset()  # fitted: sims/plants/positioning_fit.py


_COMMON_KEYS = ("F_1", "T", "K_a", "closed_loop_poles", "transfer_function",
                "sampled_closed_loop_poles")
#: the design keys of each controller, in the order of the table
_DESIGN_KEYS = {"p": _COMMON_KEYS, "pi": ("F_0", "zeros", *_COMMON_KEYS),
                "ip": ("F_0", *_COMMON_KEYS), "imc": ("T_f", *_COMMON_KEYS)}
_T = relabel("T", "閉ループ時定数 T", "closed-loop time constant T")


def _pid_labels(eq: str, f1: str, poles_ja: str, poles_en: str, tf: str
                ) -> dict[str, DesignLabel]:
    return {
        "F_1": design(f"比例ゲイン F_1 = {f1} {eq}", f"proportional gain F_1 = {f1} {eq}",
                      "1/s", "F_1"),
        "F_0": design(f"積分ゲイン F_0 = 1/T² {eq}", f"integral gain F_0 = 1/T² {eq}",
                      "1/s²", "F_0"),
        "T": _T,
        "closed_loop_poles": relabel("closed_loop_poles", f"閉ループ極 {poles_ja}",
                                     f"closed-loop poles {poles_en}"),
        "transfer_function": relabel("transfer_function", f"閉ループ伝達関数 y/r_f {tf}",
                                     f"closed-loop transfer function y/r_f {tf}"),
    }


_DESIGN_LABELS = {
    "p": _pid_labels("(5.4)", "1/T", "−1/T ((5.3)–(5.5))", "−1/T ((5.3)–(5.5))", "(5.3)"),
    "pi": {**_pid_labels("(5.11)", "2/T", "{−1/T, −1/T} (5.10)", "{−1/T, −1/T} (5.10)",
                         "(5.12)"),
           "zeros": design("閉ループ零点 −1/(2T) (5.12)", "closed-loop zero −1/(2T) (5.12)",
                           "1/s", "", "complex_list")},
    "ip": _pid_labels("(5.15)", "2/T", "{−1/T, −1/T}", "{−1/T, −1/T}", "(5.16)"),
    "imc": {"F_1": design("P 制御系 P の比例ゲイン F_1 = 1/T (5.4)",
                          "proportional gain of the P loop P, F_1 = 1/T (5.4)", "1/s", "F_1"),
            "T": _T,
            "T_f": relabel("T_f", "IMC フィルタの時定数 T_f (5.24)",
                           "IMC filter time constant T_f (5.24)"),
            "closed_loop_poles": relabel(
                "closed_loop_poles", "平衡点近くの閉ループ極 {−1/T_f, −1/T}",
                "closed-loop poles near equilibrium {−1/T_f, −1/T}"),
            "transfer_function": relabel(
                "transfer_function", "平衡点近くの閉ループ伝達関数 C_0(s) P̄(s)",
                "closed-loop transfer function near equilibrium C_0(s) P̄(s)")},
}
_PANELS = {"main": Text("台車の変位 y", "cart position y"),
           "input": Text("速度指令 v_0", "velocity command v_0"),
           "voltage": Text("ドライバ電圧 u", "driver voltage u")}


def _scenario(fid: str, method: str, title: Text, description: Text, omega: float,
              saturate: bool, build, facts: tuple[Fact, ...], imc: bool = False,
              preset_notes: dict[str, PresetNote] | None = None) -> Scenario:
    return Scenario(
        id=f"fig{fid}", figures=(fid,), chapter=5, plant="cart", method=method,
        title=title, description=description,
        params=_params(omega, saturate, with_T_f=imc),
        plant_params=cart.POSITIONING_REALISM,
        signals=IMC_SIGNALS if imc else SIGNALS, dt=DT, duration=DURATION, build=build,
        facts=facts, presets={"apparatus": _preset}, input_signal="v",
        design_keys=_DESIGN_KEYS[method], design_labels=_DESIGN_LABELS[method],
        panel_labels=_PANELS, preset_notes=preset_notes or {},
    )


def _fit() -> dict[str, float]:
    """The fitted friction of the 'apparatus' preset, in the units the texts print."""
    f = positioning_fit.fitted()
    return {"d": f["dead_zone_V"], "v_s": f["stribeck_speed_m_s"] * 1e3,
            "p": f["p_offset_mm"], "pi": f["pi_offset_mm"], "ip": f["ip_offset_mm"],
            "os": f["imc_overshoot_pct"], "k_true": f["k_true_m_per_s_V"]}


_F = _fit()
_PLANT_NOTE = Text(
    "制御対象は図 4.11 の速度フィードバック補償された台車 (y/v_0 = 1/s, (5.1))。"
    f"「実機条件」プリセットは駆動系にストライベック摩擦を入れる: 止まった台車は |u| が静止摩擦 "
    f"d = {_F['d']:.3f} V を超えるまで動かず、動き出すと摩擦は速さ v_s = {_F['v_s']:.2f} mm/s "
    "で 0 まで下がる (走行中の摩擦 0 は仮定: 第 4.1 節「回転摩擦が小さい」)。d は図 5.3 の"
    "定常偏差 1.3 mm に、v_s は図 4.7 の「|u| < 0.1 V でモータが止まる」(速度フィードバックの"
    "ない駆動系が止まる電圧) に合わせて一度だけ求めた値で、d は講義が不感帯を打ち消すために"
    "加える 0.12 V (第 6 章脚注) に近い。走っているときの駆動ゲインは、図 4.7 の記録に最小"
    f"二乗で合わせた k が講義の 0.083 になる値 {_F['k_true']:.4f} m/(s·V) (同じ装置)。"
    "これにエンコーダ"
    "分解能 0.00171 mm (演習 4.3) を加える。電圧だけで決まる不感帯では講義の数値がそろわない: "
    "0.1 V では P 制御の偏差は 1.06 mm、1.3 mm を与える 0.12 V では走行中の台車も遅れ、"
    "図 5.14 の IMC が目標値の反転ごとに 4〜6 % 行き過ぎる。",
    "Plant: the cart compensated by the velocity loop of fig. 4.11 (y/v_0 = 1/s, (5.1)). "
    "The 'apparatus' preset gives the drive Stribeck friction: a cart at rest does not move "
    f"until |u| exceeds the breakaway d = {_F['d']:.3f} V, and once moving the friction "
    f"falls to 0 over the speed v_s = {_F['v_s']:.2f} mm/s (no running friction is assumed: "
    "'small rotational friction', ch. 4.1). d is fitted once to fig. 5.3's 1.3 mm offset, "
    "v_s to fig. 4.7's 'the motor stops for |u| < 0.1 V' (where the drive without velocity "
    "feedback stops) (sims/plants/positioning_fit.py); d is close to the 0.12 V the lecture "
    "adds to cancel the dead zone (ch. 6, note 2). The running drive gain is the "
    f"k_true = {_F['k_true']:.4f} for which least squares on fig. 4.7's record reads the "
    "lecture's 0.083 (the same apparatus). The encoder resolution 0.00171 mm "
    "(exercise 4.3) comes on top. A dead zone of the voltage alone cannot give the "
    "lecture's numbers together: 0.1 V leaves a P offset of 1.06 mm, and the 0.12 V that "
    "leaves 1.3 mm also slows the running cart, so fig. 5.14's IMC overshoots by 4–6 % at "
    "every reversal.",
)


def _desc(ja: str, en: str) -> Text:
    return Text(ja + " " + _PLANT_NOTE.ja, en + " " + _PLANT_NOTE.en)


_OFFSET_GAP = Text(
    "「実機条件」: 講義の実験では積分動作があっても 0.1 mm 程度の偏差が残るが、双子の偏差は "
    f"{_F['pi']:.3f} mm (図 5.6)、{_F['ip']:.3f} mm (図 5.8) である。双子の台車は慣性を持たず、"
    "速度フィードバックが指令ごとにただ一つの速さを与える (付着と滑りの繰り返しがない) ので、"
    "積分器は静止摩擦を押し切った後、台車を目標値までじわじわ動かす。図 4.7 と図 5.3 の数値を"
    "保ったまま走行中の摩擦を 0〜0.09 V のどれにしても偏差は 0.03 mm 以下で、0.075 V 以上では"
    "ループに付着と滑りが起き、図 5.14 がオーバーシュートするようになる。実機で 0.1 mm を残す"
    "原因 (モータの慣性による付着と滑り、バックラッシなど) は双子にはまだない。",
    "The 'apparatus' preset: the lecture's experiment keeps about 0.1 mm of offset despite "
    f"the integral action; the twin leaves {_F['pi']:.3f} mm (fig. 5.6) and "
    f"{_F['ip']:.3f} mm (fig. 5.8). The twin's cart has no inertia and its velocity loop "
    "gives one speed per command (no stick-slip), so once the integrator has overcome the "
    "breakaway it creeps the cart onto the target. Keeping figs. 4.7 and 5.3's numbers, "
    "any running friction from 0 to 0.09 V leaves under 0.03 mm, and from 0.075 V the loop "
    "stick-slips and fig. 5.14 overshoots. Whatever leaves 0.1 mm on the real cart "
    "(stick-slip through the motor's inertia, backlash) is not in the twin yet.")


SCENARIOS = (
    _scenario(
        "5.3", "p",
        Text("P 制御系の応答", "P control response"),
        _desc("P 制御 v_0 = F_1(r_f − y) (5.2)、F_1 = 1/T (5.4)、T = 0.5 s、"
              "r_f = 0.02 sgn(sin 0.5t) (5.6)。",
              "P control v_0 = F_1(r_f − y) (5.2), F_1 = 1/T (5.4), T = 0.5 s, "
              "r_f = 0.02 sgn(sin 0.5t) (5.6)."),
        0.5, False, _build_pid("p"),
        (
            Fact("pole", Text("閉ループ極は −1/T", "closed-loop pole at −1/T"), "(5.3)–(5.5)",
                 "design.closed_loop_poles"),
            Fact("exp_offset", Text("実験では 1.3 mm 程度の定常偏差が残る (不感帯)",
                                    "the experiment keeps an offset of about 1.3 mm "
                                    "(dead zone)"),
                 "fig. 5.3", "abs(metrics.steady_state_error@apparatus)", "1.3", "m",
                 printed_unit="mm"),
        ),
    ),
    _scenario(
        "5.6", "pi",
        Text("PI 制御系の応答", "PI control response"),
        _desc("PI 制御 (5.8)、極 {−1/T, −1/T} で F_0 = 1/T², F_1 = 2/T (5.11)。"
              "零点 −1/(2T) (5.12) のためオーバーシュートする。",
              "PI control (5.8) with poles {−1/T, −1/T}: F_0 = 1/T², F_1 = 2/T (5.11). "
              "The zero −1/(2T) of (5.12) makes it overshoot."),
        0.5, False, _build_pid("pi"),
        (
            Fact("overshoot", Text("零点 −1/(2T) によりオーバーシュートが現れる",
                                   "the zero −1/(2T) causes overshoot"), "(5.12), fig. 5.6",
                 "metrics.overshoot_pct", unit="%", criterion=visible_overshoot()),
            Fact("exp_offset", Text("偏差は 0.1 mm 程度", "offset about 0.1 mm"), "fig. 5.6",
                 "abs(metrics.steady_state_error@apparatus)", "0.1", "m", printed_unit="mm",
                 known_gap=_OFFSET_GAP),
        ),
    ),
    _scenario(
        "5.8", "ip",
        Text("IP 制御系の応答", "IP control response"),
        _desc("IP 制御 (5.13)、F_0 = 1/T², F_1 = 2/T (5.15)、閉ループは 1/(Ts+1)² (5.16)。",
              "IP control (5.13), F_0 = 1/T², F_1 = 2/T (5.15); the closed loop is "
              "1/(Ts+1)² (5.16)."),
        0.5, False, _build_pid("ip"),
        (
            Fact("no_overshoot", Text("オーバーシュートは見られない", "no overshoot"),
                 "(5.16), fig. 5.8", "metrics.overshoot_pct", unit="%",
                 criterion=no_overshoot()),
            Fact("exp_offset", Text("定常偏差は 0.1 mm 程度", "offset about 0.1 mm"),
                 "fig. 5.8", "abs(metrics.steady_state_error@apparatus)", "0.1", "m",
                 printed_unit="mm", known_gap=_OFFSET_GAP),
        ),
    ),
    _scenario(
        "5.10", "ip",
        Text("v_0 が飽和する IP 制御系の応答 (リセットワインドアップ)",
             "IP control with saturated v_0 (reset windup)"),
        _desc("v_max = 0.015 m/s (5.17)、r_f = 0.02 sgn(sin 0.25t) (5.19)。積分器が飽和中に"
              "偏差を積み上げ、オーバーシュートする。",
              "v_max = 0.015 m/s (5.17), r_f = 0.02 sgn(sin 0.25t) (5.19). The integrator "
              "winds up while v_0 saturates and the response overshoots."),
        0.25, True, _build_pid("ip"),
        (
            Fact("windup", Text("リセットワインドアップでオーバーシュートが現れる",
                                "reset windup makes the response overshoot"), "fig. 5.10",
                 "metrics.overshoot_pct", unit="%", criterion=visible_overshoot()),
        ),
    ),
    _scenario(
        "5.12", "p",
        Text("v_0 が飽和する P 制御系の応答", "P control with saturated v_0"),
        _desc("飽和要素があっても P 制御系は安定でオーバーシュートしない。実験では積分特性が"
              "ないため偏差が残る。",
              "With the saturation the P loop stays stable and does not overshoot; without "
              "integral action the experiment keeps an offset."),
        0.25, True, _build_pid("p"),
        (
            Fact("no_overshoot", Text("オーバーシュートは現れない", "no overshoot"), "fig. 5.12",
                 "metrics.overshoot_pct", unit="%", criterion=no_overshoot()),
            Fact("exp_offset", Text("実験では目標値に収束しない", "the experiment does not reach "
                                    "the target"), "fig. 5.12",
                 "abs(metrics.steady_state_error/params.a0@apparatus)",
                 criterion=does_not_converge()),
        ),
    ),
    _scenario(
        "5.14", "imc",
        Text("v_0 が飽和する IMC 制御系の応答", "IMC with saturated v_0"),
        _desc("図 5.13 の IMC: 飽和付き P 制御系 P とそのモデル P_M、C_0 = 1/(T_f s + 1) (5.24)、"
              "T_f = 0.5 s。「実機条件」でも講義の実験と同じくオーバーシュートは抑えられる "
              f"(双子は {_F['os']:.1f} %)。電圧だけで決まる不感帯 0.12 V では、飽和中に台車が"
              "モデル P_M より遅れ、その差 y − y_M を C_0 が積み上げて x_f を目標値の先へずらす"
              "ので、台車は反転のたびに行き過ぎる。摩擦が走行中に下がる双子ではこの遅れがない。",
              "IMC of fig. 5.13: the saturated P loop P, its model P_M, "
              "C_0 = 1/(T_f s + 1) (5.24), T_f = 0.5 s. Under the 'apparatus' preset the "
              "overshoot is suppressed, as in the lecture's experiment (the twin: "
              f"{_F['os']:.1f} %). With a dead zone of the voltage alone (0.12 V) the "
              "saturated cart falls behind the model P_M, C_0 accumulates the difference "
              "y − y_M and moves x_f past the target, and the cart overshoots at every "
              "reversal; the twin's friction, falling once the cart moves, has no such lag."),
        0.25, True, _build_imc,
        (
            Fact("converges", Text("出力は目標値に収束する", "the output converges to the "
                                   "reference"), "fig. 5.14",
                 "abs(metrics.steady_state_error/params.a0)", criterion=converges("a_0")),
            Fact("no_overshoot", Text("オーバーシュートも抑えられている", "overshoot is "
                                      "suppressed"), "fig. 5.14", "metrics.overshoot_pct",
                 unit="%", criterion=no_overshoot()),
            Fact("integral", Text("C(s) (5.23) は 0 に極を持つ (C_0(0) = 1, (5.22))",
                                  "C(s) of (5.23) has a pole at 0 (C_0(0) = 1, (5.22))"),
                 "(5.22), (5.23)"),
        ),
        imc=True,
    ),
)


