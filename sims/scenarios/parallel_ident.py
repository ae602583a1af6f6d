"""Seed 000, sec. 4: identifying the parallel pendulum's arm and pendulums (Figs. 6–9).

The experiments run on the twin: the simulated apparatus is measured with encoder noise
and identified by least squares on filtered derivatives
(:mod:`sims.design.filtered_least_squares`, (15)–(23)); the identified model is then
simulated against the "measurement", as Figs. 6–9 compare experiment and simulation.

- ``parallel-fig6``: the arm without pendulums under ``u = sin 2πft`` [V] (15)–(19); the
  run shown is one input, the identified values the mean over table 3's nine inputs, as
  the paper does;
- ``parallel-fig7``, ``-fig8``, ``-fig9``: the free response of the 10, 25 and 40 cm
  pendulums (20)–(23), the mean over three initial angles measured three times each.

The twin's true values: table 3's means for the arm (settable), table 4's identified
``r_9``, ``b_p1`` for each rod; the rods' masses from table 5's 20 cm rod (0.15 kg/m,
ASSUMED), the centre of mass at half the length. Noise: white, on the measured angles
(ASSUMED default 5×10⁻⁴ rad, about the quantization error of a 1000 P/R encoder read ×4).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.stats import t as student_t

from ..controllers import feedforward
from ..design import filtered_least_squares as fls
from ..design.result import Design
from ..engine import SimResult, simulate
from ..labels import design
from ..params import Param, Text
from ..plants import parallel_rotary as pp
from ..plants.base import NOISE_SEED, Sensor
from ..references import times
from .base import Criterion, Fact, Scenario, Setup, Signal, float_param

DT = 0.001  # s, sec. 5.5, 6
DURATION = 10.0  # s per experiment; ASSUMED (the paper gives none)
#: table 3: input frequency [Hz] (sin πt is 0.5 Hz), J_a [kg·m²], b_a [N·m·s/rad]
TABLE3 = ((0.5, 6.49e-3, 4.55e-2), (1.0, 7.75e-3, 6.50e-2), (1.0, 6.73e-3, 4.85e-2),
          (1.0, 6.69e-3, 4.92e-2), (1.0, 6.65e-3, 4.90e-2), (2.0, 7.03e-3, 5.35e-2),
          (2.0, 6.67e-3, 5.00e-2), (2.0, 7.18e-3, 4.99e-2), (3.0, 8.04e-3, 6.82e-2))
J_A_CAD = 9.467e-3  # kg·m², sec. 4.3.1
#: table 4: full length [cm] → r_9 by CAD, r_9 identified [kg·m²], printed error [%], b_p1
TABLE4 = {40: (3.10e-3, 3.16e-3, 1.83, 4.87e-4), 35: (2.06e-3, 2.11e-3, 2.19, 5.50e-4),
          30: (1.28e-3, 1.31e-3, 1.67, 3.94e-4), 25: (7.33e-4, 7.34e-4, 0.15, 3.35e-4),
          20: (3.67e-4, 3.73e-4, 1.69, 3.48e-4), 15: (1.49e-4, 1.48e-4, 0.83, 2.42e-4),
          10: (4.12e-5, 3.60e-5, 12.6, 1.10e-4)}
NOISE_STD = 5e-4  # rad; ASSUMED (see the module docstring)
OMEGA_F = 20.0  # rad/s, the filter F of sec. 4; ASSUMED (the paper gives none)
THETA0 = 1.2  # rad from upright: "振り上げた状態" (raised); ASSUMED
THETA0_STEP = 0.3  # rad: the three initial angles are 0.3 rad apart; ASSUMED
#: "初期値を変更し各 3 回実験": three initial angles, each measured three times (the
#: paper's words allow "three runs in all" too; nine give the interval its meaning)
RUNS_PER_ANGLE = 3
#: the method's own error without noise (central differences, Tustin's F): at most
#: 7e-5 relative (b_a over table 3's inputs; the test checks the floor); ASSUMED
METHOD_FLOOR = 1e-4
#: "noise-consistent": the truth within this confidence interval of the runs' mean
#: (Student's t over the few runs, plus the method's floor)
CONFIDENCE = 0.99


def _noise_params() -> tuple[Param, ...]:
    return (
        float_param("noise_std", NOISE_STD, 0.0, 0.05, "rad", "角度の測定雑音 (標準偏差)",
                    "angle measurement noise (standard deviation)", "assumed"),
        NOISE_SEED,
        float_param("omega_f", OMEGA_F, 1.0, 300.0, "rad/s",
                    "フィルタ F(s) = (ω_f/(s + ω_f))³ の ω_f",
                    "ω_f of the filter F(s) = (ω_f/(s + ω_f))³", "assumed: sec. 4.3.1",
                    log=True),
    )


def _sensor(values: dict[str, Any], seed_offset: int = 0) -> Sensor:
    return Sensor(np.zeros(1), np.zeros(1), np.array([values["noise_std"]]),
                  int(values["noise_seed"]) + seed_offset)


def summary(estimates: np.ndarray, truth: np.ndarray) -> dict[str, np.ndarray]:
    """Mean and standard deviation of the runs' estimates (rows), their error from the
    truth and the noise-consistent bound [%]: the half-width of the :data:`CONFIDENCE`
    interval of the mean, ``t · s/√n`` (Student's t, ``n − 1`` degrees of freedom), plus
    :data:`METHOD_FLOOR`."""
    n = len(estimates)
    mean, std = estimates.mean(axis=0), estimates.std(axis=0, ddof=1)
    error = 100 * np.abs(mean - truth) / truth
    t = float(student_t.ppf(0.5 + CONFIDENCE / 2, n - 1))
    bound = 100 * (t * std / math.sqrt(n) / truth + METHOD_FLOOR)
    return {"mean": mean, "std": std, "error_pct": error, "bound_pct": bound}


def _entries(names: tuple[str, ...], s: dict[str, np.ndarray], truth: np.ndarray
             ) -> dict[str, float]:
    out: dict[str, float] = {}
    for i, n in enumerate(names):
        out.update({f"{n}_identified": float(s["mean"][i]), f"{n}_std": float(s["std"][i]),
                    f"{n}_true": float(truth[i]), f"{n}_error_pct": float(s["error_pct"][i]),
                    f"{n}_bound_pct": float(s["bound_pct"][i]),
                    f"{n}_error_ratio": float(s["error_pct"][i] / s["bound_pct"][i])})
    return out


def _labels(n: str, ja: str, en: str, unit: str, tex: str) -> dict[str, Any]:
    """The design labels of one identified unknown."""
    return {
        f"{n}_identified": design(f"{ja} の同定値 (各実験の平均)",
                                  f"identified {en} (mean over the runs)", unit, tex,
                                  simulated=True),
        f"{n}_run": design(f"{ja} の同定値 (表示している実験)",
                           f"identified {en} (the run shown)", unit, tex, simulated=True),
        f"{n}_std": design(f"{ja} の同定値の標準偏差 (各実験の間)",
                           f"standard deviation of the identified {en} (over the runs)", unit,
                           "", simulated=True),
        f"{n}_true": design(f"双子の真の {ja}", f"the twin's true {en}", unit, ""),
        f"{n}_error_pct": design(f"{ja} の同定誤差 (真値との相対誤差)",
                                 f"error of the identified {en} (relative to the truth)",
                                 "%", "", simulated=True),
        f"{n}_bound_pct": design(
            f"{ja} の雑音から見込む誤差の上限 (平均の {100 * CONFIDENCE:g} % 信頼区間の幅 + "
            f"{100 * METHOD_FLOOR:g} %)",
            f"error bound of {en} the noise allows (the {100 * CONFIDENCE:g} % confidence "
            f"interval of the mean + {100 * METHOD_FLOOR:g} %)", "%", "", simulated=True),
        f"{n}_error_ratio": design(f"{ja} の同定誤差 / 上限", f"{en} error / bound", "", "",
                                   simulated=True),
    }


def _recovered(n: str, ja: str, en: str, source: str) -> Fact:
    return Fact(f"{n}_recovered", Text(f"双子の真の {ja} を同定できる",
                                       f"the twin's true {en} is recovered"), source,
                f"design.{n}_error_ratio", criterion=Criterion("<=", 1.0, Text(
                    f"基準: 真値が各実験の平均の {100 * CONFIDENCE:g} % 信頼区間 (+ "
                    f"{100 * METHOD_FLOOR:g} %) に入る",
                    f"criterion: the truth lies in the {100 * CONFIDENCE:g} % confidence "
                    f"interval of the runs' mean (+ {100 * METHOD_FLOOR:g} %)")))


def _identified_signals(measured: Callable[[SimResult], np.ndarray], model: np.ndarray,
                        name: str, with_input: bool) -> Callable:
    def signals(s: SimResult) -> dict[str, np.ndarray]:
        # the identified model may be unstable (a short record, J ≤ 0): it then stops early
        simulated = np.full(len(s.t), np.nan)
        simulated[: min(len(model), len(s.t))] = model[: len(s.t)]
        out = {name: measured(s), f"{name}_sim": simulated,
               "u": s.u_applied[:, 0] if with_input else np.zeros(len(s.t))}
        if not with_input:  # internal (not declared): the runner's metrics need a reference
            out["r"] = np.zeros(len(s.t))
        return out

    return signals


# ------------------------------------------------------------------ Fig. 6: the arm


def _arm_run(values: dict[str, Any], frequency: float, seed_offset: int, duration: float,
             J_a: float, b_a: float, noise: bool = True) -> SimResult:
    t = times(duration, DT)
    u = values["amplitude"] * np.sin(2 * np.pi * frequency * t)
    sensor = _sensor(values, seed_offset) if noise else None
    return simulate(pp.arm_alone(J_a, b_a), feedforward.controller(), u[:, None], DT,
                    sensor=sensor)


def _arm_estimate(values: dict[str, Any], s: SimResult) -> np.ndarray:
    p = pp.TABLE5
    return fls.identify_arm(s.y_meas[:, 0], s.u_applied[:, 0], DT, values["omega_f"], p.t_a,
                            p.t_b, values["align_input"]).psi


def _build_fig6(values: dict[str, Any], plant: dict[str, Any], dt: float, duration: float
                ) -> Setup:
    truth = np.array([values["J_a_true"], values["b_a_true"]])
    runs = [_arm_run(values, f, k + 1, duration, *truth) for k, (f, _, _) in enumerate(TABLE3)]
    estimates = np.array([_arm_estimate(values, s) for s in runs])
    shown = _arm_run(values, values["frequency"], 0, duration, *truth)
    J_run, b_run = _arm_estimate(values, shown)
    model = (_arm_run(values, values["frequency"], 0, duration, J_run, b_run, noise=False).y[:, 0]
             if J_run > 0 else np.zeros(0))
    table = np.array([row[1:] for row in TABLE3])
    extra = {**_entries(("J_a", "b_a"), summary(estimates, truth), truth),
             "J_a_run": float(J_run), "b_a_run": float(b_run),
             "J_a_table3": float(table[:, 0].mean()), "b_a_table3": float(table[:, 1].mean()),
             "J_a_table3_std": float(table[:, 0].std()),
             "b_a_table3_std": float(table[:, 1].std()), "J_a_cad": J_A_CAD,
             "J_a_cad_error_pct": float(100 * abs(table[:, 0].mean() - J_A_CAD) / J_A_CAD)}
    signals = _identified_signals(lambda s: s.y_meas[:, 0], model, "phi", True)
    return Setup(pp.arm_alone(*truth), feedforward.controller(), shown.ref,
                 Design({}, (), extra), signals, _sensor(values), sim=shown)


_T3 = np.array([row[1:] for row in TABLE3])
_FIG6_STD = Text(
    f"表 3 の標準偏差 (9 回の母標準偏差) は b_a で {_T3[:, 1].std():.3g}、J_a は丸めた表の値から "
    f"{_T3[:, 0].std():.3g} (本文は 5.08×10⁻⁴)。",
    f"Table 3's standard deviations (population, over the nine runs): b_a "
    f"{_T3[:, 1].std():.3g}; J_a {_T3[:, 0].std():.3g} from the rounded table (the text "
    "prints 5.08×10⁻⁴). ")

PARALLEL_FIG6 = Scenario(
    id="parallel-fig6", figures=("parallel-fig6",), chapter=None, plant="parallel_rotary",
    method="identification",
    title=Text("アームの慣性モーメントと粘性摩擦の同定", "Identifying the arm's inertia and "
               "friction"),
    description=Text(
        "振子を外したアームに正弦波の電圧 u = sin 2πft を加え、角度 φ だけを測る (4.3.1 節)。"
        "φ の中心差分で φ̇, φ̈ を作り、すべての信号に同じフィルタ F(s) を通して、(15) から "
        "J_a h̃_3 + b_a h̃_2 = τ̃ の最小二乗解 (19) を求める。(15) の n K_dc u は定義がないので"
        "、(24) と同じくモータの式 (10) のトルク t_b u − t_a φ̇ と読んだ (b_a は (11) と同じ"
        "アーム自身の摩擦)。F は書かれていないので (ω_f/(s + ω_f))³ とした (仮定)。零次ホールド"
        "の入力は中心差分から見て半サンプル遅れるので、入力を (u[k−1] + u[k])/2 にそろえる "
        "(そろえないと J_a が Δt (b_a + t_a)/(2J_a) だけ大きく出る)。同定値は論文と同じく"
        "表 3 の 9 通りの入力での平均、図は表示中の入力での測定と、その実験の同定値による"
        "シミュレーションの比較 (図 6)。双子の真値は表 3 の平均 (変更できる)。測定雑音が大きい"
        "と、回帰の側の h̃_3 も雑音を含むので J_a が小さく出る (変数誤差)。" + _FIG6_STD.ja,
        "The arm without its pendulums gets a sine voltage u = sin 2πft; only its angle φ "
        "is measured (sec. 4.3.1). Central differences of φ give φ̇, φ̈; every signal "
        "passes through one filter F(s), and (15) becomes J_a h̃_3 + b_a h̃_2 = τ̃, solved "
        "by least squares (19). (15)'s n K_dc u is not defined: read as the motor torque of "
        "(10), t_b u − t_a φ̇, as (24) writes it (so b_a is the arm's own friction as in "
        "(11)). F is not given: (ω_f/(s + ω_f))³ (assumed). The held input is half a "
        "sample late for a central difference: the input is aligned as (u[k−1] + u[k])/2 "
        "(without it J_a comes out high by Δt (b_a + t_a)/(2J_a)). The identified values "
        "are the mean over table 3's nine inputs, as the paper's; the plot compares the "
        "measurement under the input shown with the simulation of that run's identified "
        "values (Fig. 6). The twin's truth: table 3's means (settable). With more "
        "measurement noise h̃_3 in the regressor is noisy too and J_a comes out low "
        "(errors in variables). " + _FIG6_STD.en),
    params=(
        float_param("frequency", 1.0, 0.05, 10.0, "Hz", "表示する実験の入力の周波数 f",
                    "input frequency f of the run shown", "table 3: sin 2πt", log=True),
        float_param("amplitude", 1.0, 0.05, 15.0, "V", "正弦波入力の振幅",
                    "amplitude of the sine input", "table 3"),
        float_param("J_a_true", float(_T3[:, 0].mean()), 1e-4, 0.1,
                    "kg·m²", "双子の真の J_a", "the twin's true J_a", "table 3", log=True),
        float_param("b_a_true", float(_T3[:, 1].mean()), 1e-4, 1.0, "N·m·s/rad",
                    "双子の真の b_a", "the twin's true b_a", "table 3", log=True),
        *_noise_params(),
        Param("align_input", True, kind="bool",
              label=Text("入力を半サンプルずらして差分にそろえる",
                         "align the held input with the differences (half a sample)"),
              source="(16)"),
    ),
    plant_params=(),
    signals=(
        Signal("phi", Text("測定した φ (双子の実験)", "measured φ (the twin's experiment)"),
               "rad", "angle"),
        Signal("phi_sim", Text("同定値によるシミュレーション", "simulation with the "
                               "identified values"), "rad", "angle", "dashed"),
        Signal("u", Text("入力電圧 u", "input voltage u"), "V", "input"),
    ),
    dt=DT, duration=DURATION, build=_build_fig6,
    facts=(
        Fact("J_a_mean", Text("アームの慣性モーメントの同定値 (表 3 の平均) は 7.03×10⁻³",
                              "the arm's identified inertia (table 3's mean) is 7.03×10⁻³"),
             "sec. 4.3.1, table 3", "design.J_a_table3", "7.03", "kg·m²",
             printed_unit="×10⁻³ kg·m²"),
        Fact("b_a_mean", Text("粘性摩擦係数の同定値 (表 3 の平均) は 5.32×10⁻²",
                              "the identified friction (table 3's mean) is 5.32×10⁻²"),
             "sec. 4.3.1, table 3", "design.b_a_table3", "5.32", "N·m·s/rad",
             printed_unit="×10⁻² N·m·s/rad"),
        Fact("b_a_std", Text("b_a の同定値の標準偏差は 7.46×10⁻³",
                             "the standard deviation of the identified b_a is 7.46×10⁻³"),
             "sec. 4.3.1, table 3", "design.b_a_table3_std", "0.746", "N·m·s/rad",
             printed_unit="×10⁻² N·m·s/rad"),
        Fact("cad_error", Text("CAD の算出値 9.467×10⁻³ との相対誤差率は 25.8 %",
                               "the relative error from CAD's 9.467×10⁻³ is 25.8 %"),
             "sec. 4.3.1", "design.J_a_cad_error_pct", "25.8", "%"),
        _recovered("J_a", "J_a", "J_a", "sec. 4.3.1, (19)"),
        _recovered("b_a", "b_a", "b_a", "sec. 4.3.1, (19)"),
    ),
    design_keys=("J_a_identified", "J_a_run", "J_a_std", "J_a_true", "J_a_error_pct",
                 "J_a_bound_pct", "J_a_error_ratio", "b_a_identified", "b_a_run", "b_a_std",
                 "b_a_true", "b_a_error_pct", "b_a_bound_pct", "b_a_error_ratio",
                 "J_a_table3", "b_a_table3", "J_a_table3_std", "b_a_table3_std", "J_a_cad",
                 "J_a_cad_error_pct"),
    design_labels={
        **_labels("J_a", "J_a", "J_a", "kg·m²", "J_a"),
        **_labels("b_a", "b_a", "b_a", "N·m·s/rad", "b_a"),
        "J_a_table3": design("表 3 の J_a の平均", "mean J_a of table 3", "kg·m²", ""),
        "b_a_table3": design("表 3 の b_a の平均", "mean b_a of table 3", "N·m·s/rad", ""),
        "J_a_table3_std": design("表 3 の J_a の標準偏差", "standard deviation of J_a in "
                                 "table 3", "kg·m²", ""),
        "b_a_table3_std": design("表 3 の b_a の標準偏差", "standard deviation of b_a in "
                                 "table 3", "N·m·s/rad", ""),
        "J_a_cad": design("CAD による J_a の算出値", "J_a computed by CAD", "kg·m²", ""),
        "J_a_cad_error_pct": design("表 3 の平均と CAD の値の相対誤差率",
                                    "relative error of table 3's mean from CAD's value",
                                    "%", ""),
    },
    panel_labels={"angle": Text("アームの角度 φ (図 6)", "arm angle φ (Fig. 6)"),
                  "input": Text("入力電圧 u", "input voltage u")},
    output_signal="phi", reference_signal="u", input_signal="u",
    metric_keys=("max_abs_u", "stable"))


# ------------------------------------------------------------ Figs. 7–9: the pendulums


def rod(length_cm: int) -> tuple[float, float]:
    """``m``, ``l_p`` of the rod of full length ``length_cm`` (sec. 2; uniform, ASSUMED)."""
    l_p = length_cm / 200
    return pp.ROD_DENSITY * 2 * l_p, l_p


def r_7(length_cm: int) -> float:
    """``r_7 = g l_p1 m_p1`` of the rod: known, not identified (sec. 4.3.2)."""
    m, l_p = rod(length_cm)
    return pp.TABLE5.g * l_p * m


def _pendulum_run(values: dict[str, Any], theta0: float, seed_offset: int, duration: float,
                  r9: float, b: float, noise: bool = True) -> SimResult:
    n = len(times(duration, DT))
    sensor = _sensor(values, seed_offset) if noise else None
    return simulate(pp.free_pendulum(r9, r_7(int(values["rod"])), b, theta0),
                    feedforward.controller(), np.zeros((n, 1)), DT, sensor=sensor)


def _pendulum_estimate(values: dict[str, Any], s: SimResult) -> np.ndarray:
    return fls.identify_pendulum(s.y_meas[:, 0], DT, values["omega_f"],
                                 r_7(int(values["rod"]))).psi


def _build_pendulum(values: dict[str, Any], plant: dict[str, Any], dt: float,
                    duration: float) -> Setup:
    length = int(values["rod"])
    cad, identified, _, b = TABLE4[length]
    truth = np.array([identified, b])
    starts = values["theta0"] + THETA0_STEP * np.arange(3)
    runs = [_pendulum_run(values, th, 1 + k + len(starts) * j, duration, *truth)
            for j in range(RUNS_PER_ANGLE) for k, th in enumerate(starts)]
    estimates = np.array([_pendulum_estimate(values, s) for s in runs])
    shown = _pendulum_run(values, values["theta0"], 0, duration, *truth)
    r9_run, b_run = _pendulum_estimate(values, shown)
    model = (_pendulum_run(values, values["theta0"], 0, duration, r9_run, b_run,
                           noise=False).y[:, 0] if r9_run > 0 else np.zeros(0))
    m, l_p = rod(length)
    extra = {**_entries(("r9", "b_p1"), summary(estimates, truth), truth),
             "r9_run": float(r9_run), "b_p1_run": float(b_run), "r9_cad": cad,
             "r9_table4_error_pct": 100 * abs(identified - cad) / cad, "m_p1": m,
             "l_p1": l_p, "r7": r_7(int(values["rod"]))}
    signals = _identified_signals(lambda s: s.y_meas[:, 0], model, "theta", False)
    return Setup(pp.free_pendulum(truth[0], r_7(length), truth[1], values["theta0"]),
                 feedforward.controller(), shown.ref, Design({}, (), extra), signals,
                 _sensor(values), sim=shown)


def _pendulum_facts(length_cm: int) -> tuple[Fact, ...]:
    cad, identified, printed, _ = TABLE4[length_cm]
    claim: Fact
    if length_cm == 10:
        claim = Fact("table4_error", Text(
            "全長 10 cm の振子で、CAD による算出値との相対誤差率が 12.6 %",
            "the 10 cm pendulum's relative error from the CAD value is 12.6 %"),
            "sec. 4.3.2, table 4", "design.r9_table4_error_pct", f"{printed:g}", "%")
    else:
        claim = Fact("table4_error", Text(
            "全長 10 cm 以外の振子で相対誤差率が 2 % 前後",
            "the pendulums other than the 10 cm one are within about 2 % of CAD"),
            "sec. 4.3.2, table 4", "design.r9_table4_error_pct", unit="%",
            criterion=Criterion("<", 3.0, Text("基準: 表 4 の値から計算した誤差 < 3 %",
                                               "criterion: the error from table 4's values "
                                               "< 3 %")))
    return (claim, _recovered("r9", "r_9", "r_9", "sec. 4.3.2, (23)"),
            _recovered("b_p1", "b_p1", "b_p1", "sec. 4.3.2, (23)"))


def _pendulum_scenario(figure: int, length_cm: int) -> Scenario:
    return Scenario(
        id=f"parallel-fig{figure}", figures=(f"parallel-fig{figure}",), chapter=None,
        plant="parallel_rotary", method="identification",
        title=Text(f"全長 {length_cm} cm の振子の慣性モーメントと粘性摩擦の同定",
                   f"Identifying the {length_cm} cm pendulum's inertia and friction"),
        description=Text(
            "アームと台座を外した振子を振り上げた状態から放し、自由応答の角度 θ だけを測る "
            "(4.3.2 節)。θ の中心差分で θ̇, θ̈ を作り、すべての信号に同じフィルタ F(s) を通して、"
            "(20) から r_9 h̃_6 + b_p1 h̃_5 = r_7 F[sin θ] の最小二乗解を求める。(21) は "
            "sin h̃_4 (フィルタ後の角度の正弦) と書くが、F は線形で sin は非線形なので、(20) に"
            "F を通した式にあるのは F[sin θ] であり、こちらを使う。r_7 = g l_p1 m_p1 は既知。"
            f"同定値は初期角を {THETA0_STEP:g} rad ずつ変えた 3 通りで各 {RUNS_PER_ANGLE} 回、"
            "計 9 回の平均 (論文は「初期値を変更し各 3 回」)。双子の"
            "真値は表 4 の同定値、棒の質量は表 5 の 20 cm の振子から "
            f"{pp.ROD_DENSITY:.2f} kg/m、重心は長さの半分 (仮定)。"
            f"図 {figure} は測定とその実験の同定値によるシミュレーションの比較。",
            "The pendulum, with arm and base removed, is released from a raised angle; only "
            "its angle θ is measured (sec. 4.3.2). Central differences of θ give θ̇, θ̈; "
            "every signal passes through one filter F(s), and (20) becomes "
            "r_9 h̃_6 + b_p1 h̃_5 = r_7 F[sin θ], solved by least squares. (21) writes "
            "sin h̃_4, the sine of the filtered angle; F is linear and sin is not, so the "
            "filtered (20) has F[sin θ], used here. r_7 = g l_p1 m_p1 is known. The "
            "identified values are the mean over three initial angles "
            f"{THETA0_STEP:g} rad apart, each measured {RUNS_PER_ANGLE} times (nine runs; the "
            "paper: three runs each, changing the initial value). The twin's truth: table 4's "
            "identified values; "
            f"the rod's mass {pp.ROD_DENSITY:.2f} kg/m from table 5's 20 cm rod, the centre of "
            f"mass at half the length (assumed). Fig. {figure} compares the measurement with the "
            "simulation of that run's identified values."),
        params=(
            Param("rod", str(length_cm), kind="choice",
                  choices=tuple(str(n) for n in sorted(TABLE4)),
                  label=Text("振子の全長", "pendulum's full length"), source="table 4",
                  choice_labels={str(n): Text(f"{n} cm", f"{n} cm") for n in sorted(TABLE4)}),
            float_param("theta0", THETA0, 0.1, 3.0, "rad", "初期角 θ(0) (倒立から)",
                        "initial angle θ(0) (from upright)", "assumed: sec. 4.3.2"),
            *_noise_params(),
        ),
        plant_params=(),
        signals=(
            Signal("theta", Text("測定した θ (双子の実験)", "measured θ (the twin's "
                                 "experiment)"), "rad", "angle"),
            Signal("theta_sim", Text("同定値によるシミュレーション", "simulation with the "
                                     "identified values"), "rad", "angle", "dashed"),
        ),
        dt=DT, duration=DURATION, build=_build_pendulum, facts=_pendulum_facts(length_cm),
        design_keys=("r9_identified", "r9_run", "r9_std", "r9_true", "r9_error_pct",
                     "r9_bound_pct", "r9_error_ratio", "b_p1_identified", "b_p1_run",
                     "b_p1_std", "b_p1_true", "b_p1_error_pct", "b_p1_bound_pct",
                     "b_p1_error_ratio", "r9_cad", "r9_table4_error_pct", "m_p1", "l_p1",
                     "r7"),
        design_labels={
            **_labels("r9", "r_9", "r_9", "kg·m²", "r_9"),
            **_labels("b_p1", "b_p1", "b_p1", "N·m·s/rad", "b_{p1}"),
            "r9_cad": design("CAD による r_9 の算出値 (表 4)", "r_9 computed by CAD (table 4)",
                             "kg·m²", ""),
            "r9_table4_error_pct": design("表 4 の同定値と CAD の値の相対誤差率",
                                          "relative error of table 4's identified value "
                                          "from CAD's", "%", ""),
            "m_p1": design("振子の質量 (仮定)", "pendulum mass (assumed)", "kg", "m_{p1}"),
            "l_p1": design("支点から重心までの長さ", "pivot to centre of mass", "m", "l_{p1}"),
            "r7": design("r_7 = g l_p1 m_p1 (既知)", "r_7 = g l_p1 m_p1 (known)", "N·m", "r_7"),
        },
        panel_labels={"angle": Text(f"振子の角度 θ (図 {figure})",
                                    f"pendulum angle θ (Fig. {figure})")},
        output_signal="theta", reference_signal="r", input_signal="u",
        metric_keys=("stable",))


SCENARIOS = (PARALLEL_FIG6, _pendulum_scenario(7, 10), _pendulum_scenario(8, 25),
             _pendulum_scenario(9, 40))
