"""Lecture ch. 13: level control of the closed tank with input dead time and saturation.

Plant: ``G = G_1 G_2`` (13.1), ``G_1 = k/s`` (13.2), the dead time ``L = 10`` s in the
design as the 2nd-order Padé ``G_2`` (13.2) and in the simulation, by default, as the true
``N``-sample delay of the Arduino program (``L = NΔt``). Controllers: mode decomposition
(13.16)–(13.23) inside the (modified) IMC of figs. 13.3/13.4, and the SIMC PI (13.30),
(13.31) with back-calculation anti-windup (fig. 13.9).

The helpers here are shared with ch. 14 (the leaky tank), which differs only in ``G_1``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..controllers import mode_imc, pi_aw
from ..design import frequency as freq
from ..design.mode_decomposition import mode_decomposition
from ..design.result import Design, tf_dict
from ..design.simc import simc_pi
from ..engine import ControllerModel, SimResult, simulate
from ..params import Param, Text
from ..plants import tank
from ..plants.base import PlantModel, Sensor
from ..plants.delay import DEAD_TIME_MODELS, delay_samples, pade_tf, with_input_pade
from ..plants.lti import lti
from ..references import ReferenceSpec, times
from .base import (
    Criterion,
    Fact,
    Scenario,
    Setup,
    Signal,
    converges,
    float_param,
    no_overshoot,
    saturates,
    visible_overshoot,
)

DT = 0.1  # s (13.29) ff., note 2
DESIGN_PADE_ORDER = 2  # (13.2): the design model uses the 2nd-order Padé approximation


# ----------------------------------------------------------------- claims in words

#: "修正 IMC ではこのピーク値が抑制されている": at most 0.8 times the plain IMC's undershoot
SUPPRESSED_RATIO = 0.8
#: "アンダーシュートが発生する": the dip is at least 5 % of the injected level rise
UNDERSHOOT_FRACTION = 0.05


def smaller_undershoot() -> Criterion:
    """Undershoot of the modified IMC over the plain IMC's ≤ :data:`SUPPRESSED_RATIO`."""
    b = SUPPRESSED_RATIO
    return Criterion("<=", b, Text(f"基準: アンダーシュートの比 (修正 IMC/IMC) ≤ {b:g}",
                                   f"criterion: undershoot ratio (modified IMC/IMC) ≤ {b:g}"))


def undershoot_occurs() -> Criterion:
    """Undershoot over the injection size ≥ :data:`UNDERSHOOT_FRACTION`."""
    b = UNDERSHOOT_FRACTION
    return Criterion(">=", b, Text(f"基準: アンダーシュート/注水による水位上昇 ≥ {b:g} "
                                   f"({100 * b:g} %)",
                                   f"criterion: undershoot/level rise of the injection ≥ {b:g} "
                                   f"({100 * b:g} %)"))


# ----------------------------------------------------------------- loop description


@dataclass(frozen=True)
class TankLoop:
    """What distinguishes the closed tank (ch. 13) from the leaky tank (ch. 14)."""

    g1: Callable[[dict[str, Any]], tuple[np.ndarray, np.ndarray, np.ndarray]]
    g1_tf: Callable[[dict[str, Any]], tuple[list[float], list[float]]]
    simc_lag: Callable[[dict[str, Any]], float | None]
    plant: Callable[[dict[str, Any], dict[str, Any], tuple[float, int] | None], PlantModel]


def design_model(loop: TankLoop, values: dict[str, Any]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``G_1`` in series with the design Padé model: (13.9)/(13.10), (14.9)/(14.10)."""
    A1, B1, C1 = loop.g1(values)
    return with_input_pade(A1, B1, C1, values["L"], DESIGN_PADE_ORDER)


def mode_design(loop: TankLoop, values: dict[str, Any]) -> tuple[tuple, Design]:
    """Mode decomposition (13.11)–(13.23) with ``v_0 = r_f/T_{y,v0}(0)`` (13.22)."""
    A, B, C = design_model(loop, values)
    d = mode_decomposition(A, B, C, values["p1"])
    X = d.gains["X"]
    extra = {**d.extra, "X1": X[0], "X2": X[1] if len(X) > 1 else 0.0,
             "v_0": values["r_f"] / d.extra["T_y_v0_0"]}
    return (A, B, C), Design(d.gains, d.closed_loop_poles, extra)


def _sensor(plant: dict[str, Any]) -> Sensor:
    return Sensor(np.zeros(1), np.array([plant["quantization"]]),
                  np.array([plant["noise_std"]]), int(plant["noise_seed"]))


def simulated_plant(loop: TankLoop, values: dict[str, Any], plant: dict[str, Any],
                    dt: float) -> tuple[PlantModel, int]:
    """The simulated tank and its input delay in samples for ``values["dead_time"]``."""
    model = values["dead_time"]
    if model == "true":
        return loop.plant(values, plant, None), delay_samples(values["L"], dt)
    return loop.plant(values, plant, (values["L"], int(model[-1]))), 0


@dataclass
class Loop:
    """One closed loop ready to simulate (the scenario's own or a comparison)."""

    controller: ControllerModel
    name: str


def _undershoot(t: np.ndarray, y: np.ndarray, r_f: float, t_d: float) -> float:
    """Deepest dip below ``r_f`` after the disturbance at ``t_d`` [m] (0 if none)."""
    sel = t >= t_d
    return float(max(0.0, np.max(r_f - y[sel]))) if np.any(sel) else 0.0


def _overshoot_pct(t: np.ndarray, y: np.ndarray, r_f: float, t_d: float) -> float:
    """Overshoot of the reference step before the disturbance, % of ``r_f``."""
    sel = t < t_d
    if not np.any(sel) or r_f == 0.0:
        return 0.0
    return float(max(0.0, np.max(np.sign(r_f) * (y[sel] - r_f)) / abs(r_f) * 100.0))


def loop_setup(loop: TankLoop, values: dict[str, Any], plant: dict[str, Any], dt: float,
               duration: float, main: ControllerModel, design: Design,
               ideal: PlantModel, comparisons: dict[str, ControllerModel | None],
               frequency: dict[str, Any] | None = None) -> Setup:
    """Setup of a tank loop, with comparison loops simulated here and added as signals.

    The engine runs one controller per run; each comparison (e.g. the plain IMC of
    fig. 13.7) is simulated with the same plant, sensor, reference and disturbance, and
    its ``y``/``v`` become the signals ``y_<name>``/``v_<name>``. A comparison given as
    ``None`` *is* the scenario's own loop (e.g. "modified" when ``modified`` is on): it is
    not simulated twice, its signals are the run's. For every loop the design gets
    ``overshoot_<name>`` (% of the reference step, before the disturbance) and
    ``undershoot_<name>`` (m below ``r_f`` after it); the scenario's own loop is ``main``,
    measured on the run itself (``Setup.derived``).
    """
    sim_plant, n_delay = simulated_plant(loop, values, plant, dt)
    t = times(duration, dt)
    r_f, t_d = values["r_f"], values["t_d"]
    spec = ReferenceSpec("step", r_f, 0.0)
    ref = spec.samples(t)
    d_in = tank.injection(len(t), dt, values["d_size"], t_d)
    sensor = _sensor(plant)
    extra = dict(design.extra)
    cmp_signals: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    same_as_main = [name for name, ctrl in comparisons.items() if ctrl is None]
    for name, ctrl in comparisons.items():
        if ctrl is None:
            continue
        s = simulate(sim_plant, ctrl, ref, dt, sensor=sensor, d_in=d_in, in_delay=n_delay)
        y = s.y[:, 0]
        extra[f"overshoot_{name}"] = _overshoot_pct(s.t, y, r_f, t_d)
        extra[f"undershoot_{name}"] = _undershoot(s.t, y, r_f, t_d)
        cmp_signals[name] = (y, s.u[:, 0])
    design = Design(design.gains, design.closed_loop_poles, extra)

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        n = len(s.t)
        out = {"r": s.ref[:, 0], "y": s.y[:, 0], "v": s.u[:, 0]}
        for name in ("x_f", "y_m", "z1_hat", "u_l"):
            if name in s.log_names:
                out[name] = s.log[:, s.log_names.index(name)]
        for name, (y, v) in cmp_signals.items():
            out[f"y_{name}"] = y[:n]
            out[f"v_{name}"] = v[:n]
        for name in same_as_main:
            out[f"y_{name}"], out[f"v_{name}"] = out["y"], out["v"]
        return out

    def derived(s: SimResult) -> dict[str, float]:
        y = s.y[:, 0]
        out = {}
        for name in ("main", *same_as_main):
            out[f"overshoot_{name}"] = _overshoot_pct(s.t, y, r_f, t_d)
            out[f"undershoot_{name}"] = _undershoot(s.t, y, r_f, t_d)
        return out

    # step metrics stop at the injection; the disturbance response is measured on its own
    return Setup(sim_plant, main, ref, design, signals, sensor, d_in=d_in, in_delay=n_delay,
                 saturation_limit=values["v_max"], stability_pair=(ideal, main),
                 frequency=frequency,
                 disturbance_at=t_d if values["d_size"] != 0.0 else None, derived=derived,
                 reference_spec=spec)


def mode_controller(loop: TankLoop, values: dict[str, Any], dt: float, modified: bool
                    ) -> tuple[ControllerModel, Design, PlantModel]:
    """Mode-decomposition loop inside the IMC (``modified``: fig. 13.4, else fig. 13.3)."""
    (A, B, C), design = mode_design(loop, values)
    ctrl = mode_imc.controller(A, B, C, design.gains["X"], design.gains["F_1"],
                               design.extra["T_y_v0_0"], values["v_max"], dt,
                               T_f=values["T_f"], e_max=values["e_max"] if modified else None)
    return ctrl, design, lti(A, B, C)


def build_mode_imc(loop: TankLoop, compare_plain: bool):
    """``build`` of a modified-IMC scenario; ``compare_plain`` adds the plain IMC (dashed)."""

    def build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
              ) -> Setup:
        modified = values["modified"]
        main, design, ideal = mode_controller(loop, values, dt, modified)
        comps: dict[str, ControllerModel | None] = {}
        if compare_plain:  # both loops are drawn; the one the switch selects is the run
            comps["imc"] = None if not modified else mode_controller(loop, values, dt, False)[0]
            comps["modified"] = None if modified else mode_controller(loop, values, dt, True)[0]
        return loop_setup(loop, values, plant, dt, duration, main, design, ideal, comps)

    return build


def pi_design(loop: TankLoop, values: dict[str, Any]) -> tuple[Design, dict[str, Any]]:
    """SIMC PI (13.31)/(14.31), ``T_t`` (13.32)/(14.32), margins and Bode/Nyquist data.

    The open loop ``C(s) G_1(s) G_2(s)`` uses the design model's 2nd-order Padé ``G_2``
    (the margins of a rational loop); the time response uses ``values["dead_time"]``.
    """
    T = loop.simc_lag(values)
    d = simc_pi(values["k"], T, values["L"], values["T_c"])
    K_P, T_I = d.gains["K_P"], d.gains["T_I"]
    c_tf = ([K_P * T_I, K_P], [T_I, 0.0])  # (13.30)
    num, den = freq.series(c_tf, loop.g1_tf(values), pade_tf(values["L"], DESIGN_PADE_ORDER))
    m = freq.margins(num, den)
    data: dict[str, Any] = freq.bode_nyquist(num, den, np.logspace(-4, 1, 400))
    data["margins"] = m
    # linear closed loop of the design model: roots of den + num of L(s) = C G_1 G_2
    poles = tuple(complex(p) for p in np.roots(np.polyadd(den, num)))
    design = Design({**d.gains, "T_t": values["T_t"] if values["anti_windup"] else None},
                    closed_loop_poles=poles,
                    extra={**d.extra, "margins": m, "open_loop": tf_dict(num, den)})
    return design, data


def build_pi(loop: TankLoop, compare: str | None):
    """``build`` of a SIMC PI scenario; ``compare``: ``"noaw"`` (PI without anti-windup) or
    ``"imc"`` (the modified IMC), simulated beside it (dashed)."""

    def build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
              ) -> Setup:
        design, data = pi_design(loop, values)
        K_P, T_I = design.gains["K_P"], design.gains["T_I"]
        T_t = values["T_t"] if values["anti_windup"] else None
        main = pi_aw.controller(K_P, T_I, dt, values["v_max"], T_t)
        comps: dict[str, ControllerModel | None] = {}
        if compare == "noaw":  # both are drawn; the one the switch selects is the run
            aw = values["anti_windup"]
            comps["noaw"] = pi_aw.controller(K_P, T_I, dt, values["v_max"], None) if aw else None
            comps["aw"] = None if aw else pi_aw.controller(K_P, T_I, dt, values["v_max"],
                                                           values["T_t"])
        elif compare == "imc":
            comps["imc"] = mode_controller(loop, values, dt, True)[0]
        ideal = lti(*design_model(loop, values))
        return loop_setup(loop, values, plant, dt, duration, main, design, ideal, comps, data)

    return build


# ----------------------------------------------------------------- parameters


def common_params(k: float, L: float, r_f: float, v_max: float, d_size: float, t_d: float,
                  k_unit: str, k_src: str, L_max: float, t_max: float,
                  extra: tuple[Param, ...] = ()) -> tuple[Param, ...]:
    """Plant/reference/disturbance parameters shared by the ch. 13/14 scenarios."""
    return (
        float_param("k", k, k / 10, k * 10, k_unit, "水槽ゲイン k (設計モデル)",
                    "tank gain k (design model)", k_src, log=True),
        *extra,
        float_param("L", L, 0.5, L_max, "s", "むだ時間 L", "dead time L", "ch. 13.3 / 14.3"),
        Param("dead_time", "true", kind="choice", choices=DEAD_TIME_MODELS,
              label=Text("シミュレーションのむだ時間 (真の遅延 / パデ 1 次 / 2 次)",
                         "simulated dead time (true delay / Padé 1st / 2nd order)")),
        float_param("r_f", r_f, -3 * r_f, 3 * r_f, "m", "目標値 r_f", "reference r_f",
                    "(13.29) / (14.29)"),
        float_param("v_max", v_max, 0.01, 5.0, "V", "入力の振幅制限 v_max", "input limit v_max",
                    "(13.3), (13.29) / (14.29)", log=True),
        float_param("d_size", d_size, -0.1, 0.1, "m", "注水外乱 (水位上昇)",
                    "water injection (level rise)", "figs. 13.7 / 14.8"),
        float_param("t_d", t_d, 0.0, t_max, "s", "外乱の時刻", "disturbance time"),
    )


def imc_params(p1: float, T_f: float, e_max: float) -> tuple[Param, ...]:
    """Tunables of the mode-decomposition + modified IMC design."""
    return (
        float_param("p1", p1, -1.0, -1e-4, "1/s", "指定極 p_1 (F_1 の設計)",
                    "assigned pole p_1 (design of F_1)", "(13.16) / (14.16)"),
        float_param("T_f", T_f, 0.01, 200.0, "s", "IMC フィルタ時定数 T_f",
                    "IMC filter time constant T_f", "(13.26), (13.29) / (14.29)", log=True),
        Param("modified", True, kind="bool",
              label=Text("修正 IMC (図 13.4 の飽和要素)", "modified IMC (saturation of "
                         "fig. 13.4)"), source="fig. 13.4"),
        float_param("e_max", e_max, 1e-4, 0.2, "m", "修正 IMC の飽和要素の振幅制限",
                    "saturation of the modified IMC", "ch. 13.3 / 14.3", log=True),
    )


def pi_params(T_c: float, T_t: float) -> tuple[Param, ...]:
    """Tunables of the SIMC PI with anti-windup."""
    return (
        float_param("T_c", T_c, 0.5, 500.0, "s", "SIMC の閉ループ時定数 T_c (= L)",
                    "SIMC closed-loop time constant T_c (= L)", "(13.31) / (14.31)", log=True),
        Param("anti_windup", True, kind="bool",
              label=Text("自動整合によるアンチワインドアップ", "back-calculation anti-windup"),
              source="fig. 13.9"),
        float_param("T_t", T_t, 0.1, 1000.0, "s", "アンチワインドアップの T_t",
                    "anti-windup tracking time T_t", "(13.32) / (14.32)", log=True),
    )


IMC_SIGNALS = (
    Signal("r", Text("目標値 r_f", "reference r_f"), "m", "main", "dotted"),
    Signal("y", Text("水位 y", "level y"), "m", "main"),
    Signal("x_f", Text("IMC 出力 x_f", "IMC output x_f"), "m", "main", "dotted"),
    Signal("v", Text("入力 v", "input v"), "V", "input"),
)
IMC_CMP_SIGNALS = (
    Signal("r", Text("目標値 r_f", "reference r_f"), "m", "main", "dotted"),
    Signal("y", Text("水位 y (修正 IMC)", "level y (modified IMC)"), "m", "main"),
    Signal("y_imc", Text("水位 y (IMC)", "level y (IMC)"), "m", "main", "dashed"),
    Signal("v", Text("入力 v (修正 IMC)", "input v (modified IMC)"), "V", "input"),
    Signal("v_imc", Text("入力 v (IMC)", "input v (IMC)"), "V", "input", "dashed"),
)
PI_SIGNALS = (
    Signal("r", Text("目標値 r_f", "reference r_f"), "m", "main", "dotted"),
    Signal("y", Text("水位 y", "level y"), "m", "main"),
    Signal("v", Text("入力 v", "input v"), "V", "input"),
    Signal("u_l", Text("飽和前の PI 出力", "PI output before saturation"), "V", "input",
           "dotted"),
)
PI_NOAW_SIGNALS = (
    Signal("r", Text("目標値 r_f", "reference r_f"), "m", "main", "dotted"),
    Signal("y", Text("水位 y (自動整合あり)", "level y (anti-windup)"), "m", "main"),
    Signal("y_noaw", Text("水位 y (自動整合なし)", "level y (no anti-windup)"), "m", "main",
           "dashed"),
    Signal("v", Text("入力 v (自動整合あり)", "input v (anti-windup)"), "V", "input"),
    Signal("v_noaw", Text("入力 v (自動整合なし)", "input v (no anti-windup)"), "V", "input",
           "dashed"),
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
        "計算して破線で示す。設計値の undershoot_modified / undershoot_imc が外乱後の"
        "目標値からの最大の落ち込み [m]。",
        "After the loop of fig. 13.5 has settled at r_f = 0.06 m (t = 250 s, assumed), water "
        "is poured in, raising the level by 4 cm. The disturbance does not enter the internal "
        "model P_M, so the level undershoots; the modified IMC (saturation 0.015 m) keeps "
        "the peak smaller. For comparison the plain IMC under the same conditions is drawn "
        "dashed. The design values undershoot_modified / undershoot_imc are the deepest dips "
        "below r_f after the disturbance [m]."),
    params=_params(0.04, T_D, imc_params(-0.05, 0.4, 0.015)),
    plant_params=PLANT_PARAMS, signals=IMC_CMP_SIGNALS, dt=DT, duration=DIST_DURATION,
    build=build_mode_imc(CLOSED_TANK, compare_plain=True),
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
        "大きく落ち込む。設計値の表に overshoot_aw/overshoot_noaw [%]、undershoot_aw/"
        "undershoot_noaw [m]。" + _PI_NOTE_JA,
        "The PI loop of fig. 13.10, after its reference response, gets the 4 cm water "
        "injection (t = 250 s, assumed). For comparison the PI without anti-windup under the "
        "same conditions is drawn dashed: it overshoots from windup after the reference "
        "step and dips deeper after the disturbance. Design values: "
        "overshoot_aw/overshoot_noaw [%], undershoot_aw/undershoot_noaw [m]. " + _PI_NOTE_EN),
    params=_params(0.04, T_D, pi_params(10.0, 18.0)),
    plant_params=PLANT_PARAMS, signals=PI_NOAW_SIGNALS, dt=DT, duration=DIST_DURATION,
    build=build_pi(CLOSED_TANK, "noaw"),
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
