"""The RC circuit of ch. 1 with dead time inside a feedback loop: ch. 2 and ch. 3.

Plant (2.20)/(3.14): ``k e^{-L_0 s}/((T_1 s+1)(T_2 s+1))`` with the fitted (1.9), or its
half-rule model (2.21)/(2.22); the simulated dead time the true ``N``-sample delay of the
Arduino program or a Padé model; the board's output range and ADC as realism. Shared by the
mode decomposition + IMC of ch. 2 and the SIMC PI of ch. 3: the plant parameters, the plant
construction, the applied input, the input limit and the signals.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..design.simc import half_rule
from ..engine import SimResult
from ..labels import DEAD_TIME_CHOICES
from ..params import Param, ParamError, Text
from ..plants import rc
from ..plants.base import PlantModel
from ..plants.delay import DEAD_TIME_MODELS, delay_samples
from .base import (
    Signal,
    float_param,
)

DT = rc.DT  # 0.1 s: ch. 1.3 (the text of ch. 2/3 does not restate it)
#: "the Padé pole is not moved": unchanged up to rounding of the eigenvalue solver
POLE_KEPT = 1e-9
PLANT_MODELS = ("second_order", "half_rule")
PLANT_MODEL_CHOICES = {
    "second_order": Text("むだ時間のある 2 次遅れ系 (2.20)", "second-order lag with dead time "
                         "(2.20)"),
    "half_rule": Text("ハーフルールの設計モデル (2.21)", "half-rule design model (2.21)"),
}


def plant_params() -> tuple[Param, ...]:
    """Plant (2.20)/(3.14) parameters and how the simulated plant realizes it."""
    return (
        float_param("k", rc.K_FIT2, 0.1, 5.0, "", "ゲイン k", "gain k", "(1.9), (2.20)"),
        float_param("T1", rc.T1_FIT2, 0.05, 20.0, "s", "時定数 T_1", "time constant T_1",
                    "(1.9), (2.20)", log=True),
        float_param("T2", rc.T2_FIT2, 0.01, 20.0, "s", "時定数 T_2", "time constant T_2",
                    "(1.9), (2.20)", log=True),
        float_param("L0", rc.L0, 0.1, 10.0, "s", "むだ時間 L_0 (真の遅延は N = L_0/Δt サンプル)",
                    "dead time L_0 (true delay: N = L_0/Δt samples)", "(2.20), ch. 1.3"),
        Param("dead_time", "true", kind="choice", choices=DEAD_TIME_MODELS,
              label=Text("シミュレーションするむだ時間: 真の遅延 / 1 次・2 次パデ近似",
                         "simulated dead time: true delay / 1st- or 2nd-order Padé"),
              source="(1.11), (1.12), ch. 1.3", choice_labels=DEAD_TIME_CHOICES),
        Param("plant_model", "second_order", kind="choice", choices=PLANT_MODELS,
              label=Text("制御対象: 2 次遅れ (2.20) / ハーフルールの設計モデル (2.21)",
                         "plant: second-order lag (2.20) / half-rule design model (2.21)"),
              source="(2.20), (2.21)", choice_labels=PLANT_MODEL_CHOICES),
    )


def half_rule_model(values: dict[str, Any]) -> tuple[float, float, float]:
    """``k, T, L`` of (2.21) by the half rule (2.22)."""
    T, L = half_rule(values["T1"], values["T2"], values["L0"])
    return values["k"], T, L


def loop_plant(values: dict[str, Any], plant_values: dict[str, Any], dt: float
               ) -> tuple[PlantModel, int, PlantModel]:
    """Simulated plant, its true input delay in samples, and its delay-free ideal twin.

    ``plant_model = "second_order"``: (2.20) with ``L_0``; ``"half_rule"``: the design
    model (2.21) itself with dead time ``L`` (so the design is checked on its own model).
    The ideal twin (no input limit, Padé instead of a true delay) is what the sampled-loop
    stability probe linearizes.
    """
    u_max = plant_values.get("u_max", 0.0)
    if values["plant_model"] == "half_rule":
        k, T, L = half_rule_model(values)
        # a lag k/(Ts+1) with state x_1 and output (k/T) x_1, as (2.5), (2.6)
        A1, B1, C1 = np.array([[-1.0 / T]]), np.array([[1.0]]), np.array([[k / T]])
        model_kind = values["dead_time"]
        Am, Bm, Cm = rc.with_dead_time(A1, B1, C1, L, model_kind)
        Ai, Bi, Ci = rc.with_dead_time(A1, B1, C1, L,
                                       "pade1" if model_kind == "true" else model_kind)
        n = delay_samples(L, dt) if model_kind == "true" else 0
        return (rc.state_space_plant(Am, Bm, Cm, "fopdt", u_max), n,
                rc.state_space_plant(Ai, Bi, Ci, "fopdt_pade"))
    return rc.plant(values["k"], values["T1"], values["T2"], values["L0"],
                    values["dead_time"], dt, u_max)


def applied_input(sim: SimResult, plant_values: dict[str, Any]) -> np.ndarray:
    """The controller output as the board puts it out: clipped to ``[0, u_max]``."""
    u = sim.u[:, 0].copy()
    u_max = plant_values.get("u_max", 0.0)
    if u_max > 0.0:
        u = np.clip(u, 0.0, u_max)
    return u


def saturation_limit(plant_values: dict[str, Any]) -> float | None:
    u_max = plant_values.get("u_max", 0.0)
    return u_max if u_max > 0.0 else None


def check_design_model(T: float, L: float) -> None:
    """(2.7)–(2.10) need ``2T ≠ L``; otherwise ``z_1`` is not controllable."""
    if abs(2 * T - L) < 1e-6 * max(1.0, T):
        raise ParamError([{
            "loc": ["params", "L0"], "field": "L0", "value": L,
            "msg": f"params.L0: half-rule L = {L:.6g} s equals 2T = {2 * T:.6g} s, so "
                   "z_1 is not controllable ((2.7), (2.10) divide by 2T − L)",
            "allowed": {"constraint": "2T != L"},
        }])


LOOP_PANELS = {"main": Text("出力 y = e_o", "output y = e_o"),
               "input": Text("入力 u", "input u")}

LOOP_SIGNALS = (
    Signal("r", Text("目標値 r_f", "reference r_f"), "V", "main", "dotted"),
    Signal("y", Text("出力 y = e_o", "output y = e_o"), "V", "main"),
    Signal("y_meas", Text("計測値 (AD 変換後)", "measured (after the ADC)"), "V", "main",
           "dotted"),
    Signal("u", Text("入力 u", "input u"), "V", "input"),
)
