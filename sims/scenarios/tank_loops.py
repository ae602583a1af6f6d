"""Level control of a tank with input dead time and saturation: ch. 13 and ch. 14.

The closed tank (ch. 13, ``G_1 = k/s`` (13.2)) and the leaky tank (ch. 14,
``G_1 = k/(Ts+1)`` (14.2)) share everything but ``G_1``: the design model with the dead time
``L`` as a 2nd-order Padé (13.2), mode decomposition (13.16)–(13.23) inside the (modified)
IMC of figs. 13.3/13.4, the SIMC PI (13.30)/(14.30) with back-calculation anti-windup
(fig. 13.9), the comparison loops drawn beside a scenario's own, their parameters and
signals, and the lecture's claims about them. A chapter describes its tank as a
:class:`TankLoop` and builds its scenarios with :func:`build_mode_imc` and
:func:`build_pi`.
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
from ..labels import DEAD_TIME_CHOICES, MODE_KEYS, PI_KEYS, DesignLabel, relabel
from ..params import Param, Text
from ..plants import tank
from ..plants.base import PlantModel, Sensor
from ..plants.delay import DEAD_TIME_MODELS, delay_samples, pade_tf, with_input_pade
from ..plants.lti import lti
from ..references import ReferenceSpec, times
from .base import (
    Criterion,
    PresetNote,
    Setup,
    Signal,
    float_param,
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


def level_sensor_note(facts: tuple[str, ...], claim_ja: str, claim_en: str,
                      seen_ja: str, seen_en: str) -> PresetNote:
    """Why the 'apparatus' level sensor makes a claim of "no overshoot"/"converges" fail.

    The preset's sensor truncates the level to :data:`~sims.plants.tank.ADC_LEVEL_STEP`
    steps and adds noise: it reads half a step low on average, the integral action brings
    the reading to ``r_f``, and the true level the metrics measure stays that much above.
    ``claim_*`` quote the claim, ``seen_*`` say what the twin shows under the preset.
    """
    return PresetNote(Text(
        f"「実機条件」では講義の「{claim_ja}」が製品の基準を満たさない: {seen_ja}。"
        "原因は計測の分解能である。このプリセットの水位センサは 0.6 mm 刻みの切り捨て"
        "(AD 変換と同じ) に標準偏差 1.5 mm のノイズを加えるので、読みは平均して半刻み "
        "(0.3 mm) 低い。積分特性は読みを r_f に合わせるため、指標が測る真の水位は r_f より"
        "平均 0.3 mm ほど上に落ち着き、ノイズでさらに揺らぐ。これはステップ応答の行き過ぎ"
        "や制御の偏差ではなく、図の縮尺では線の太さに隠れる。講義の主張は実験の応答の形に"
        "ついてのもので、理想条件の双子でも成り立つ。",
        f"Under the 'apparatus' preset the lecture's claim '{claim_en}' misses the product's "
        f"criterion: {seen_en}. The cause is the sensor's resolution. The preset's level "
        "sensor truncates to 0.6 mm steps (as the ADC does) and adds noise of σ = 1.5 mm, so "
        "on average it reads half a step (0.3 mm) low. The integral action brings the "
        "reading to r_f, so the true level the metrics measure settles about 0.3 mm above "
        "r_f and wanders with the noise. That is neither an overshoot of the step response "
        "nor a control error, and at the figure's scale it is thinner than a line. The "
        "lecture's claim is about the shape of the measured response and holds for the twin "
        "in the ideal preset."), facts)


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


def pour(n: int, dt: float, size: float, at: float, over: float = 0.0) -> np.ndarray:
    """``d_in`` (n, 2) of water poured in by hand: the level rises by ``size`` [m] from ``at``.

    Parameters
    ----------
    n, dt : int, float
        Number of samples and sample period Δt [s].
    size : float
        Level rise of the poured water [m] (its volume over the cross-section ``A``).
    at : float
        Time the pouring starts [s].
    over : float
        How long the pouring lasts [s]: the inflow ``q_d = size/(m Δt)`` over
        ``m = round(over/Δt)`` samples. Up to one sample it is
        :func:`sims.plants.tank.injection`'s one-sample pulse ``q_d = size/Δt``.

    Returns
    -------
    ndarray, shape (n, 2)
        Column 1 is the level rate ``q_d`` [m/s] added outside the pump, after the dead time.
    """
    m = max(1, int(round(over / dt)))
    if m == 1:
        return tank.injection(n, dt, size, at)
    d = np.zeros((n, 2))
    i = int(round(at / dt))
    if size != 0.0 and 0 <= i < n:
        d[i:i + m, 1] = size / (m * dt)  # the whole volume: Σ q_d Δt = size
    return d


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
    # figs. 13.7/14.8: water poured in by hand (over ``t_pour`` where a chapter has it)
    d_in = pour(len(t), dt, values["d_size"], t_d, values.get("t_pour", 0.0))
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
                         "simulated dead time (true delay / Padé 1st / 2nd order)"),
              choice_labels=DEAD_TIME_CHOICES),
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


# ----------------------------------------------------------------- labels

#: the plot panels of a tank loop
PANELS = {"main": Text("水位 y", "level y"), "input": Text("入力 v", "input v")}

#: comparison loops drawn beside a run: the design keys each adds, and its name
_COMPARED = {
    "plain": (("imc", "modified"), {}),
    "noaw": (("noaw", "aw"), {}),
    "imc": (("imc",), {"imc": ("修正 IMC (破線)", "modified IMC (dashed)")}),
}


def _shoot_labels(name: str, rename: dict[str, tuple[str, str]]) -> dict[str, DesignLabel]:
    if name not in rename:
        return {}
    ja, en = rename[name]
    return {
        f"overshoot_{name}": relabel(
            f"overshoot_{name}", f"{ja}のオーバーシュート (目標値応答、外乱の前)",
            f"overshoot of the {en} (reference step, before the disturbance)"),
        f"undershoot_{name}": relabel(
            f"undershoot_{name}", f"{ja}のアンダーシュート (外乱の後、r_f からの最大の落ち込み)",
            f"undershoot of the {en} (deepest dip below r_f after the disturbance)"),
    }


def design_labels(ch: int, kind: str, compare: str | None = None
                  ) -> tuple[tuple[str, ...], dict[str, DesignLabel]]:
    """The design keys and their chapter's labels of a tank loop.

    ``kind``: ``"mode"`` (mode decomposition + (modified) IMC) or ``"pi"`` (SIMC PI);
    ``compare``: the comparison loops drawn beside it (``"plain"``: the IMC and the modified
    IMC, ``"noaw"``: the PI without and with anti-windup, ``"imc"``: the modified IMC).
    """
    names, rename = _COMPARED[compare] if compare else ((), {})
    shoots = tuple(f"{w}shoot_{n}" for n in ("main", *names) for w in ("over", "under"))
    labels: dict[str, DesignLabel] = {}
    for name in names:
        labels.update(_shoot_labels(name, rename))
    if kind == "mode":
        f1 = "F_1 = p_1 (13.16)" if ch == 13 else "F_1 = (1 + T p_1)/(1 + T X_2) (14.16)"
        labels.update({
            "F_1": relabel("F_1", f"状態フィードバックゲイン {f1}", f"state-feedback gain {f1}"),
            "X": relabel("X", f"座標変換 ({ch}.11) の X", f"X of the transform ({ch}.11)"),
            "S": relabel("S", f"座標変換行列 S ({ch}.11)", f"transform matrix S ({ch}.11)"),
            "X1": relabel("X1", f"X の第 1 要素 X_1 ({ch}.11)",
                          f"first element X_1 of X ({ch}.11)"),
            "X2": relabel("X2", f"X の第 2 要素 X_2 ({ch}.11)",
                          f"second element X_2 of X ({ch}.11)"),
            "p1": relabel("p1", f"指定極 p_1 ({ch}.16)", f"assigned pole p_1 ({ch}.16)"),
            "A_tilde": relabel("A_tilde", f"座標変換後の係数行列 Ã ({ch}.14)",
                               f"transformed matrix Ã ({ch}.14)"),
            "B_tilde": relabel("B_tilde", f"座標変換後の入力行列 B̃ ({ch}.14)",
                               f"transformed input matrix B̃ ({ch}.14)"),
            "C_tilde": relabel("C_tilde", f"座標変換後の出力行列 C̃ ({ch}.15)",
                               f"transformed output matrix C̃ ({ch}.15)"),
            "T_y_v0_0": relabel("T_y_v0_0", f"v_0 から y への直流ゲイン T_{{y,v_0}}(0) ({ch}.23)",
                                f"DC gain from v_0 to y, T_{{y,v_0}}(0) ({ch}.23)"),
            "v_0": relabel("v_0", f"目標値に応じた入力 v_0 = r_f/T_{{y,v_0}}(0) ({ch}.22)",
                           f"input for the reference v_0 = r_f/T_{{y,v_0}}(0) ({ch}.22)"),
            "closed_loop_poles": relabel("closed_loop_poles",
                                         "閉ループ極 (2 次パデ近似の設計モデル)",
                                         "closed-loop poles (design model, 2nd-order Padé)"),
        })
        return (*MODE_KEYS, "X1", "X2", "v_0", *shoots), labels
    k_p = "1/(k(T_c + L))" if ch == 13 else "T/(k(T_c + L))"
    t_i = "4(T_c + L)" if ch == 13 else "min{T, 4(T_c + L)}"
    labels.update({
        "K_P": relabel("K_P", f"比例ゲイン K_P = {k_p} ({ch}.31)",
                       f"proportional gain K_P = {k_p} ({ch}.31)", unit="V/m"),
        "T_I": relabel("T_I", f"積分時間 T_I = {t_i} ({ch}.31)",
                       f"integral time T_I = {t_i} ({ch}.31)"),
        "T_c": relabel("T_c", f"SIMC 法の閉ループ時定数 T_c = L ({ch}.31)",
                       f"SIMC closed-loop time constant T_c = L ({ch}.31)"),
        "T_t": relabel("T_t", f"アンチワインドアップの時定数 T_t (自動整合) ({ch}.32)",
                       f"anti-windup tracking time T_t (back-calculation) ({ch}.32)"),
        "controller": relabel("controller", f"PI コントローラ C(s) = K_P(1 + 1/(T_I s)) ({ch}.30)",
                              f"PI controller C(s) = K_P(1 + 1/(T_I s)) ({ch}.30)"),
        "open_loop": relabel("open_loop", f"開ループ伝達関数 C(s)G_1(s)G_2(s) (({ch}.1), "
                             "2 次パデ近似)", f"open loop C(s)G_1(s)G_2(s) (({ch}.1), "
                             "2nd-order Padé)", tex="C(s)G_1(s)G_2(s)"),
        "margins": relabel("margins", "安定余裕 (開ループ C(s)G_1(s)G_2(s))",
                           "stability margins (open loop C(s)G_1(s)G_2(s))"),
        "closed_loop_poles": relabel("closed_loop_poles", "閉ループ極 (2 次パデ近似の設計モデル)",
                                     "closed-loop poles (design model, 2nd-order Padé)"),
    })
    return (*PI_KEYS, "T_t", "open_loop", *shoots), labels


def scenario_labels(ch: int, kind: str, compare: str | None = None) -> dict[str, Any]:
    """The label fields of a tank-loop :class:`~.base.Scenario` (:func:`design_labels`)."""
    keys, labels = design_labels(ch, kind, compare)
    return {"design_keys": keys, "design_labels": labels, "panel_labels": PANELS}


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
