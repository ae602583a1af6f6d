"""Inverted pendulum on the cart of ch. 4–5 (lecture ch. 7, 8).

The cart is the velocity loop of fig. 4.11 (:func:`sims.plants.cart.velocity_loop`): its
velocity ``ṙ`` follows the command ``v_0`` at once, ``ṙ = v_0`` (5.1) when the design
gain matches. The pendulum obeys (7.1), ``Lθ̈ − g sin θ + r̈ cos θ = 0``; the cart force
(7.2) is left out as the lecture does (``M ≫ m``, the velocity loop holds the cart).

A velocity-source cart jumps in velocity whenever the command does (every Δt), so ``r̈``
is a train of impulses. The state is therefore ``[r, σ, κ, φ, θ]`` with ``σ = sin θ``,
``κ = 1 − cos θ`` and ``φ = Lθ̇ + ṙ cos θ``, which the impulses leave continuous:

* ``ṙ = w`` (``w`` the cart velocity the loop delivers),
* ``θ̇ = (φ − w cos θ)/L``,
* ``σ̇ = θ̇ cos θ``, ``κ̇ = θ̇ sin θ``,
* ``φ̇ = (g − w θ̇) sin θ`` (``Lθ̈ + r̈ cos θ − ṙ θ̇ sin θ`` with (7.1)),
* and ``θ`` itself, ``θ̇`` being known in every stage (the encoder reads it).

Carrying ``sin θ`` and ``cos θ`` as states keeps trigonometry out of the four RK4 stages,
and carrying ``θ`` too keeps an ``atan2`` out of the output (they agree to RK4's error,
~1e-13); ``κ`` beyond 1 is ``|θ| > π/2``: the pendulum has fallen and the run stops.

Within one sample the cart's velocity ``w`` is held, so ``r̈ = 0`` and the pendulum swings
freely: ``d(φ − w cos θ)/dt = g sin θ``, ``θ̇ = θ̇(t_k) + (g/L)∫ sin θ``.
:func:`pendulum_rk4_step` is RK4 of :func:`pendulum_rhs` written with that identity (in
each stage ``θ̇ = θ̇_1 + c (g/L) σ`` of the previous stage, the ``φ`` and ``κ`` terms of
``w`` cancelling exactly in RK4's own stage arithmetic): the same result up to rounding,
a third of the dependent operations per stage.

Linearized ((7.3): ``sin θ ≈ θ``, ``cos θ ≈ 1``) the state is ``[r, θ, φ]`` with
``θ̇ = (φ − w)/L``, ``φ̇ = gθ``, and ``φ = q̇`` with ``q = r + Lθ`` (7.4), (7.6): the
design model (7.11), integrated exactly.

Packed parameters ``[k_true, dead_zone, F_v, K_a, L, g, linear, 1/L, ṙ/v_0]`` (the
first four those of the velocity loop; the last two precomputed: a division or the
loop's algebra in each of RK4's four stages would double the run time). Outputs
``[r, θ, u]`` (``u`` the driver voltage).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..blocks import dead_zone
from ..signatures import PLANT_FUNCTION, PLANT_RK4_STEP
from .base import PlantModel
from .cart import CartParams, loop_voltage, velocity_loop_gain

#: a run stops when the pendulum is beyond ±π/2 (it has fallen) or the cart off its rail
FALLEN_ANGLE = math.pi / 2
RAIL_HALF_LENGTH = 0.5  # m; ASSUMED: the lecture gives no rail length (r moves ±0.15 m)


@njit(cache=True, inline="always")
def _cart_velocity(v0, p):
    if p[1] == 0.0:  # no dead zone: the loop is the gain ṙ/v_0 of (4.12), (4.16)
        return p[8] * v0
    return p[0] * dead_zone(loop_voltage(v0, p), p[1])  # fig. 4.11 around (4.1)


@njit(PLANT_FUNCTION, cache=True)
def pendulum_rhs(x, u, p, dx):
    w = _cart_velocity(u[0], p)
    g, inv_L = p[5], p[7]
    dx[0] = w
    if p[6] > 0.5:  # linearized (7.3), x = [r, θ, φ]
        dx[1] = (x[2] - w) * inv_L
        dx[2] = g * x[1]
    else:  # (7.1), x = [r, sin θ, 1 − cos θ, φ, θ]
        sin_theta, cos_theta, phi = x[1], 1.0 - x[2], x[3]
        theta_dot = (phi - w * cos_theta) * inv_L
        dx[1] = theta_dot * cos_theta
        dx[2] = theta_dot * sin_theta
        dx[3] = (g - w * theta_dot) * sin_theta
        dx[4] = theta_dot


@njit(PLANT_RK4_STEP, cache=True)
def pendulum_rk4_step(x, u, p, h):
    w = _cart_velocity(u[0], p)  # held over the step
    g, inv_L = p[5], p[7]
    half, sixth = 0.5 * h, h / 6.0
    r = x[0]
    x[0] = r + sixth * (w + 2.0 * w + 2.0 * w + w)
    if p[6] > 0.5:  # linearized (7.3), x = [r, θ, φ]: RK4 written out
        theta, phi = x[1], x[2]
        td1, pd1 = (phi - w) * inv_L, g * theta
        td2, pd2 = (phi + half * pd1 - w) * inv_L, g * (theta + half * td1)
        td3, pd3 = (phi + half * pd2 - w) * inv_L, g * (theta + half * td2)
        td4, pd4 = (phi + h * pd3 - w) * inv_L, g * (theta + h * td3)
        x[1] = theta + sixth * (td1 + 2.0 * td2 + 2.0 * td3 + td4)
        x[2] = phi + sixth * (pd1 + 2.0 * pd2 + 2.0 * pd3 + pd4)
        return
    # (7.1), x = [r, σ, κ, φ, θ]; stage i at x + c_i k_{i−1} with c = h/2, h/2, h
    sin1, cos1, phi, theta = x[1], 1.0 - x[2], x[3], x[4]
    td1 = phi * inv_L - w * (cos1 * inv_L)  # w, from the controller's v_0, enters last
    free_half, free_full = half * g * inv_L, h * g * inv_L  # c (g/L): the free swing
    td2 = td1 + free_half * sin1  # (φ_2 − w cos θ_2)/L = θ̇_1 + (h/2)(g/L) σ_1
    sin2 = sin1 + (half * cos1) * td1
    cos2 = cos1 - (half * sin1) * td1
    td3 = td1 + free_half * sin2
    sin3 = sin1 + (half * td2) * cos2
    cos3 = cos1 - (half * td2) * sin2
    td4 = td1 + free_full * sin3
    sin4 = sin1 + (h * td3) * cos3
    cos4 = cos1 - (h * td3) * sin3
    # the last stage's term added last: the next sample waits on it alone
    x[1] = (sin1 + sixth * (td1 * cos1 + 2.0 * td2 * cos2 + 2.0 * td3 * cos3)
            ) + sixth * (td4 * cos4)
    ds1, ds2, ds3, ds4 = td1 * sin1, td2 * sin2, td3 * sin3, td4 * sin4  # κ̇ of each stage
    x[2] = (x[2] + sixth * (ds1 + 2.0 * ds2 + 2.0 * ds3)) + sixth * ds4
    x[3] = (phi + sixth * ((g * sin1 - w * ds1) + 2.0 * (g * sin2 - w * ds2)
                           + 2.0 * (g * sin3 - w * ds3))) + sixth * (g * sin4 - w * ds4)
    x[4] = (theta + sixth * (td1 + 2.0 * td2 + 2.0 * td3)) + sixth * td4


@njit(PLANT_FUNCTION, cache=True)
def pendulum_output(x, u, p, y):
    y[0] = x[0]
    y[1] = x[1] if p[6] > 0.5 else x[4]
    y[2] = loop_voltage(u[0], p)


def cart_pendulum(L: float, g: float = 9.81, linear: bool = False,
                  F_v: float = CartParams.F_v, k: float = CartParams.k,
                  k_true: float | None = None, dead_zone_V: float = 0.0,
                  theta0: float = 0.0, substeps: int = 1) -> PlantModel:
    """The pendulum of length ``L`` on the velocity-loop cart: ``v_0 → [r, θ, u]``.

    Parameters
    ----------
    L : float
        Equivalent pendulum length [m], ``g/ω_n²`` (7.5).
    linear : bool
        The linearized model (7.3) instead of (7.1).
    F_v, k, k_true, dead_zone_V
        The cart's velocity loop, as :func:`sims.plants.cart.velocity_loop`.
    theta0 : float
        Initial angle [rad] (the pendulum released off upright).
    """
    k_true = k if k_true is None else k_true
    K_a = velocity_loop_gain(F_v, k)
    gain = k_true * F_v / (1.0 + F_v * k_true) / K_a  # ṙ per unit v_0
    p = np.array([k_true, dead_zone_V, F_v, K_a, L, g, 1.0 if linear else 0.0, 1.0 / L, gain])
    if linear:
        A = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0 / L], [0.0, g, 0.0]])
        B = np.array([[gain], [-gain / L], [0.0]])
        return PlantModel("cart_pendulum", pendulum_rhs, pendulum_output, p,
                          np.array([0.0, theta0, 0.0]), dead_zone_V == 0.0, A, B, substeps,
                          np.array([RAIL_HALF_LENGTH, FALLEN_ANGLE, 1e3]),
                          ("r", "theta", "phi"), ("v0",), ("r", "theta", "u"),
                          pendulum_rk4_step)
    x0 = np.array([0.0, math.sin(theta0), 1.0 - math.cos(theta0), 0.0, theta0])
    return PlantModel("cart_pendulum", pendulum_rhs, pendulum_output, p, x0, False, None, None,
                      substeps, np.array([RAIL_HALF_LENGTH, 1.0, 1.0, 1e3, 1e3]),  # κ > 1: fallen
                      ("r", "sin_theta", "one_minus_cos_theta", "phi", "theta"), ("v0",),
                      ("r", "theta", "u"), pendulum_rk4_step)
