"""Lecture ch. 9: the ball & beam by state feedback, method (1) (figs. 9.11–9.14).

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
from ..labels import design, relabel
from ..params import Param, Text
from ..plants.ball_beam import ball_beam
from ..plants.base import NOISE_SEED, Sensor, realism_param
from ..poles import as_complex
from ..references import ReferenceSpec
from .base import Criterion, Fact, PresetNote, Scenario, Setup, Signal, float_param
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


def _params(kind: str) -> tuple[Param, ...]:
    T = bb.T_DRIVE
    return (
        poles_param("poles", bb.method1_poles(T, bb.MU), 4,
                    "状態フィードバックの極 (A − BF の固有値)",
                    "state-feedback poles (eigenvalues of A − BF)", "(9.12), ch. 9.3"),
        poles_param("observer_poles", (bb.OBSERVER_POLE, bb.OBSERVER_POLE), 2,
                    "オブザーバの極 (A_b − K C_b の固有値)",
                    "observer poles (eigenvalues of A_b − K C_b)", "(9.23), ch. 9.3"),
        float_param("T", T, 0.02, 2.0, "s", "駆動系の時定数 T (1/(Ts+1)²)",
                    "drive time constant T (1/(Ts+1)²)", "(9.6), ch. 9.3", log=True),
        float_param("v_max", bb.V_MAX, 0.005, 0.5, "rad", "入力 v の制限 |v| ≤ v_max",
                    "input limit |v| ≤ v_max", "(9.7), ch. 9.3", log=True),
        *reference_params(0.15 if kind == "track" else 0.0, 0.2, 0.5, 0.05, "(9.39)",
                          "fig. 9.10"),
        float_param("push", PUSH if kind == "push" else 0.0, -0.2, 0.2, "m",
                    "指で押したボールの初期位置 r(0)", "ball position r(0) after the push",
                    "fig. 9.13"),
        Param("linear", False, kind="bool",
              label=Text("線形化したモデル (9.3) でボールを模擬する",
                         "simulate the ball by the linearization (9.3)"), source="(9.3)"),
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


SIGNALS = (
    Signal("r_0", Text("目標値 r_0 (9.39)", "reference r_0 (9.39)"), "m", "main", "dotted"),
    Signal("r_f", Text("目標値 r_f (図 9.10)", "reference r_f (fig. 9.10)"), "m", "main",
           "dashed"),
    Signal("r", Text("ボールの位置 r", "ball position r"), "m", "main"),
    Signal("theta", Text("ビーム角 θ", "beam angle θ"), "rad", "angle"),
    Signal("v", Text("入力 v (|v| ≤ v_max)", "input v (|v| ≤ v_max)"), "rad", "input"),
    Signal("u0", Text("ビームの角速度指令 u_0", "beam angular velocity command u_0"),
           "rad/s", "drive"),
)
PANELS = {"main": Text("ボールの位置 r", "ball position r"),
          "angle": Text("ビーム角 θ", "beam angle θ"),
          "input": Text("入力 v", "input v"),
          "drive": Text("ビームの角速度指令 u_0", "beam angular velocity command u_0")}

DESIGN_KEYS = ("F", "K", "closed_loop_poles", "observer_poles", "M0", "T", "A", "B",
               "sampled_closed_loop_poles", "theta_max_abs", "settled_error_mean",
               "settled_error_rms")
DESIGN_LABELS = {
    "F": design("状態フィードバックゲイン F = [f_1, f_2, f_3, f_4] (9.11)",
                "state-feedback gain F = [f_1, f_2, f_3, f_4] (9.11)", "", "F", "vector"),
    "K": design("オブザーバゲイン K (9.23)", "observer gain K (9.23)", "", "K", "vector"),
    "closed_loop_poles": relabel("closed_loop_poles", "指定極 (A − BF の固有値)",
                                 "placed poles (eigenvalues of A − BF)"),
    "observer_poles": design("オブザーバの極 (A_b − K C_b の固有値)",
                             "observer poles (eigenvalues of A_b − K C_b)", "1/s", "",
                             "complex_list"),
    "M0": design("M_0 = M/(J_b/R² + M)", "M_0 = M/(J_b/R² + M)", "", "M_0"),
    "T": relabel("T", "駆動系の時定数 T (9.6)", "drive time constant T (9.6)"),
    "A": design("状態方程式の A (9.9)", "A of the state equation (9.9)", "", "A", "matrix"),
    "B": design("状態方程式の B (9.9)", "B of the state equation (9.9)", "", "B", "vector"),
    "theta_max_abs": design("1 s 以降のビーム角の最大値 |θ|", "largest |θ| after the first "
                            "second", "rad", "", simulated=True),
    **settled_error_labels(SETTLE),
}


def _design(values: dict[str, Any]):
    try:
        return bb.method1_state_feedback(values["T"], as_complex(values["poles"]),
                                         as_complex(values["observer_poles"]))
    except DesignError as err:
        raise design_error("poles", values["poles"], err) from None


def _build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
           ) -> Setup:
    d = _design(values)
    ctrl = ball_beam_sf.controller(d.gains["F"], d.gains["K"], values["T"], dt,
                                   values["T_0"], values["rate"], values["v_max"])
    model = ball_beam(values["linear"], r0=values["push"])
    sensor = Sensor(offset=np.array([0.0, plant["theta_offset"]]),
                    quantization=np.zeros(2),
                    noise_std=np.array([plant["r_noise"], 0.0]),
                    noise_seed=int(plant["noise_seed"]))
    spec = ReferenceSpec("square", values["a0"], values["omega"])  # (9.39)

    def signals(s: SimResult) -> dict[str, np.ndarray]:
        return {"r_0": s.ref[:, 0], "r_f": s.log[:, s.log_names.index("r_f")],
                "r": s.y[:, 0], "theta": s.y[:, 1], "v": s.log[:, s.log_names.index("v")],
                "u0": s.u_applied[:, 0]}

    def derived(s: SimResult) -> dict[str, float | None]:
        return settled_errors(s, values["omega"], SETTLE, 0.0, dt)

    return Setup(model, ctrl, spec.sampled(duration, dt), d, signals, sensor,
                 stability_pair=(ball_beam(True), ctrl), derived=derived,
                 reference_spec=spec)


def _beam_limit() -> Criterion:
    b = bb.V_MAX
    return Criterion("<=", b, Text(f"基準: 1 s 以降 |θ| ≤ {b:g} rad",
                                   f"criterion: |θ| ≤ {b:g} rad after the first second"))


def _facts(kind: str) -> tuple[Fact, ...]:
    common = (
        Fact("drive_pole", Text("指定極に −1/T = −5 が含まれる", "the placed poles contain "
                                "−1/T = −5"), "(9.12), ch. 9.3", "design.closed_loop_poles",
             "−5", "1/s", 1e-9, relation="∋"),
        Fact("ball_pole", Text("指定極に −μ = −2.5 が含まれる", "the placed poles contain "
                               "−μ = −2.5"), "(9.12), ch. 9.3", "design.closed_loop_poles",
             "−2.5", "1/s", 1e-9, relation="∋"),
        Fact("beam_limit", Text("|v(t)| ≤ 0.05 と制限することで |θ(t)| ≤ 0.05 rad を確保した",
                                "limiting |v(t)| ≤ 0.05 kept |θ(t)| ≤ 0.05 rad"),
             "ch. 9.3, (9.7)", "design.theta_max_abs", unit="rad", criterion=_beam_limit()),
    )
    if kind == "track":
        return common + (
            Fact("offset", Text("目標値が一定になるところで出力 r(t) に約 1 cm の偏差が見られる "
                                "(実機条件: θ の零点誤差)", "where the reference is constant "
                                "the output r(t) is off by about 1 cm (apparatus: θ zero "
                                "error)"), "ch. 9.3, fig. 9.11",
                 "abs(design.settled_error_mean@apparatus)", "1", "m", printed_unit="cm"),
        )
    after = f"{SETTLE:g} s"
    return common + (
        Fact("returns", Text("ボールはほぼ元の位置に戻る", "the ball returns almost to where "
                             "it was"), "ch. 9.3, fig. 9.13", "abs(design.settled_error_mean)",
             unit="m", criterion=Criterion("<=", 0.001, Text(
                 f"基準: {after} 以降の |r| の平均 ≤ 1 mm",
                 f"criterion: mean |r| after {after} ≤ 1 mm"))),
        Fact("offset", Text("出力に (目標値追従と) 同程度の偏差が残った (実機条件: θ の零点誤差)",
                            "an offset of the same size (as in tracking) remained "
                            "(apparatus: θ zero error)"), "ch. 9.3, fig. 9.13",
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


def _scenario(kind: str) -> Scenario:
    figs = ("9.11", "9.12") if kind == "track" else ("9.13", "9.14")
    how = (Text("目標値 r_0 = 0.15 sgn(sin 0.2t) (9.39) を図 9.10 の 1 次遅れ (T_0 = 0.5 s、速度の"
                "上限 0.05 m/s) に通した r_f への追従。",
                "Tracking r_f, the square wave r_0 = 0.15 sgn(sin 0.2t) (9.39) through the lag "
                "of fig. 9.10 (T_0 = 0.5 s, rate limit 0.05 m/s).")
           if kind == "track" else
           Text("r_f = 0 でボールを指で押す外乱: 押されたボールが r(0) = 0.05 m (仮定) から静止"
                "状態で離されたとして模擬する。",
                "The finger push with r_f = 0: the ball, pushed to r(0) = 0.05 m (assumed), is "
                "let go at rest."))
    common = Text(
        " ビームの駆動系を速度フィードバックで θ/u_0 = 1/s (9.5) とし、図 9.5 の IP 制御で 1/"
        "(Ts+1)² (9.6) に補償する (T = 0.2 s)。状態 x = [r, ṙ, θ, u_1] (9.8) の状態フィードバ"
        "ック v = −F(x − x_e) (9.11)(9.13) の F を指定極 {−1/T, −1/T, −μ, −μ} = {−5, −5, −2.5"
        ", −2.5} (9.12) からアッカーマンの公式で計算し、ṙ は部分系のオブザーバ (9.23) (極 {−8"
        ", −8}) で推定する。|v| ≤ 0.05 と制限して |θ| ≤ 0.05 rad (9.7)。ボールは非線形の運動"
        "方程式 (9.1) で模擬する (線形化 (9.3) も選べる)。「実機条件」は θ の零点誤差 0.002 r"
        "ad (仮定: 講義の約 1 cm の偏差を与える値。講義が挙げる転がり摩擦は模擬していない)。",
        " The beam drive is made θ/u_0 = 1/s (9.5) by velocity feedback and 1/(Ts+1)² (9.6) "
        "by the IP loop of fig. 9.5 (T = 0.2 s). The state feedback v = −F(x − x_e) (9.11)(9.13) "
        "on x = [r, ṙ, θ, u_1] (9.8) places {−1/T, −1/T, −μ, −μ} = {−5, −5, −2.5, −2.5} (9.12) "
        "by Ackermann's formula; ṙ is estimated by the subsystem's observer (9.23) (poles "
        "{−8, −8}). |v| ≤ 0.05 keeps |θ| ≤ 0.05 rad (9.7). The ball follows the nonlinear "
        "equation (9.1) (or the linearization (9.3)). The 'apparatus' preset adds an error "
        "of 0.002 rad in the zero of θ (assumed: what gives the offset of about 1 cm the "
        "lecture reports; the rolling friction it also names is not modelled).")
    return Scenario(
        id=f"fig{figs[0]}", figures=figs, chapter=9, plant="ball_beam",
        method="pole_placement",
        title=Text("ボールビーム系の状態フィードバック: 方法 (1)" if kind == "track" else
                   "ボールビーム系: 指で押した外乱に対する応答",
                   "Ball and beam, state feedback: method (1)" if kind == "track" else
                   "Ball and beam: response to a push"),
        description=Text(how.ja + common.ja, how.en + common.en),
        params=_params(kind), plant_params=PLANT_REALISM, signals=SIGNALS, dt=DT,
        duration=DURATION[kind], build=_build, facts=_facts(kind),
        presets={"apparatus": apparatus}, output_signal="r", reference_signal="r_0",
        input_signal="u0", design_keys=DESIGN_KEYS, design_labels=DESIGN_LABELS,
        panel_labels=PANELS, preset_notes={"apparatus": _PUSH_NOTE} if kind == "push" else {},
    )


SCENARIOS = (_scenario("track"), _scenario("push"))

