"""Lecture ch. 16: the two-wheeled inverted pendulum (figs. 16.5–16.12).

Plant: the robot of fig. 16.2 behind its wheel loop ``1/(Ts + 1)`` (16.18)
(:mod:`sims.plants.two_wheel`), nonlinear (16.7), (16.8) by default, (16.9), (16.10) on
request. ``L_0``, ``L_1``, ``ω_n`` come from the apparatus' data by (16.12), (16.13),
(16.16); ``T = 1/ω_n`` (ch. 16.3). Controller (:mod:`sims.controllers.two_wheel_sf`):

- method (1), figs. 16.5–16.8: the IMC structure (16.23)–(16.26) around the state
  feedback placing ``{−1/T, −ω_n, −ε}`` (16.22), ``ε = 0.2ω_n``, ``k_0`` by (16.24),
  ``C_0`` (16.26) with ``T_f = 0.2`` s;
- method (2), figs. 16.9–16.12: the IP type (16.27), (16.28) placing ``{−1/T, −ω_n, −ε,
  p_1}`` (16.29), ``p_1 = −ε``, ``C_0`` as the prefilter.

Observer poles ``{−ω_n, −2ω_n}``; ``r_0 = 0.15 sgn(sin ωt)`` (16.31) through the lag of
fig. 7.5 (``T_0 = 0.2`` s, 0.2 m/s); figs. 16.7, 16.8, 16.11, 16.12 add the input
disturbance (16.32) at ``ω = 0.1`` rad/s.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ..controllers import two_wheel_sf
from ..design import two_wheel as tw
from ..design.state_feedback import DesignError
from ..engine import SimResult
from ..labels import design, relabel
from ..params import Param, Text
from ..plants.base import NOISE_SEED, Sensor, realism_param
from ..plants.two_wheel import two_wheel
from ..poles import as_complex
from ..references import ReferenceSpec, times
from . import ch7
from .base import Criterion, Fact, Scenario, Setup, Signal, float_param

DT = 0.001  # s; ASSUMED: the Arduino Due program's sample time as in ch. 7
#: ω = 0.2: steps of (16.31) at 0, 15.7 and 31.4 s; ω = 0.1 with (16.32) (10 s to 42 s and
#: its decay): steps at 0 and 31.4 s. ASSUMED: the lecture gives no time axis
DURATION = {0.2: 40.0, 0.1: 60.0}
SETTLE = 5.0  # s after each switch of r_0; ASSUMED as in ch. 8
#: "良好な目標値追従性と外乱抑制特性": once settled the mean of r_0 − q within this
#: fraction of a_0 (ASSUMED reading, as ch. 8's)
SMALL_OFFSET_FRACTION = 0.02
APPARATUS = tw.APPARATUS
#: θ resolution of the MES-12-2048PC encoder (2048 P/R, ×4): ASSUMED that θ is read at
#: that resolution (the apparatus reads it through a caster wheel, ch. 16.4)
THETA_RESOLUTION = 2 * np.pi / (4 * 2048)
#: r = Rφ resolution of the E6A2-CW3C (500 P/R, ×4)
R_RESOLUTION = APPARATUS.R * 2 * np.pi / (4 * 500)
#: "θ のゼロ点が偏っている" (ch. 16.3): the offset of the apparatus preset; ASSUMED size
THETA_OFFSET = 0.01


@functools.lru_cache(maxsize=8)
def sampled_disturbance(duration: float, dt: float) -> np.ndarray:
    """(16.32) on the run's grid as the engine's ``d_in`` column, remembered (a slider
    re-runs the same 60 k samples); read-only, as it is shared."""
    d = disturbance(times(duration, dt)).reshape(-1, 1)
    d.flags.writeable = False
    return d


def disturbance(t: np.ndarray) -> np.ndarray:
    """``d(t)`` of (16.32), added to ``v``."""
    d = np.zeros_like(t)
    rise = (t >= 10.0) & (t < 42.0)
    d[rise] = 0.05 * (1.0 - np.exp(-2.0 * (t[rise] - 10.0)))
    fall = t >= 42.0
    d[fall] = 0.05 * np.exp(-2.0 * (t[fall] - 42.0))
    return d


def _params(law: str, omega: float, with_disturbance: bool) -> tuple[Param, ...]:
    w = tw.natural_frequency(APPARATUS)
    T, eps = 1.0 / w, 0.2 * w
    if law == "imc":
        poles = ch7.poles_param("poles", tw.imc_poles(w, T, eps), 3,
                                "状態フィードバックの極 (A − BF の固有値)",
                                "state-feedback poles (eigenvalues of A − BF)", "(16.22)")
    else:
        poles = ch7.poles_param("poles", tw.ip_poles(w, T, eps, -eps), 4,
                                "IP 型制御系の極 (A_a − B_a F_a の固有値)",
                                "poles of the IP-type loop (eigenvalues of A_a − B_a F_a)",
                                "(16.29)")
    k0 = (Param("k0_source", "design", kind="choice", choices=("design", "experiment"),
                label=Text("v = −Fx + x_f/k_0 の k_0", "k_0 of v = −Fx + x_f/k_0"),
                source="(16.24), ch. 16.3",
                choice_labels={"design": Text("(16.24) による計算値", "computed by (16.24)"),
                               "experiment": Text(f"実験で同定した値 {tw.K0_IDENTIFIED:g}",
                                                  f"identified in the experiment, "
                                                  f"{tw.K0_IDENTIFIED:g}")}),)
    return (
        poles, *(k0 if law == "imc" else ()),
        ch7.poles_param("observer_poles", (-w, -2 * w), 2,
                        "オブザーバの極", "observer poles", "ch. 16.3"),
        float_param("epsilon", eps, 0.05, 20.0, "1/s", "C_0 の零点 −ε の ε (16.26)",
                    "ε of the zero −ε of C_0 (16.26)", "ch. 16.3: ε = 0.2ω_n", log=True),
        float_param("T", T, 0.02, 2.0, "s", "車輪系の時定数 T (1/(Ts+1))",
                    "wheel loop time constant T (1/(Ts+1))", "(16.18), ch. 16.3: T = 1/ω_n",
                    log=True),
        float_param("T_f", 0.2, 0.01, 5.0, "s", "C_0 の時定数 T_f (16.26)",
                    "time constant T_f of C_0 (16.26)", "ch. 16.3", log=True),
        float_param("a0", 0.15, 0.0, 0.3, "m", "目標値の振幅 a_0", "reference amplitude a_0",
                    "(16.31)"),
        float_param("omega", omega, 0.01, 2.0, "rad/s", "矩形波目標値の角周波数 ω",
                    "square-wave reference frequency ω", "ch. 16.3", log=True),
        float_param("T_0", 0.2, 0.01, 5.0, "s", "目標値の 1 次遅れの時定数 T_0",
                    "time constant T_0 of the reference lag", "ch. 16.3, fig. 7.5", log=True),
        float_param("rate", 0.2, 0.001, 2.0, "m/s", "目標値の速度の上限",
                    "reference rate limit", "ch. 16.3", log=True),
        Param("disturbance", with_disturbance, kind="bool",
              label=Text("v に外乱 d(t) (16.32) を加える", "add the disturbance d(t) (16.32) "
                         "to v"), source="(16.32)"),
        float_param("theta0", 0.0, -0.3, 0.3, "rad", "振り子の初期角 θ(0)",
                    "initial body angle θ(0)"),
        Param("linear", False, kind="bool",
              label=Text("線形化したモデル (16.9), (16.10) で模擬する",
                         "simulate the linearization (16.9), (16.10)"),
              source="(16.9), (16.10)"),
    )


PLANT_REALISM: tuple[Param, ...] = (
    Param("wheel_gain", 1.0, 0.85, 1.5, "",
          Text("車輪系の直流ゲイン κ (r/v = κ/(Ts+1)、設計では 1)",
               "wheel loop DC gain κ (r/v = κ/(Ts+1), 1 as designed)"),
          source="ch. 16.3: k_0 = −3.5 identified"),
    realism_param("theta_offset", "rad", 0.05, "姿勢角 θ の零点ずれ",
                  "body angle θ zero offset", "ch. 16.3", lo=-0.05),
    realism_param("theta_quantization", "rad", 0.01, "姿勢角 θ の分解能",
                  "body angle θ resolution", "ch. 16.1: 2048 P/R"),
    realism_param("r_quantization", "m", 0.001, "車軸の移動距離 r の分解能",
                  "axle travel r resolution", "ch. 16.1: 500 P/R"),
    NOISE_SEED,
)


def _lecture_design() -> tuple[float, float]:
    """``κ`` of the apparatus preset and ``P(0)`` the computed ``k_0`` leaves there."""
    w = tw.natural_frequency(APPARATUS)
    T, eps = 1.0 / w, 0.2 * w
    poles = tw.imc_poles(w, T, eps)
    k0 = tw.imc_state_feedback(w, T, poles, (-w, -2 * w), eps, 0.2).gains["k0"]
    return tw.wheel_gain_for_k0(tw.K0_IDENTIFIED, w, T, poles), tw.K0_IDENTIFIED / k0


KAPPA, P0_COMPUTED_K0 = _lecture_design()


def _apparatus() -> dict[str, float]:
    """The θ and r encoders, a θ offset, and the wheel gain that makes (16.24) on the
    plant give the identified k_0 = −3.5 for the lecture's design (ASSUMED: the lecture
    names no cause of the difference, only that k_0 is sensitive to model error)."""
    return {"theta_offset": THETA_OFFSET, "theta_quantization": THETA_RESOLUTION,
            "r_quantization": R_RESOLUTION, "wheel_gain": KAPPA}


SIGNALS = (
    Signal("r_0", Text("目標値 r_0 (16.31)", "reference r_0 (16.31)"), "m", "main", "dotted"),
    Signal("r_f", Text("目標値 r_f (図 7.5)", "reference r_f (fig. 7.5)"), "m", "main",
           "dashed"),
    Signal("q", Text("出力 q = r + L_1 θ", "output q = r + L_1 θ"), "m", "main"),
    Signal("r_wheel", Text("車軸の移動距離 r", "axle travel r"), "m", "main"),
    Signal("theta", Text("姿勢角 θ", "body angle θ"), "rad", "angle"),
    Signal("v", Text("入力 v", "input v"), "m", "input"),
    Signal("d", Text("外乱 d (16.32)", "disturbance d (16.32)"), "m", "input", "dashed"),
)
PANELS = {"main": Text("出力 q と車軸の移動距離 r", "output q and axle travel r"),
          "angle": Text("姿勢角 θ", "body angle θ"),
          "input": Text("入力 v と外乱 d", "input v and d")}

COMMON_KEYS = ("F", "K", "closed_loop_poles", "observer_poles", "L0", "L1", "omega_n", "T",
               "A", "B", "sampled_closed_loop_poles", "theta_max_abs", "settled_error_mean",
               "settled_error_rms")
IMC_KEYS = ("F", "k0", "P_M_dc", "C0_dc") + COMMON_KEYS[1:]
IP_KEYS = ("F_a", "F", "F_i") + COMMON_KEYS[1:]

DESIGN_LABELS = {
    **ch7.settled_error_labels(SETTLE),
    "theta_max_abs": design("1 s 以降の姿勢角の最大値 |θ|", "largest |θ| after the first "
                            "second", "rad", "", simulated=True),
    "F": design("状態フィードバックゲイン F = [f_1, f_2, f_3] (16.23)",
                "state-feedback gain F = [f_1, f_2, f_3] (16.23)", "", "F", "vector"),
    "F_a": design("状態フィードバックゲイン [F, F_i] (16.28)",
                  "state-feedback gain [F, F_i] (16.28)", "", "F_a", "vector"),
    "F_i": design("積分器の出力 x_i に掛かるゲイン F_i (16.28)",
                  "gain F_i on the integrator output x_i (16.28)", "", "F_i"),
    "k0": design("k_0 = −C(A − BF)⁻¹B (16.24)", "k_0 = −C(A − BF)⁻¹B (16.24)", "", "k_0"),
    "P_M_dc": design("モデル P_M の直流ゲイン P_M(0)", "DC gain P_M(0) of the model P_M",
                     "", "P_M(0)"),
    "C0_dc": design("IMC フィルタの直流ゲイン C_0(0) (16.26)",
                    "DC gain C_0(0) of the IMC filter (16.26)", "", "C_0(0)"),
    "K": design("オブザーバゲイン K", "observer gain K", "", "K", "vector"),
    "observer_poles": design("オブザーバの極", "observer poles", "1/s", "", "complex_list"),
    "L0": design("L_0 = L + I/(mL) + R (16.12)", "L_0 = L + I/(mL) + R (16.12)", "m",
                 "L_0"),
    "L1": design("L_1 (16.13)", "L_1 (16.13)", "m", "L_1"),
    "omega_n": design("固有角振動数 ω_n = √(g/L_0) (16.16)",
                      "natural frequency ω_n = √(g/L_0) (16.16)", "rad/s", "\\omega_n"),
    "T": relabel("T", "車輪系の時定数 T (16.18)", "wheel loop time constant T (16.18)"),
    "A": design("状態方程式の A (16.20)", "A of the state equation (16.20)", "", "A",
                "matrix"),
    "B": design("状態方程式の B (16.20)", "B of the state equation (16.20)", "", "B",
                "vector"),
    "closed_loop_poles": relabel("closed_loop_poles", "指定極", "placed poles"),
}


def _design(law: str, values: dict[str, Any]):
    w = tw.natural_frequency(APPARATUS)
    observer = as_complex(values["observer_poles"])
    try:
        if law == "imc":
            return tw.imc_state_feedback(w, values["T"], as_complex(values["poles"]),
                                         observer, values["epsilon"], values["T_f"],
                                         APPARATUS)
        return tw.ip_state_feedback(w, values["T"], as_complex(values["poles"]), observer,
                                    values["epsilon"], APPARATUS)
    except DesignError as err:  # e.g. a pole at 0: no k_0 (16.24)
        raise ch7.design_error("poles", values["poles"], err) from None


def _builder(law: str):
    def build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
              ) -> Setup:
        d = _design(law, values)
        w, T = tw.natural_frequency(APPARATUS), values["T"]
        L_1 = tw.length_L1(APPARATUS)
        C0 = tw.imc_filter(values["epsilon"], values["T_f"])  # (16.26)
        if law == "imc":
            A, B, _C = tw.model(w, T)
            F = np.asarray(d.gains["F"]).reshape(1, 3)
            k0 = d.gains["k0"]  # (16.24) on the model: P_M(0) = 1 whatever k_0 v uses
            k0_used = tw.K0_IDENTIFIED if values["k0_source"] == "experiment" else k0
            ctrl = two_wheel_sf.controller(d.gains["F"], d.gains["K"], L_1, w, C0, dt,
                                           values["T_0"], values["rate"], k0=k0_used,
                                           model=(A - B @ F, B / k0))  # (16.25)
        else:
            ctrl = two_wheel_sf.controller(d.gains["F"], d.gains["K"], L_1, w, C0, dt,
                                           values["T_0"], values["rate"],
                                           F_i=d.gains["F_i"])
        model = two_wheel(T, APPARATUS, values["linear"], values["theta0"],
                          wheel_gain=plant["wheel_gain"])
        sensor = Sensor(offset=np.array([0.0, plant["theta_offset"]]),
                        quantization=np.array([plant["r_quantization"],
                                               plant["theta_quantization"]]),
                        noise_std=np.zeros(2), noise_seed=int(plant["noise_seed"]))
        spec = ReferenceSpec("square", values["a0"], values["omega"])  # (16.31)
        d_in = (sampled_disturbance(float(duration), float(dt)) if values["disturbance"]
                else None)

        def signals(s: SimResult) -> dict[str, np.ndarray]:
            n = len(s.t)
            d = d_in[:n, 0] if d_in is not None else np.zeros(n)
            return {"r_0": s.ref[:, 0], "r_f": s.log[:, s.log_names.index("r_f")],
                    "q": s.y[:, 0] + L_1 * s.y[:, 1], "r_wheel": s.y[:, 0],
                    "theta": s.y[:, 1], "v": s.u[:, 0], "d": d}

        def derived(s: SimResult) -> dict[str, Any]:
            return ch7.settled_errors(s, values["omega"], SETTLE, L_1, dt)

        return Setup(model, ctrl, spec.sampled(duration, dt), d, signals, sensor, d_in=d_in,
                     stability_pair=(two_wheel(T, APPARATUS, True), ctrl), derived=derived,
                     reference_spec=spec,
                     disturbance_at=10.0 if values["disturbance"] else None)
    return build


def _small_offset() -> Criterion:
    b = SMALL_OFFSET_FRACTION
    return Criterion("<=", b, Text(f"基準: 整定後の平均誤差 |r_0 − q|/a_0 ≤ {b:g} (実機条件)",
                                   f"criterion: settled mean error |r_0 − q|/a_0 ≤ {b:g} "
                                   "(apparatus)"))


_ROUNDED = Text("講義は L_0 = 0.305 m と丸めて印刷し、ω_n = 5.67 rad/s もその丸めた値から"
                "計算している。講義自身のデータ (m, M, L, R, I, J) からは (16.12) で "
                f"L_0 = {tw.length_L0(APPARATUS):.4f} m、(16.16) で "
                f"ω_n = {tw.natural_frequency(APPARATUS):.3f} rad/s。",
                "The lecture prints L_0 rounded to 0.305 m and computes ω_n = 5.67 rad/s "
                "from the rounded value; its own data (m, M, L, R, I, J) give L_0 = "
                f"{tw.length_L0(APPARATUS):.4f} m by (16.12) and ω_n = "
                f"{tw.natural_frequency(APPARATUS):.3f} rad/s by (16.16).")


_GAP = Text("双子は講義のデータから計算する。" + _ROUNDED.ja,
            "The twin computes from the data. " + _ROUNDED.en)


def _facts(law: str, with_disturbance: bool) -> tuple[Fact, ...]:
    out = (
        Fact("L0", Text("L_0 = L + I/(mL) + R = 0.305 m", "L_0 = L + I/(mL) + R = 0.305 m"),
             "(16.12), ch. 16.3", "design.L0", "0.305", "m", known_gap=_GAP),
        Fact("omega_n", Text("ω_n = √(g/L_0) = 5.67 rad/s", "ω_n = √(g/L_0) = 5.67 rad/s"),
             "(16.16), ch. 16.3", "design.omega_n", "5.67", "rad/s", known_gap=_GAP),
        Fact("L1", Text("L_1 = 0.224 m", "L_1 = 0.224 m"), "(16.13), ch. 16.3", "design.L1",
             "0.224", "m"),
        Fact("T", Text("車輪系の時定数 T = 1/ω_n = 0.176 s", "wheel loop time constant "
                       "T = 1/ω_n = 0.176 s"), "ch. 16.3", "design.T", "0.176", "s"),
    )
    if law == "imc":
        out += (
            Fact("k0", Text("(16.24) による計算値 k_0 = −5", "k_0 = −5 computed by (16.24)"),
                 "ch. 16.3", "design.k0", "−5", "", 1e-9),
            Fact("C0_dc", Text("C_0(0) = 1 (コントローラ C が積分特性を持つ条件)",
                               "C_0(0) = 1 (the controller C integrates)"), "ch. 16.2",
                 "design.C0_dc", "1", "", 1e-9),
            Fact("P_M_dc", Text("P(0) = 1 (k_0 (16.24) による)", "P(0) = 1 (by k_0 (16.24))"),
                 "ch. 16.2", "design.P_M_dc", "1", "", 1e-9),
        )
    words = (Text("良好な目標値追従性と外乱抑制特性 (実機条件)",
                  "good tracking and disturbance rejection (apparatus)")
             if with_disturbance else
             Text("良好な目標値追従性 (実機条件)", "good tracking (apparatus)"))
    return out + (Fact("small_offset", words, "ch. 16.3",
                       "abs(design.settled_error_mean/params.a0@apparatus)",
                       criterion=_small_offset()),)


_COMMON = Text(
    "二輪倒立振子 (m = 0.770 kg、M = 0.181 kg、L = 0.099 m、R = 0.028 m、I = 0.0135 kgm²、"
    "J = 1.77×10⁻⁵ kgm²) を非線形の運動方程式 (16.7), (16.8) で模擬する (線形化 (16.9), "
    "(16.10) も選べる)。車輪系は図 16.3 の補償で 1/(Ts+1) (16.18)、T = 1/ω_n。q = r + L_1 θ "
    "(16.14)、q̇ は G_1 部分系のオブザーバ (極 {−ω_n, −2ω_n}) で推定する。目標値は r_0 = "
    "0.15 sgn(sin ωt) (16.31) を速度の上限 0.2 m/s、T_0 = 0.2 s の 1 次遅れに通した r_f。"
    "|θ| が π/2 を超えると倒れたとして止める。" + _ROUNDED.ja + "「実機条件」は θ の分解能 "
    "(2048 P/R)、r の分解能 (500 P/R)、θ の零点ずれ 0.01 rad (仮定)、そして車輪系の直流ゲイン "
    f"κ = {KAPPA:.4g} (仮定: 講義の設計の F で (16.24) が実験の k_0 = −3.5 になるモデル誤差)。",
    "The two-wheeled pendulum (body m = 0.770 kg and I = 0.0135 kgm² at L = 0.099 m; "
    "wheels M = 0.181 kg and J = 1.77×10⁻⁵ kgm² of radius R = 0.028 m) follows the "
    "nonlinear equations (16.7), (16.8) (or the linearization (16.9), (16.10)). The "
    "wheels are made 1/(Ts+1) (16.18) by the loop of fig. 16.3, T = 1/ω_n. "
    "q = r + L_1 θ (16.14); q̇ is estimated by the observer of "
    "the G_1 subsystem (poles {−ω_n, −2ω_n}). The reference is r_0 = 0.15 sgn(sin ωt) "
    "(16.31) through the lag of fig. 7.5 (0.2 m/s, T_0 = 0.2 s). Beyond |θ| = π/2 the robot "
    "has fallen and the run stops. " + _ROUNDED.en + " The 'apparatus' preset adds the θ "
    "resolution (2048 P/R), the r resolution (500 P/R), a θ zero offset of 0.01 rad "
    f"(assumed) and a wheel loop DC gain κ = {KAPPA:.4g} (assumed: the model error under which "
    "(16.24) with the lecture's F gives the experiment's k_0 = −3.5).")

_HOW = {
    "imc": Text(
        "方法 (1) IMC 構造: 閉ループ極 {−1/T, −ω_n, −ε} (16.22) (ε = 0.2ω_n) に配置する "
        "v = −Fx + x_f/k_0 (16.23)、k_0 = −C(A − BF)⁻¹B (16.24)。その系を P (16.25) とし、"
        "IMC フィルタ C_0 = ((1/ε)s + 1)/(T_f s + 1)² (16.26) (T_f = 0.2 s) の零点が P の"
        "極 −ε を打ち消す。講義の実験で同定した k_0 は −3.5 (計算値 −5): k_0 を選べる。"
        f"実機条件では計算値の k_0 だと P(0) = {P0_COMPUTED_K0:.2g} となり応答が遅くなる。",
        "Method (1), IMC structure: v = −Fx + x_f/k_0 (16.23) places {−1/T, −ω_n, −ε} "
        "(16.22) (ε = 0.2ω_n), k_0 = −C(A − BF)⁻¹B (16.24); that loop is P (16.25), and the "
        "zero of the IMC filter C_0 = ((1/ε)s + 1)/(T_f s + 1)² (16.26) (T_f = 0.2 s) "
        "cancels its pole −ε. The lecture's experiment identified k_0 = −3.5 (computed: "
        "−5): k_0 is a choice. On the apparatus preset the computed k_0 leaves "
        f"P(0) = {P0_COMPUTED_K0:.2g} and a slower response. "),
    "ip": Text(
        "方法 (2) IP 型: 積分器 ẋ_i = r_f − q (16.27) を加え、v = −Fx − F_i x_i (16.28) で"
        "閉ループ極を {−1/T, −ω_n, −ε, p_1} (16.29) (p_1 = −ε = −0.2ω_n) に配置する。"
        "C_0 (16.26) を前置補償器とし、r_f の代わりに C_0 r_f を積分器に入れる。",
        "Method (2), IP type: the integrator ẋ_i = r_f − q (16.27) is added and v = −Fx − "
        "F_i x_i (16.28) places {−1/T, −ω_n, −ε, p_1} (16.29) (p_1 = −ε = −0.2ω_n); C_0 "
        "(16.26) is a prefilter: C_0 r_f enters the integrator instead of r_f. "),
}
_DISTURBANCE = Text("ω = 0.1 rad/s、v に外乱 d(t) (16.32) を加える。",
                    "ω = 0.1 rad/s, with the disturbance d(t) (16.32) added to v. ")


def _scenario(law: str, with_disturbance: bool) -> Scenario:
    figs = {("imc", False): ("16.5", "16.6"), ("imc", True): ("16.7", "16.8"),
            ("ip", False): ("16.9", "16.10"), ("ip", True): ("16.11", "16.12")}[
        (law, with_disturbance)]
    omega = 0.1 if with_disturbance else 0.2
    how = _HOW[law]
    if with_disturbance:
        how = Text(how.ja + _DISTURBANCE.ja, how.en + _DISTURBANCE.en)
    title = {"imc": Text("二輪倒立振子の IMC 構造を持つ制御系",
                         "Two-wheeled pendulum, IMC structure"),
             "ip": Text("二輪倒立振子の IP 型制御系", "Two-wheeled pendulum, IP-type loop")}[law]
    if with_disturbance:
        title = Text(title.ja + " (外乱あり)", title.en + " (with a disturbance)")
    return Scenario(
        id=f"fig{figs[0]}", figures=figs, chapter=16, plant="two_wheel",
        method="imc" if law == "imc" else "pole_placement", title=title,
        description=Text(how.ja + _COMMON.ja, how.en + _COMMON.en),
        params=_params(law, omega, with_disturbance), plant_params=PLANT_REALISM,
        signals=SIGNALS, dt=DT, duration=DURATION[omega], build=_builder(law),
        facts=_facts(law, with_disturbance), presets={"apparatus": _apparatus},
        output_signal="q", reference_signal="r_0", input_signal="v",
        design_keys=IMC_KEYS if law == "imc" else IP_KEYS, design_labels=DESIGN_LABELS,
        panel_labels=PANELS)


SCENARIOS = tuple(_scenario(law, dist) for law in ("imc", "ip") for dist in (False, True))
