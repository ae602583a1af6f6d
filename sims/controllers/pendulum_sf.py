"""State feedback of the inverted pendulum with the observer of its subsystem (ch. 7).

The compensated cart of fig. 7.3 (IP loop (5.13) with ``F_1 = 2/T``, ``F_0 = 1/T²``
(5.15), ``r/v = 1/(Ts + 1)²`` (7.8)) runs inside the step; around it the state feedback
``v = −Fx + v_0`` (7.31) on ``x = [q, q̇, r, u_1]`` (7.10). ``q = r + Lθ`` (7.4) comes from
the two encoders, ``q̇`` from the observer (7.30) of the pendulum subsystem, and ``u_1``
is the IP loop's own integral. The reference ``r_f`` is ``r_0`` through the rate-limited
lag of fig. 7.5, and ``v_0 = r_f / T_{q,v0}(0)`` (7.32).

Measurements ``y = [r, θ, …]``, reference ``[r_0]``, output the cart's velocity command
``v_0`` (the velocity loop of fig. 4.11 is the plant's).

Packed parameters (20)::

    [f_1, f_2, f_3, f_4,          F of (7.13)
     v0_gain,                     1/T_{q,v0}(0) of (7.32)
     a_11, a_12, a_21, a_22,      observer (7.30) over Δt (ZOH): x̂ ← A_o x̂ + B_o [r, q]
     b_11, b_12, b_21, b_22,
     L, F_1, F_0, v_max,          q = r + Lθ (7.4); IP (5.13), saturation (5.17)
     a_0, rate·Δt, Δt]            fig. 7.5, a_0 = e^{−Δt/T_0}

State ``[q̂, q̂̇, x_c, r_f]`` (``u_1 = F_0 x_c``). Logged: ``q``, ``qdot_hat``, ``v``,
``r_f``, ``u_1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..blocks import integrator_step, rate_limited_lag_step, saturation, zoh
from ..engine import ControllerModel
from ..signatures import CONTROLLER_STEP

LOG_NAMES = ("q", "qdot_hat", "v", "r_f", "u_1")
N_PARAMS = 20


@njit(CONTROLLER_STEP, cache=True)
def pendulum_sf_step(s, p, y, r, t, u, log):
    L, F_1, F_0, v_max, a_0, rate_dt, dt = p[13], p[14], p[15], p[16], p[17], p[18], p[19]
    r_cart = y[0]
    q = r_cart + L * y[1]  # (7.4)
    r_f = rate_limited_lag_step(s, 3, r[0], a_0, rate_dt)  # fig. 7.5
    qdot_hat = s[1]  # q̇ from the observer (7.30)
    u_1 = F_0 * s[2]
    v = -(p[0] * q + p[1] * qdot_hat + p[2] * r_cart + p[3] * u_1) + p[4] * r_f  # (7.31)
    u[0] = saturation(u_1 - F_1 * r_cart, v_max)  # IP (5.13), (5.17): fig. 7.3
    integrator_step(s, 2, v - r_cart, dt)  # u̇_1 = F_0 (v − r)
    q_hat = s[0]
    s[0] = p[5] * q_hat + p[6] * qdot_hat + p[9] * r_cart + p[10] * q  # (7.30)
    s[1] = p[7] * q_hat + p[8] * qdot_hat + p[11] * r_cart + p[12] * q
    log[0] = q
    log[1] = qdot_hat
    log[2] = v
    log[3] = r_f
    log[4] = u_1


def controller(F, v0_gain: float, A_u, B_u, C_u, K, L: float, T: float, dt: float,
               T_0: float, rate: float, v_max: float | None = None) -> ControllerModel:
    """Pack the ch. 7 controller: ``F`` (1 × 4), the observer gain ``K`` of (7.30) for the
    subsystem ``(A_u, B_u, C_u)`` (7.16), the cart time constant ``T`` (7.8)."""
    A_o = np.asarray(A_u, float) - np.asarray(K, float).reshape(2, 1) @ np.asarray(C_u, float)
    B_o = np.hstack([np.asarray(B_u, float).reshape(2, 1), np.asarray(K, float).reshape(2, 1)])
    Ad, Bd = zoh(A_o, B_o, dt)  # inputs [r, q] held over Δt
    limit = math.inf if v_max is None else float(v_max)
    params = np.array([*np.ravel(F), v0_gain, *Ad.ravel(), *Bd.ravel(), L, 2.0 / T,
                       1.0 / T**2, limit, math.exp(-dt / T_0), rate * dt, dt])  # (5.15)
    return ControllerModel(pendulum_sf_step, params, np.zeros(4), LOG_NAMES)
