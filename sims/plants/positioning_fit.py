"""The cart's positioning preset (ch. 5), fitted once to the lecture's experiments.

A drive dead zone alone cannot give the lecture's numbers: in the velocity loop of fig. 4.11
a P loop (5.2) stops where the voltage at standstill reaches the dead zone ``d``, ``K_a d T /
F_v`` short of the target (:func:`sims.plants.cart.equivalent_velocity_dead_zone`), so fig.
4.7's 0.1 V leaves 1.06 mm, not fig. 5.3's 1.3 mm; and a dead zone that also holds the
running cart back (12 % of the 15 mm/s of v_max) makes fig. 5.14's IMC overshoot by 4–6 %,
where the experiment shows none.

The friction of the twin is therefore Stribeck's (:func:`sims.plants.cart.friction_speed`):
a breakaway ``d`` at rest falling, once moving, to the running friction ``d_r`` over the
speed ``v_s``. Its three numbers come from the lecture:

* ``d_r = 0`` (assumed): the motor's rotational friction is small (ch. 4.1) and fig. 4.7
  fits ẏ by 0.083 u at speed, without an offset;
* ``v_s``: fig. 4.7's motor, driven open loop, stops for ``|u| < 0.1`` V
  (:func:`sims.plants.cart.open_loop_stop_voltage`, bisection);
* ``d``: fig. 5.3's P loop stops 1.3 mm short (the scenario's own run with the encoder of
  exercise 4.3, bisection on ``d``); the fit gives 0.122 V, the 0.12 V the lecture adds to
  the driver voltage to cancel the dead zone (ch. 6, note 2);
* the drive gain ``k_true`` at speed: fig. 4.7's least squares on its record (stops
  included) reads the lecture's k = 0.083 (4.7) (bisection on the scenario's own run with
  the open-loop friction drive of :func:`sims.plants.cart.drive`). ``v_s`` and ``k_true``
  depend on each other (the stop voltage is ``d_r + (v_s/k)(1 + ln(kΔ/v_s))``): ``v_s`` is
  refitted for every ``k_true`` tried. The same apparatus serves ch. 4 and ch. 5.

``python -m sims.plants.positioning_fit`` re-fits it and writes :data:`FITTED`, which the repo
commits; ``tests/test_sims_positioning_fit.py`` checks that the committed values are what the
fit gives and that the preset reproduces the lecture's numbers.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path
from typing import Any

from .cart import CartParams, closed_loop_is_monotone, encoder_resolution, open_loop_stop_voltage

P = CartParams()
#: the committed output of :func:`main`
FITTED = Path(__file__).with_name("positioning_fit.json")
#: fig. 4.7: "|u(t)| < 0.1 [V] でモータが止まる"
STOP_VOLTAGE = 0.1
#: fig. 5.3: "1.3 [mm] 程度の定常偏差が残った"
P_OFFSET = 1.3e-3
#: ch. 4.1 and fig. 4.7: the running friction (assumed 0, see the module docstring)
RUNNING_FRICTION = 0.0
#: (4.7): "k = 0.083 [m/s/V]", what fig. 4.7's identification reads
K_IDENTIFIED = 0.083


def quantization(params: CartParams = P) -> float:
    """The encoder resolution of exercise 4.3 [m]."""
    return encoder_resolution(params.counts_per_rev, params.gear_ratio, params.wheel_diameter)


def stribeck_speed_for(breakaway: float, running: float = RUNNING_FRICTION,
                       stop_voltage: float = STOP_VOLTAGE, k: float = P.k,
                       tol: float = 1e-12) -> float:
    """The ``v_s`` at which fig. 4.7's open-loop motor stops at ``stop_voltage``.

    The stop voltage rises with ``v_s`` from ``d_r`` (``v_s → 0``) to ``d`` (``v_s = kΔ``),
    so bisection on ``(0, k(d − d_r))``.
    """
    if not running < stop_voltage < breakaway:
        raise ValueError(f"{stop_voltage} V is not between d_r = {running} and d = {breakaway}")
    lo, hi = 0.0, k * (breakaway - running)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if open_loop_stop_voltage(breakaway, running, mid, k) > stop_voltage:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def preset_values(breakaway: float, running: float = RUNNING_FRICTION,
                  k_true: float = P.k) -> dict[str, float]:
    """The plant settings of the preset for the breakaway ``d`` and the drive gain
    ``k_true`` (``v_s`` from fig. 4.7's stop voltage)."""
    return {"dead_zone": breakaway, "running_friction": running,
            "stribeck_speed": stribeck_speed_for(breakaway, running, k=k_true),
            "k_true": k_true, "quantization": quantization()}


def identified_gain(plant: dict[str, float]) -> float:
    """Fig. 4.7's least-squares k (4.7) read off the scenario's run on ``plant``."""
    return float(_run("fig4.7", plant).design["k_identified"])


def fit_drive_gain(breakaway: float, target: float = K_IDENTIFIED, tol: float = 1e-9
                   ) -> float:
    """The drive gain at speed whose fig. 4.7 record least squares reads as ``target``,
    ``v_s`` refitted to the stop voltage for each (bisection: the reading rises with it)."""
    lo, hi = target, 1.2 * target
    if not identified_gain(preset_values(breakaway, k_true=lo)) < target < identified_gain(
            preset_values(breakaway, k_true=hi)):
        raise ValueError(f"k = {target} is not bracketed by k_true in [{lo}, {hi}]")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if identified_gain(preset_values(breakaway, k_true=mid)) > target:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _run(scenario_id: str, plant: dict[str, float]):
    from ..runner import run  # the scenario's own run: the same model, loop and reading

    return run(scenario_id, plant=plant, max_points=10)


def offset(scenario_id: str, plant: dict[str, float]) -> float:
    """``|steady_state_error|`` of the scenario's run: the largest over its steps [m]."""
    return abs(float(_run(scenario_id, plant).metrics["steady_state_error"]))


def fit_breakaway(target: float = P_OFFSET, lo: float = 0.1001, hi: float = 0.2,
                  tol: float = 1e-9) -> float:
    """The breakaway ``d`` whose P loop (fig. 5.3) stops ``target`` short (bisection: the
    offset ``K_a d T/F_v`` rises with ``d``)."""
    f_lo = offset("fig5.3", preset_values(lo)) - target
    f_hi = offset("fig5.3", preset_values(hi)) - target
    if not f_lo < 0.0 < f_hi:
        raise ValueError(f"{target} m is not bracketed by d in [{lo}, {hi}] V")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if offset("fig5.3", preset_values(mid)) > target:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def compute() -> dict[str, Any]:
    """The fit and what the preset gives, as :func:`main` writes it."""
    d = fit_breakaway()  # the P offset K_a d T/F_v does not depend on the drive gain
    k_true = fit_drive_gain(d)
    plant = preset_values(d, k_true=k_true)
    imc = _run("fig5.14", plant).metrics
    fig4_7 = _run("fig4.7", plant).design
    return {
        "dead_zone_V": round(d, 9), "running_friction_V": RUNNING_FRICTION,
        "stribeck_speed_m_s": round(plant["stribeck_speed"], 12),
        "k_true_m_per_s_V": round(k_true, 9),
        "fig4_7_k_identified": round(float(fig4_7["k_identified"]), 9),
        "fig4_7_stop_voltage_identified_V": round(float(fig4_7["dead_zone_identified"]), 6),
        "quantization_m": quantization(),
        "stop_voltage_V": round(open_loop_stop_voltage(d, RUNNING_FRICTION,
                                                       plant["stribeck_speed"], k_true), 9),
        "closed_loop_monotone": closed_loop_is_monotone(d, RUNNING_FRICTION,
                                                        plant["stribeck_speed"], k=k_true),
        "p_offset_mm": round(offset("fig5.3", plant) * 1e3, 6),
        "saturated_p_offset_mm": round(offset("fig5.12", plant) * 1e3, 6),
        "pi_offset_mm": round(offset("fig5.6", plant) * 1e3, 6),
        "ip_offset_mm": round(offset("fig5.8", plant) * 1e3, 6),
        "imc_overshoot_pct": round(float(imc["overshoot_pct"]), 6),
        "imc_offset_mm": round(abs(float(imc["steady_state_error"])) * 1e3, 6),
        "source": "sims/plants/positioning_fit.py: d by bisection on fig. 5.3's simulated "
                  "P offset (1.3 mm, encoder of ex. 4.3), v_s by bisection on fig. 4.7's "
                  "open-loop stop voltage (0.1 V), k_true by bisection on fig. 4.7's "
                  "least-squares k (0.083), d_r = 0 (ch. 4.1, fig. 4.7)",
    }


@lru_cache(maxsize=1)
def fitted() -> dict[str, Any]:
    """The committed fit (:data:`FITTED`)."""
    return json.loads(FITTED.read_text(encoding="utf-8"))


def apparatus_preset() -> dict[str, float]:
    """Ch. 5's apparatus preset: the fitted Stribeck friction and the encoder."""
    f = fitted()
    return {"dead_zone": float(f["dead_zone_V"]),
            "running_friction": float(f["running_friction_V"]),
            "stribeck_speed": float(f["stribeck_speed_m_s"]),
            "k_true": float(f["k_true_m_per_s_V"]),
            "quantization": float(f["quantization_m"])}


def main() -> int:
    out = compute()
    if not all(math.isfinite(v) for v in out.values() if isinstance(v, float)):
        raise SystemExit("the fit did not converge")
    FITTED.write_text(json.dumps(out, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    print(json.dumps(out, ensure_ascii=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
