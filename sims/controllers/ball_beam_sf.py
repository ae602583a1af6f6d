"""State feedback of the ball & beam (ch. 9, methods (1) and (2)) on the one step of
:mod:`.state_feedback`.

Measurements ``y = [r, θ]`` (the laser sensor and the beam's encoder). The IP loop of
fig. 9.5 runs in the controller (``F_1 = 2/T``, ``F_0 = 1/T²`` as (5.15)): ``u_0 = u_1 −
(2/T)θ``, ``u_1 = F_0 x_c``, ``x_c ← x_c + Δt (v̄ − θ)``, so that ``θ/v = 1/(Ts + 1)²``
(9.6). Around it ``v = −F(x − x_e)`` (9.11), (9.13) with ``x = [r, ṙ̂, θ, u_1]`` (9.8) and
``x_e = [r_f, 0, 0, 0]``; ``v̄ = sat(v, v_max)``, a saturated signal of the step: with
``|v̄| ≤ v_max`` the compensated drive keeps ``|θ| ≤ v_max`` (9.7) (ch. 9.3: 0.05).
``ṙ̂`` comes from the observer (9.23) of the ball subsystem (9.22), ``r_f`` from the
rate-limited lag of fig. 9.10.

States ``w = [r̂, ṙ̂, x_c]``. Logged: ``r_f``, ``v`` (after the saturation), ``rdot_hat``,
``u_1``.

Method (2) (:func:`method2_controller`): the drive made ``θ̈ = v`` (fig. 9.7) by
integrating ``v`` into the velocity command, ``u_0 = θ̇``, ``θ̇ ← θ̇ + Δt v`` (``θ̇`` is the
controller's own, as the lecture says); ``v = (r_f⁽⁴⁾ − F(x − x_d))/(M_0g)`` (9.17) with
``x = [r, ṙ̂, M_0gθ, M_0gθ̇]`` (9.14); ``x_d`` (9.18) and ``r_f⁽⁴⁾`` from the smoothing
filter (:func:`sims.design.ball_beam.reference_smoother`) driven by fig. 9.10's lag. States
``w = [r̂, ṙ̂, θ̇, x_d (4)]``; logged: ``r_f`` (the smoothed one, which ``r`` tracks),
``v``, ``rdot_hat``.
"""

from __future__ import annotations

import math

import numpy as np

from ..blocks import zoh
from ..design.ball_beam import ball_subsystem, method1_model, reference_smoother
from ..engine import ControllerModel
from ..plants.ball_beam import M0, G
from .pendulum_sf import observer_rows
from .state_feedback import LinearLaw

LOG_NAMES = ("r_f", "v", "rdot_hat", "u_1")
METHOD2_LOG_NAMES = ("r_f", "v", "rdot_hat")
X_D = ("x_d1", "x_d2", "x_d3", "x_d4")


def controller(F, K, T: float, dt: float, T_0: float, rate: float,
               v_max: float | None = None, M_0: float = M0, g: float = G) -> ControllerModel:
    """Pack the ch. 9 method (1) controller.

    Parameters
    ----------
    F, K : array_like
        ``F`` of (9.11) (4 entries) and the observer gain of (9.23) (2 entries).
    T : float
        The compensated drive's time constant (9.6).
    dt, T_0, rate : float
        Sample time; the reference lag's time constant and rate limit (fig. 9.10).
    v_max : float, optional
        ``|v| ≤ v_max`` (ch. 9.3: 0.05); none by default.
    M_0, g : float
        The ball subsystem (9.22) of the observer.
    """
    F = np.ravel(np.asarray(F, float))
    if F.size != 4:
        raise ValueError(f"F must have 4 entries, not {F.size}")
    limit = math.inf if v_max is None else float(v_max)

    def state_feedback(law: LinearLaw, x: list[np.ndarray], logs: dict) -> np.ndarray:
        error = [x[0] - law.r_f(), *x[1:]]  # x − x_e (9.13)
        v = -sum(F[k] * error[k] for k in range(4))  # (9.11), (9.13)
        return law.saturated("v", v, limit)  # (9.7)

    return compensated_drive_controller(state_feedback, K, T, dt, T_0, rate, M_0, g)


def compensated_drive_controller(v_law, K, T: float, dt: float, T_0: float | None,
                                 rate: float, M_0: float = M0, g: float = G,
                                 states: tuple[str, ...] = ()) -> ControllerModel:
    """The loop chs. 9 (method (1)), 10 and 11 share: the IP loop of fig. 9.5 (10.2), the
    observer (9.23), the reference lag.

    ``v_law(law, x, logs)`` returns the row of ``v̄`` (made a saturated signal of ``law``)
    from the state ``x = [r, ṙ̂, θ, u_1]`` (rows, (9.8), (10.2)); it may update its own
    ``states`` (an integrator, a model), set the lag's input and add to ``logs``.
    """
    law = LinearLaw(("r_hat", "rdot_hat", "x_c", *states), n_y=2)
    r, theta = law.y(0), law.y(1)
    u_1 = (1.0 / T**2) * law.w("x_c")  # F_0 x_c (5.15)
    logs = {"r_f": law.r_f(), "rdot_hat": law.w("rdot_hat"), "u_1": u_1}
    v_bar = v_law(law, [r, law.w("rdot_hat"), theta, u_1], logs)
    law.set_output(u_1 - (2.0 / T) * theta)  # u_0, fig. 9.5
    law.set_update("x_c", law.w("x_c") + dt * (v_bar - theta))  # u̇_1 = (v − θ)/T²
    A_b, B_b, C_b = ball_subsystem(M_0, g)
    observer_rows(law, A_b, B_b, C_b, K, r, theta, dt, names=("r_hat", "rdot_hat"))  # (9.23)
    return law.controller({"r_f": logs.pop("r_f"), "v": v_bar, **logs}, T_0, rate, dt)


def method2_controller(F, K, dt: float, T_0: float, rate: float, T_s: float,
                       M_0: float = M0, g: float = G) -> ControllerModel:
    """Pack the ch. 9 method (2) controller.

    Parameters
    ----------
    F, K : array_like
        ``F`` of (9.17) (4 entries, on (9.14)) and the observer gain of (9.23) (2 entries).
    dt, T_0, rate : float
        Sample time; the reference lag's time constant and rate limit (fig. 9.10).
    T_s : float
        Time constant of the filter ``1/(T_s s + 1)⁴`` that makes ``r_f`` ``C⁴``.
    M_0, g : float
        ``M_0 g`` of (9.14)–(9.17) and the ball subsystem (9.22) of the observer.
    """
    F = np.ravel(np.asarray(F, float))
    if F.size != 4:
        raise ValueError(f"F must have 4 entries, not {F.size}")
    law = LinearLaw(("r_hat", "rdot_hat", "theta_dot", *X_D), n_y=2)
    r, theta = law.y(0), law.y(1)
    M0g = M_0 * g
    A_s, B_s, c_4, d_4 = reference_smoother(T_s)
    x_d = [law.w(name) for name in X_D]  # (9.18)
    r_f4 = sum(c_4[0, k] * x_d[k] for k in range(4)) + d_4 * law.r_f()  # r_f⁽⁴⁾
    x = [r, law.w("rdot_hat"), M0g * theta, M0g * law.w("theta_dot")]  # (9.14)
    v = (1.0 / M0g) * (r_f4 - sum(F[k] * (x[k] - x_d[k]) for k in range(4)))  # (9.17)
    law.set_output(law.w("theta_dot"))  # u_0 = θ̇: the drive θ/u_0 = 1/s (9.5)
    law.set_update("theta_dot", law.w("theta_dot") + dt * v)  # θ̈ = v (fig. 9.7)
    Ad, Bd = zoh(A_s, B_s, dt)  # the smoother, fig. 9.10's r_f held over the sample
    for i, name in enumerate(X_D):
        law.set_update(name, sum(Ad[i, k] * x_d[k] for k in range(4))
                       + Bd[i, 0] * law.r_f())
    A_b, B_b, C_b = ball_subsystem(M_0, g)
    observer_rows(law, A_b, B_b, C_b, K, r, theta, dt, names=("r_hat", "rdot_hat"))  # (9.23)
    logs = {"r_f": x_d[0], "v": v, "rdot_hat": law.w("rdot_hat")}
    return law.controller(logs, T_0, rate, dt)


def saturating_controller(law_name: str, S_u, K, T: float, dt: float, T_0: float, rate: float,
                          a: float, inner: float | None = None, f_0: float | None = None,
                          f_1: float | None = None, M_0: float = M0,
                          g: float = G) -> ControllerModel:
    """Pack a ch. 10 saturating law around the compensated drive.

    ``z_u = S_u e`` (10.5), (10.24) with ``e = x − x_e``; ``v`` by (10.18)/(10.19)
    (``law_name`` ``"teel"``/``"sussmann"``, ``inner`` = ``a_1``/``a_2``) or (10.22)
    (``"max_speed"``, ``f_0``, ``f_1``), each saturation a saturated signal of the step (so
    ``|v| ≤ a`` holds at every sample by construction). ``sat`` is odd: ``−sat(q, a) =
    sat(−q, a)``.

    Parameters
    ----------
    S_u : array_like
        Rows 1–2 of ``S`` (10.6).
    K : array_like
        The observer gain of (9.23) (2 entries).
    T, dt, T_0, rate : float
        The drive's time constant (10.2), the sample time, the reference lag (fig. 10.5).
    a : float
        ``|v| ≤ a`` (10.16), so ``|θ| ≤ a`` (10.4).
    """
    def saturating(law: LinearLaw, x: list[np.ndarray], logs: dict) -> np.ndarray:
        error = [x[0] - law.r_f(), *x[1:]]  # x − x_e, x_e of (10.24)
        return saturating_rows(law, law_name, S_u, error, a, inner, f_0, f_1)

    return compensated_drive_controller(saturating, K, T, dt, T_0, rate, M_0, g)


def saturating_rows(law: LinearLaw, law_name: str, S_u, error: list[np.ndarray], a: float,
                    inner: float | None = None, f_0: float | None = None,
                    f_1: float | None = None, prefix: str = "") -> np.ndarray:
    """``v`` of (10.18)/(10.19)/(10.22) on ``z_u = S_u e`` (10.5) as two nested saturated
    signals of ``law`` (named ``prefix`` + ``v_inner``, ``v``); returns the row of ``v``."""
    S_u = np.asarray(S_u, float).reshape(2, 4)
    z_1, z_2 = (sum(S_u[i, k] * error[k] for k in range(4)) for i in range(2))  # (10.5)
    if law_name == "max_speed":
        inner_sat = law.saturated(f"{prefix}v_inner", f_0 * f_1 * (z_1 - z_2) + f_1 * z_2, a)
        return law.saturated(f"{prefix}v", -(f_0 * z_2 + inner_sat), a)  # (10.22)
    inner_sat = law.saturated(f"{prefix}v_inner", z_1, inner)
    return law.saturated(f"{prefix}v", -(z_2 + inner_sat), a)  # (10.18), (10.19)


def ip_controller(F, F_i: float, K, T: float, dt: float, T_0: float, rate: float, a: float,
                  M_0: float = M0, g: float = G) -> ControllerModel:
    """Pack ch. 11's IP type: ``v = sat(−Fx − F_i x_i, a)`` (11.8), ``x_i ← x_i + Δt (r_f −
    r)`` (11.4), around the compensated drive; ``x_i`` logged."""
    F = np.ravel(np.asarray(F, float))

    def integral(law: LinearLaw, x: list[np.ndarray], logs: dict) -> np.ndarray:
        x_i = law.w("x_i")
        law.set_update("x_i", x_i + dt * (law.r_f() - x[0]))  # (11.4)
        logs["x_i"] = x_i
        return law.saturated("v", -sum(F[k] * x[k] for k in range(4)) - F_i * x_i, a)

    return compensated_drive_controller(integral, K, T, dt, T_0, rate, M_0, g, ("x_i",))


MODEL_STATES = ("x_M1", "x_M2", "x_M3", "x_M4")


def imc_controller(S_u, K, T: float, dt: float, T_f: float, rate: float, a: float,
                   f_0: float, f_1: float, feedback_limit: float | None = None,
                   M_0: float = M0, g: float = G) -> ControllerModel:
    """Pack ch. 11's IMC around the maximum-speed law (fig. 11.5), or the modified IMC with
    ``sat(r − r_M, feedback_limit)`` in the feedback path (fig. 11.20).

    ``P`` is ch. 10's loop (10.22) from its reference ``x_f`` to ``r``; the model ``P_M``
    is the same law on the model (10.2) (ZOH over Δt, its state ``x_M`` the controller's
    own, so it needs no observer); ``r_M = x_{M1}``. ``C_0`` (fig. 11.13) is the
    rate-limited lag (``T_f``, ``rate``): ``x_f = C_0(r_0 − (r − r_M))`` — the step's own
    lag; with ``feedback_limit`` the lag is written in the rows instead (its input then
    holds a saturated signal): ``x_f ← x_f + sat((1 − e^{−Δt/T_f})(r_0 − sat(r − r_M) −
    x_f), rate·Δt)``, the same arithmetic. Logged: ``r_f`` (= ``x_f``), ``v``, ``r_M``.
    """
    A, B, _C = method1_model(T, M_0, g)
    Ad, Bd = zoh(A, B, dt)  # P_M's plant (10.2), v_M held
    modified = feedback_limit is not None
    states = (*MODEL_STATES, "x_f") if modified else MODEL_STATES

    def imc(law: LinearLaw, x: list[np.ndarray], logs: dict) -> np.ndarray:
        x_M = [law.w(name) for name in MODEL_STATES]
        gap = x[0] - x_M[0]  # r − r_M, the IMC feedback
        if modified:
            fed_back = law.saturated("feedback", gap, float(feedback_limit))  # fig. 11.20
            step = law.saturated("lag_step", (1.0 - math.exp(-dt / T_f)) * (
                law.r_f() - fed_back - law.w("x_f")), rate * dt)  # C_0 (fig. 7.5 shape)
            x_f = law.w("x_f") + step
            law.set_update("x_f", x_f)
        else:
            law.set_lag_input(-gap)  # e = r_0 − (r − r_M); the step's lag makes x_f
            x_f = law.r_f()
        v = saturating_rows(law, "max_speed", S_u, [x[0] - x_f, *x[1:]], a, f_0=f_0, f_1=f_1)
        v_M = saturating_rows(law, "max_speed", S_u, [x_M[0] - x_f, *x_M[1:]], a, f_0=f_0,
                              f_1=f_1, prefix="model_")  # P_M: the same law on the model
        for i, name in enumerate(MODEL_STATES):
            law.set_update(name, sum(Ad[i, k] * x_M[k] for k in range(4)) + Bd[i, 0] * v_M)
        logs.update(r_f=x_f, r_M=x_M[0])
        return v

    # the modified IMC's lag is its own rows: the step's passes r_0 through (T_0 = None)
    return compensated_drive_controller(imc, K, T, dt, None if modified else T_f, rate,
                                        M_0, g, states)
