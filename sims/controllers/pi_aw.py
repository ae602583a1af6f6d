"""PI controller ``C(s) = K_P(1 + 1/(T_I s))`` (3.10) with optional input saturation and
back-calculation anti-windup (fig. 13.9).

``u_l = K_P e + I``, ``u = sat(u_l, v_max)``, and the integral part ``I`` integrates
``K_P e / T_I + (u − u_l)/T_t``: while the input saturates the tracking term pulls ``I``
back so it does not wind up; ``T_t = inf`` is the plain PI of figs. 3.x, 6.7, 14.x.

Packed parameters ``[K_P, T_I, v_max, 1/T_t, Δt]``, state ``[I]``.
Logged signals: ``e``, ``I``, ``u_l``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..blocks import integrator_step, saturation
from ..engine import ControllerModel
from ..signatures import CONTROLLER_STEP
from .card import ControllerCard

LOG_NAMES = ("e", "I", "u_l")


@njit(CONTROLLER_STEP, cache=True)
def pi_aw_step(s, p, y, r, t, u, log):
    K_P, T_I, v_max, inv_T_t, dt = p[0], p[1], p[2], p[3], p[4]
    e = r[0] - y[0]
    integral = s[0]
    u_l = K_P * e + integral
    v = saturation(u_l, v_max)
    integrator_step(s, 0, K_P * e / T_I + (v - u_l) * inv_T_t, dt)
    u[0] = v
    log[0] = e
    log[1] = integral
    log[2] = u_l


def controller(K_P: float, T_I: float, dt: float, v_max: float | None = None,
               T_t: float | None = None) -> ControllerModel:
    """Build the PI controller; ``v_max=None`` no saturation, ``T_t=None`` no anti-windup."""
    params = np.array([K_P, T_I, math.inf if v_max is None else v_max,
                       0.0 if T_t is None else 1.0 / T_t, dt])
    return ControllerModel(pi_aw_step, params, np.zeros(1), LOG_NAMES)


CARDS = (
    ControllerCard("pi_aw", 6, pi_aw_step, ("K_P", "T_I", "v_max", "1/T_t", "Δt"),
                   ("real", "positive_inf", "positive_inf", "nonneg", "dt"), (5, 5),
                   LOG_NAMES, 1, "[I]", "(3.10), fig. 13.9",
                   "`T_I = inf`: P only; `1/T_t = 0`: no anti-windup"),
)
