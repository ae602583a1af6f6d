"""State feedback of the two-wheeled inverted pendulum (ch. 16) on the one step of
:mod:`.state_feedback`.

Measurements ``y = [r, θ]``; ``q = r + L_1θ`` (16.14), ``q̇`` from the observer of the
``G_1`` subsystem (ch. 16.2, as (7.30)); the wheel loop (16.18) is the plant's. ``r_f`` is
``r_0`` through the rate-limited lag of fig. 7.5. ``C_0`` (16.26) has states ``c = [c_1,
c_2]``, output ``x_f = c_1 + c_2/ε``. Two laws:

- IMC (16.23)–(16.26): ``x_f = C_0(r_f − (q − q_M))``, ``v = −Fx + x_f/k_0``, the model
  ``P_M`` (16.25) of that loop (states ``x_M``) driven by ``x_f``;
- IP type (16.27)–(16.29): ``x_f = C_0(r_f)`` (the prefilter), ``ẋ_i = x_f − q``,
  ``v = −Fx − F_i x_i``.

Logged: ``r_f``, ``x_f``, and ``q_M`` or ``x_i`` (``q`` is the measurements', ``v`` the
output: a log per sample costs the 60 s runs of figs. 16.7, 16.11 a tenth of their time).
"""

from __future__ import annotations

import numpy as np

from ..blocks import zoh
from ..engine import ControllerModel
from .pendulum_sf import observer_rows
from .state_feedback import LinearLaw

MODEL_STATES = ("x_M1", "x_M2", "x_M3")


def _filter_rows(law: LinearLaw, C0: tuple[np.ndarray, np.ndarray, np.ndarray],
                 given: np.ndarray, dt: float) -> np.ndarray:
    """``c ← A_d c + B_d · given`` (ZOH of (16.26), its input held); returns ``x_f``'s row."""
    A0, B0, C0_out = C0
    Ad, Bd = zoh(A0, B0, dt)
    c = [law.w("c_1"), law.w("c_2")]
    for i, name in enumerate(("c_1", "c_2")):
        law.set_update(name, Ad[i, 0] * c[0] + Ad[i, 1] * c[1] + Bd[i, 0] * given)
    return C0_out[0, 0] * c[0] + C0_out[0, 1] * c[1]


def controller(F, K, L_1: float, omega_n: float, C0, dt: float, T_0: float, rate: float,
               k0: float | None = None, model: tuple[np.ndarray, np.ndarray] | None = None,
               F_i: float | None = None) -> ControllerModel:
    """Pack the ch. 16 controller: IMC (``k0``, the one ``v`` uses, and ``model`` =
    ``(A − BF, B/k_0)``) or the IP type (``F_i``).

    Parameters
    ----------
    F, K : array_like
        ``F`` (3 entries, (16.23) or (16.28)) and the observer gain (2 entries).
    L_1, omega_n : float
        ``q = r + L_1θ`` (16.14); the subsystem ``G_1`` (16.17).
    C0 : (A, B, C)
        The filter (16.26), :func:`sims.design.two_wheel.imc_filter`.
    dt, T_0, rate : float
        Sample time; the reference lag (fig. 7.5).
    """
    if (F_i is None) == (model is None):
        raise ValueError("either the IMC (k0, model) or the IP type (F_i)")
    F = np.ravel(np.asarray(F, float))
    extra = MODEL_STATES if model is not None else ("x_i",)
    law = LinearLaw(("q_hat", "qdot_hat", "c_1", "c_2", *extra), n_y=2)
    r = law.y(0)
    q = law.y(0) + L_1 * law.y(1)  # (16.14)
    state = F[0] * q + F[1] * law.w("qdot_hat") + F[2] * r  # F x, x = [q, q̇, r] (16.19)
    logs: dict[str, np.ndarray] = {}
    if model is not None:
        q_M = law.w("x_M1")
        x_f = _filter_rows(law, C0, law.r_f() - q + q_M, dt)  # C_0(r_f − (q − q_M))
        v = -state + x_f / k0  # (16.23)
        M, N = zoh(np.asarray(model[0], float), np.asarray(model[1], float).reshape(3, 1), dt)
        x_M = [law.w(n) for n in MODEL_STATES]
        for i, name in enumerate(MODEL_STATES):  # P_M (16.25) driven by x_f, held
            law.set_update(name, sum(M[i, k] * x_M[k] for k in range(3)) + N[i, 0] * x_f)
        logs["q_M"] = q_M
    else:
        x_f = _filter_rows(law, C0, law.r_f(), dt)  # C_0 as the prefilter
        v = -state - F_i * law.w("x_i")  # (16.28)
        law.set_update("x_i", law.w("x_i") + dt * (x_f - q))  # (16.27)
        logs["x_i"] = law.w("x_i")
    logs.update(r_f=law.r_f(), x_f=x_f)
    law.set_output(v)
    A_u = np.array([[0.0, 1.0], [omega_n**2, 0.0]])
    observer_rows(law, A_u, np.array([0.0, -omega_n**2]), np.array([[1.0, 0.0]]), K, q, r, dt)
    return law.controller(logs, T_0, rate, dt)
