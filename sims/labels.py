"""What a page shows for a key: the labels (ja/en) and units of metrics, design entries,
plot panels, choice values, methods and plants.

One table per kind of key, shared by every scenario. A scenario only declares what is its
own: the design keys it produces (``Scenario.design_keys``), labels of design keys that
mean something else in its chapter (``Scenario.design_labels``, built with
:func:`relabel`), and the axis titles of its panels (``Scenario.panel_labels``). The
detail of a scenario (``GET /api/scenarios/{id}``) resolves them into ``metric_info``,
``design_info`` and ``panel_info`` (docs/api.md).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from .params import Text

# -------------------------------------------------------------------------- metrics


@dataclass(frozen=True)
class MetricLabel:
    """Label and unit rule of a metric.

    ``unit`` may name the scenario's signals: ``{y}`` the output's unit, ``{u}`` the
    input's; ``{y}·s`` and ``{y}²·s`` are the units of the error integrals.
    """

    label: Text
    unit: str = ""
    #: shown ×scale in display_unit (a fraction shown as %), or None
    display: tuple[float, str] | None = None

    def resolve(self, y_unit: str, u_unit: str, u_label: Text | None = None
                ) -> dict[str, Any]:
        """``{"label", "unit"}`` (and ``display``) with the scenario's units filled in;
        ``{input}`` in the label is the input signal's own label (``u_label``: which signal
        "the input" is, ``velocity command v_0`` on the cart of ch. 5)."""
        label = self.label
        if "{input}" in label.en or "{input}" in label.ja:
            if u_label is not None and u_label.en and u_label.ja:
                # "input v (PI)" says "input" once: "largest input magnitude (v (PI))"
                ja = u_label.ja.removeprefix("入力 ").strip()
                en = u_label.en.removeprefix("input ").strip()
                label = Text(label.ja.replace("{input}", f" ({ja}) "),
                             label.en.replace("{input}", f" ({en})"))
            else:
                label = Text(label.ja.replace("{input}", ""), label.en.replace("{input}", ""))
        out: dict[str, Any] = {"label": label.to_dict(),
                               "unit": resolve_unit(self.unit, y_unit, u_unit)}
        if self.display is not None:
            out["display"] = {"scale": self.display[0], "unit": self.display[1]}
        return out


def _squared(unit: str) -> str:
    return f"({unit})²" if any(c in unit for c in "/·") else f"{unit}²"


def resolve_unit(rule: str, y_unit: str, u_unit: str) -> str:
    """``rule`` with ``{y}``/``{u}`` replaced; an empty unit leaves no stray ``·``."""
    if rule == "{y}·s":
        return f"{y_unit}·s" if y_unit else "s"
    if rule == "{y}²·s":
        return f"{_squared(y_unit)}·s" if y_unit else "s"
    return rule.replace("{y}", y_unit).replace("{u}", u_unit)


def _m(ja: str, en: str, unit: str = "", display: tuple[float, str] | None = None
       ) -> MetricLabel:
    return MetricLabel(Text(ja, en), unit, display)


#: every metric a run can report (sims.metrics), and the note key ``steps``
METRICS: dict[str, MetricLabel] = {
    "iae": _m("偏差の絶対値の積分 IAE = ∫|r − y| dt", "integral of the absolute error "
              "IAE = ∫|r − y| dt", "{y}·s"),
    "ise": _m("偏差の 2 乗の積分 ISE = ∫(r − y)² dt", "integral of the squared error "
              "ISE = ∫(r − y)² dt", "{y}²·s"),
    "max_abs_error": _m("偏差の最大値 max|r − y|", "largest error max|r − y|", "{y}"),
    # the largest |input signal| (Scenario.input_signal: v_0 on the cart of ch. 5, not the
    # driver voltage u); a batch reports it as ``max_abs_input`` (METRIC_RENAMES)
    "max_abs_u": _m("入力{input}の大きさの最大値", "largest input magnitude{input}", "{u}"),
    "saturated_fraction": _m("入力が制限値にある時間の割合", "fraction of the run with the "
                             "input at its limit", "", (100.0, "%")),
    "overshoot_pct": _m("オーバーシュート (行き過ぎ量)", "overshoot", "%"),
    "undershoot_pct": _m("アンダーシュート (逆向きの行き過ぎ)", "undershoot", "%"),
    "rise_time": _m("立ち上がり時間 (10 % → 90 %)", "rise time (10 % → 90 %)", "s"),
    "settling_time": _m("整定時間 (±2 %)", "settling time (±2 %)", "s"),
    "steady_state_error": _m("定常偏差 r − y", "steady-state error r − y", "{y}"),
    "stable": _m("安定性 (サンプル値閉ループ系)", "stability (sampled closed loop)"),
    "disturbance_peak": _m("外乱による偏差のピーク |r − y|", "peak error after the "
                           "disturbance |r − y|", "{y}"),
    "disturbance_peak_signed": _m("外乱による偏差のピーク (符号付き y − r)", "peak error after "
                                  "the disturbance (signed y − r)", "{y}"),
    "recovery_time": _m("外乱からの回復時間 (ピークの 10 % 以内に戻るまで)",
                        "recovery time (until within 10 % of the peak)", "s"),
    "final_error": _m("最終偏差 r − y (最後の 2 % の平均)", "final error r − y (mean of the "
                      "last 2 %)", "{y}"),
    "steps": _m("ステップごとの指標", "per-step metrics"),
    # fig. 4.16 (a frequency-kind scenario)
    "w_gain_crossover": _m("ゲイン交差周波数 (|F_v(jω) k/(jω)| = 1)",
                           "gain crossover frequency (|F_v(jω) k/(jω)| = 1)", "rad/s"),
    "condition_4_23": _m("条件 1/T_1 ≤ ω_b ≤ 1/T_2 (4.23) を満たす",
                         "condition 1/T_1 ≤ ω_b ≤ 1/T_2 (4.23) holds"),
    # smc-fig6 (a frequency-kind scenario)
    "peak_gain": _m("利得の最大値 max|F(jω)|", "largest gain max|F(jω)|"),
    "peak_frequency": _m("利得が最大になる角周波数", "frequency of the largest gain", "rad/s"),
}

#: what every time-kind run reports
TIME_METRICS = ("overshoot_pct", "undershoot_pct", "rise_time", "settling_time",
                "steady_state_error", "iae", "ise", "max_abs_error", "max_abs_u",
                "saturated_fraction", "stable", "steps")
#: what a run with a disturbance adds (scenarios with a parameter ``t_d``)
DISTURBANCE_METRICS = ("disturbance_peak", "disturbance_peak_signed", "recovery_time",
                       "final_error")

#: metrics a batch job reports under a name that says what they measure: run key → name.
#: ``max_abs_u`` is the largest |input signal| of the scenario (``input_signal``: v_0, in
#: m/s, on the cart of ch. 5 — not the signal called ``u``); the run key stays accepted in
#: a batch's ``metrics`` as a deprecated alias, and comes back under that name when asked
#: for by it. A run (``POST /api/scenarios/{id}/run``) keeps its keys.
METRIC_RENAMES: dict[str, str] = {"max_abs_u": "max_abs_input"}
#: the other way: a batch name → the run key it reads
RUN_KEYS: dict[str, str] = {v: k for k, v in METRIC_RENAMES.items()}


def batch_metric_name(key: str) -> str:
    """The name a batch reports the run metric ``key`` under (``max_abs_u`` →
    ``max_abs_input``; most metrics keep their key)."""
    return METRIC_RENAMES.get(key, key)


def run_metric_key(name: str) -> str:
    """The run metric a batch metric name reads (its canonical name or an alias)."""
    return RUN_KEYS.get(name, name)


#: the fields of each entry of a run's ``steps``
STEP_FIELDS: dict[str, MetricLabel] = {
    "t_step": _m("ステップの時刻", "time of the step", "s"),
    "step_size": _m("ステップの大きさ", "step size", "{y}"),
    **{k: METRICS[k] for k in ("overshoot_pct", "undershoot_pct", "rise_time",
                               "settling_time", "steady_state_error")},
}


# -------------------------------------------------------------------------- panels

#: axis titles of the plot panels (``Signal.panel``); a scenario may name its own
PANELS: dict[str, Text] = {
    "main": Text("出力", "output"),
    "input": Text("入力", "input"),
    "voltage": Text("ドライバ電圧", "driver voltage"),
    "error": Text("偏差 e = r_f − y", "error e = r_f − y"),
    "sensor": Text("センサ電圧", "sensor voltage"),
    "state": Text("状態の推定値", "state estimate"),
    "disturbance": Text("外乱 d", "disturbance d"),
    "position": Text("台車の変位", "cart position"),
}


# ------------------------------------------------------------------ methods, plants

#: the ``method`` tag of a scenario
METHODS: dict[str, Text] = {
    "step_response": Text("ステップ応答", "step response"),
    "mode_imc": Text("モード分解法 + IMC", "mode decomposition + IMC"),
    "simc_pi": Text("SIMC 法による PI 制御", "SIMC PI control"),
    "identification": Text("モデルの同定", "model identification"),
    "velocity_feedback": Text("速度フィードバック補償", "velocity feedback compensation"),
    "pi_lpf_compensator": Text("ローパスフィルタ付き PI 補償器",
                               "PI compensator with low-pass filter"),
    "p": Text("P 制御", "P control"),
    "pi": Text("PI 制御", "PI control"),
    "ip": Text("IP 制御", "IP control"),
    "imc": Text("IMC (内部モデル制御)", "IMC (internal model control)"),
    "calibration": Text("センサの較正", "sensor calibration"),
    "pole_placement": Text("極配置による状態フィードバック", "state feedback by pole placement"),
    "lqr": Text("最適レギュレータによる状態フィードバック", "state feedback by LQR"),
    "saturating": Text("飽和制御則 (モード分解)", "saturating law (mode decomposition)"),
    "linearization": Text("非線形補償による線形化制御", "feedback linearization"),
    "sliding_mode": Text("スライディングモード制御", "sliding-mode control"),
    "filter": Text("フィルタの周波数特性", "filter frequency response"),
    "controllability": Text("可制御性の解析", "controllability analysis"),
}

#: the ``plant`` tag of a scenario
PLANTS: dict[str, Text] = {
    "rc1": Text("RC 回路 (1 次遅れ系)", "RC circuit (first order)"),
    "rc2": Text("RC 回路 (2 次遅れ系)", "RC circuit (second order)"),
    "rc2_delay": Text("むだ時間のある RC 回路 (2 次遅れ系)",
                      "RC circuit with dead time (second order)"),
    "cart": Text("速度フィードバック補償した台車", "cart with velocity feedback"),
    "cart_drive": Text("台車の駆動系", "cart drive"),
    "cart_velocity_loop": Text("速度フィードバック補償した台車", "cart with velocity feedback"),
    "cart_delay": Text("むだ時間のある台車", "cart with dead time"),
    "tank": Text("水槽 (流出孔なし)", "tank (no outflow hole)"),
    "tank_leaky": Text("流出孔のある水槽", "leaky tank"),
    "cart_pendulum": Text("倒立振子 (台車と振り子)", "inverted pendulum (cart and pendulum)"),
    "two_wheel": Text("二輪倒立振子", "two-wheeled inverted pendulum"),
    "ball_beam": Text("ボールビーム系", "ball and beam"),
    "crane": Text("巻上げ式クレーン", "hoisting crane"),
    "rotary_pendulum": Text("回転型倒立振子", "rotary inverted pendulum"),
    "parallel_rotary": Text("並列回転型倒立振子", "parallel rotary inverted pendulum"),
}

#: the realism presets (``plant.preset``)
PRESETS: dict[str, Text] = {
    "ideal": Text("理想 (講義の数学モデル)", "ideal (the lecture's model)"),
    "apparatus": Text("実機条件", "apparatus"),
}


# ------------------------------------------------------------------ choice values

#: ``dead_time``: how the simulated plant realizes its dead time
DEAD_TIME_CHOICES: dict[str, Text] = {
    "true": Text("真の遅延 (N サンプル)", "true delay (N samples)"),
    "pade1": Text("1 次パデ近似", "1st-order Padé approximation"),
    "pade2": Text("2 次パデ近似", "2nd-order Padé approximation"),
}


# ------------------------------------------------------------------ design entries

#: what a design entry is, for the page to draw it
DESIGN_KINDS = ("scalar", "int", "vector", "matrix", "complex_list", "transfer_function",
                "group", "curve", "surface", "notes")
#: ``unit`` of a :class:`DesignLabel` that is the unit of the parameter of the same name
PARAM_UNIT = None


@dataclass(frozen=True)
class DesignLabel:
    """How the page shows one design key.

    Parameters
    ----------
    label : Text
        What it is, citing the lecture's equation where the lecture names it.
    unit : str or None
        Its unit; :data:`PARAM_UNIT` (None) takes the unit of the scenario parameter of
        the same name, or of ``unit_param`` (``k`` is m/(s·V) on the cart, m/(V·s) on the
        tank).
    tex : str
        The lecture's symbol in TeX (``K_P``, ``\\phi_M``); empty when it is not a symbol.
    kind : str
        One of :data:`DESIGN_KINDS`: ``complex_list`` is ``[[re, im], ...]``,
        ``transfer_function`` ``{"num", "den"}`` (descending powers of s), ``group`` a
        dict whose members ``fields`` labels, ``curve`` a dict of arrays to plot, ``surface``
        ``{"x", "y", "z"}`` drawn as a heatmap (``z[i][j]`` at ``y[i]``, ``x[j]``; its
        ``fields`` label the three axes), ``notes`` ``{key: text}``.
    simulated : bool
        Measured on the simulated run (identified, fitted, an overshoot), not designed:
        it describes the response and means nothing when the run is unstable.
    hidden : Text, optional
        Why the page does not show it (the wire still carries it).
    instead : tuple of str
        The design keys the page shows in its place.
    fields : mapping
        Labels of the members of a ``group``, ``curve`` or ``surface``.
    unit_param : str
        The parameter whose unit :data:`PARAM_UNIT` takes (the key itself by default).
    present_when : Text, optional
        The key is in the design only at some parameters, these (``a_5`` of a fit of order
        ``n ≥ 5``).
    """

    label: Text
    unit: str | None = ""
    tex: str = ""
    kind: str = "scalar"
    simulated: bool = False
    hidden: Text | None = None
    instead: tuple[str, ...] = ()
    fields: Mapping[str, DesignLabel] = field(default_factory=dict)
    unit_param: str = ""
    present_when: Text | None = None

    def __post_init__(self) -> None:
        if self.kind not in DESIGN_KINDS:
            raise ValueError(f"design kind {self.kind!r} not in {DESIGN_KINDS}")

    def to_dict(self, unit: str) -> dict[str, Any]:
        """The ``design_info`` entry, ``unit`` resolved by the scenario."""
        out: dict[str, Any] = {"label": self.label.to_dict(), "unit": unit, "tex": self.tex,
                               "kind": self.kind}
        if self.simulated:
            out["simulated"] = True
        if self.hidden is not None:
            out["hidden"] = True
            out["reason"] = self.hidden.to_dict()
            if self.instead:
                out["instead"] = list(self.instead)
        if self.fields:
            out["fields"] = {k: f.to_dict(f.unit or "") for k, f in self.fields.items()}
        if self.present_when is not None:
            out["present_when"] = self.present_when.to_dict()
        return out


def design(ja: str, en: str, unit: str | None = "", tex: str = "", kind: str = "scalar",
           **kw: Any) -> DesignLabel:
    """Shorthand for a :class:`DesignLabel`."""
    return DesignLabel(Text(ja, en), unit, tex, kind, **kw)


def relabel(key: str, ja: str | None = None, en: str | None = None, **changes: Any
            ) -> DesignLabel:
    """The shared label of ``key`` (:data:`DESIGN`) with another text or fields."""
    base = DESIGN[key]
    label = Text(ja if ja is not None else base.label.ja, en if en is not None else base.label.en)
    return dataclasses.replace(base, label=label, **changes)


def hidden(ja: str, en: str, instead: Iterable[str] = ()) -> dict[str, Any]:
    """``relabel``/``design`` keywords that hide a key, saying why and what to show."""
    return {"hidden": Text(ja, en), "instead": tuple(instead)}


_MARGIN_FIELDS = {
    "gain_margin": design("ゲイン余裕 G_M (比)", "gain margin G_M (ratio)", "", "G_M"),
    "phase_margin_deg": design("位相余裕 φ_M", "phase margin φ_M", "°", "\\phi_M"),
    "w_gain_crossover": design("ゲイン交差周波数 ω_P", "gain crossover frequency ω_P",
                               "rad/s", "\\omega_P"),
    "w_phase_crossover": design("位相交差周波数 ω_Q", "phase crossover frequency ω_Q",
                                "rad/s", "\\omega_Q"),
}


def _shoot(what: str, which: str, which_en: str) -> DesignLabel:
    if what == "over":
        return design(f"{which}のオーバーシュート (目標値応答、外乱の前)",
                      f"overshoot of the {which_en} (reference step, before the disturbance)",
                      "%", simulated=True)
    return design(f"{which}のアンダーシュート (外乱の後、r_f からの最大の落ち込み)",
                  f"undershoot of the {which_en} (deepest dip below r_f after the "
                  "disturbance)", "m", simulated=True)


#: design keys shared by chapters, with their usual meaning (a chapter relabels its own)
DESIGN: dict[str, DesignLabel] = {
    # ---- the loop a design makes
    "closed_loop_poles": design("閉ループ極", "closed-loop poles", "1/s", "",
                                "complex_list"),
    "sampled_closed_loop_poles": design(
        "サンプル値閉ループ系の極 (z 平面、Δt ごと)",
        "poles of the sampled closed loop (z-plane, per Δt)", "", "", "complex_list"),
    "transfer_function": design("閉ループ伝達関数 y/r_f", "closed-loop transfer function y/r_f",
                                "", "\\frac{y(s)}{r_f(s)}", "transfer_function"),
    "controller": design("コントローラ C(s)", "controller C(s)", "", "C(s)",
                         "transfer_function"),
    "open_loop": design("開ループ伝達関数 L(s) = C(s)G(s)", "open loop L(s) = C(s)G(s)", "",
                        "L(s)", "transfer_function"),
    "margins": design("安定余裕 (開ループ L(s))", "stability margins (open loop L(s))", "", "",
                      "group", fields=_MARGIN_FIELDS),
    "identification_notes": design(
        "同定できなかった理由", "why a value could not be identified", "", "", "notes",
        **hidden("注記として表示する (日本語/英語の注記がある)",
                 "shown as notes (with their ja/en texts)", ("identification_notes_i18n",))),
    "identification_notes_i18n": design(
        "同定できなかった理由 (日本語/英語)", "why a value could not be identified (ja/en)",
        "", "", "notes", **hidden("注記として表示する", "shown as notes")),
    # ---- plant and model symbols
    "k": design("ゲイン k", "gain k", PARAM_UNIT, "k"),
    "T": design("時定数 T", "time constant T", "s", "T"),
    "L": design("むだ時間 L", "dead time L", "s", "L"),
    "N": design("むだ時間のサンプル数 N = L/Δt", "dead time in samples N = L/Δt", "", "N",
                "int"),
    "K_a": design("速度ループのゲイン K_a = F_v k/(1 + F_v k) (4.15)",
                  "velocity-loop gain K_a = F_v k/(1 + F_v k) (4.15)", "", "K_a"),
    "F_v": design("速度フィードバックゲイン F_v (4.14)", "velocity feedback gain F_v (4.14)",
                  "", "F_v"),
    "omega_b": design("バンド幅 ω_b = F_v k", "bandwidth ω_b = F_v k", "rad/s", "\\omega_b"),
    # ---- PI (SIMC)
    "K_P": design("比例ゲイン K_P", "proportional gain K_P", "", "K_P"),
    "T_I": design("積分時間 T_I", "integral time T_I", "s", "T_I"),
    "T_c": design("SIMC 法の閉ループ時定数 T_c", "SIMC closed-loop time constant T_c", "s",
                  "T_c"),
    "T_t": design("アンチワインドアップの時定数 T_t (自動整合)",
                  "anti-windup tracking time T_t (back-calculation)", "s", "T_t"),
    # ---- mode decomposition + IMC
    "F_1": design("状態フィードバックゲイン F_1", "state-feedback gain F_1", "", "F_1"),
    "X": design("座標変換 z = Sx の X", "X of the transform z = Sx", "", "X", "vector"),
    "S": design("座標変換行列 S", "transform matrix S", "", "S", "matrix"),
    "X1": design("X の第 1 要素 X_1", "first element X_1 of X", "", "X_1"),
    "X2": design("X の第 2 要素 X_2", "second element X_2 of X", "", "X_2"),
    "p1": design("指定極 p_1", "assigned pole p_1", "1/s", "p_1"),
    "T_f": design("IMC フィルタの時定数 T_f", "IMC filter time constant T_f", "s", "T_f"),
    "A_tilde": design("座標変換後の係数行列 Ã = SAS⁻¹", "transformed matrix Ã = SAS⁻¹", "",
                      "\\tilde{A}", "matrix"),
    "B_tilde": design("座標変換後の入力行列 B̃ = SB", "transformed input matrix B̃ = SB", "",
                      "\\tilde{B}", "matrix"),
    "C_tilde": design("座標変換後の出力行列 C̃ = CS⁻¹", "transformed output matrix C̃ = CS⁻¹",
                      "", "\\tilde{C}", "matrix"),
    "T_y_v0_0": design("v_0 から y への直流ゲイン T_{y,v_0}(0)",
                       "DC gain from v_0 to y, T_{y,v_0}(0)", "", "T_{y,v_0}(0)"),
    "v_0": design("目標値に応じた入力 v_0 = r_f/T_{y,v_0}(0)",
                  "input for the reference v_0 = r_f/T_{y,v_0}(0)", "V", "v_0"),
    # ---- comparison loops of ch. 13/14 (sims.scenarios.tank_loops)
    "overshoot_main": _shoot("over", "この制御系", "loop of this run"),
    "undershoot_main": _shoot("under", "この制御系", "loop of this run"),
    "overshoot_imc": _shoot("over", "IMC (破線)", "IMC (dashed)"),
    "undershoot_imc": _shoot("under", "IMC (破線)", "IMC (dashed)"),
    "overshoot_modified": _shoot("over", "修正 IMC", "modified IMC"),
    "undershoot_modified": _shoot("under", "修正 IMC", "modified IMC"),
    "overshoot_aw": _shoot("over", "自動整合ありの PI", "PI with anti-windup"),
    "undershoot_aw": _shoot("under", "自動整合ありの PI", "PI with anti-windup"),
    "overshoot_noaw": _shoot("over", "自動整合なしの PI (破線)",
                             "PI without anti-windup (dashed)"),
    "undershoot_noaw": _shoot("under", "自動整合なしの PI (破線)",
                              "PI without anti-windup (dashed)"),
    # ---- identification read off a simulated record
    "k_identified": design("記録から同定したゲイン k", "gain k identified from the record",
                           PARAM_UNIT, "k", simulated=True, unit_param="k"),
}

#: the design keys of a mode decomposition (sims.design.mode_decomposition)
MODE_KEYS = ("F_1", "X", "S", "p1", "closed_loop_poles", "A_tilde", "B_tilde", "C_tilde",
             "T_y_v0_0", "sampled_closed_loop_poles")
#: the design keys of a SIMC PI with margins
PI_KEYS = ("K_P", "T_I", "T_c", "closed_loop_poles", "controller", "margins",
           "sampled_closed_loop_poles")
#: the notes a step identification may add
IDENTIFICATION_NOTE_KEYS = ("identification_notes", "identification_notes_i18n")


def design_info(keys: Iterable[str], own: Mapping[str, DesignLabel],
                param_units: Mapping[str, str]) -> dict[str, dict[str, Any]]:
    """``design_info`` of a scenario: each key's label (``own`` first, then :data:`DESIGN`).

    Raises
    ------
    KeyError
        A key with no label anywhere.
    """
    out = {}
    for key in keys:
        label = own[key] if key in own else DESIGN[key]
        if label.unit is PARAM_UNIT:
            unit = param_units.get(label.unit_param or key, "")
        else:
            unit = label.unit
        out[key] = label.to_dict(unit)
    return out


def choice_labels(table: Mapping[str, Text], choices: Iterable[str]) -> dict[str, Text]:
    """The entries of ``table`` for ``choices`` (``KeyError`` for a value without one)."""
    return {c: table[c] for c in choices}
