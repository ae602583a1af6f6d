"""Lecture ch. 8: integral action for the inverted pendulum (figs. 8.7–8.12).

The plant and the compensated cart are ch. 7's (:mod:`.ch7`). Two ways to make the
controller integrate the error ``r_f − q``:

- the IP type (figs. 8.3, 8.7–8.10): the state augmented with ``x_i = ∫ (r_f − q) dt``
  (8.2)–(8.5) and ``v = −F_a x_a`` (8.6), (8.7), ``F_a`` placing five poles (fig. 8.7) or
  minimizing ``J = ∫ (x_i² + v²) dt`` (8.13) (fig. 8.9: the weights are the student's
  ``Q``, ``R``, the poles come from the Riccati solution);
- the IMC structure (fig. 8.5, figs. 8.11, 8.12): the loop of ch. 7 method (1) is ``P``
  (8.8), its model ``P_M`` runs in the controller, ``C_0`` is the rate-limited lag with
  ``C̄_0(0) = 1`` (8.10), so ``C`` (8.11) has a pole at 0.

The reference is ``r_0 = 0.15 sgn(sin 0.2t)`` (8.12), through the lag of fig. 8.6 (rate
limit 1 m/s, ``T_0 = 0.2`` s) for the IP type, directly (``r_f = r_0``) for the IMC.
"""

from __future__ import annotations

from typing import Any

from ..design import pendulum as pd
from ..design.state_feedback import DesignError
from ..labels import design, hidden, relabel
from ..params import Param, Text
from ..poles import as_complex
from . import ch7
from .base import Criterion, Fact, Scenario, Setup, Signal, float_param

DURATION = 40.0  # s: the steps of (8.12) at 0, π/ω = 15.7 s and 31.4 s; ASSUMED
#: the IP type settles in 4.2 s (2 % band) at the lecture's poles: settled 5 s after each
#: switch of r_0; ASSUMED
SETTLE = 5.0
#: "偏差を小さく抑えており": once settled, the mean of r_0 − q stays within this fraction
#: of a_0 in the apparatus preset (ch. 7's loop leaves about 9 %); ASSUMED reading
SMALL_OFFSET_FRACTION = 0.02

Q_ENTRIES = ("q", "q̇", "r", "u_1", "x_i")  # x_a of (8.3)


def _ip_params(law: str) -> tuple[Param, ...]:
    w, T = pd.OMEGA_N, pd.T_CART
    if law == "lqr":
        head: tuple[Param, ...] = (
            Param("Q", [0.0, 0.0, 0.0, 0.0, 1.0], 0.0, 1e4, "",
                  Text("状態の重み Q (対角成分 q_1, …, q_5、x_a = [q, q̇, r, u_1, x_i])",
                       "state weights Q (diagonal q_1, …, q_5, x_a = [q, q̇, r, u_1, x_i])"),
                  kind="diag", count=5, entries=Q_ENTRIES, log=True, log_min=1e-4,
                  source="(8.13)"),
            float_param("R", 1.0, 1e-4, 1e4, "", "入力の重み R", "input weight R", "(8.13)",
                        log=True),
        )
    elif law == "imc":
        head = (ch7.poles_param("poles", pd.method1_poles(w, T), 4,
                                "状態フィードバックの極 (A − BF の固有値)",
                                "state-feedback poles (eigenvalues of A − BF)", "ch. 8.3"),)
    else:
        head = (ch7.poles_param("poles", pd.ip_type_poles(w, T, 0.2 * w), 5,
                                "IP 型制御系の極 (A_a − B_a F_a の固有値)",
                                "poles of the IP-type loop (eigenvalues of A_a − B_a F_a)",
                                "ch. 8.3"),)
    return head + ch7.loop_params(0.2, 1.0, "(8.12)", "fig. 8.6")


def _design(law: str, values: dict[str, Any]):
    w, T = values["omega_n"], values["T"]
    observer = as_complex(values["observer_poles"])
    try:
        if law == "lqr":
            return pd.ip_type_lqr(w, T, values["Q"], values["R"], observer)  # (8.13)
        if law == "imc":
            return pd.imc_state_feedback(w, T, as_complex(values["poles"]), observer)
        return pd.ip_type_state_feedback(w, T, as_complex(values["poles"]), observer)
    except DesignError as err:
        field = "Q" if law == "lqr" else "poles"
        raise ch7.design_error(field, values[field], err) from None


def _builder(law: str):
    def build(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
              ) -> Setup:
        d = _design(law, values)
        if law == "imc":
            A_M, B_M, _C_M = pd.imc_model(d)  # (8.8)
            ctrl = ch7.controller_for(values, d, dt, v0_gain=d.gains["v0_gain"],
                                      model=(A_M, B_M))
            return ch7.pendulum_setup(values, plant, dt, duration, d, ctrl,
                                      {"x_f": "r_f", "q_M": "q_M"}, SETTLE)
        ctrl = ch7.controller_for(values, d, dt, F_i=d.gains["F_i"])  # (8.6)
        return ch7.pendulum_setup(values, plant, dt, duration, d, ctrl, settle=SETTLE)
    return build


def _signals(law: str) -> tuple[Signal, ...]:
    reference = Signal("r_0", Text("目標値 r_0 (8.12)", "reference r_0 (8.12)"), "m", "main",
                       "dotted")
    base = tuple(reference if s.name == "r_0" else s for s in ch7.SIGNALS)
    if law != "imc":
        return tuple(s if s.name != "r_f" else Signal(
            "r_f", Text("目標値 r_f (図 8.6)", "reference r_f (fig. 8.6)"), "m", "main",
            "dashed") for s in base)
    imc = (Signal("x_f", Text("IMC フィルタ C_0 の出力 x_f", "output x_f of the IMC filter "
                              "C_0"), "m", "main", "dashed"),
           Signal("q_M", Text("モデルの出力 q_M (P_M)", "model output q_M (P_M)"), "m",
                  "main", "dotted"))
    return tuple(s for s in base if s.name != "r_f")[:1] + imc + tuple(
        s for s in base if s.name not in ("r_0", "r_f"))


IP_KEYS = ("F_a", "F", "F_i", "K", "closed_loop_poles", "observer_poles", "L", "omega_n",
           "T", "A_a", "B_a", "sampled_closed_loop_poles", "theta_max_abs",
           "settled_error_mean", "settled_error_rms")
LQR_KEYS = IP_KEYS + ("pole_real_parts", "pole_imag_parts_abs")
IMC_KEYS = ("F", "K", "v0_gain", "T_qv0", "P_M_dc", "closed_loop_poles", "observer_poles",
            "L", "omega_n", "T", "A", "B", "sampled_closed_loop_poles", "theta_max_abs",
            "settled_error_mean", "settled_error_rms")

_POLES_INSTEAD = hidden("極は閉ループ極として複素数で示す",
                        "the poles are shown as complex numbers (closed_loop_poles)",
                        ("closed_loop_poles",))
DESIGN_LABELS = {
    **ch7.DESIGN_LABELS,
    **ch7.settled_error_labels(SETTLE),
    "F_a": design("状態フィードバックゲイン F_a = [F, F_i] = [f_1, …, f_5] (8.7)",
                  "state-feedback gain F_a = [F, F_i] = [f_1, …, f_5] (8.7)", "", "F_a",
                  "vector"),
    "F": design("F_a のうち状態 x に掛かる部分 F = [f_1, f_2, f_3, f_4] (8.7)",
                "the part F = [f_1, f_2, f_3, f_4] of F_a acting on x (8.7)", "", "F",
                "vector"),
    "F_i": design("積分器の出力 x_i に掛かるゲイン F_i = f_5 (8.7)",
                  "gain F_i = f_5 on the integrator output x_i (8.7)", "", "F_i"),
    "A_a": design("拡大系の A_a (8.4)", "A_a of the augmented system (8.4)", "", "A_a",
                  "matrix"),
    "B_a": design("拡大系の B_a (8.4)", "B_a of the augmented system (8.4)", "", "B_a",
                  "vector"),
    "pole_real_parts": design("閉ループ極の実部", "real parts of the closed-loop poles",
                              "1/s", "", "vector", **_POLES_INSTEAD),
    "pole_imag_parts_abs": design("閉ループ極の虚部の絶対値",
                                  "|imaginary parts| of the closed-loop poles", "1/s", "",
                                  "vector", **_POLES_INSTEAD),
    "P_M_dc": design("モデル P_M の直流ゲイン P_M(0) (8.10)", "DC gain P_M(0) of the model "
                     "P_M (8.10)", "", "P_M(0)"),
}
LQR_LABELS = {**DESIGN_LABELS, "closed_loop_poles": relabel(
    "closed_loop_poles", "閉ループ極 (リッカチ方程式の解から: A_a − B_a F_a の固有値)",
    "closed-loop poles (from the Riccati solution: eigenvalues of A_a − B_a F_a)")}
IP_LABELS = {**DESIGN_LABELS, "closed_loop_poles": relabel(
    "closed_loop_poles", "指定極 (A_a − B_a F_a の固有値)",
    "placed poles (eigenvalues of A_a − B_a F_a)")}


def _small_offset() -> Criterion:
    b = SMALL_OFFSET_FRACTION
    return Criterion("<=", b, Text(f"基準: 整定後の平均誤差 |r_0 − q|/a_0 ≤ {b:g} (実機条件)",
                                   f"criterion: settled mean error |r_0 − q|/a_0 ≤ {b:g} "
                                   "(apparatus)"))


def _pole(fid: str, value: str, ja: str, en: str, key: str = "design.closed_loop_poles",
          source: str = "ch. 8.3") -> Fact:
    return Fact(fid, Text(ja, en), source, key, value, "1/s", relation="∋")


def _facts(law: str) -> tuple[Fact, ...]:
    common = (
        Fact("L", Text("等価的な振り子長 L = g/ω_n² = 0.254 m", "equivalent pendulum length "
                       "L = g/ω_n² = 0.254 m"), "ch. 8.3", "design.L", "0.254", "m"),
    )
    offset = Fact(
        "small_offset", Text("積分特性により偏差を小さく抑え、良好な目標値追従性を示す "
                             "(実機条件: θ の零点ずれ、不感帯)",
                             "integral action keeps the error small: good tracking "
                             "(apparatus: θ zero offset, dead zone)"), "ch. 8.3",
        "abs(design.settled_error_mean/params.a0@apparatus)", criterion=_small_offset())
    if law == "ip":
        return common + (
            _pole("cart_pole", "−5", "指定極に −1/T = −5 が含まれる",
                  "the placed poles contain −1/T = −5"),
            _pole("pendulum_pole", "−6.22", "指定極に −ω_n = −6.22 が含まれる",
                  "the placed poles contain −ω_n = −6.22"),
            _pole("slow_pole", "−1.244", "遅いモードの極 −0.2ω_n = −1.244 が残る",
                  "the slow mode's pole −0.2ω_n = −1.244 remains"),
            offset)
    if law == "lqr":
        re = "design.pole_real_parts"
        return common + tuple(
            _pole(f"lqr_pole_{i}", v, f"(8.13) の最適レギュレータの極の実部に {v} が含まれる",
                  f"the real parts of the poles of the LQR (8.13) contain {v}", re)
            for i, v in enumerate(("−5.822", "−6.755", "−3.808"), 1)) + (
            _pole("lqr_slow_pole", "−1.082", "遅いモードの極 −1.082 が残る",
                  "the slow mode's pole −1.082 remains", re),
            _pole("lqr_pole_imag", "0.927", "複素極 −5.822 ± j0.927 の虚部 0.927",
                  "the imaginary part 0.927 of the complex poles −5.822 ± j0.927",
                  "design.pole_imag_parts_abs"),
            offset)
    return common + (
        _pole("cart_pole", "−5", "指定極に −1/T = −5 が含まれる",
              "the placed poles contain −1/T = −5"),
        _pole("pendulum_pole", "−6.22", "指定極に −ω_n = −6.22 が含まれる",
              "the placed poles contain −ω_n = −6.22"),
        Fact("P_M_dc", Text("P_M(0) = 1 (v_0 = r_f/T_{q,v0}(0) (7.32) による)",
                            "P_M(0) = 1 (by v_0 = r_f/T_{q,v0}(0) (7.32))"), "ch. 8.2",
             "design.P_M_dc", "1", "", 1e-9),
        Fact("small_offset", Text("C_0 の線形近似が C_0(0) = 1 (8.10) なので C (8.11) が 0 極を"
                                  "持ち、偏差が残らない (実機条件)", "the linear approximation "
                                  "of C_0 has C_0(0) = 1 (8.10), so C (8.11) has a "
                                  "pole at 0: no lasting error (apparatus)"), "(8.10), (8.11)",
             "abs(design.settled_error_mean/params.a0@apparatus)", criterion=_small_offset()),
    )


_COMMON = Text(
    "台車系・振り子・オブザーバ (極 {−ω_n, −ω_n}) は 7 章と同じ。目標値は r_0 = 0.15 "
    "sgn(sin 0.2t) (8.12)。振り子は非線形の運動方程式 (7.1) で模擬し (線形化 (7.3) も選べる)、"
    "|θ| が π/2 を超えると倒れたとして止める。「実機条件」は θ の分解能 0.00677 rad、θ の"
    "零点ずれ 0.005 rad (仮定)、エンコーダの分解能と駆動系の不感帯 0.12 V。",
    "The cart loop, the pendulum and the observer (poles {−ω_n, −ω_n}) are those of ch. 7. "
    "The reference is r_0 = 0.15 sgn(sin 0.2t) (8.12). The pendulum follows the nonlinear "
    "equation (7.1) (or the linearization (7.3)); beyond |θ| = π/2 it has fallen and the run "
    "stops. The 'apparatus' preset adds the θ resolution 0.00677 rad, a θ zero offset of "
    "0.005 rad (assumed), the encoder resolution and the drive dead zone 0.12 V.")

_HOW = {
    "ip": Text(
        "IP 型制御系 (図 8.3): 偏差の積分 x_i (8.2) を状態に加えた拡大系 (8.4) に v = −F_a x_a "
        "(8.6) を施し、F_a を指定極 {−1/T, −1/T, −ω_n, −ω_n, −0.2ω_n}、すなわち {−5, −5, "
        "−6.22, −6.22, −1.244} からアッカーマンの公式で求める。r_f は r_0 を図 8.6 の "
        "1 次遅れ (T_0 = 0.2 s、速度の上限 1 m/s) に通したもの。"
        "講義の実験では積分器の極を −ω_n へ近づけると応答が振動的になったが、"
        "このシミュレーション (実機条件を含む) ではその振動は再現されない。",
        "IP-type loop (fig. 8.3): the integral x_i of the error (8.2) joins the state (8.4) "
        "and v = −F_a x_a (8.6); F_a places {−1/T, −1/T, −ω_n, −ω_n, −0.2ω_n}, that is {−5, "
        "−5, −6.22, −6.22, −1.244}, by Ackermann's formula. r_f is r_0 through the lag of fig. 8.6 "
        "(T_0 = 0.2 s, rate limit 1 m/s). In the lecture's experiment, moving the "
        "integrator's pole toward −ω_n made the response oscillate; this simulation "
        "(apparatus preset included) does not reproduce that oscillation. "),
    "lqr": Text(
        "IP 型制御系 (図 8.3) の F_a を最適レギュレータで求める: 評価関数 J = ∫ (x_aᵀ Q x_a + "
        "R v²) dt、講義は (8.13) の J = ∫ (x_i² + v²) dt、すなわち Q の対角成分が (0, 0, 0, 0, 1)、"
        "R = 1。閉ループ極はリッカチ方程式の解から計算され、講義の {−5.822 ± j0.927, −6.755, "
        "−3.808, −1.082} になる。r_f は図 8.6 の 1 次遅れ (T_0 = 0.2 s、1 m/s)。",
        "The IP-type loop (fig. 8.3) with F_a from the LQR: J = ∫ (x_aᵀ Q x_a + R v²) dt; "
        "the lecture's (8.13) is J = ∫ (x_i² + v²) dt, i.e. Q = diag(0, 0, 0, 0, 1), R = 1. "
        "The closed-loop poles come from the Riccati solution: the lecture's {−5.822 ± "
        "j0.927, −6.755, −3.808, −1.082}. r_f is the lag of fig. 8.6 (T_0 = 0.2 s, 1 m/s). "),
    "imc": Text(
        "IMC 構造 (図 8.5): 7 章の方法 (1) (指定極 {−5, −5, −6.22, −6.22}) の制御系を P (8.8) "
        "とし、そのモデル P_M をコントローラ内で計算して、C_0 (図 8.6 の飽和のある 1 次遅れ、"
        "T_0 = 0.2 s、1 m/s) に r_0 − (q − q_M) を通した x_f を P に入れる。"
        "C_0 の線形近似は C_0(0) = 1 (8.10) なので C (8.11) は 0 極を持つ。r_f = r_0。"
        "0 極の追加がないので IP 型より速い。",
        "IMC structure (fig. 8.5): the loop of ch. 7 method (1) (poles {−5, −5, −6.22, "
        "−6.22}) is P (8.8); its model P_M runs in the controller, and x_f = C_0(r_0 − (q − "
        "q_M)) drives P, C_0 the rate-limited lag of fig. 8.6 (T_0 = 0.2 s, 1 m/s). "
        "The linear approximation of C_0 has C_0(0) = 1 (8.10), so C (8.11) has a pole "
        "at 0. r_f = r_0. No pole is added at 0: faster than the IP type. "),
}
_TITLES = {"ip": Text("倒立振子の IP 型制御系 (極配置法)", "Inverted pendulum, IP-type loop "
                      "(pole placement)"),
           "lqr": Text("倒立振子の IP 型制御系 (最適レギュレータ法)",
                       "Inverted pendulum, IP-type loop (LQR)"),
           "imc": Text("倒立振子の IMC 構造を持つ制御系", "Inverted pendulum, IMC structure")}


def _scenario(law: str) -> Scenario:
    figs = {"ip": ("8.7", "8.8"), "lqr": ("8.9", "8.10"), "imc": ("8.11", "8.12")}[law]
    return Scenario(
        id=f"fig{figs[0]}", figures=figs, chapter=8, plant="cart_pendulum",
        method={"ip": "pole_placement", "lqr": "lqr", "imc": "imc"}[law],
        title=_TITLES[law],
        description=Text(_HOW[law].ja + _COMMON.ja, _HOW[law].en + _COMMON.en),
        params=_ip_params(law), plant_params=ch7.PLANT_REALISM, signals=_signals(law),
        dt=ch7.DT, duration=DURATION, build=_builder(law), facts=_facts(law),
        presets={"apparatus": ch7.apparatus}, output_signal="q", reference_signal="r_0",
        input_signal="v0",
        design_keys={"ip": IP_KEYS, "lqr": LQR_KEYS, "imc": IMC_KEYS}[law],
        design_labels={"ip": IP_LABELS, "lqr": LQR_LABELS, "imc": DESIGN_LABELS}[law],
        panel_labels=ch7.PANELS)


SCENARIOS = (_scenario("ip"), _scenario("lqr"), _scenario("imc"))
