"""Lecture ch. 11: integral action for the ball & beam under ``|v| ≤ a`` (figs. 11.7–11.23).

Three controllers around ch. 10's compensated drive (:mod:`sims.controllers.ball_beam_sf`):

- the IP type (11.4)–(11.9): ``v = sat(−Fx − F_i x_i, a)``, ``F_a`` placing ``{−5, −5, −4,
  −4, −1}``; its stability is not guaranteed once ``v`` saturates (a push that keeps it
  saturated long enough makes it unstable, as the lecture reports);
- IMC (fig. 11.5) around the maximum-speed law (10.22): ``C_0`` the rate-limited lag (fig.
  11.13, ``T_f = 0.5``, 0.05 m/s), ``P_M`` the same law on the model (10.2);
- the modified IMC (fig. 11.20): ``sat(r − r_M, 0.02)`` in the feedback path.

Plant, sensors and realism are ch. 9's; the θ zero error of the apparatus preset is ch. 10's
(integral action removes the offset it causes).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers import ball_beam_sf
from ..design import ball_beam as bb
from ..design import saturating as sd
from ..design.state_feedback import DesignError
from ..engine import SimResult
from ..labels import design, relabel
from ..params import Param, Text
from ..poles import as_complex
from . import ch9, ch10
from .base import Criterion, Fact, Scenario, Signal, float_param
from .ch7 import design_error, poles_param, reference_params

A = sd.A_LIMIT
PUSH_RANGE = 0.4  # m: up to the push that drives the IP type unstable (the beam: ±0.5 m)
V_SIGNAL = Text("入力 v (|v| ≤ a)", "input v (|v| ≤ a)")


def _common(kind: str) -> tuple[Param, ...]:
    return (
        float_param("a", A, 0.005, 0.2, "rad", "ビーム角の制限 |θ| ≤ a (|v| ≤ a)",
                    "beam angle limit |θ| ≤ a (|v| ≤ a)", "(11.2), ch. 11.3", log=True),
        poles_param("observer_poles", (sd.OBSERVER_POLE, sd.OBSERVER_POLE), 2,
                    "オブザーバの極 (A_o − K C_o の固有値)",
                    "observer poles (eigenvalues of A_o − K C_o)", "ch. 11.3"),
        ch9.drive_param("(11.1), ch. 11.3"),
    )


def _tail(kind: str) -> tuple[Param, ...]:
    return ch9.push_params(kind, "figs. 11.10, 11.17, 11.21", PUSH_RANGE)


def _params(kind: str, family: str) -> tuple[Param, ...]:
    a0 = 0.15 if kind == "track" else 0.0
    if family == "ip":
        return (
            poles_param("poles", sd.ip_poles(bb.T_DRIVE), 5,
                        "状態フィードバックの極 (A_a − B_a F_a の固有値)",
                        "state-feedback poles (eigenvalues of A_a − B_a F_a)", "ch. 11.3"),
            *_common(kind), *reference_params(a0, 0.2, 0.5, 0.05, "(11.14)", "fig. 11.6"),
            *_tail(kind))
    own = (
        float_param("v_max", sd.V_MAX, 0.005, 2.0, "m/s", "ボールの最大速度 v_max",
                    "largest ball speed v_max", "(10.21), ch. 11.3", log=True),
        float_param("f_1", sd.F_1, 0.05, 50.0, "1/s", "設計パラメータ f_1 (> 0)",
                    "design parameter f_1 (> 0)", "(10.21), ch. 11.3", log=True),
        *reference_params(a0, 0.2, 0.5, 0.05, "(11.14)", "fig. 11.13")[:2],
        float_param("T_f", sd.IMC_T_F, 0.01, 5.0, "s", "IMC フィルタ C_0 の時定数 T_f",
                    "time constant T_f of the IMC filter C_0", "fig. 11.13, ch. 11.3",
                    log=True),
        float_param("rate", sd.IMC_RATE, 0.001, 2.0, "m/s", "IMC フィルタ C_0 の速度の上限",
                    "rate limit of the IMC filter C_0", "fig. 11.13", log=True),
    )
    if family == "modified":
        own += (float_param("feedback_limit", sd.IMC_FEEDBACK_LIMIT, 0.001, 0.5, "m",
                            "IMC のフィードバック経路の飽和 |r − r_M| ≤", "saturation in the "
                            "IMC feedback path |r − r_M| ≤", "fig. 11.20", log=True),)
    return (*_common(kind), *own, *_tail(kind))


def _design(values: dict[str, Any], family: str):
    observer = as_complex(values["observer_poles"])
    try:
        if family == "ip":
            return sd.ip_state_feedback(values["T"], values["a"],
                                        as_complex(values["poles"]), observer)
        d = sd.saturating_design("max_speed", values["T"], values["a"], observer,
                                 f_0=sd.max_speed_f0(values["a"], values["v_max"]),
                                 f_1=values["f_1"])
    except DesignError as err:
        field = "poles" if family == "ip" else "v_max"
        raise design_error(field, values[field], err) from None
    d.extra["T_f"] = values["T_f"]
    return d


def _controller(values: dict[str, Any], d, family: str, dt: float):
    g = d.gains
    if family == "ip":
        return ball_beam_sf.ip_controller(g["F"], g["F_i"], g["K"], values["T"], dt,
                                          values["T_0"], values["rate"], values["a"])
    limit = values["feedback_limit"] if family == "modified" else None
    return ball_beam_sf.imc_controller(g["S_u"], g["K"], values["T"], dt, values["T_f"],
                                       values["rate"], values["a"], g["f0"], g["f1"], limit)


def _undershoot(values: dict[str, Any], s: SimResult) -> dict[str, float | None]:
    """How far the pushed ball passes its place to the other side (ch. 11.3)."""
    push = values["push"]
    if push == 0.0 or not len(s.t):
        return {"undershoot": None}
    return {"undershoot": float(max(0.0, np.max(-np.sign(push) * s.y[:, 0])))}


def _signals(family: str) -> tuple[Signal, ...]:
    base = ch9._signals(1, V_SIGNAL, "(11.14)", "11.6")
    if family == "ip":
        return base
    r_f = Signal("r_f", Text("IMC フィルタの出力 x_f (P の入力)", "IMC filter output x_f (the "
                             "input of P)"), "m", "main", "dashed")
    r_M = Signal("r_M", Text("モデル P_M の出力 r_M", "model output r_M of P_M"), "m", "main",
                 "dotted")
    return tuple(r_f if s.name == "r_f" else s for s in base) + (r_M,)


DESIGN_KEYS = ("F_a", "F", "F_i", "S_u", "K", "F_u", "f0", "f1", "T_f", "closed_loop_poles",
               "observer_poles", "a", "M0", "T", "S", "A", "B", "sampled_closed_loop_poles",
               "theta_max_abs", "settled_error_mean", "settled_error_rms",
               "tracking_error_max", "signal_bounds", "undershoot")


def _design_labels(family: str) -> dict:
    labels = {**ch10._design_labels("max_speed")}
    labels.update({
        "F_a": design("状態フィードバックゲイン F_a = [F, F_i] (11.9)",
                      "state-feedback gain F_a = [F, F_i] (11.9)", "", "F_a", "vector"),
        "F": design("F = [f_1, f_2, f_3, f_4] (11.9)", "F = [f_1, f_2, f_3, f_4] (11.9)", "",
                    "F", "vector"),
        "F_i": design("積分ゲイン F_i = f_5 (11.9)", "integral gain F_i = f_5 (11.9)", "",
                      "F_i"),
        "T_f": design("IMC フィルタ C_0 の時定数 T_f", "time constant T_f of the IMC filter "
                      "C_0", "s", "T_f"),
        "undershoot": design("アンダーシュート (押した側と反対へ行き過ぎた距離)", "undershoot "
                             "(how far the ball passes to the other side)", "m", "",
                             simulated=True, present_when=Text("押した外乱のとき",
                                                               "for a push")),
    })
    if family == "ip":
        labels.update({
            "closed_loop_poles": relabel("closed_loop_poles", "指定極 (A_a − B_a F_a の固有値)",
                                         "placed poles (eigenvalues of A_a − B_a F_a)"),
            "A": design("状態方程式の A_a (11.6)", "A_a of the state equation (11.6)", "",
                        "A_a", "matrix"),
            "B": design("状態方程式の B_a (11.6)", "B_a of the state equation (11.6)", "",
                        "B_a", "vector"),
        })
    return labels


def _facts(kind: str, family: str) -> tuple[Fact, ...]:
    fig = {("ip", "track"): "fig. 11.8", ("ip", "push"): "fig. 11.11",
           ("imc", "track"): "fig. 11.15", ("imc", "push"): "fig. 11.18",
           ("modified", "push"): "fig. 11.22"}[family, kind]
    out: list[Fact] = [Fact(
        "theta_within_a", Text("|v| ≤ a と制限して |θ(t)| ≤ a = 0.05 rad",
                               "limiting |v| ≤ a keeps |θ(t)| ≤ a = 0.05 rad"),
        f"(11.2), {fig}", "design.theta_max_abs", unit="rad", criterion=ch10._within_a())]
    if family == "ip":
        out += [Fact(f"pole_{abs(p):g}", Text(f"指定極に {p:g} が含まれる",
                                               f"the placed poles contain {p:g}"),
                     "ch. 11.3", "design.closed_loop_poles", f"{p:g}".replace("-", "−"),
                     "1/s", 1e-9, relation="∋") for p in (-5.0, -4.0, -1.0)]
    if kind == "track":
        out.append(Fact("offset", Text("目標値が一定になるところでは偏差が 1 mm 程度 (以下) に抑え"
                                       "られている (実機条件: θ の零点誤差)", "where the "
                                       "reference is constant the offset is held to about "
                                       "1 mm (apparatus: θ zero error)"),
                        f"ch. 11.3, {fig}", "abs(design.settled_error_mean@apparatus)", "1",
                        "m", relation="<=", printed_unit="mm"))
    else:
        out.append(Fact("undershoot", Text("外乱応答にアンダーシュート (ボールが元の位置を通り過ぎ"
                                           "て反対方向に移動すること) が見られた", "the response "
                                           "to the push undershoots (the ball passes its "
                                           "place to the other side)"),
                        f"ch. 11.3, {fig}", "design.undershoot", unit="m",
                        criterion=Criterion(">=", 0.005, Text(
                            "基準: アンダーシュート ≥ 5 mm", "criterion: undershoot ≥ 5 mm"))))
        out.append(Fact("returns", Text("定常偏差は小さく抑えられている", "the steady offset is "
                                        "held small"), f"ch. 11.3, {fig}",
                        "abs(design.settled_error_mean@apparatus)", "1", "m", relation="<=",
                        printed_unit="mm"))
    return tuple(out)


_HOW = {"track": Text("目標値 r_0 = 0.15 sgn(sin 0.2t) (11.14) への追従。",
                      "Tracking r_0 = 0.15 sgn(sin 0.2t) (11.14)."),
        "push": Text("r_0 = 0 でボールを指で押す外乱: 押されたボールが r(0) = 0.05 m (仮定) から"
                     "静止状態で離されたとして模擬する。", "The finger push with r_0 = 0: the "
                     "ball, pushed to r(0) = 0.05 m (assumed), is let go at rest.")}
_LAW = {
    "ip": Text(
        " 駆動系を 1/(Ts+1)² に補償し (11.1)、偏差の積分 ẋ_i = r_f − r (11.4) を加えた IP 型 "
        "v = sat(−Fx − F_i x_i, a) (11.8)。F_a = [F, F_i] は指定極 {−5, −5, −4, −4, −1} から"
        "計算する。r_f は図 11.6 の 1 次遅れ (T_0 = 0.5 s、0.05 m/s)。線形制御を飽和させただけな"
        "ので、v が長く飽和すると (大きく押す: r(0) ≈ 0.25 m 以上) リセットワインドアップで不安"
        "定になる。極を速くすると不安定になりやすい。",
        " The drive compensated to 1/(Ts+1)² (11.1), the error integral ẋ_i = r_f − r "
        "(11.4) added: the IP type v = sat(−Fx − F_i x_i, a) (11.8), F_a = [F, F_i] placing "
        "{−5, −5, −4, −4, −1}; r_f is the lag of fig. 11.6 (T_0 = 0.5 s, 0.05 m/s). It is "
        "the linear law saturated: when v stays saturated long (a large push, r(0) ≈ 0.25 m "
        "or more) reset windup makes it unstable, the sooner the faster its poles."),
    "imc": Text(
        " 第 10 章の最大速度を考慮した飽和制御則 (10.22) (v_max = 0.1 m/s、f_1 = 2) の閉ループ "
        "P に IMC 構造 (図 11.5) を加える: x_f = C_0(r_0 − (r − r_M))、C_0 は速度の上限 0.05 m/s"
        " の 1 次遅れ (図 11.13、T_f = 0.5 s)、モデル P_M は同じ制御則をモデル (10.2) に施した"
        "もので、その状態はコントローラ内で計算する。平衡点近くで積分特性を持つ (11.12)"
        "(11.13)。押した外乱に対しても安定だが、P_M に外乱が入らないためアンダーシュートが大きい。",
        " IMC (fig. 11.5) around P, ch. 10's loop with the maximum-speed law (10.22) (v_max "
        "= 0.1 m/s, f_1 = 2): x_f = C_0(r_0 − (r − r_M)), C_0 the lag limited to 0.05 m/s "
        "(fig. 11.13, T_f = 0.5 s), the model P_M the same law on the model (10.2), its state "
        "computed in the controller. Near the equilibrium the controller integrates "
        "(11.12)(11.13). Stable under pushes that saturate v, but the disturbance never "
        "enters P_M, hence a large undershoot."),
}
_LAW["modified"] = Text(
    _LAW["imc"].ja + "IMC のフィードバック経路に飽和 (振幅制限 0.02 m) を入れた修正 IMC 構造"
    " (図 11.20): 大きな外乱ではフィードバックを絞って IMC を弱め、アンダーシュートを抑える。",
    _LAW["imc"].en + " The modified IMC puts a saturation (0.02 m) in the IMC feedback path "
    "(fig. 11.20): under a large disturbance less is fed back, the IMC is weakened and the "
    "undershoot held smaller.")
_FIGURES = {("ip", "track"): ("11.7", "11.8", "11.9"), ("ip", "push"): ("11.10", "11.11",
                                                                        "11.12"),
            ("imc", "track"): ("11.14", "11.15", "11.16"),
            ("imc", "push"): ("11.17", "11.18", "11.19"),
            ("modified", "push"): ("11.21", "11.22", "11.23")}
_TITLES = {
    ("ip", "track"): Text("ボールビーム系: 飽和のある IP 型制御系", "Ball and beam: the "
                          "saturated IP type"),
    ("ip", "push"): Text("ボールビーム系: 飽和のある IP 型制御系、指で押した外乱", "Ball and "
                         "beam: the saturated IP type, a push"),
    ("imc", "track"): Text("ボールビーム系: 飽和制御則と IMC 構造", "Ball and beam: the "
                           "saturating law with IMC"),
    ("imc", "push"): Text("ボールビーム系: 飽和制御則と IMC 構造、指で押した外乱", "Ball and "
                          "beam: the saturating law with IMC, a push"),
    ("modified", "push"): Text("ボールビーム系: 修正 IMC 構造、指で押した外乱", "Ball and beam: "
                               "the modified IMC, a push"),
}
def _scenario(kind: str, family: str) -> Scenario:
    figs = _FIGURES[family, kind]
    drop = {"ip": ("S_u", "F_u", "f0", "f1", "T_f", "S"),
            "imc": ("F_a", "F", "F_i"), "modified": ("F_a", "F", "F_i")}[family]
    keys = tuple(k for k in DESIGN_KEYS if k not in drop
                 and not (kind == "track" and k == "undershoot"))
    return Scenario(
        id=f"fig{figs[0]}", figures=figs, chapter=11, plant="ball_beam",
        method="ip" if family == "ip" else "imc", title=_TITLES[family, kind],
        description=Text(_HOW[kind].ja + _LAW[family].ja + ch10._PLANT.ja,
                         _HOW[kind].en + _LAW[family].en + ch10._PLANT.en),
        params=_params(kind, family), plant_params=ch9.PLANT_REALISM,
        signals=_signals(family), dt=ch9.DT, duration=ch9.DURATION[kind] + (
            15.0 if kind == "push" else 0.0),
        build=ch9.builder(lambda values: _design(values, family),
                          lambda values, d, dt: _controller(values, d, family, dt),
                          lambda values: {"v": values["a"], "theta": values["a"]},
                          () if family == "ip" else ("r_M",),
                          _undershoot if kind == "push" else None),
        facts=_facts(kind, family), presets={"apparatus": ch10.apparatus},
        output_signal="r", reference_signal="r_0", input_signal="u0", design_keys=keys,
        design_labels=_design_labels(family), panel_labels=ch9.PANELS,
    )


SCENARIOS = tuple(_scenario(kind, family)
                  for family, kind in (("ip", "track"), ("ip", "push"), ("imc", "track"),
                                       ("imc", "push"), ("modified", "push")))
