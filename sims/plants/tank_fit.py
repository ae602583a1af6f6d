"""The tanks' apparatus presets, fitted once to the lecture's experiments (figs. 12.5, 14.5).

**Level sensor (fig. 12.5).** The twin's sensor is a resistive tape in a divider
(:class:`sims.plants.tank.ResistiveLevelSensor`), not the inverse of the lecture's cubic
(12.2): the draining experiment's least-squares cubic is then identified from data. Its
three constants (supply, ``r_0``, ``G``) are fitted once so that the lecture's cubic reads
the twin's sensor as the true level over the 41 samples of (12.1) (least squares on the
level error): what the lecture's calibration says about its own sensor.

**Leaky tank (fig. 14.5).**

The twin of fig. 14.5 is the Torricelli tank ``A ḣ = k_p dz(u, u_d) − f a √(2gh)`` whose
pump (``k_p``, ``u_d``) is fitted to the two equilibria of fig. 14.5 (0.07 m at 0.8 V,
0.104 m at 0.95 V) for any flow coefficient ``f`` (:func:`sims.plants.tank.torricelli_pump_fit`),
so ``k = Δy(∞)/Δu = 0.2267`` (14.28) holds for every ``f``. The step's 63 % time does not:
with exercise 12.1's ``f = 0.9`` it is about 190 s, while the lecture reads T = 230 s off
its experiment. The apparatus's own flow coefficient ``f_true`` is the ``f`` whose
simulated step (the scenario's own run, read by the lecture's 63 % rule) takes 230 s.

``python -m sims.plants.tank_fit`` re-fits it and writes :data:`FITTED`, which the repo
commits; ``tests/test_sims_tank_fit.py`` checks that the committed value is what the fit
gives and that the preset reproduces k, T and the final level.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from .tank import ResistiveLevelSensor, TankParams, calibration_poly

P = TankParams()
#: the committed output of :func:`main`
FITTED = Path(__file__).with_name("tank_fit.json")


def step_time_constant(f_true: float) -> float:
    """T read off fig. 14.5's simulated step (the 63 % time) for flow coefficient ``f_true``."""
    from ..runner import run  # the scenario's own run: the same model, step and reading

    return float(run("fig14.5", plant={"f_true": f_true}, max_points=None).design["T"])


def fit_flow_coefficient(T_target: float = P.T_leaky, lo: float = 0.4, hi: float = 1.0,
                         tol: float = 1e-9) -> float:
    """The ``f_true`` whose step takes ``T_target`` to 63 % (bisection: T falls as f rises).

    Examples
    --------
    >>> round(fit_flow_coefficient(), 3)  # doctest: +SKIP
    0.744
    """
    t_lo, t_hi = step_time_constant(lo) - T_target, step_time_constant(hi) - T_target
    if not t_lo > 0.0 > t_hi:
        raise ValueError(f"T = {T_target} s is not bracketed by f in [{lo}, {hi}]")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if step_time_constant(mid) > T_target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


#: the sampled levels of the draining experiment (12.1): 41 from 0.169 m to 0.048 m
def _calibration_levels() -> np.ndarray:
    from ..design.calibration import draining_level, sample_times

    return draining_level(sample_times())


def lecture_reading_error(sensor: ResistiveLevelSensor) -> np.ndarray:
    """Level the lecture's cubic (12.2) reads from ``sensor`` minus the true level, at the
    41 levels of the draining experiment (12.1) [m]."""
    h = _calibration_levels()
    return np.polyval(calibration_poly(), sensor.voltage(h)) - h


def fit_level_sensor() -> ResistiveLevelSensor:
    """The resistive sensor (supply, ``r_0``, ``G``) that the cubic (12.2) calibrates best
    (least squares on :func:`lecture_reading_error`).

    Examples
    --------
    >>> s = fit_level_sensor()  # doctest: +SKIP
    >>> float(np.max(np.abs(lecture_reading_error(s)))) < 0.003  # doctest: +SKIP
    True
    """
    from scipy.optimize import least_squares

    def residual(p: np.ndarray) -> np.ndarray:
        return lecture_reading_error(ResistiveLevelSensor(*map(float, p)))

    # start: a 3.3 V divider whose tape halves its resistance over the range (see the docs)
    sol = least_squares(residual, [3.3, 1.2, 4.0], xtol=1e-14, ftol=1e-14, gtol=1e-14)
    if not sol.success:
        raise ValueError(f"the level-sensor fit did not converge: {sol.message}")
    return ResistiveLevelSensor(*(float(v) for v in sol.x))


@lru_cache(maxsize=1)
def fitted() -> dict[str, Any]:
    """The committed fit (:data:`FITTED`)."""
    return json.loads(FITTED.read_text(encoding="utf-8"))


def apparatus_preset_orifice() -> dict[str, float]:
    """Fig. 14.5's apparatus preset: the fitted flow coefficient (T = 230 s, (14.28))."""
    return {"f_true": float(fitted()["f_true"])}


def apparatus_level_sensor() -> ResistiveLevelSensor:
    """Fig. 12.5's apparatus sensor: the committed fit of :func:`fit_level_sensor`."""
    s = fitted()["level_sensor"]
    return ResistiveLevelSensor(float(s["supply"]), float(s["r0"]), float(s["gradient"]))


def main() -> int:
    f = fit_flow_coefficient()
    sensor = fit_level_sensor()
    error = lecture_reading_error(sensor)
    out = {"f_true": round(f, 9), "T_target_s": P.T_leaky,
           "T_63_s": round(step_time_constant(f), 6),
           "source": "sims/plants/tank_fit.py: fig. 14.5's step read by the 63 % rule, "
                     "bisection on f_true; the pump fitted to 0.07 m / 0.8 V and 0.104 m / "
                     "0.95 V for every f (torricelli_pump_fit)",
           "level_sensor": {
               "supply": round(sensor.supply, 9), "r0": round(sensor.r0, 9),
               "gradient": round(sensor.gradient, 9),
               "max_reading_error_m": round(float(np.max(np.abs(error))), 9),
               "source": "sims/plants/tank_fit.py: the resistive sensor whose reading the "
                         "cubic (12.2) maps to the true level over the 41 levels of (12.1), "
                         "least squares"}}
    if not math.isfinite(out["T_63_s"]):
        raise SystemExit("the fit did not converge")
    FITTED.write_text(json.dumps(out, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    print(json.dumps(out, ensure_ascii=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
