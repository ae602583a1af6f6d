"""P, PI and IP position control with optional input saturation (lecture ch. 5).

Packed parameters ``[F_1, F_0, v_max, Δt]`` (``v_max = inf`` means no saturation),
state ``[x_c]`` (the integral of the error). Logged signals: ``e``, ``x_c``, ``v1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..blocks import integrator_step, saturation
from ..engine import ControllerModel
from ..signatures import CONTROLLER_STEP
from .card import ControllerCard

LOG_NAMES = ("e", "x_c", "v1")


@njit(CONTROLLER_STEP, cache=True)
def p_step(s, p, y, r, t, u, log):
    e = r[0] - y[0]
    v1 = p[0] * e  # (5.2)
    u[0] = saturation(v1, p[2])  # (5.17)
    log[0] = e
    log[1] = 0.0
    log[2] = v1


@njit(CONTROLLER_STEP, cache=True)
def pi_step(s, p, y, r, t, u, log):
    e = r[0] - y[0]
    x_c = integrator_step(s, 0, e, p[3])
    v1 = p[0] * e + p[1] * x_c  # (5.8)
    u[0] = saturation(v1, p[2])  # (5.17)
    log[0] = e
    log[1] = x_c
    log[2] = v1


@njit(CONTROLLER_STEP, cache=True)
def ip_step(s, p, y, r, t, u, log):
    e = r[0] - y[0]
    x_c = integrator_step(s, 0, e, p[3])
    v1 = -p[0] * y[0] + p[1] * x_c  # (5.13)
    u[0] = saturation(v1, p[2])  # (5.17), fig. 5.9
    log[0] = e
    log[1] = x_c
    log[2] = v1


_STEPS = {"p": p_step, "pi": pi_step, "ip": ip_step}


def controller(kind: str, F_1: float, F_0: float = 0.0, v_max: float | None = None,
               dt: float = 0.001) -> ControllerModel:
    """Build a P/PI/IP controller.

    Parameters
    ----------
    kind : {"p", "pi", "ip"}
    F_1, F_0 : float
        Gains of (5.2), (5.8), (5.13).
    v_max : float, optional
        Saturation of the output (5.17); None for none.
    dt : float
        Sample period Δt of the integrator.
    """
    limit = math.inf if v_max is None else float(v_max)
    return ControllerModel(_STEPS[kind], np.array([F_1, F_0, limit, dt]), np.zeros(1),
                           LOG_NAMES)


def _card(name: str, wire_id: int, step, equations: str) -> ControllerCard:
    return ControllerCard(name, wire_id, step, ("F_1", "F_0", "v_max", "Δt"),
                          ("real", "real", "positive_inf", "dt"), (4, 4), LOG_NAMES, 1,
                          "[x_c]", equations)


CARDS = (
    _card("p", 1, p_step, "(5.2)(5.17)"),
    _card("pi", 2, pi_step, "(5.8)(5.17)"),
    _card("ip", 3, ip_step, "(5.13)(5.17), fig. 5.9"),
)
