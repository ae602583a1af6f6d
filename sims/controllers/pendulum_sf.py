"""State feedback of the inverted pendulum with the observer of its subsystem (ch. 7, 8).

Assembled on the one state-feedback step of :mod:`.state_feedback`. The compensated cart of
fig. 7.3 (IP loop (5.13) with ``F_1 = 2/T``, ``F_0 = 1/T²`` (5.15), ``r/v = 1/(Ts + 1)²``
(7.8)) runs inside the controller; around it the state feedback on ``x = [q, q̇, r, u_1]``
(7.10). ``q = r + Lθ`` (7.4) comes from the two encoders, ``q̇`` from the observer (7.30)
of the pendulum subsystem, and ``u_1`` is the IP loop's own integral. Three laws:

- ch. 7: ``v = −Fx + v_0``, ``v_0 = v0_gain · r_f`` (7.31), (7.32);
- IP type (ch. 8.1): ``v = −Fx − F_i x_i``, ``ẋ_i = r_f − q`` (8.2), (8.6);
- IMC (ch. 8.2, fig. 8.5): the ch. 7 law driven by ``x_f = C_0(r_0 − (q − q_M))``, ``q_M``
  the model ``P_M`` (8.8) of that loop simulated in the controller.

``r_f`` (``x_f`` under IMC) is the rate-limited lag of figs. 7.5, 8.6 (``C_0`` of fig. 8.5).

Measurements ``y = [r, θ, …]``, reference ``[r_0]``, output the cart's velocity command
``v_0`` (the velocity loop of fig. 4.11 is the plant's). States ``w = [q̂, q̂̇, x_c]``
(``u_1 = F_0 x_c``), then ``x_i`` (IP type) or ``x_M`` (IMC, 4). Logged: ``q``,
``qdot_hat``, ``v``, ``r_f``, ``u_1``, and ``x_i`` or ``q_M``.
"""

from __future__ import annotations

import numpy as np

from ..blocks import zoh
from ..engine import ControllerModel
from .state_feedback import LinearLaw

LOG_NAMES = ("q", "qdot_hat", "v", "r_f", "u_1")
MODEL_STATES = ("x_M1", "x_M2", "x_M3", "x_M4")


def observer_rows(law: LinearLaw, A_u, B_u, C_u, K, q: np.ndarray, r: np.ndarray,
                  dt: float, names: tuple[str, str] = ("q_hat", "qdot_hat")) -> None:
    """``[q̂, q̂̇] ← A_o [q̂, q̂̇] + B_o [r, q]``: the observer (7.30) of the subsystem
    (7.16), ``ZOH`` over Δt with the input ``r`` and the measured ``q`` held (``q``, ``r``
    are rows); the two states are ``names`` of ``law`` (the ball's (9.23): ``r̂, ṙ̂`` with
    input ``θ``)."""
    K = np.asarray(K, float).reshape(2, 1)
    A_o = np.asarray(A_u, float) - K @ np.asarray(C_u, float)
    B_o = np.hstack([np.asarray(B_u, float).reshape(2, 1), K])
    Ad, Bd = zoh(A_o, B_o, dt)
    for i, name in enumerate(names):
        law.set_update(name, Ad[i, 0] * law.w(names[0]) + Ad[i, 1] * law.w(names[1])
                       + Bd[i, 0] * r + Bd[i, 1] * q)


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
    F = np.ravel(np.asarray(F, float))
    if F.size != 4:
        raise ValueError(f"F must have 4 entries, not {F.size}")
    extra = ("x_i",) if F_i else MODEL_STATES if model is not None else ()
    law = LinearLaw(("q_hat", "qdot_hat", "x_c", *extra), n_y=2)  # [r, θ]: the encoders
    F_1, F_0 = 2.0 / T, 1.0 / T**2  # (5.15)
    r = law.y(0)
    q = law.y(0) + L * law.y(1)  # (7.4)
    u_1 = F_0 * law.w("x_c")
    v = (-(F[0] * q + F[1] * law.w("qdot_hat") + F[2] * r + F[3] * u_1)  # (7.31), (8.6)
         + v0_gain * law.r_f())
    logs = {"q": q, "qdot_hat": law.w("qdot_hat"), "v": v, "r_f": law.r_f(), "u_1": u_1}
    if F_i:
        v = v - F_i * law.w("x_i")
        logs["v"] = v
        law.set_update("x_i", law.w("x_i") + dt * (law.r_f() - q))  # (8.2)
        logs["x_i"] = law.w("x_i")
    if model is not None:  # P_M (8.8) driven by x_f, held over Δt
        M, N = zoh(np.asarray(model[0], float), np.asarray(model[1], float).reshape(4, 1), dt)
        x_M = [law.w(n) for n in MODEL_STATES]
        for i, name in enumerate(MODEL_STATES):
            law.set_update(name, sum(M[i, k] * x_M[k] for k in range(4)) + N[i, 0] * law.r_f())
        law.set_lag_input(law.w("x_M1") - q)  # fig. 8.5: r_0 − (q − q_M)
        logs["q_M"] = law.w("x_M1")
    law.set_output(u_1 - F_1 * r)  # IP (5.13), (5.17): fig. 7.3
    law.set_update("x_c", law.w("x_c") + dt * (v - r))  # u̇_1 = F_0 (v − r)
    observer_rows(law, A_u, B_u, C_u, K, q, r, dt)  # (7.30)
    return law.controller(logs, T_0, rate, dt, v_max)
