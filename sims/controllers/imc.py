"""IMC around the saturated P loop (fig. 5.13, (5.20)–(5.24)).

``P`` is the loop of fig. 5.11 (P control (5.2) with the saturation (5.17) around the
compensated cart (5.1)); ``P_M`` is the same loop simulated inside the controller.
``x_f = C_0(s)[r_f - (y - y_M)]`` with ``C_0 = 1/(T_f s + 1)`` (5.24), and ``x_f`` is the
reference of the real P loop (5.21).

Packed parameters ``[F_1, v_max, a_f, Δt]`` with ``a_f = exp(-Δt/T_f)``; state
``[x_f, y_M]``. Logged signals: ``x_f``, ``y_M``, ``e_imc``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..blocks import lag_step, saturation
from ..engine import ControllerModel
from ..signatures import CONTROLLER_STEP
from .card import ControllerCard

LOG_NAMES = ("x_f", "y_m", "e_imc")


@njit(CONTROLLER_STEP, cache=True)
def imc_p_step(s, p, y, r, t, u, log):
    F_1, v_max, a_f, dt = p[0], p[1], p[2], p[3]
    y_m = s[1]
    e_imc = r[0] - (y[0] - y_m)
    x_f = lag_step(s, 0, e_imc, a_f)  # C_0(s) (5.24)
    u[0] = saturation(F_1 * (x_f - y[0]), v_max)  # P (5.21)
    # P_M: the same saturated P loop around 1/s, integrated exactly over Δt (ZOH)
    s[1] = y_m + dt * saturation(F_1 * (x_f - y_m), v_max)
    log[0] = x_f
    log[1] = y_m
    log[2] = e_imc


def controller(F_1: float, T_f: float, v_max: float | None, dt: float) -> ControllerModel:
    """Build the IMC controller of fig. 5.13 with filter time constant ``T_f``."""
    limit = math.inf if v_max is None else float(v_max)
    return ControllerModel(imc_p_step, np.array([F_1, limit, math.exp(-dt / T_f), dt]),
                           np.zeros(2), LOG_NAMES)


CARDS = (
    ControllerCard("imc_p", 4, imc_p_step, ("F_1", "v_max", "a_f", "Δt"),
                   ("real", "positive_inf", "fraction", "dt"), (4, 4), LOG_NAMES, 2,
                   "[x_f, y_M]", "fig. 5.13, (5.20)–(5.24)", "`a_f = e^{−Δt/T_f}`"),
)
