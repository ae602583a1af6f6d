"""Lecture ch. 12: calibrating the level sensor and modelling the closed water tank.

Plant: the tank without outflow hole, ``y/u = k/s`` (12.3), ``k = 0.0012`` m/(V·s)
(12.4); the level sensor is the apparatus's resistive sensor
(:class:`sims.plants.tank.ResistiveLevelSensor`, fitted once in :mod:`sims.plants.tank_fit`),
which the lecture calibrates by the cubic (12.2): fig. 12.5 identifies that cubic from the
draining record, fig. 12.6 reads the level through the lecture's (12.2).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import feedforward
from ..design import calibration as cal
from ..design.result import Design
from ..engine import SimResult, simulate
from ..labels import design, hidden, relabel
from ..params import Param, ParamError, Text
from ..plants import tank, tank_fit
from ..plants.base import NOISE_SEED, Sensor, realism_param
from ..references import ReferenceSpec, times
from .base import Criterion, Fact, PresetNote, Scenario, Setup, Signal, float_param

DT = 0.1  # s; ch. 12 states no sample period: ASSUMED the 0.1 s of ch. 13
DURATION = cal.DRAIN_TIME  # 120 s, (12.1) and fig. 12.6

#: the apparatus's resistive level sensor (gradient 0: the sensor is the lecture's curve
#: (12.2) itself; supply or r0 0: the value fitted once, sims.plants.tank_fit); the
#: 'apparatus' preset sets all three to the fit
_FIT = tank_fit.apparatus_level_sensor()
_READ_MM = tank_fit.fitted()["level_sensor"]["max_reading_error_m"] * 1e3  # quoted
SENSOR_CONSTANTS: tuple[Param, ...] = (
    realism_param("sensor_supply", "V", 10.0,
                  "抵抗式水位センサの分圧回路の電源電圧 V_s (0 で合わせた値)",
                  "supply V_s of the resistive level sensor's divider (0 = the fitted)",
                  "ch. 12.1"),
    realism_param("sensor_r0", "", 10.0,
                  "水位 0 のセンサ抵抗と基準抵抗の比 R(0)/R_ref (0 で合わせた値)",
                  "sensor resistance at level 0 over the reference, R(0)/R_ref (0 = the "
                  "fitted)", "ch. 12.1"),
    # at most what the fitted r0 allows over the 0.2 m tank (R(h) > 0 up to the brim)
    realism_param("sensor_gradient", "1/m", float(np.floor(_FIT.r0 / tank.P.height * 10) / 10),
                  "センサ抵抗の水位に対する勾配 G/R_ref (0 で (12.2) そのものをセンサとする)",
                  "sensor resistance gradient G/R_ref (0: the sensor is (12.2) itself)",
                  "ch. 12.1"),
)
SENSOR_REALISM: tuple[Param, ...] = SENSOR_CONSTANTS + (
    realism_param("noise_std", "V", 0.05, "センサ電圧 x のノイズ標準偏差",
                  "sensor-voltage noise standard deviation", "ch. 12: max error ≈ 5 mm"),
    realism_param("quantization", "V", 0.01, "センサ電圧 x の量子化幅 (A_0/500 → 0.002)",
                  "sensor-voltage quantization (A_0/500 → 0.002)", "fig. 12.4"),
    NOISE_SEED, tank.LEVEL_LIMITS, tank.HEIGHT,
)
#: σ of the voltage x whose ±3σ band is about the 5 mm max error (|dg/dx| ≈ 0.3 m/V)
X_NOISE_STD = 0.005


def _apparatus_sensor() -> dict[str, float]:
    s = tank_fit.apparatus_level_sensor()  # the resistive sensor (12.2) calibrates best
    return {"noise_std": X_NOISE_STD, "quantization": tank.P.adc_step,
            "sensor_supply": s.supply, "sensor_r0": s.r0, "sensor_gradient": s.gradient}


def _apparatus_pump() -> dict[str, float]:
    # the dead zone the text cancels by adding 0.1 V (ch. 12.1), plus the sensor realism
    return {**_apparatus_sensor(), "dead_zone": 0.1, "dz_compensation": 0.1}


class _LectureCurve:
    """The ideal sensor: the lecture's calibration (12.2) itself (its inverse is the voltage)."""

    @staticmethod
    def level(x: np.ndarray) -> np.ndarray:
        return _lecture_level(x)


def _level_sensor(plant: dict[str, Any]) -> tank.ResistiveLevelSensor | None:
    """The apparatus's resistive sensor of the plant settings; None: the sensor is (12.2)
    itself (ParamError if the resistive sensor cannot read the tank's levels)."""
    if plant["sensor_gradient"] == 0.0:
        return None
    sensor = tank.ResistiveLevelSensor(plant["sensor_supply"] or _FIT.supply,
                                       plant["sensor_r0"] or _FIT.r0, plant["sensor_gradient"])
    why = sensor.check(plant["height"])
    if why is not None:
        raise ParamError([{
            "loc": ["plant", "sensor_r0"], "field": "sensor_r0", "value": plant["sensor_r0"],
            "msg": f"plant.sensor_r0, plant.sensor_gradient, plant.sensor_supply: {why}",
            "allowed": {"min": plant["sensor_gradient"] * plant["height"], "max": 10.0,
                        "unit": "", "when": "sensor_r0 > sensor_gradient × height and the "
                                            "empty reading ≤ 3.3 V"}}])
    return sensor


def _sensor(plant: dict[str, Any]) -> Sensor:
    return Sensor(np.zeros(2), np.array([0.0, plant["quantization"]]),
                  np.array([0.0, plant["noise_std"]]), int(plant["noise_seed"]))


def _lecture_level(x: np.ndarray) -> np.ndarray:
    """Level from the sensor voltage through the lecture's cubic (12.2)."""
    return np.polyval(tank.calibration_poly(), x)


# ------------------------------------------------------------------ figs. 12.4, 12.5

#: points of the fitted curve in ``design.calibration_curve``
CURVE_POINTS = 101


def _coefficient(i: int, unit: str) -> tuple[str, object]:
    power = {0: "定数項", 1: "x の係数", 2: "x² の係数", 3: "x³ の係数"}[i]
    power_en = {0: "constant term", 1: "coefficient of x", 2: "coefficient of x²",
                3: "coefficient of x³"}[i]
    return f"c{i}", design(f"近似した 3 次多項式の{power} ((12.2) の形)",
                           f"fitted cubic, {power_en} (the form of (12.2))", unit,
                           simulated=True)


_CURVE_FIELDS = {
    "x": design("サンプルのセンサ電圧 x", "sensor voltage x of the samples", "V"),
    "y": design("排水実験のサンプル (12.1)", "samples of the draining experiment (12.1)", "m"),
    "x_fit": design("近似曲線のセンサ電圧 x", "sensor voltage x of the fitted curve", "V"),
    "y_fit": design("3 次近似 (最小二乗)", "cubic fit (least squares)", "m"),
    "y_lecture": design("講義の近似曲線 (12.2)", "lecture's fitted curve (12.2)", "m"),
    "y_true": design("双子のセンサの真の特性", "true characteristic of the twin's sensor", "m"),
    "axis_x": design("センサ電圧 x", "sensor voltage x", "V"),
    "axis_y": design("水位 y", "level y", "m"),
}


def calibration_samples(t: np.ndarray, x: np.ndarray, values: dict[str, Any]
                        ) -> dict[str, np.ndarray]:
    """The draining experiment's samples (12.1): ``n_samples`` equally spaced instants of
    the record ``(t, x)`` over the 120 s (or the record, if shorter), each paired with the
    level interpolated between the measured ``h_0`` and ``h_1``."""
    ts = cal.sample_times(int(values["n_samples"]), min(cal.DRAIN_TIME, float(t[-1])))
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    idx = np.clip(np.round((ts - t[0]) / dt).astype(int), 0, len(t) - 1)
    return {"t": ts, "x": np.asarray(x, float)[idx],
            "y": cal.draining_level(ts, values["h0"], values["h1"])}


def _build_12_5(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                ) -> Setup:
    h0, h1 = values["h0"], values["h1"]
    k = tank.P.k
    u_drain = (h1 - h0) / (cal.DRAIN_TIME * k)  # constant drain flow giving (12.1)
    level_sensor = _level_sensor(plant)
    model = tank.tank(tank.MODE_INTEGRATOR, k, x0=h0, height=plant["height"],
                      limits=plant["level_limits"], sensor_voltage_output=True,
                      level_sensor=level_sensor)
    t = times(duration, dt)
    spec = ReferenceSpec("constant", u_drain)  # the pump drains at a constant rate; no q_d
    ref = np.column_stack([spec.samples(t), np.zeros(len(t))])
    sensor = _sensor(plant)
    ctrl = feedforward.controller()
    sim = simulate(model, ctrl, ref, dt, sensor=sensor)

    def calibrate(s: SimResult, twin: bool = True) -> dict[str, Any]:
        # the lecture's procedure on a record (simulated, or a device's): the sensor reading
        # at n equally spaced instants against the interpolated level (12.1), cubic LS (12.2)
        samples = calibration_samples(s.t, s.y_meas[:, 1], values)
        fit = cal.fit_cubic(samples["x"], samples["y"])
        c = fit.coefficients
        xs = samples["x"]
        # the figure the lecture draws: the samples (voltage, level) and the fitted cubic
        x_fit = np.linspace(float(np.min(xs)), float(np.max(xs)), CURVE_POINTS)
        y_fit, y_lecture = np.asarray(fit(x_fit)), _lecture_level(x_fit)
        curve = {"x": xs.tolist(), "y": samples["y"].tolist(), "x_fit": x_fit.tolist(),
                 "y_fit": y_fit.tolist(), "y_lecture": y_lecture.tolist()}
        out = {"c0": c[0], "c1": c[1], "c2": c[2], "c3": c[3],
               "calibration_coefficients": list(c), "max_fit_error": fit.max_error,
               "lecture_curve_deviation": float(np.max(np.abs(y_fit - y_lecture))),
               "samples": {"t": samples["t"].tolist(), "x": xs.tolist(),
                           "y": samples["y"].tolist(), "residual": fit.residuals.tolist()},
               "calibration_curve": curve}
        if twin:  # the simulated sensor's truth: not what a device's record can know
            y_true = (level_sensor or _LectureCurve).level(x_fit)
            curve["y_true"] = y_true.tolist()
            out["sensor_fit_error"] = float(np.max(np.abs(y_fit - y_true)))
        return out

    fitted = calibrate(sim)
    coefficients = np.asarray(fitted["calibration_coefficients"])[::-1]
    design = Design(gains={}, extra={"u_drain": u_drain})

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        x_meas = s.y_meas[:, 1]
        return {"y": s.y[:, 0], "y_cal": np.polyval(coefficients, x_meas),
                "y_lecture": _lecture_level(x_meas), "x": x_meas, "u": s.u_applied[:, 0]}

    return Setup(model, ctrl, ref, design, signals, sensor, sim=sim, reference_spec=spec,
                 derived=lambda s: fitted if s is sim else calibrate(s, twin=False))


FIG_12_5 = Scenario(
    id="fig12.5", figures=("12.4", "12.5"), chapter=12, plant="tank", method="calibration",
    title=Text("水位センサの較正: 排水実験と 3 次多項式近似",
               "Level-sensor calibration: draining experiment and cubic fit"),
    description=Text(
        "水槽から一定流量で 120 s 排水し、水位を h_0 = 0.169 m から h_1 = 0.048 m まで線形に"
        "内挿 (12.1) して、等間隔 41 点の (センサ電圧 x = A_0/500, 水位) から 3 次多項式 (12.2) "
        "を最小二乗近似する。静的な曲線だが、ここでは排水実験そのものを時間応答として示す: "
        "実線は近似曲線で較正したセンサの水位、破線は真の水位、下段はセンサ電圧 (図 12.4)。"
        "近似した係数と最大誤差は設計値の表に、サンプル点と近似曲線は較正曲線に示す。"
        "「理想」のセンサは講義の曲線 (12.2) そのもの (電圧は (12.2) の逆関数、g が減少する枝)"
        "で、近似は (12.2) を返すだけである。「実機条件」のセンサは講義のセンサと同じ抵抗式 "
        "(水位とともに抵抗が減るテープを分圧回路で読む。仮定: 抵抗は水位に比例して減り、"
        "分圧回路の定数は本文にない) で、その 3 つの定数は講義の (12.2) がこのセンサを真の"
        "水位に換算するように一度だけ合わせた (リポジトリのスクリプト、結果は保存: (12.2) の"
        f"読みの誤差は最大 {_READ_MM:.1f} mm)。これに "
        "A_0/500 の量子化 0.002 と電圧ノイズ (σ = 0.005 V、"
        "最大誤差 ≈ 5 mm 相当) を加える。係数はこのセンサの排水実験のデータから同定するので、"
        "センサの定数、ノイズのシード、h_0, h_1 を変えると変わる。0.66〜1.02 V の範囲の 3 次"
        "多項式の係数は条件が悪く、曲線がほぼ同じでも係数は大きく違いうる: 講義と比べるのは"
        "曲線 (較正曲線と (12.2) の差) である。"
        "サンプル周期 0.1 s (仮定)、ポンプは角速度フィードバックで吐出量が電圧に比例。",
        "The tank is drained at constant flow for 120 s; the level is interpolated linearly "
        "from h_0 = 0.169 m to h_1 = 0.048 m (12.1) and a cubic (12.2) is fitted by least "
        "squares to 41 equally spaced (sensor voltage x = A_0/500, level) pairs. The curve "
        "is static; this scenario shows the draining experiment as a time response instead: "
        "solid, the level read through the fitted cubic; dashed, the true level; below, the "
        "sensor voltage (fig. 12.4). The fitted coefficients and the largest error are in the "
        "design table, the samples and the fitted curve in the calibration curve. The 'ideal' "
        "sensor is the lecture's curve (12.2) itself (the voltage is its inverse on the "
        "branch where g decreases), so the fit just returns (12.2). The 'apparatus' sensor "
        "is of the lecture's kind, resistive (a tape whose resistance falls with the level, "
        "read through a divider; assumed: the resistance falls linearly with the level, the "
        "divider's constants are not printed); its three constants are fitted once so that "
        "the lecture's (12.2) reads it as the true level (a script in the repo, output "
        f"committed: (12.2) reads it within {_READ_MM:.1f} "
        "mm), with the A_0/500 quantization 0.002 and "
        "voltage noise (σ = 0.005 V, about the 5 mm max error) on top. The coefficients are "
        "identified from that sensor's draining data, so they change with the sensor's "
        "constants, the noise seed and h_0, h_1. The coefficients of a cubic over "
        "0.66–1.02 V are ill-conditioned: nearly the same curve can have very different "
        "coefficients, so the comparison with the lecture is the curve's (the calibration "
        "curve's distance from (12.2)). Sample period 0.1 s (assumed); the pump "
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
        # the curve, not the coefficients: a cubic over 0.66–1.02 V is ill-conditioned
        Fact("cubic", Text("41 組のデータの 3 次の最小二乗近似が "
                           "y = 0.160 + 0.369x − 0.664x² + 0.190x³ (12.2)",
                           "the least-squares cubic of the 41 samples is "
                           "y = 0.160 + 0.369x − 0.664x² + 0.190x³ (12.2)"), "(12.2)",
             "design.lecture_curve_deviation@apparatus", unit="m", criterion=Criterion(
                 "<=", 0.002, Text(
                     "基準: 「実機条件」の記録から同定した 3 次曲線がサンプルの電圧の範囲で "
                     "(12.2) から 2 mm 以内 (センサの最大誤差 5 mm の半分未満)",
                     "criterion: the cubic identified from the 'apparatus' record lies "
                     "within 2 mm of (12.2) over the samples' voltages (under half the "
                     "sensor's 5 mm maximum error)"))),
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
    design_keys=("c0", "c1", "c2", "c3", "calibration_coefficients", "max_fit_error",
                 "lecture_curve_deviation", "sensor_fit_error", "u_drain", "samples",
                 "calibration_curve"),
    identifies=("c0", "c1", "c2", "c3", "calibration_coefficients", "max_fit_error",
                "lecture_curve_deviation", "samples", "calibration_curve"),
    design_labels={
        **dict(_coefficient(i, u) for i, u in enumerate(("m", "m/V", "m/V²", "m/V³"))),
        "calibration_coefficients": design(
            "近似した 3 次多項式の係数 [c_0, c_1, c_2, c_3]",
            "coefficients of the fitted cubic [c_0, c_1, c_2, c_3]", "", "", "vector",
            simulated=True, **hidden("c_0〜c_3 として 1 つずつ示す",
                                     "shown one by one as c_0 … c_3",
                                     ("c0", "c1", "c2", "c3"))),
        "max_fit_error": design("サンプル点での近似の最大誤差", "largest fit error at the "
                                "samples", "m", simulated=True),
        "lecture_curve_deviation": design(
            "同定した 3 次曲線と講義の (12.2) の最大の差 (サンプルの電圧の範囲)",
            "largest distance of the identified cubic from the lecture's (12.2) (over the "
            "samples' voltages)", "m", simulated=True),
        "sensor_fit_error": design(
            "同定した 3 次曲線と双子のセンサの真の特性の最大の差",
            "largest distance of the identified cubic from the twin sensor's true "
            "characteristic", "m", simulated=True),
        "u_drain": design("排水の一定の指令電圧 u ((12.1) の勾配を与える)",
                          "constant drain command u (gives the slope of (12.1))", "V"),
        "samples": design(
            "排水実験のサンプル (時刻、電圧、水位、残差)", "samples of the draining "
            "experiment (time, voltage, level, residual)", "", "", "curve", simulated=True,
            **hidden("生のサンプル列: 較正曲線 (電圧と水位の関係) として描く",
                     "raw sample arrays: drawn as the calibration curve (level against "
                     "voltage)", ("calibration_curve",))),
        "calibration_curve": design(
            "較正曲線: センサ電圧 x に対する水位 (サンプル点と近似した 3 次多項式、(12.2))",
            "calibration curve: level against sensor voltage x (samples and fitted cubic, "
            "(12.2))", "", "", "curve", simulated=True, fields=_CURVE_FIELDS),
    },
    panel_labels={"main": Text("水位", "level"), "sensor": Text("センサ電圧 x", "sensor "
                  "voltage x"), "input": Text("排水の指令電圧 u", "drain command u")},
)


# ------------------------------------------------------------------ fig. 12.6


def _build_12_6(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                ) -> Setup:
    u0 = values["u0"]
    model = tank.tank(tank.MODE_INTEGRATOR, values["k"], x0=values["h_start"],
                      height=plant["height"], limits=plant["level_limits"],
                      dead_zone_V=plant["dead_zone"], compensation_V=plant["dz_compensation"],
                      sensor_voltage_output=True, level_sensor=_level_sensor(plant))
    t = times(duration, dt)
    spec = ReferenceSpec("constant", u0)  # fig. 12.6's u(t) = 0.8 V; no inflow q_d
    ref = np.column_stack([spec.samples(t), np.zeros(len(t))])
    sensor = _sensor(plant)
    ctrl = feedforward.controller()
    sim = simulate(model, ctrl, ref, dt, sensor=sensor)

    def identify(s: SimResult) -> dict[str, Any]:
        # (12.4) on a record (simulated, or a device's): the sensor read through (12.2) at
        # 0 and 120 s (or the record's end)
        y_meas = _lecture_level(s.y_meas[:, 1])
        i1 = min(int(round((cal.DRAIN_TIME) / dt)), len(s.t) - 1)
        t1 = float(s.t[i1] - s.t[0])
        return {"k": cal.integrator_gain(float(y_meas[0]), float(y_meas[i1]), t1, u0),
                "y_0": float(y_meas[0]), "y_120": float(y_meas[i1]), "t_1": t1}

    identified = identify(sim)
    y_0, k_id = identified["y_0"], identified["k"]
    design = Design(gains={}, extra={"k_true": values["k"]})

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        return {"y": _lecture_level(s.y_meas[:, 1]), "y_true": s.y[:, 0],
                "y_model": y_0 + k_id * u0 * s.t, "u": s.u_applied[:, 0]}

    return Setup(model, ctrl, ref, design, signals, sensor, sim=sim, reference_spec=spec,
                 derived=lambda s: identified if s is sim else identify(s))


FIG_12_6 = Scenario(
    id="fig12.6", figures=("12.6", "12.7"), chapter=12, plant="tank", method="identification",
    title=Text("水槽系のステップ応答 (u = 0.8 V) と積分器モデル",
               "Step response of the tank (u = 0.8 V) and the integrator model"),
    description=Text(
        "u(t) = 0.8 V を与えると水位はほぼ一定勾配で 0.045 m から 120 s 後に 0.160 m となる。"
        "水槽を積分器 k/s (12.3) とし、k = (y(120) − y(0))/(120 × 0.8) (12.4) をシミュレーション"
        "で測った水位 (センサ電圧を (12.2) で換算) から計算する (設計値の表の"
        "「同定した水槽ゲイン k」)。破線はその k の積分器モデル。「実機条件」は不感帯 0.1 V を "
        "+0.1 V の補償で打ち消した状態"
        "(12 章) とセンサのノイズ・量子化。補償を外すと勾配が (0.8 − d)/0.8 倍になる。",
        "With u(t) = 0.8 V the level rises at an almost constant slope from 0.045 m to "
        "0.160 m in 120 s. The tank is modelled as the integrator k/s (12.3) and "
        "k = (y(120) − y(0))/(120 × 0.8) (12.4) is computed from the simulated level as the "
        "sensor reads it (voltage through (12.2)) (the design table's 'identified tank gain "
        "k'); dashed: the integrator model "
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
             "0.0012", "m/(V·s)", truth="design.k_true"),
        Fact("y120", Text("120 s 後の水位 0.160 m", "level after 120 s: 0.160 m"),
             "fig. 12.6", "design.y_120", "0.160", "m"),
        Fact("k_apparatus", Text("不感帯補償ありでも k ≈ 0.0012", "with the dead-zone "
                                 "compensation k ≈ 0.0012 still"), "(12.4)",
             "design.k@apparatus", "0.0012", "m/(V·s)", truth="design.k_true"),
    ),
    presets={"apparatus": _apparatus_pump},
    output_signal="y", reference_signal="y_model", input_signal="u",
    design_keys=("k", "k_true", "y_0", "y_120", "t_1"),
    identifies=("k", "y_0", "y_120", "t_1"),
    preset_notes={"apparatus": PresetNote(Text(
        "「実機条件」ではセンサ電圧にノイズ (σ = 0.005 V、水位で約 1.5 mm) と量子化 0.002 V が"
        "加わり、講義の「120 s 後の水位 0.160 m」(図 12.6) が読みの丸めの幅 (±0.5 mm) を"
        "外れる: 120 s 後の水位は記録の 1 サンプルを (12.2) で換算して読むので、ノイズの分"
        "だけずれる (この条件では 0.161 m、真の水位は 0.160 m)。講義の 0.160 m は実験の記録"
        "から読んだ値で、双子の 1 サンプルが 2 mm ずれるのはノイズのためであり、講義の誤り"
        "ではない。傾きから求める k (12.4) はこの条件でもほぼ 0.0012 のまま。",
        "Under the 'apparatus' preset the sensor voltage gets noise (σ = 0.005 V, about "
        "1.5 mm of level) and 0.002 V quantization, and the lecture's 'level after 120 s: "
        "0.160 m' (fig. 12.6) falls outside its rounding (±0.5 mm): the level after 120 s "
        "is one sample of the record read through (12.2), so it is off by the noise "
        "(0.161 m here, while the true level is 0.160 m). The lecture's 0.160 m is read off "
        "the experiment's record; the twin's single sample being 2 mm off is the noise, not "
        "an error of the lecture. k (12.4), a slope, stays close to 0.0012 under the "
        "preset."), ("y120",))},
    design_labels={
        "k": relabel("k", "同定した水槽ゲイン k = (y(120) − y(0))/(120 × u) (12.4)",
                     "identified tank gain k = (y(120) − y(0))/(120 × u) (12.4)",
                     simulated=True),
        "y_0": design("センサで読んだ初期水位 y(0)", "initial level y(0) as the sensor reads "
                      "it", "m", "y(0)", simulated=True),
        "y_120": design("センサで読んだ 120 s 後の水位 y(120)", "level after 120 s, y(120), "
                        "as the sensor reads it", "m", "y(120)", simulated=True),
        "t_1": design("水位を読む時刻 (120 s)", "time the level is read (120 s)", "s"),
        "k_true": design("双子の水槽の真のゲイン k (パラメータ)", "true gain k of the twin's "
                         "tank (the parameter)", "m/(V·s)", "k"),
    },
    panel_labels={"main": Text("水位 y", "level y"),
                  "input": Text("入力電圧 u", "input voltage u")},
)

SCENARIOS = (FIG_12_5, FIG_12_6)
