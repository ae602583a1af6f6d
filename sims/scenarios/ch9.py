"""Lecture ch. 9: the ball & beam by state feedback, methods (1) and (2) (figs. 9.11–9.18),
and the calibration of its laser sensor (example 9.2, fig. 9.9).

Plant: the ball (9.1) on the beam whose drive is compensated to ``θ/u_0 = 1/s`` (9.5)
(:mod:`sims.plants.ball_beam`), nonlinear by default, the linearization (9.3) on request.
Controller (:mod:`sims.controllers.ball_beam_sf`): the IP loop of fig. 9.5 makes the drive
``1/(Ts + 1)²`` (9.6); around it ``v = −F(x − x_e)`` (9.11), (9.13) with ``F`` placing the
poles the student sets (lecture: ``{−1/T, −1/T, −μ, −μ}`` (9.12)), ``ṙ`` from the observer
(9.23), ``|v| ≤ 0.05`` so that ``|θ| ≤ 0.05`` (9.7). The reference is the square wave
(9.39) through the rate-limited lag of fig. 9.10; figs. 9.13, 9.14 are the finger push with
``r_f = 0``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import ball_beam_sf
from ..design import ball_beam as bb
from ..design.state_feedback import DesignError
from ..engine import SimResult
from ..labels import DesignLabel, design, hidden, relabel
from ..params import Param, Text
from ..plants.ball_beam import ball_beam
from ..plants.base import NOISE_SEED, Sensor, realism_param
from ..poles import as_complex
from ..references import ReferenceSpec
from .base import (
    Criterion,
    Fact,
    PresetNote,
    Scenario,
    Setup,
    Signal,
    StaticData,
    float_param,
)
from .ch7 import (
    design_error,
    poles_param,
    reference_params,
    settled_error_labels,
    settled_errors,
)

DT = 0.001  # s; ASSUMED: the Arduino Due program's sample time, as in chs. 7 and 15
DURATION = {"track": 40.0, "push": 15.0}  # s: both switches of (9.39) (15.7 s, 31.4 s)
#: "約 1 [cm] の偏差": the zero error of θ (the beam is levelled by hand) that gives it:
#: ASSUMED, 0.002 rad ≈ 0.11° (the rolling friction the lecture names too is not modelled)
THETA_OFFSET = 0.002
#: a step of r_0 through the 0.05 m/s limit (0.3 m in 6 s) has settled 10 s after the
#: switch; ASSUMED
SETTLE = 10.0
PUSH = 0.05  # m: the finger moves the ball 5 cm and lets go (fig. 9.13); ASSUMED


def drive_param(source: str) -> Param:
    """``T`` of the drive compensated to ``1/(Ts + 1)²`` (chs. 9 (1), 10, 11)."""
    return float_param("T", bb.T_DRIVE, 0.02, 2.0, "s", "駆動系の時定数 T (1/(Ts+1)²)",
                       "drive time constant T (1/(Ts+1)²)", source, log=True)


def push_params(kind: str, source: str, limit: float = 0.2) -> tuple[Param, ...]:
    """The finger push (``r(0)``, within ``±limit``) and the linear-ball toggle (9.3) every
    ball & beam scenario has."""
    return (
        float_param("push", PUSH if kind == "push" else 0.0, -limit, limit, "m",
                    "指で押したボールの初期位置 r(0)", "ball position r(0) after the push",
                    source),
        Param("linear", False, kind="bool",
              label=Text("線形化したモデル (9.3) でボールを模擬する",
                         "simulate the ball by the linearization (9.3)"), source="(9.3)"),
    )


def _params(kind: str, method: int) -> tuple[Param, ...]:
    T = bb.T_DRIVE
    source = "(9.12), ch. 9.3" if method == 1 else "(9.21), ch. 9.3"
    if method == 1:
        own = (drive_param("(9.6), ch. 9.3"),
               float_param("v_max", bb.V_MAX, 0.005, 0.5, "rad", "入力 v の制限 |v| ≤ v_max",
                           "input limit |v| ≤ v_max", "(9.7), ch. 9.3", log=True))
    else:
        own = (float_param("T_s", bb.T_SMOOTH, 0.02, 2.0, "s",
                           "目標値を C⁴ 級にするフィルタ 1/(T_s s+1)⁴ の時定数 T_s",
                           "time constant T_s of the filter 1/(T_s s+1)⁴ that makes the "
                           "reference C⁴", "(9.17), assumed", log=True),)
    return (
        poles_param("poles", bb.placed_poles(T, bb.MU), 4,
                    "状態フィードバックの極 (A − BF の固有値)",
                    "state-feedback poles (eigenvalues of A − BF)", source),
        poles_param("observer_poles", (bb.OBSERVER_POLE, bb.OBSERVER_POLE), 2,
                    "オブザーバの極 (A_b − K C_b の固有値)",
                    "observer poles (eigenvalues of A_b − K C_b)", "(9.23), ch. 9.3"),
        *own,
        *reference_params(0.15 if kind == "track" else 0.0, 0.2, 0.5, 0.05, "(9.39)",
                          "fig. 9.10"),
        *push_params(kind, "fig. 9.13" if method == 1 else "fig. 9.17"),
    )


PLANT_REALISM: tuple[Param, ...] = (
    realism_param("theta_offset", "rad", 0.02, "ビーム角 θ の零点ずれ",
                  "beam angle θ zero offset", "ch. 9.3", lo=-0.02),
    realism_param("r_noise", "m", 0.005, "ボール位置センサの雑音 (標準偏差)",
                  "ball position sensor noise (standard deviation)", "ch. 9.1"),
    NOISE_SEED,
)


def apparatus() -> dict[str, float]:
    return {"theta_offset": THETA_OFFSET}


def _signals(method: int, v_label: Text | None = None, reference: str = "(9.39)",
             lag_figure: str = "9.10") -> tuple[Signal, ...]:
    v = (Signal("v", v_label or Text("入力 v (|v| ≤ v_max)", "input v (|v| ≤ v_max)"), "rad",
                "input")
         if method == 1 else
         Signal("v", Text("入力 v = θ̈ の指令 (9.17)", "input v, the command of θ̈ (9.17)"),
                "rad/s²", "input"))
    r_f = (Text(f"目標値 r_f (図 {lag_figure})", f"reference r_f (fig. {lag_figure})")
           if method == 1 else
           Text("目標値 r_f (図 9.10 を C⁴ 級に平滑化)", "reference r_f (fig. 9.10 made C⁴)"))
    return (
        Signal("r_0", Text(f"目標値 r_0 {reference}", f"reference r_0 {reference}"), "m",
               "main", "dotted"),
        Signal("r_f", r_f, "m", "main", "dashed"),
        Signal("r", Text("ボールの位置 r", "ball position r"), "m", "main"),
        Signal("theta", Text("ビーム角 θ", "beam angle θ"), "rad", "angle"),
        v,
        Signal("u0", Text("ビームの角速度指令 u_0", "beam angular velocity command u_0"),
               "rad/s", "drive"),
    )


PANELS = {"main": Text("ボールの位置 r", "ball position r"),
          "angle": Text("ビーム角 θ", "beam angle θ"),
          "input": Text("入力 v", "input v"),
          "drive": Text("ビームの角速度指令 u_0", "beam angular velocity command u_0")}

DESIGN_KEYS = ("F", "K", "closed_loop_poles", "observer_poles", "M0", "T", "A", "B",
               "sampled_closed_loop_poles", "theta_max_abs", "settled_error_mean",
               "settled_error_rms", "tracking_error_max", "signal_bounds")


def _design_labels(method: int) -> dict:
    eq, state = ("(9.11)", "(9.9)") if method == 1 else ("(9.17)", "(9.15)")
    return {
        "F": design(f"状態フィードバックゲイン F = [f_1, f_2, f_3, f_4] {eq}",
                    f"state-feedback gain F = [f_1, f_2, f_3, f_4] {eq}", "", "F", "vector"),
        "K": design("オブザーバゲイン K (9.23)", "observer gain K (9.23)", "", "K", "vector"),
        "closed_loop_poles": relabel("closed_loop_poles", "指定極 (A − BF の固有値)",
                                     "placed poles (eigenvalues of A − BF)"),
        "observer_poles": design("オブザーバの極 (A_b − K C_b の固有値)",
                                 "observer poles (eigenvalues of A_b − K C_b)", "1/s", "",
                                 "complex_list"),
        "M0": design("M_0 = M/(J_b/R² + M)", "M_0 = M/(J_b/R² + M)", "", "M_0"),
        "T": relabel("T", "駆動系の時定数 T (9.6)", "drive time constant T (9.6)"),
        "A": design(f"状態方程式の A {state}", f"A of the state equation {state}", "", "A",
                    "matrix"),
        "B": design(f"状態方程式の B {state}", f"B of the state equation {state}", "", "B",
                    "vector"),
        "theta_max_abs": design("1 s 以降のビーム角の最大値 |θ|", "largest |θ| after the "
                                "first second", "rad", "", simulated=True),
        "tracking_error_max": design("1 s 以降の追従誤差の最大値 |r − r_f|", "largest "
                                     "tracking error |r − r_f| after the first second", "m",
                                     "", simulated=True),
        **settled_error_labels(SETTLE),
        "signal_bounds": bounds_label(),
    }


def bounds_label() -> DesignLabel:
    """``signal_bounds``: the bounds a law keeps, drawn as dashed lines on the plots."""
    return design("制御則が守る制限 (|v|、|θ|)", "bounds the law keeps (|v|, |θ|)", "", "",
                  "group", fields={"v": design("入力 v の制限", "bound on the input v", "rad"),
                                   "theta": design("ビーム角 θ の制限", "bound on the beam "
                                                   "angle θ", "rad")},
                  **hidden("グラフに破線 (±) で描く", "drawn on the plots as dashed lines (±)"))


def _design(values: dict[str, Any], method: int):
    poles, observer = as_complex(values["poles"]), as_complex(values["observer_poles"])
    try:
        if method == 1:
            return bb.method1_state_feedback(values["T"], poles, observer)
        return bb.method2_state_feedback(poles, observer)
    except DesignError as err:
        raise design_error("poles", values["poles"], err) from None


def _controller(values: dict[str, Any], d, method: int, dt: float):
    if method == 1:
        return ball_beam_sf.controller(d.gains["F"], d.gains["K"], values["T"], dt,
                                       values["T_0"], values["rate"], values["v_max"])
    return ball_beam_sf.method2_controller(d.gains["F"], d.gains["K"], dt, values["T_0"],
                                           values["rate"], values["T_s"])


def _builder(method: int):
    # method (1): |v| ≤ v_max, so |θ| ≤ v_max (9.7); method (2) bounds nothing
    bounds = (lambda values: {"v": values["v_max"], "theta": values["v_max"]}) \
        if method == 1 else None
    return builder(lambda values: _design(values, method),
                   lambda values, d, dt: _controller(values, d, method, dt), bounds)


def builder(design_of, controller_of, bounds_of=None, logged: tuple[str, ...] = (),
            derived_of=None):
    """The build of a ball & beam scenario (chs. 9–11): ``design_of(values)`` and
    ``controller_of(values, design, dt)`` give the law, ``bounds_of(values)`` the bounds it
    keeps (``{signal: bound}``, drawn on the plots as ``design.signal_bounds``), ``logged``
    the controller's logs shown as signals too, ``derived_of(values, sim)`` more derived
    keys; the plant (9.1), its sensors, the reference (9.39), (10.25), (11.14) and the
    settled errors are the same for all."""
    def build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
              ) -> Setup:
        d = design_of(values)
        if bounds_of is not None:
            d.extra["signal_bounds"] = bounds_of(values)
        ctrl = controller_of(values, d, dt)
        model = ball_beam(values["linear"], r0=values["push"])
        sensor = Sensor(offset=np.array([0.0, plant["theta_offset"]]),
                        quantization=np.zeros(2),
                        noise_std=np.array([plant["r_noise"], 0.0]),
                        noise_seed=int(plant["noise_seed"]))
        spec = ReferenceSpec("square", values["a0"], values["omega"])  # (9.39)

        def signals(s: SimResult) -> dict[str, np.ndarray]:
            return {"r_0": s.ref[:, 0], "r_f": s.log[:, s.log_names.index("r_f")],
                    "r": s.y[:, 0], "theta": s.y[:, 1],
                    "v": s.log[:, s.log_names.index("v")], "u0": s.u_applied[:, 0],
                    **{name: s.log[:, s.log_names.index(name)] for name in logged}}

        def derived(s: SimResult) -> dict[str, float | None]:
            first = int(round(1.0 / dt))
            gap = s.y[first:, 0] - s.log[first:, s.log_names.index("r_f")]
            return {**settled_errors(s, values["omega"], SETTLE, 0.0, dt),
                    "tracking_error_max": float(np.max(np.abs(gap))) if gap.size else None,
                    **(derived_of(values, s) if derived_of is not None else {})}

        return Setup(model, ctrl, spec.sampled(duration, dt), d, signals, sensor,
                     stability_pair=(ball_beam(True), ctrl), derived=derived,
                     reference_spec=spec)

    return build


def _beam_limit() -> Criterion:
    b = bb.V_MAX
    return Criterion("<=", b, Text(f"基準: 1 s 以降 |θ| ≤ {b:g} rad",
                                   f"criterion: |θ| ≤ {b:g} rad after the first second"))


def _facts(kind: str, method: int) -> tuple[Fact, ...]:
    placed = "(9.12), ch. 9.3" if method == 1 else "(9.21), ch. 9.3"
    track_fig, push_fig = ("fig. 9.11", "fig. 9.13") if method == 1 else ("fig. 9.15",
                                                                          "fig. 9.17")
    common = (
        Fact("drive_pole", Text("指定極に −1/T = −5 が含まれる", "the placed poles contain "
                                "−1/T = −5"), placed, "design.closed_loop_poles",
             "−5", "1/s", 1e-9, relation="∋"),
        Fact("ball_pole", Text("指定極に −μ = −2.5 が含まれる", "the placed poles contain "
                               "−μ = −2.5"), placed, "design.closed_loop_poles",
             "−2.5", "1/s", 1e-9, relation="∋"),
    )
    if method == 1:
        common += (
            Fact("beam_limit", Text("|v(t)| ≤ 0.05 と制限することで |θ(t)| ≤ 0.05 rad を確保"
                                    "した", "limiting |v(t)| ≤ 0.05 kept |θ(t)| ≤ 0.05 rad"),
                 "ch. 9.3, (9.7)", "design.theta_max_abs", unit="rad",
                 criterion=_beam_limit()),)
    if kind == "track":
        text = (Text("目標値が一定になるところで出力 r(t) に約 1 cm の偏差が見られる "
                     "(実機条件: θ の零点誤差)", "where the reference is constant the output "
                     "r(t) is off by about 1 cm (apparatus: θ zero error)") if method == 1
                else Text("目標値が一定のときには出力に (1) の場合と同様の偏差 (約 1 cm) が生じた "
                          "(実機条件: θ の零点誤差)", "where the reference is constant the "
                          "output is off as with method (1) (about 1 cm; apparatus: θ zero "
                          "error)"))
        return common + (Fact("offset", text, f"ch. 9.3, {track_fig}",
                              "abs(design.settled_error_mean@apparatus)", "1", "m",
                              printed_unit="cm"),)
    after = f"{SETTLE:g} s"
    return common + (
        Fact("returns", Text("ボールはほぼ元の位置に戻る", "the ball returns almost to where "
                             "it was"), f"ch. 9.3, {push_fig}",
             "abs(design.settled_error_mean)", unit="m", criterion=Criterion(
                 "<=", 0.001, Text(f"基準: {after} 以降の |r| の平均 ≤ 1 mm",
                                   f"criterion: mean |r| after {after} ≤ 1 mm"))),
        Fact("offset", Text("出力に (目標値追従と) 同程度の偏差が残った (実機条件: θ の零点誤差)",
                            "an offset of the same size (as in tracking) remained "
                            "(apparatus: θ zero error)"), f"ch. 9.3, {push_fig}",
             "abs(design.settled_error_mean@apparatus)", "1", "m", printed_unit="cm"),
    )


_PUSH_NOTE = PresetNote(Text(
    "「実機条件」(θ の零点誤差 0.002 rad) では、押されたボールは元の位置から約 1 cm ずれた所で"
    "止まる: 講義の実験の「出力に同程度の偏差が残った」であり、「ほぼ元の位置に戻る」(基準 1 mm) "
    "は零点誤差のない理想モデルについての記述。偏差は積分動作のない状態フィードバックで θ の"
    "零点誤差が平衡点をずらすために生じる。",
    "Under 'apparatus' (θ zero error 0.002 rad) the pushed ball stops about 1 cm from where "
    "it was: the lecture's experiment, 'an offset of the same size remained'; 'returns "
    "almost to where it was' (criterion 1 mm) describes the ideal model without the zero "
    "error. The offset comes from the θ zero error shifting the equilibrium of a state "
    "feedback without integral action."), ("returns",))


_HOW = {
    "track": Text("目標値 r_0 = 0.15 sgn(sin 0.2t) (9.39) を図 9.10 の 1 次遅れ (T_0 = 0.5 s、速度"
                  "の上限 0.05 m/s) に通した r_f への追従。",
                  "Tracking r_f, the square wave r_0 = 0.15 sgn(sin 0.2t) (9.39) through the "
                  "lag of fig. 9.10 (T_0 = 0.5 s, rate limit 0.05 m/s)."),
    "push": Text("r_f = 0 でボールを指で押す外乱: 押されたボールが r(0) = 0.05 m (仮定) から静止"
                 "状態で離されたとして模擬する。",
                 "The finger push with r_f = 0: the ball, pushed to r(0) = 0.05 m (assumed), "
                 "is let go at rest."),
}
_METHOD = {
    1: Text(
        " ビームの駆動系を速度フィードバックで θ/u_0 = 1/s (9.5) とし、図 9.5 の IP 制御で 1/"
        "(Ts+1)² (9.6) に補償する (T = 0.2 s)。状態 x = [r, ṙ, θ, u_1] (9.8) の状態フィードバ"
        "ック v = −F(x − x_e) (9.11)(9.13) の F を指定極 {−1/T, −1/T, −μ, −μ} = {−5, −5, −2.5"
        ", −2.5} (9.12) からアッカーマンの公式で計算し、ṙ は部分系のオブザーバ (9.23) (極 {−8"
        ", −8}) で推定する。|v| ≤ 0.05 と制限して |θ| ≤ 0.05 rad (9.7)。",
        " The beam drive is made θ/u_0 = 1/s (9.5) by velocity feedback and 1/(Ts+1)² (9.6) "
        "by the IP loop of fig. 9.5 (T = 0.2 s). The state feedback v = −F(x − x_e) "
        "(9.11)(9.13) on x = [r, ṙ, θ, u_1] (9.8) places {−1/T, −1/T, −μ, −μ} = {−5, −5, "
        "−2.5, −2.5} (9.12) by Ackermann's formula; ṙ is estimated by the subsystem's "
        "observer (9.23) (poles {−8, −8}). |v| ≤ 0.05 keeps |θ| ≤ 0.05 rad (9.7)."),
    2: Text(
        " ビームの駆動系を θ/u_0 = 1/s (9.5) とし、v を積分して u_0 = θ̇ とすることで θ̈ = v (図 "
        "9.7) に補償する。状態 x = [r, ṙ, M_0gθ, M_0gθ̇] (9.14) の制御 v = {r_f⁽⁴⁾ − F(x − x_d)}"
        "/(M_0g) (9.17)、x_d = [r_f, ṙ_f, r̈_f, r_f⁽³⁾] (9.18) で誤差は ė = (A − BF)e (9.21) に"
        "従う。F は方法 (1) と同じ指定極 {−5, −5, −2.5, −2.5} から計算し、ṙ はオブザーバ (9.23)"
        " (極 {−8, −8}) で推定する。この方法は r_f が 4 回連続微分可能 (C⁴ 級) であることを要す"
        "るが、図 9.10 の r_f は速度制限の始まりと終わりで傾きが跳ぶので C⁴ 級ではない。そこで"
        "図 9.10 の出力を 1/(T_s s+1)⁴ (T_s = 0.2 s、仮定) に通したものを r_f とし、このフィルタ"
        "の状態を x_d、その入力と状態から r_f⁽⁴⁾ を得る (入力が連続なので r_f⁽⁴⁾ も連続)。θ の振幅"
        "を抑える工夫はしていない (講義)。",
        " The beam drive θ/u_0 = 1/s (9.5) is made θ̈ = v (fig. 9.7) by integrating v into "
        "u_0 = θ̇. On the state x = [r, ṙ, M_0gθ, M_0gθ̇] (9.14) the law v = {r_f⁽⁴⁾ − F(x − "
        "x_d)}/(M_0g) (9.17), x_d = [r_f, ṙ_f, r̈_f, r_f⁽³⁾] (9.18), leaves the error ė = (A − "
        "BF)e (9.21); F places the same poles as method (1), {−5, −5, −2.5, −2.5}, and ṙ "
        "comes from the observer (9.23) (poles {−8, −8}). The method needs an r_f four times "
        "continuously differentiable (C⁴); fig. 9.10's r_f is not (its slope jumps where the "
        "rate limit starts and ends). So r_f here is fig. 9.10's output through 1/(T_s s+1)⁴ "
        "(T_s = 0.2 s, assumed): the filter's state is x_d, and its input and state give "
        "r_f⁽⁴⁾ (continuous, as the input is). Nothing limits the amplitude of θ (the "
        "lecture)."),
}
_PLANT = Text(
    "ボールは非線形の運動方程式 (9.1) で模擬する (線形化 (9.3) も選べる)。「実機条件」は θ の零点"
    "誤差 0.002 rad (仮定: 講義の約 1 cm の偏差を与える値。講義が挙げる転がり摩擦は模擬していな"
    "い)。",
    " The ball follows the nonlinear equation (9.1) (or the linearization (9.3)). The "
    "'apparatus' preset adds an error of 0.002 rad in the zero of θ (assumed: what gives the "
    "offset of about 1 cm the lecture reports; the rolling friction it also names is not "
    "modelled).")
_FIGURES = {(1, "track"): ("9.11", "9.12"), (1, "push"): ("9.13", "9.14"),
            (2, "track"): ("9.15", "9.16"), (2, "push"): ("9.17", "9.18")}
_TITLES = {
    (1, "track"): Text("ボールビーム系の状態フィードバック: 方法 (1)",
                       "Ball and beam, state feedback: method (1)"),
    (1, "push"): Text("ボールビーム系: 指で押した外乱に対する応答",
                      "Ball and beam: response to a push"),
    (2, "track"): Text("ボールビーム系の状態フィードバック: 方法 (2) (目標値の微分を使う)",
                       "Ball and beam, state feedback: method (2) (reference derivatives)"),
    (2, "push"): Text("ボールビーム系 方法 (2): 指で押した外乱に対する応答",
                      "Ball and beam, method (2): response to a push"),
}


def _scenario(kind: str, method: int) -> Scenario:
    figs = _FIGURES[method, kind]
    how, law = _HOW[kind], _METHOD[method]
    keys = DESIGN_KEYS if method == 1 else tuple(k for k in DESIGN_KEYS
                                                 if k not in ("T", "signal_bounds"))
    return Scenario(
        id=f"fig{figs[0]}", figures=figs, chapter=9, plant="ball_beam",
        method="pole_placement", title=_TITLES[method, kind],
        description=Text(how.ja + law.ja + _PLANT.ja, how.en + law.en + _PLANT.en),
        params=_params(kind, method), plant_params=PLANT_REALISM, signals=_signals(method),
        dt=DT, duration=DURATION[kind], build=_builder(method), facts=_facts(kind, method),
        presets={"apparatus": apparatus}, output_signal="r", reference_signal="r_0",
        input_signal="u0", design_keys=keys, design_labels=_design_labels(method),
        panel_labels=PANELS, preset_notes={"apparatus": _PUSH_NOTE} if kind == "push" else {},
    )


# ------------------------------------------------------------------ fig. 9.9, example 9.2

#: the printed (9.29), y = 0.664x⁴ − 1.394x³ + 0.940x² + 0.464x − 0.237: facts only
_PRINTED_9_29 = ("−0.237", "0.464", "0.940", "−1.394", "0.664")

_CALIBRATION_FIELDS = {
    "x": design("表 9.1 の電圧データ x (値/1000)", "voltage data x of table 9.1 (value/1000)",
                ""),
    "y": design("表 9.1 のデータ", "data of table 9.1", "m"),
    "x_fit": design("近似曲線の電圧データ x", "voltage data x of the fitted curve", ""),
    "y_fit": design("n 次の最小二乗近似 (9.30)", "least-squares polynomial of order n (9.30)",
                    "m"),
    "y_lecture": design("講義の設定 (n = 4、(9.29))", "the lecture's setting (n = 4, (9.29))",
                        "m"),
    "axis_x": design("電圧データ x (値/1000)", "voltage data x (value/1000)", ""),
    "axis_y": design("ボールの位置 y", "ball position y", "m"),
}


def _coefficient_label(k: int) -> DesignLabel:
    when = (Text(f"次数 n ≥ {k} のとき", f"for an order n ≥ {k}")
            if k > bb.CALIBRATION_ORDER else None)
    return design(f"多項式の係数 a_{k} (x^{k} の係数)", f"polynomial coefficient a_{k} (of x^{k})",
                  "m", f"a_{k}", simulated=True, present_when=when)


def _build_calibration(values: dict[str, Any], plant: dict[str, Any], dt: float,
                       duration: float) -> StaticData:
    d = bb.laser_calibration(int(values["order"]))
    return StaticData(d)


FIG_9_9 = Scenario(
    id="fig9.9", figures=("9.9",), chapter=9, plant="ball_beam", method="calibration",
    title=Text("レーザー距離センサの較正 (例題 9.2)", "Calibrating the laser distance sensor "
               "(example 9.2)"),
    description=Text(
        "表 9.1 のボールの位置 y [m] と電圧データ x (値/1000) の 8 組に、最小二乗法で n 次の多"
        "項式 (9.30) を当てはめる: 係数 a は正規方程式 X'Xa = X'y (9.38) の解。n = 4 が講義の "
        "(9.29)。係数は表のデータから計算しており、(9.29) の印刷された値は照合にだけ使う。次数を"
        "上げると表の点には近づくが、点の間で曲線が波打つ (n = 7 で 8 点を通る)。",
        "Fits the n-th order polynomial (9.30) by least squares to the 8 pairs of table 9.1, "
        "ball position y [m] against voltage data x (value/1000): the coefficients a solve "
        "the normal equations X'Xa = X'y (9.38). n = 4 is the lecture's (9.29). The "
        "coefficients are computed from the table's data; the printed (9.29) only checks "
        "them. A higher order comes closer to the table's points but waves between them "
        "(n = 7 passes through all 8)."),
    params=(Param("order", bb.CALIBRATION_ORDER, 1, bb.CALIBRATION_MAX_ORDER, "",
                  Text("多項式の次数 n", "polynomial order n"), kind="int",
                  source="(9.29), (9.30)"),),
    plant_params=(), signals=(), dt=DT, duration=0.0, build=_build_calibration,
    facts=tuple(
        Fact(f"a{k}", Text(f"(9.29) の x^{k} の係数は {_PRINTED_9_29[k]}",
                           f"the coefficient of x^{k} in (9.29) is {_PRINTED_9_29[k]}"),
             "(9.29), table 9.1", f"design.a{k}", _PRINTED_9_29[k], "m")
        for k in range(5)),
    kind="static", metric_keys=("stable",), reference_signal="", output_signal="", input_signal="",
    design_keys=(*(f"a{k}" for k in range(bb.CALIBRATION_MAX_ORDER + 1)),
                 "calibration_coefficients", "max_fit_error", "calibration_curve"),
    design_labels={
        **{f"a{k}": _coefficient_label(k) for k in range(bb.CALIBRATION_MAX_ORDER + 1)},
        "calibration_coefficients": design(
            "近似多項式の係数 [a_0, …, a_n]", "coefficients of the fitted polynomial [a_0, …, "
            "a_n]", "", "", "vector", simulated=True, **hidden(
                "a_0〜a_n として 1 つずつ示す", "shown one by one as a_0 … a_n",
                tuple(f"a{k}" for k in range(bb.CALIBRATION_MAX_ORDER + 1)))),
        "max_fit_error": design("表 9.1 の点での近似の最大誤差", "largest fit error at the "
                                "points of table 9.1", "m", simulated=True),
        "calibration_curve": design(
            "較正曲線: 電圧データ x に対するボールの位置 (表 9.1 の点と近似多項式、(9.29))",
            "calibration curve: ball position against voltage data x (the points of table "
            "9.1 and the fitted polynomial, (9.29))", "", "", "curve", simulated=True,
            fields=_CALIBRATION_FIELDS),
    },
)


SCENARIOS = (*(_scenario(kind, method) for method in (1, 2) for kind in ("track", "push")),
             FIG_9_9)
