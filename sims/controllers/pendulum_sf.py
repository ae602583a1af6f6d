"""State feedback of the inverted pendulum with the observer of its subsystem (ch. 7, 8).

The compensated cart of fig. 7.3 (IP loop (5.13) with ``F_1 = 2/T``, ``F_0 = 1/T²``
(5.15), ``r/v = 1/(Ts + 1)²`` (7.8)) runs inside the step; around it the state feedback
on ``x = [q, q̇, r, u_1]`` (7.10). ``q = r + Lθ`` (7.4) comes from the two encoders, ``q̇``
from the observer (7.30) of the pendulum subsystem, and ``u_1`` is the IP loop's own
integral. Three laws share the step, chosen by the packed gains:

- ch. 7: ``v = −Fx + v_0``, ``v_0 = v0_gain · r_f`` (7.31), (7.32) (``f_i = 0``);
- IP type (ch. 8.1): ``v = −Fx − F_i x_i``, ``ẋ_i = r_f − q`` (8.2), (8.6) (``v0_gain = 0``);
- IMC (ch. 8.2, fig. 8.5): the ch. 7 law driven by ``x_f = C_0(r_0 − (q − q_M))``, ``q_M``
  the model ``P_M`` (8.8) of that loop simulated here (``imc = 1``).

``r_f`` (or ``x_f``) is the rate-limited lag of figs. 7.5, 8.6 (``C_0`` of fig. 8.5).

Measurements ``y = [r, θ, …]``, reference ``[r_0]``, output the cart's velocity command
``v_0`` (the velocity loop of fig. 4.11 is the plant's).

Packed parameters (42)::

    [f_1, f_2, f_3, f_4,          F of (7.13), (8.7)
     f_i,                         F_i of (8.7); 0 without integral action
     v0_gain,                     1/T_{q,v0}(0) of (7.32); 0 for the IP type (8.6)
     a_11, a_12, a_21, a_22,      observer (7.30) over Δt (ZOH): x̂ ← A_o x̂ + B_o [r, q]
     b_11, b_12, b_21, b_22,
     L, F_1, F_0, v_max,          q = r + Lθ (7.4); IP (5.13), saturation (5.17)
     a_0, rate·Δt, Δt,            figs. 7.5, 8.6, a_0 = e^{−Δt/T_0}
     imc,                         1: IMC of fig. 8.5, 0: the lag of r_0 is r_f
     m_11 … m_44, n_1 … n_4]      P_M over Δt (ZOH): x_M ← M x_M + N x_f, q_M = x_M[0]

State ``[q̂, q̂̇, x_c, r_f, x_i, x_M (4)]`` (``u_1 = F_0 x_c``). Logged: ``q``,
``qdot_hat``, ``v``, ``r_f`` (``x_f`` under IMC), ``u_1``, ``x_i``, ``q_M``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..blocks import integrator_step, rate_limited_lag_step, saturation, zoh
from ..engine import ControllerModel
from ..signatures import CONTROLLER_STEP

LOG_NAMES = ("q", "qdot_hat", "v", "r_f", "u_1", "x_i", "q_M")
N_PARAMS = 42
N_STATES = 9
_MODEL = 22  # index of m_11


@njit(CONTROLLER_STEP, cache=True)
def pendulum_sf_step(s, p, y, r, t, u, log):
    L, F_1, F_0, v_max, a_0, rate_dt, dt = p[14], p[15], p[16], p[17], p[18], p[19], p[20]
    r_cart = y[0]
    q = r_cart + L * y[1]  # (7.4)
    q_M = s[5]
    lag_input = r[0] - (q - q_M) if p[21] != 0.0 else r[0]  # fig. 8.5 / fig. 7.5
    r_f = rate_limited_lag_step(s, 3, lag_input, a_0, rate_dt)  # C_0: figs. 7.5, 8.6
    qdot_hat = s[1]  # q̇ from the observer (7.30)
    u_1 = F_0 * s[2]
    x_i = integrator_step(s, 4, r_f - q, dt)  # (8.2)
    v = (-(p[0] * q + p[1] * qdot_hat + p[2] * r_cart + p[3] * u_1)  # (7.31), (8.6)
         - p[4] * x_i + p[5] * r_f)
    u[0] = saturation(u_1 - F_1 * r_cart, v_max)  # IP (5.13), (5.17): fig. 7.3
    integrator_step(s, 2, v - r_cart, dt)  # u̇_1 = F_0 (v − r)
    q_hat = s[0]
    s[0] = p[6] * q_hat + p[7] * qdot_hat + p[10] * r_cart + p[11] * q  # (7.30)
    s[1] = p[8] * q_hat + p[9] * qdot_hat + p[12] * r_cart + p[13] * q
    if p[21] != 0.0:  # P_M (8.8) driven by x_f, held over Δt
        m0, m1, m2, m3 = s[5], s[6], s[7], s[8]
        for k in range(4):
            row = _MODEL + 4 * k
            s[5 + k] = (p[row] * m0 + p[row + 1] * m1 + p[row + 2] * m2 + p[row + 3] * m3
                        + p[_MODEL + 16 + k] * r_f)
    log[0] = q
    log[1] = qdot_hat
    log[2] = v
    log[3] = r_f
    log[4] = u_1
    log[5] = x_i
    log[6] = q_M


def controller(F, v0_gain: float, A_u, B_u, C_u, K, L: float, T: float, dt: float,
               T_0: float, rate: float, v_max: float | None = None, F_i: float = 0.0,
               model: tuple[np.ndarray, np.ndarray] | None = None) -> ControllerModel:
    """Pack the ch. 7/8 controller.

    Parameters
    ----------
    F : array_like
        ``F`` (4 entries) of (7.13), or the first four of ``F_a`` (8.7).
    v0_gain : float
        ``1/T_{q,v0}(0)`` (7.32); 0 for the IP type.
    A_u, B_u, C_u, K : array_like
        The pendulum subsystem (7.16) and the observer gain of (7.30).
    L, T : float
        ``L = g/ω_n²`` (7.5) and the cart's time constant (7.8).
    dt, T_0, rate : float
        Sample time, the reference lag's time constant and rate limit (figs. 7.5, 8.6).
    v_max : float, optional
        Saturation of the cart's velocity command (5.17); none by default.
    F_i : float
        ``F_i`` of (8.7) (IP type); 0 without integral action.
    model : (A_M, B_M), optional
        ``P_M`` (8.8) from ``x_f`` to ``x_M`` (``q_M = x_M[0]``): the IMC of fig. 8.5.
    """
    A_o = np.asarray(A_u, float) - np.asarray(K, float).reshape(2, 1) @ np.asarray(C_u, float)
    B_o = np.hstack([np.asarray(B_u, float).reshape(2, 1), np.asarray(K, float).reshape(2, 1)])
    Ad, Bd = zoh(A_o, B_o, dt)  # inputs [r, q] held over Δt
    if model is None:
        imc, M, N = 0.0, np.zeros((4, 4)), np.zeros(4)
    else:
        M, N = zoh(np.asarray(model[0], float), np.asarray(model[1], float).reshape(4, 1), dt)
        imc, N = 1.0, N[:, 0]
    limit = math.inf if v_max is None else float(v_max)
    params = np.array([*np.ravel(F), F_i, v0_gain, *Ad.ravel(), *Bd.ravel(), L, 2.0 / T,
                       1.0 / T**2, limit, math.exp(-dt / T_0), rate * dt, dt, imc,
                       *M.ravel(), *N])  # (5.15)
    if len(params) != N_PARAMS:
        raise ValueError(f"F must have 4 entries, not {np.size(F)}")
    return ControllerModel(pendulum_sf_step, params, np.zeros(N_STATES), LOG_NAMES)
