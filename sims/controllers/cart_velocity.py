"""The cart's velocity loop of fig. 4.11 as the Arduino program runs it, one sample at Δt.

``ẏ[k] = (y[k] − y[k−1])/Δt`` (4.6) from the encoder position, ``v_1 = v_0/K_a`` (4.16)
with the loop gain ``K_a = F_v k/(1 + F_v k)`` (4.15), ``u = F_v (v_1 − ẏ)`` (4.9); at the
first sample there is no previous position and ``ẏ = 0``. The reference input is the
velocity command ``v_0``, the output the driver voltage ``u``.

The scenarios of ch. 4–5 solve this loop as the lecture's algebraic loop inside the cart
plant (:mod:`sims.plants.cart`); this step is the discrete program of the firmware
(controller ``cart_velocity``, and the inner loop of a cascaded ch. 5 controller).

Packed parameters ``[F_v, K_a, Δt]``, state ``[y_prev, primed]`` (``primed`` is 1 once a
position was seen). Logged signals: ``ydot``, ``v_1``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..engine import ControllerModel
from ..signatures import CONTROLLER_STEP
from .card import ControllerCard

LOG_NAMES = ("ydot", "v_1")


@njit(CONTROLLER_STEP, cache=True)
def cart_velocity_step(s, p, y, r, t, u, log):
    F_v, K_a, dt = p[0], p[1], p[2]
    ydot = 0.0
    if s[1] > 0.5:
        ydot = (y[0] - s[0]) / dt  # (4.6)
    s[0] = y[0]
    s[1] = 1.0
    v1 = r[0] / K_a  # gain compensation (4.16), K_a of (4.15)
    u[0] = F_v * (v1 - ydot)  # velocity feedback (4.9)
    log[0] = ydot
    log[1] = v1


def controller(F_v: float, K_a: float, dt: float) -> ControllerModel:
    """The fig. 4.11 program with gain ``F_v`` (4.14) and loop gain ``K_a`` (4.15)."""
    return ControllerModel(cart_velocity_step, np.array([F_v, K_a, dt]), np.zeros(2),
                           LOG_NAMES)


CARDS = (
    ControllerCard(
        "cart_velocity", 0, cart_velocity_step, ("F_v", "K_a", "Δt"),
        ("positive", "positive", "dt"), (3, 3), LOG_NAMES, 2, "[y_prev, primed]",
        "fig. 4.11, (4.6)(4.9)(4.15)(4.16)",
        "`r` is `v_0`: `u = F_v (v_0/K_a − (y[k] − y[k−1])/Δt)`, ẏ = 0 at k = 0"),
)
