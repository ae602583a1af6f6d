"""Lecture ch. 7: the inverted pendulum stabilized by state feedback (figs. 7.6–7.9).

Plant: the pendulum (7.1) on the cart of fig. 4.11 (:mod:`sims.plants.pendulum`),
nonlinear by default, the linearization (7.3) on request. Controller
(:mod:`sims.controllers.pendulum_sf`): the IP loop of fig. 7.3 makes the cart
``1/(Ts + 1)²`` (7.8); around it ``v = −Fx + v_0`` (7.31) with ``F`` placing the poles
the student sets (by Ackermann's formula, repeated poles included), ``q̇`` from the observer
(7.30), ``r_f`` the square wave (7.34) through the rate-limited lag of fig. 7.5.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._metric_passes import settled_error_pass
from ..controllers import pendulum_sf
from ..design import pendulum as pd
from ..design.state_feedback import DesignError
from ..engine import SimResult
from ..labels import design, relabel
from ..params import Param, ParamError, Text
from ..plants import cart, positioning_fit
from ..plants.base import NOISE_SEED, Sensor, realism_param
from ..plants.pendulum import cart_pendulum
from ..poles import as_complex, as_pairs
from ..references import ReferenceSpec
from .base import Criterion, Fact, Scenario, Setup, Signal, does_not_converge, float_param

DT = cart.CartParams.dt  # 1 ms, the cart's Arduino program (4.6)
DURATION = 40.0  # s: both steps of (7.34) (at 0 and π/ω = 20.9 s) and their settling; ASSUMED
THETA_RESOLUTION = 0.00677  # rad, "θ の計測の分解能は 0.00677 rad = 0.388°" (ch. 7.3)
#: θ zero offset of the 'apparatus' preset: ASSUMED (the text says only that it shifts a
#: little at every start, the pendulum being set upright by hand)
THETA_OFFSET = 0.005
#: "θ はほぼ真上に保たれ": after the first second, within a degree of upright
UPRIGHT_RAD = np.radians(1.0)
#: a step of r_0 through the 0.04 m/s rate limit (0.3 m in 7.5 s) has settled 10 s after
#: the switch; ASSUMED
SETTLE = 10.0


def poles_param(name: str, value, count: int, ja: str, en: str, source: str) -> Param:
    return Param(name, as_pairs(value), -100.0, 20.0, "1/s", Text(ja, en), kind="poles",
                 count=count, imag_max=100.0, source=source)


def _params(method: int) -> tuple[Param, ...]:
    w, T = pd.OMEGA_N, pd.T_CART
    poles = pd.method1_poles(w, T) if method == 1 else pd.method2_poles(w, T, 0.2 * w)
    return (
        poles_param("poles", poles, 4, "状態フィードバックの極 (A − BF の固有値)",
                    "state-feedback poles (eigenvalues of A − BF)",
                    "(7.22)" if method == 1 else "(7.29)"),
        *loop_params(0.15, 0.04, "(7.34)", "fig. 7.5"),
    )


def reference_params(a0: float, omega: float, T_0: float, rate: float,
                     reference_source: str, lag_source: str) -> tuple[Param, ...]:
    """``a_0``, ``ω`` of the square wave ``r_0 = a_0 sgn(sin ωt)`` and ``T_0``, the rate
    limit of the lag it goes through (figs. 7.5, 8.6, 9.10)."""
    return (
        float_param("a0", a0, 0.0, 0.3, "m", "目標値の振幅 a_0", "reference amplitude a_0",
                    reference_source),
        float_param("omega", omega, 0.01, 2.0, "rad/s", "矩形波目標値の角周波数 ω",
                    "square-wave reference frequency ω", reference_source, log=True),
        float_param("T_0", T_0, 0.01, 5.0, "s", "目標値の 1 次遅れの時定数 T_0",
                    "time constant T_0 of the reference lag", lag_source, log=True),
        float_param("rate", rate, 0.001, 2.0, "m/s", "目標値の速度の上限",
                    "reference rate limit", lag_source, log=True),
    )


def loop_params(omega: float, rate: float, reference_source: str, lag_source: str
                ) -> tuple[Param, ...]:
    """The observer, pendulum, cart, reference and initial-angle parameters ch. 7 and 8
    share (ch. 8 changes only ω and the rate limit)."""
    w, T = pd.OMEGA_N, pd.T_CART
    return (
        poles_param("observer_poles", (-w, -w), 2, "オブザーバの極 (A_u − K C_u の固有値)",
                    "observer poles (eigenvalues of A_u − K C_u)", "ch. 7.3, (7.30)"),
        float_param("omega_n", w, 1.0, 20.0, "rad/s", "振り子の固有角振動数 ω_n",
                    "pendulum natural frequency ω_n", "ch. 7.3"),
        float_param("T", T, 0.02, 2.0, "s", "台車系の時定数 T (1/(Ts+1)²)",
                    "cart time constant T (1/(Ts+1)²)", "(7.8), ch. 7.3", log=True),
        *reference_params(0.15, omega, 0.2, rate, reference_source, lag_source),
        float_param("theta0", 0.0, -0.3, 0.3, "rad", "振り子の初期角 θ(0)",
                    "initial pendulum angle θ(0)"),
        Param("linear", False, kind="bool",
              label=Text("線形化したモデル (7.3) で振り子を模擬する",
                         "simulate the pendulum by the linearization (7.3)"), source="(7.3)"),
    )


PLANT_REALISM: tuple[Param, ...] = (
    realism_param("theta_offset", "rad", 0.05, "振り子角 θ の零点ずれ",
                  "pendulum angle θ zero offset", "ch. 7.3", lo=-0.05),
    realism_param("theta_quantization", "rad", 0.05, "振り子角 θ の分解能",
                  "pendulum angle θ resolution", "ch. 7.3: 0.00677 rad"),
    cart.QUANTIZATION,
    realism_param("dead_zone", "V", 1.0, "駆動系の不感帯 |u| < d", "drive dead zone |u| < d",
                  "fig. 4.7: 0.1 V"),
    NOISE_SEED,
)


_BREAKAWAY = positioning_fit.fitted()["dead_zone_V"]  # quoted in the descriptions


def apparatus() -> dict[str, float]:
    pre = positioning_fit.apparatus_preset()
    return {"theta_offset": THETA_OFFSET, "theta_quantization": THETA_RESOLUTION,
            "quantization": pre["quantization"], "dead_zone": pre["dead_zone"]}


SIGNALS = (
    Signal("r_0", Text("目標値 r_0 (7.34)", "reference r_0 (7.34)"), "m", "main", "dotted"),
    Signal("r_f", Text("目標値 r_f (図 7.5)", "reference r_f (fig. 7.5)"), "m", "main",
           "dashed"),
    Signal("q", Text("出力 q = r + Lθ", "output q = r + Lθ"), "m", "main"),
    Signal("r_cart", Text("台車の変位 r", "cart position r"), "m", "main"),
    Signal("theta", Text("振り子角 θ", "pendulum angle θ"), "rad", "angle"),
    Signal("v0", Text("速度指令 v_0", "velocity command v_0"), "m/s", "input"),
    Signal("u", Text("ドライバ電圧 u", "driver voltage u"), "V", "voltage"),
)
PANELS = {"main": Text("出力 q と台車の変位 r", "output q and cart position r"),
          "angle": Text("振り子角 θ", "pendulum angle θ"),
          "input": Text("速度指令 v_0", "velocity command v_0"),
          "voltage": Text("ドライバ電圧 u", "driver voltage u")}

def settled_error_labels(settle: float) -> dict[str, Any]:
    """Labels of ``settled_error_mean``/``_rms`` measured ``settle`` s after each switch."""
    after_ja, after_en = f"(r_0 の切り替えから {settle:g} s 以降)", f"({settle:g} s after " \
        "each switch of r_0 onward)"
    return {"settled_error_mean": design(f"整定後の追従誤差 r_0 − q の平均 {after_ja}",
                                         f"mean tracking error r_0 − q once settled "
                                         f"{after_en}", "m", "", simulated=True),
            "settled_error_rms": design(f"整定後の追従誤差 r_0 − q の実効値 {after_ja}",
                                        f"RMS tracking error r_0 − q once settled {after_en}",
                                        "m", "", simulated=True)}


DESIGN_KEYS = ("F", "K", "v0_gain", "T_qv0", "closed_loop_poles", "observer_poles", "L",
               "omega_n", "T", "A", "B", "sampled_closed_loop_poles", "theta_max_abs",
               "settled_error_mean", "settled_error_rms")
DESIGN_LABELS = {
    "F": design("状態フィードバックゲイン F = [f_1, f_2, f_3, f_4] (7.13)",
                "state-feedback gain F = [f_1, f_2, f_3, f_4] (7.13)", "", "F", "vector"),
    "K": design("オブザーバゲイン K (7.30)", "observer gain K (7.30)", "", "K", "vector"),
    "v0_gain": design("v_0 = r_f / T_{q,v0}(0) の係数 (7.32)",
                      "factor of v_0 = r_f / T_{q,v0}(0) (7.32)", "", "1/T_{q,v_0}(0)"),
    "T_qv0": design("v_0 から q までの直流ゲイン T_{q,v0}(0) (7.33)",
                    "DC gain T_{q,v0}(0) from v_0 to q (7.33)", "", "T_{q,v_0}(0)"),
    "closed_loop_poles": relabel("closed_loop_poles", "指定極 (A − BF の固有値)",
                                 "placed poles (eigenvalues of A − BF)"),
    "observer_poles": design("オブザーバの極 (A_u − K C_u の固有値)",
                             "observer poles (eigenvalues of A_u − K C_u)", "1/s", "",
                             "complex_list"),
    "L": design("等価的な振り子長 L = g/ω_n² (7.5)", "equivalent pendulum length L = g/ω_n² "
                "(7.5)", "m", "L"),
    "omega_n": design("振り子の固有角振動数 ω_n (7.5)", "pendulum natural frequency ω_n (7.5)",
                      "rad/s", "\\omega_n"),
    "T": relabel("T", "台車系の時定数 T (7.8)", "cart time constant T (7.8)"),
    "A": design("状態方程式の A (7.11)", "A of the state equation (7.11)", "", "A", "matrix"),
    "B": design("状態方程式の B (7.11)", "B of the state equation (7.11)", "", "B", "vector"),
    "theta_max_abs": design("1 s 以降の振り子角の最大値 |θ|", "largest |θ| after the first "
                            "second", "rad", "", simulated=True),
    **settled_error_labels(SETTLE),
}


def design_error(field: str, value: Any, err: DesignError) -> ParamError:
    """A design the parameters cannot realize, as a 422 naming ``field``."""
    return ParamError([{"loc": ["params", field], "field": field, "value": value,
                        "msg": f"params.{field}: {err}", "allowed": {"when": str(err)}}])


def _design(values: dict[str, Any]):
    try:
        return pd.pendulum_state_feedback(values["omega_n"], values["T"],
                                          as_complex(values["poles"]),
                                          as_complex(values["observer_poles"]))
    except DesignError as err:  # e.g. a pole at 0: no v_0 reaches r_f (7.32)
        raise design_error("poles", values["poles"], err) from None


def controller_for(values: dict[str, Any], d, dt: float, **law: Any):
    """The step of :mod:`~sims.controllers.pendulum_sf` for ``d``'s gains, observer ``K``,
    the reference lag of ``values``; ``law`` picks ch. 8's (``F_i``, ``model``)."""
    w = values["omega_n"]
    A_u, B_u, C_u = pd.pendulum_subsystem(w)
    return pendulum_sf.controller(np.asarray(d.gains["F"]), law.pop("v0_gain", 0.0), A_u,
                                  B_u, C_u, np.asarray(d.gains["K"]), pd.pendulum_length(w),
                                  values["T"], dt, values["T_0"], values["rate"], **law)


def pendulum_setup(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float,
                   d, ctrl, logs: Mapping[str, str] | None = None,
                   settle: float = SETTLE) -> Setup:
    """The cart and pendulum (nonlinear or (7.3)) behind ``ctrl``, the θ sensor of the
    realism settings, the square wave (7.34)/(8.12); ``logs`` maps plotted signals to the
    controller's logs (by default ``r_f``). ``settle`` is how long after each switch of
    ``r_0`` the response counts as settled for ``settled_error_mean``/``_rms``."""
    L = pd.pendulum_length(values["omega_n"])
    model = cart_pendulum(L, pd.G, values["linear"], dead_zone_V=plant["dead_zone"],
                          theta0=values["theta0"])
    ideal = cart_pendulum(L, pd.G, True)
    sensor = Sensor(offset=np.array([0.0, plant["theta_offset"], 0.0]),
                    quantization=np.array([plant["quantization"], plant["theta_quantization"],
                                           0.0]),
                    noise_std=np.zeros(3), noise_seed=int(plant["noise_seed"]))
    spec = ReferenceSpec("square", values["a0"], values["omega"])  # (7.34), (8.12)

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        logged = {name: s.log[:, s.log_names.index(log)]
                  for name, log in (logs or {"r_f": "r_f"}).items()}
        return {"r_0": s.ref[:, 0], **logged, "q": s.y[:, 0] + L * s.y[:, 1],
                "r_cart": s.y[:, 0], "theta": s.y[:, 1], "v0": s.u_applied[:, 0],
                "u": s.y[:, 2]}

    def derived(s: SimResult) -> dict[str, float]:
        return settled_errors(s, values["omega"], settle, L, dt)

    return Setup(model, ctrl, spec.sampled(duration, dt), d, signals, sensor,
                 stability_pair=(ideal, ctrl), derived=derived, reference_spec=spec)


def settled_errors(s: SimResult, omega: float, settle: float, L: float, dt: float
                   ) -> dict[str, float | None]:
    """``theta_max_abs`` after the first second, and the mean and RMS of ``r_0 − q``
    (``q = y_0 + L y_1``) once ``settle`` seconds have passed after each switch of the
    square wave ``r_0 = a_0 sgn(sin ωt)`` (at ``kπ/ω``)."""
    first = int(round(1.0 / dt))  # after the first second
    n, total, square, peak = settled_error_pass(s.t, s.ref, s.y, L, np.pi / omega, settle,
                                                first)
    return {"theta_max_abs": float(peak) if len(s.t) > first else None,
            "settled_error_mean": float(total / n) if n else None,
            "settled_error_rms": float(np.sqrt(square / n)) if n else None}


def _build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
           ) -> Setup:
    d = _design(values)
    ctrl = controller_for(values, d, dt, v0_gain=d.gains["v0_gain"])
    return pendulum_setup(values, plant, dt, duration, d, ctrl)


def upright() -> Criterion:
    b = float(UPRIGHT_RAD)
    return Criterion("<=", b, Text(f"基準: 1 s 以降 |θ| ≤ {b:.4f} rad (1°)",
                                   f"criterion: |θ| ≤ {b:.4f} rad (1°) after the first second"))


def _common_facts() -> tuple[Fact, ...]:
    return (
        Fact("L", Text("等価的な振り子長 L = g/ω_n² = 0.254 m", "equivalent pendulum length "
                       "L = g/ω_n² = 0.254 m"), "ch. 7.3", "design.L", "0.254", "m"),
        Fact("cart_pole", Text("指定極に台車系の極 −1/T = −5 が含まれる", "the placed poles "
                               "contain the cart's −1/T = −5"), "(7.22), (7.29)",
             "design.closed_loop_poles", "−5", "1/s", 1e-9, relation="∋"),
        Fact("pendulum_pole", Text("指定極に −ω_n = −6.22 が含まれる", "the placed poles "
                                   "contain −ω_n = −6.22"), "(7.22), (7.29)",
             "design.closed_loop_poles", "−6.22", "1/s", 1e-9, relation="∋"),
        Fact("upright", Text("θ はほぼ真上に保たれ、系は良好に安定化されている",
                             "θ is kept almost upright: the loop is well stabilized"),
             "ch. 7.3, figs. 7.7, 7.9", "design.theta_max_abs", unit="rad",
             criterion=upright()),
        Fact("offset", Text("積分特性がないため、θ の基準点のずれで q(t) に追従誤差が残る "
                            "(実機条件)", "without integral action the θ zero offset leaves a "
                            "tracking error in q(t) (apparatus)"), "ch. 7.3, figs. 7.6, 7.8",
             "abs(metrics.steady_state_error/params.a0@apparatus)",
             criterion=does_not_converge()),
    )


def _scenario(method: int) -> Scenario:
    figs = ("7.6", "7.7") if method == 1 else ("7.8", "7.9")
    extra: tuple[Fact, ...] = ()
    if method == 2:
        extra = (Fact("slow_pole", Text("4 番目の極は −0.2ω_n = −1.244", "the fourth pole is "
                                        "−0.2ω_n = −1.244"), "ch. 7.3",
                      "design.closed_loop_poles", "−1.244", "1/s", 1e-9, relation="∋"),)
    how = (Text("方法 (1): 部分系の最適レギュレータ (7.14)–(7.21) の極 {−ω_n, −ω_n} を使い、"
                "指定極 {−1/T, −1/T, −ω_n, −ω_n} = {−5, −5, −6.22, −6.22} (7.22)。",
                "Method (1): the poles {−ω_n, −ω_n} of the subsystem's LQR (7.14)–(7.21), "
                "placed poles {−1/T, −1/T, −ω_n, −ω_n} = {−5, −5, −6.22, −6.22} (7.22).")
           if method == 1 else
           Text("方法 (2): 不安定モードだけを −ε = −0.2ω_n に移し (7.23)–(7.28)、指定極 "
                "{−1/T, −1/T, −ω_n, −ε} = {−5, −5, −6.22, −1.244} (7.29)。講義では 4 番目の極を "
                "−0.1ω_n にすると q が振動的になり、さらに 0 に近づけると実機では不安定になった。",
                "Method (2): only the unstable mode is moved, to −ε = −0.2ω_n (7.23)–(7.28); "
                "placed poles {−1/T, −1/T, −ω_n, −ε} = {−5, −5, −6.22, −1.244} (7.29). In the "
                "lecture a fourth pole at −0.1ω_n made q oscillate, and nearer 0 the "
                "apparatus went unstable."))
    common = Text(
        " F は指定極からアッカーマンの公式で計算する (重根も可)。q̇ は部分系のオブザーバ (7.30) "
        "(極 {−ω_n, −ω_n}) で推定し、v = −Fx + v_0 (7.31)、v_0 = r_f/T_{q,v0}(0) (7.32)。"
        "目標値は r_0 = 0.15 sgn(sin 0.15t) (7.34) を図 7.5 の速度制限 0.04 m/s、T_0 = 0.2 s の "
        "1 次遅れに通した r_f。振り子は非線形の運動方程式 (7.1) で模擬する (線形化 (7.3) も"
        "選べる)。|θ| が π/2 を超えると振り子は倒れたとして止める。「実機条件」は θ の分解能 "
        "0.00677 rad、θ の零点ずれ 0.005 rad (仮定)、エンコーダの分解能と駆動系の不感帯 "
        f"(第 5 章の「実機条件」で一度だけ合わせた静止摩擦 約 {_BREAKAWAY:.3f} V。振り子の模型には"
        "走行中に摩擦が下がる効果はない)。",
        " F is computed from the poles by Ackermann's formula (repeated poles work). q̇ is "
        "estimated by the subsystem's observer (7.30) (poles {−ω_n, −ω_n}); v = −Fx + v_0 "
        "(7.31), v_0 = r_f/T_{q,v0}(0) (7.32). The reference is r_0 = 0.15 sgn(sin 0.15t) "
        "(7.34) through the rate-limited lag of fig. 7.5 (0.04 m/s, T_0 = 0.2 s). The "
        "pendulum follows the nonlinear equation (7.1) (or the linearization (7.3)); beyond "
        "|θ| = π/2 it has fallen and the run stops. The 'apparatus' preset adds the θ "
        "resolution 0.00677 rad, a zero offset of θ of 0.005 rad (assumed), the encoder "
        "resolution and the drive dead zone (ch. 5's breakaway friction, fitted once for its "
        f"'apparatus' preset: about {_BREAKAWAY:.3f} V; "
        "the pendulum's model has no friction that falls "
        "once the cart moves).")
    return Scenario(
        id=f"fig{figs[0]}", figures=figs, chapter=7, plant="cart_pendulum",
        method="pole_placement",
        title=Text(f"倒立振子の状態フィードバック: 方法 ({method})",
                   f"Inverted pendulum, state feedback: method ({method})"),
        description=Text(how.ja + common.ja, how.en + common.en),
        params=_params(method), plant_params=PLANT_REALISM, signals=SIGNALS, dt=DT,
        duration=DURATION, build=_build, facts=_common_facts() + extra,
        presets={"apparatus": apparatus}, output_signal="q", reference_signal="r_0",
        input_signal="v0", design_keys=DESIGN_KEYS, design_labels=DESIGN_LABELS,
        panel_labels=PANELS,
    )


SCENARIOS = (_scenario(1), _scenario(2))
