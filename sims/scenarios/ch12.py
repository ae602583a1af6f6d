"""Lecture ch. 12: calibrating the level sensor and modelling the closed water tank.

Plant: the tank without outflow hole, ``y/u = k/s`` (12.3), ``k = 0.0012`` m/(V·s)
(12.4); the level sensor is the inverse of the calibration cubic (12.2).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import feedforward
from ..design import calibration as cal
from ..design.result import Design
from ..engine import SimResult, simulate
from ..params import Param, Text
from ..plants import tank
from ..plants.base import NOISE_SEED, Sensor, realism_param
from ..references import times
from .base import Fact, Scenario, Setup, Signal, float_param

DT = 0.1  # s; ch. 12 states no sample period: ASSUMED the 0.1 s of ch. 13
DURATION = cal.DRAIN_TIME  # 120 s, (12.1) and fig. 12.6

SENSOR_REALISM: tuple[Param, ...] = (
    realism_param("noise_std", "V", 0.05, "センサ電圧 x のノイズ標準偏差",
                  "sensor-voltage noise standard deviation", "ch. 12: max error ≈ 5 mm"),
    realism_param("quantization", "V", 0.01, "センサ電圧 x の量子化幅 (A_0/500 → 0.002)",
                  "sensor-voltage quantization (A_0/500 → 0.002)", "fig. 12.4"),
    NOISE_SEED, tank.LEVEL_LIMITS, tank.HEIGHT,
)
#: σ of the voltage x whose ±3σ band is about the 5 mm max error (|dg/dx| ≈ 0.3 m/V)
X_NOISE_STD = 0.005


def _apparatus_sensor() -> dict[str, float]:
    return {"noise_std": X_NOISE_STD, "quantization": tank.P.adc_step}


def _apparatus_pump() -> dict[str, float]:
    # the dead zone the text cancels by adding 0.1 V (ch. 12.1), plus the sensor realism
    return {**_apparatus_sensor(), "dead_zone": 0.1, "dz_compensation": 0.1}


def _sensor(plant: dict[str, Any]) -> Sensor:
    return Sensor(np.zeros(2), np.array([0.0, plant["quantization"]]),
                  np.array([0.0, plant["noise_std"]]), int(plant["noise_seed"]))


def _lecture_level(x: np.ndarray) -> np.ndarray:
    """Level from the sensor voltage through the lecture's cubic (12.2)."""
    return np.polyval(tank.calibration_poly(), x)


# ------------------------------------------------------------------ figs. 12.4, 12.5


def _build_12_5(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                ) -> Setup:
    h0, h1 = values["h0"], values["h1"]
    k = tank.P.k
    u_drain = (h1 - h0) / (cal.DRAIN_TIME * k)  # constant drain flow giving (12.1)
    model = tank.tank(tank.MODE_INTEGRATOR, k, x0=h0, height=plant["height"],
                      limits=plant["level_limits"], sensor_voltage_output=True)
    t = times(duration, dt)
    ref = np.column_stack([np.full(len(t), u_drain), np.zeros(len(t))])
    sensor = _sensor(plant)
    ctrl = feedforward.controller()
    sim = simulate(model, ctrl, ref, dt, sensor=sensor)
    n = int(values["n_samples"])
    ts = cal.sample_times(n, min(cal.DRAIN_TIME, float(sim.t[-1])))
    idx = np.clip(np.round(ts / dt).astype(int), 0, len(sim.t) - 1)
    xs = sim.y_meas[idx, 1]
    ys = cal.draining_level(ts, h0, h1)  # the level the text assigns to each sample (12.1)
    fit = cal.fit_cubic(xs, ys)
    c = fit.coefficients
    design = Design(
        gains={"c0": c[0], "c1": c[1], "c2": c[2], "c3": c[3]},
        extra={"calibration_coefficients": list(c), "max_fit_error": fit.max_error,
               "u_drain": u_drain,
               "samples": {"t": ts.tolist(), "x": xs.tolist(), "y": ys.tolist(),
                           "residual": fit.residuals.tolist()}},
    )

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        x_meas = s.y_meas[:, 1]
        return {"y": s.y[:, 0], "y_cal": fit(x_meas), "y_lecture": _lecture_level(x_meas),
                "x": x_meas, "u": s.u_applied[:, 0]}

    return Setup(model, ctrl, ref, design, signals, sensor)


FIG_12_5 = Scenario(
    id="fig12.5", figures=("12.4", "12.5"), chapter=12, plant="tank", method="calibration",
    title=Text("水位センサの較正: 排水実験と 3 次多項式近似",
               "Level-sensor calibration: draining experiment and cubic fit"),
    description=Text(
        "水槽から一定流量で 120 s 排水し、水位を h_0 = 0.169 m から h_1 = 0.048 m まで線形に"
        "内挿 (12.1) して、等間隔 41 点の (センサ電圧 x = A_0/500, 水位) から 3 次多項式 (12.2) "
        "を最小二乗近似する。静的な曲線だが、ここでは排水実験そのものを時間応答として示す: "
        "実線は近似曲線で較正したセンサの水位、破線は真の水位、下段はセンサ電圧 (図 12.4)。"
        "近似係数と残差は設計値の表 (calibration_coefficients, max_fit_error) に示す。"
        "仮定: 生のセンサ値は本文にないので、(12.2) の逆関数 (g が減少する枝) で真の水位から"
        "生成した (このため理想条件では (12.2) の係数がそのまま戻り、係数は検証する事実"
        "ではなく引用として示す)。「実機条件」で "
        "A_0/500 の量子化 0.002 と電圧ノイズ (σ = 0.005 V、最大誤差 ≈ 5 mm 相当) を加える。"
        "サンプル周期 0.1 s (仮定)、ポンプは角速度フィードバックで吐出量が電圧に比例。",
        "The tank is drained at constant flow for 120 s; the level is interpolated linearly "
        "from h_0 = 0.169 m to h_1 = 0.048 m (12.1) and a cubic (12.2) is fitted by least "
        "squares to 41 equally spaced (sensor voltage x = A_0/500, level) pairs. The curve "
        "is static; this scenario shows the draining experiment as a time response instead: "
        "solid, the level read through the fitted cubic; dashed, the true level; below, the "
        "sensor voltage (fig. 12.4). Coefficients and residuals are in design "
        "(calibration_coefficients, max_fit_error, samples). Assumptions: the raw sensor "
        "values are not printed, so they are generated from the true level by the inverse of "
        "(12.2) on its decreasing branch (ideally the fit therefore returns (12.2), so the "
        "coefficients are quoted, not verified facts); the "
        "'apparatus' preset adds the A_0/500 quantization 0.002 and voltage noise "
        "(σ = 0.005 V, about the 5 mm max error). Sample period 0.1 s (assumed); the pump "
        "flow is proportional to the voltage (angular-velocity feedback)."),
    params=(
        float_param("h0", 0.169, 0.05, 0.2, "m", "初期水位 h_0", "initial level h_0", "(12.1)"),
        float_param("h1", 0.048, 0.0, 0.15, "m", "最終水位 h_1", "final level h_1", "(12.1)"),
        Param("n_samples", 41, 5, 401, "", Text("サンプル数", "number of samples"), kind="int",
              source="(12.1)"),
    ),
    plant_params=SENSOR_REALISM,
    signals=(
        Signal("y_cal", Text("較正したセンサの水位", "level from the calibrated sensor"), "m",
               "main"),
        Signal("y", Text("真の水位 (12.1)", "true level (12.1)"), "m", "main", "dashed"),
        Signal("y_lecture", Text("(12.2) で換算した水位", "level through (12.2)"), "m", "main",
               "dotted"),
        Signal("x", Text("センサ電圧 x = A_0/500", "sensor voltage x = A_0/500"), "V",
               "sensor"),
        Signal("u", Text("排水の指令電圧 u", "drain command u"), "V", "input"),
    ),
    dt=DT, duration=DURATION, build=_build_12_5,
    facts=(
        # (12.2) is quoted, not verified: the lecture does not print its raw samples, and
        # the scenario's samples come from (12.2) itself, so a fit could only return it
        Fact("cubic", Text("41 組のデータの 3 次の最小二乗近似が "
                           "y = 0.160 + 0.369x − 0.664x² + 0.190x³ (12.2)",
                           "the least-squares cubic of the 41 samples is "
                           "y = 0.160 + 0.369x − 0.664x² + 0.190x³ (12.2)"), "(12.2)"),
        Fact("max_error", Text("センサの最大測定誤差は 5 mm 程度",
                               "the sensor's maximum error is about 5 mm"), "ch. 12",
             "metrics.max_abs_error@apparatus", "5", "m", printed_unit="mm",
             known_gap=Text(
                 "講義は実機のセンサの最大誤差を 5 mm 程度としている (測り方は書かれて"
                 "いない)。双子の「実機条件」のセンサはガウスノイズ (σ = 0.005 V、±3σ が"
                 "約 5 mm) と量子化で、120 s の記録全体の最大誤差はノイズの最大値で決まり "
                 "5 mm より大きくなる (最大値はサンプル数とともに増える)。",
                 "The lecture puts the real sensor's maximum error at about 5 mm (without "
                 "saying how it was measured). The twin's 'apparatus' sensor has Gaussian "
                 "noise (σ = 0.005 V, ±3σ about 5 mm) and quantization; the maximum error "
                 "over the whole 120 s record is set by the largest noise sample and comes "
                 "out above 5 mm (the maximum grows with the number of samples).")),
    ),
    presets={"apparatus": _apparatus_sensor},
    output_signal="y_cal", reference_signal="y", input_signal="u",
)


# ------------------------------------------------------------------ fig. 12.6


def _build_12_6(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                ) -> Setup:
    u0 = values["u0"]
    model = tank.tank(tank.MODE_INTEGRATOR, values["k"], x0=values["h_start"],
                      height=plant["height"], limits=plant["level_limits"],
                      dead_zone_V=plant["dead_zone"], compensation_V=plant["dz_compensation"],
                      sensor_voltage_output=True)
    t = times(duration, dt)
    ref = np.column_stack([np.full(len(t), u0), np.zeros(len(t))])
    sensor = _sensor(plant)
    ctrl = feedforward.controller()
    sim = simulate(model, ctrl, ref, dt, sensor=sensor)
    y_meas = _lecture_level(sim.y_meas[:, 1])  # the sensor read through (12.2)
    i1 = min(int(round(cal.DRAIN_TIME / dt)), len(sim.t) - 1)
    t1 = float(sim.t[i1])
    k_id = cal.integrator_gain(float(y_meas[0]), float(y_meas[i1]), t1, u0)  # (12.4)
    design = Design(gains={"k": k_id},
                    extra={"y_0": float(y_meas[0]), "y_120": float(y_meas[i1]), "t_1": t1})

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        return {"y": _lecture_level(s.y_meas[:, 1]), "y_true": s.y[:, 0],
                "y_model": float(y_meas[0]) + k_id * u0 * s.t, "u": s.u_applied[:, 0]}

    return Setup(model, ctrl, ref, design, signals, sensor)


FIG_12_6 = Scenario(
    id="fig12.6", figures=("12.6", "12.7"), chapter=12, plant="tank", method="identification",
    title=Text("水槽系のステップ応答 (u = 0.8 V) と積分器モデル",
               "Step response of the tank (u = 0.8 V) and the integrator model"),
    description=Text(
        "u(t) = 0.8 V を与えると水位はほぼ一定勾配で 0.045 m から 120 s 後に 0.160 m となる。"
        "水槽を積分器 k/s (12.3) とし、k = (y(120) − y(0))/(120 × 0.8) (12.4) をシミュレーション"
        "で測った水位 (センサ電圧を (12.2) で換算) から計算する (design.k)。破線はその k の"
        "積分器モデル。「実機条件」は不感帯 0.1 V を +0.1 V の補償で打ち消した状態"
        "(12 章) とセンサのノイズ・量子化。補償を外すと勾配が (0.8 − d)/0.8 倍になる。",
        "With u(t) = 0.8 V the level rises at an almost constant slope from 0.045 m to "
        "0.160 m in 120 s. The tank is modelled as the integrator k/s (12.3) and "
        "k = (y(120) − y(0))/(120 × 0.8) (12.4) is computed from the simulated level as the "
        "sensor reads it (voltage through (12.2)) (design.k); dashed: the integrator model "
        "with that k. The 'apparatus' preset has the 0.1 V dead zone cancelled by the +0.1 V "
        "compensation (ch. 12) and the sensor noise and quantization; without the "
        "compensation the slope shrinks by (0.8 − d)/0.8."),
    params=(
        float_param("u0", 0.8, 0.05, 3.0, "V", "入力電圧 u", "input voltage u", "fig. 12.6"),
        float_param("h_start", 0.045, 0.0, 0.15, "m", "初期水位 y(0)", "initial level y(0)",
                    "fig. 12.6"),
        float_param("k", 0.0012, 1e-4, 0.01, "m/(V·s)", "シミュレーションの水槽ゲイン k",
                    "tank gain k of the simulated tank", "(12.4)", log=True),
    ),
    plant_params=SENSOR_REALISM + (tank.DEAD_ZONE, tank.COMPENSATION),
    signals=(
        Signal("y", Text("水位 y (センサ)", "level y (sensor)"), "m", "main"),
        Signal("y_model", Text("積分器モデル k u t", "integrator model k u t"), "m", "main",
               "dashed"),
        Signal("y_true", Text("真の水位", "true level"), "m", "main", "dotted"),
        Signal("u", Text("入力電圧 u", "input voltage u"), "V", "input"),
    ),
    dt=DT, duration=DURATION, build=_build_12_6,
    facts=(
        Fact("k", Text("k = 0.0012 m/(V·s)", "k = 0.0012 m/(V·s)"), "(12.4)", "design.k",
             "0.0012", "m/(V·s)"),
        Fact("y120", Text("120 s 後の水位 0.160 m", "level after 120 s: 0.160 m"),
             "fig. 12.6", "design.y_120", "0.160", "m"),
        Fact("k_apparatus", Text("不感帯補償ありでも k ≈ 0.0012", "with the dead-zone "
                                 "compensation k ≈ 0.0012 still"), "(12.4)",
             "design.k@apparatus", "0.0012", "m/(V·s)"),
    ),
    presets={"apparatus": _apparatus_pump},
    output_signal="y", reference_signal="y_model", input_signal="u",
)

SCENARIOS = (FIG_12_5, FIG_12_6)
