"""The two-wheeled inverted pendulum of lecture ch. 16 behind its wheel loop.

The body (mass ``m``, inertia ``I`` about the axle, centre of mass ``L`` above it) and the
wheels (``M``, ``J``, radius ``R``) obey (16.7), (16.8); the wheel loop of fig. 16.3 makes
the axle's travel ``r = Rφ`` follow ``v`` as ``1/(Ts + 1)`` (16.18): ``ṙ = (v − r)/T``.
The torque ``τ`` is whatever the wheel loop needs, so it drops out of the sum of
(16.7) and (16.8): with ``a(θ) = mL² + I + mLR cos θ`` and ``b(θ) = (M + m)R² + J +
mLR cos θ`` the momentum ``p = a(θ)θ̇ + b(θ)ṙ/R`` obeys

    ṗ = mgL sin θ − mL ṙ θ̇ sin θ,        θ̇ = (p − b(θ)ṙ/R)/a(θ),

free of ``r̈`` (which a sampled ``v`` makes a train of impulses). As for the cart
pendulum (:mod:`.pendulum`) the nonlinear state is ``[r, σ, κ, p, θ, μ]`` with ``σ = sin θ``,
``κ = 1 − cos θ`` (``κ > 1``: fallen) and ``μ = 1/a(θ)``, ``μ̇ = mLR σ θ̇ μ²``: carried
as a state, the division leaves the four RK4 stages (it was half the run time of the
60 s runs). Linearized ((16.9), (16.10)) the state is ``[r, θ, p]`` with ``a``, ``b`` at
``θ = 0`` and ``ṗ = mgLθ``, which is (16.11).

Within one sample the wheel loop's ``ṙ = w`` decays, ``ẇ = −w/T``, and with ``c = mLR``,
``c/R = mL``: ``d(p − b(θ)w/R)/dt = mgL sin θ − b(θ)ẇ/R``, the ``θ̇``-terms cancelling.
:func:`two_wheel_rk4_step` is RK4 of :func:`two_wheel_rhs` arranged on that: in each
stage ``θ̇ = (α + β θ̇_prev)(μ + γ θ̇_prev)``, with ``α``, ``β``, ``γ`` from the stage before
the previous one (``β`` is RK4's own small remainder of the cancellation, ``∝ w_i −
w_{i−1}``): the same result up to rounding, a run in two thirds of the time.

A wheel loop whose DC gain is ``κ`` instead of 1 (``r/v = κ/(Ts + 1)``: a model error of
the apparatus) is ``ṙ = (κv − r)/T``.

Packed parameters ``[1/T, (b(0))/R, mLR/R, mLR, mgL, mL, linear, κ, 1/a(0)]``: with
``cos θ = 1 − κ_θ`` (the state ``κ``), ``b(θ)/R = b(0)/R − (mLR/R) κ_θ``, one multiply and one
subtraction on the path to ``θ̇``, and ``μ̇ = (mLR σ μ²) θ̇`` with the bracket formed beside
``θ̇``: every stage of RK4 waits on that path (the runs are latency-bound, not
throughput-bound). Outputs ``[r, θ]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..design.two_wheel import APPARATUS, TwoWheelParams
from ..signatures import PLANT_FUNCTION, PLANT_RK4_STEP
from .base import PlantModel

FALLEN_ANGLE = math.pi / 2
#: a run stops when the robot has run this far from its start; ASSUMED (a lab floor:
#: the lecture's runs move ±0.15 m)
TRAVEL_LIMIT = 1.0


@njit(PLANT_FUNCTION, cache=True)
def two_wheel_rhs(x, u, p, dx):
    inv_T, b_R0, c_R, c, mgL, mL = p[0], p[1], p[2], p[3], p[4], p[5]
    w = (p[7] * u[0] - x[0]) * inv_T  # ṙ of the wheel loop (16.18), gain κ
    dx[0] = w
    if p[6] > 0.5:  # (16.9), (16.10): x = [r, θ, p]
        dx[1] = (x[2] - b_R0 * w) * p[8]
        dx[2] = mgL * x[1]
    else:  # (16.7), (16.8): x = [r, sin θ, 1 − cos θ, p, θ, 1/a(θ)]
        sin_theta, inv_a = x[1], x[5]
        cos_theta = 1.0 - x[2]
        b_R = b_R0 - c_R * x[2]  # b(θ)/R = ((M + m)R² + J + mLR cos θ)/R
        inv_a_rate = c * sin_theta * inv_a * inv_a  # formed beside θ̇, not after it
        theta_dot = (x[3] - b_R * w) * inv_a
        dx[1] = theta_dot * cos_theta
        dx[2] = theta_dot * sin_theta
        dx[3] = (mgL - mL * w * theta_dot) * sin_theta
        dx[4] = theta_dot
        dx[5] = inv_a_rate * theta_dot  # d(1/a)/dt, a' = −c sin θ


@njit(PLANT_RK4_STEP, cache=True)
def two_wheel_rk4_step(x, u, p, h):
    inv_T, b_R0, c_R, c, mgL, mL = p[0], p[1], p[2], p[3], p[4], p[5]
    half, sixth = 0.5 * h, h / 6.0
    r = x[0]
    # (16.18) in each stage, r by RK4 like the rest: w_i = (κv − r − c_i w_{i−1})/T
    w1 = (p[7] * inv_T) * u[0] - inv_T * r
    w2 = w1 - (half * inv_T) * w1
    w3 = w1 - (half * inv_T) * w2
    w4 = w1 - (h * inv_T) * w3
    x[0] = r + sixth * (w1 + 2.0 * w2 + 2.0 * w3 + w4)
    if p[6] > 0.5:  # (16.9), (16.10): x = [r, θ, p], RK4 written out
        theta, mom, inv_a0 = x[1], x[2], p[8]
        td1, pd1 = (mom - b_R0 * w1) * inv_a0, mgL * theta
        td2, pd2 = (mom + half * pd1 - b_R0 * w2) * inv_a0, mgL * (theta + half * td1)
        td3, pd3 = (mom + half * pd2 - b_R0 * w3) * inv_a0, mgL * (theta + half * td2)
        td4, pd4 = (mom + h * pd3 - b_R0 * w4) * inv_a0, mgL * (theta + h * td3)
        x[1] = theta + sixth * (td1 + 2.0 * td2 + 2.0 * td3 + td4)
        x[2] = mom + sixth * (pd1 + 2.0 * pd2 + 2.0 * pd3 + pd4)
        return
    # (16.7), (16.8): x = [r, σ, κ, p, θ, μ]; stage i at x + c_i k_{i−1}, c = h/2, h/2, h.
    # θ̇_i = N_i μ_i; expanding p_i, κ_i of the stage, N_i = p_i − b(κ_i)w_i/R =
    # (p − b(κ)w_i/R + c_i mgL σ_{i−1}) + c_i σ_{i−1}(mL_R w_i − mL w_{i−1}) θ̇_{i−1}, and
    # μ_i = μ + c_i c σ_{i−1} μ_{i−1}² θ̇_{i−1}: θ̇_{i−1} enters last
    sin1, kap, mom, theta, mu1 = x[1], x[2], x[3], x[4], x[5]
    cos1 = 1.0 - kap
    b_held = c_R * kap - b_R0  # −b(κ)/R at the step's start
    td1 = mom * mu1 + (b_held * mu1) * w1
    mu2 = mu1 + ((half * c) * sin1 * (mu1 * mu1)) * td1
    n2 = (mom + b_held * w2 + (half * mgL) * sin1) + (
        (half * sin1) * (c_R * w2 - mL * w1)) * td1
    td2 = n2 * mu2
    sin2 = sin1 + (half * cos1) * td1
    cos2 = cos1 - (half * sin1) * td1
    mu3 = mu1 + (((half * c) * sin2) * (mu2 * mu2)) * td2
    n3 = (mom + b_held * w3 + (half * mgL) * sin2) + (
        (half * sin2) * (c_R * w3 - mL * w2)) * td2
    td3 = n3 * mu3
    sin3 = sin1 + (half * cos2) * td2
    cos3 = cos1 - (half * sin2) * td2
    mu4 = mu1 + (((h * c) * sin3) * (mu3 * mu3)) * td3
    n4 = (mom + b_held * w4 + (h * mgL) * sin3) + ((h * sin3) * (c_R * w4 - mL * w3)) * td3
    td4 = n4 * mu4
    sin4 = sin1 + (h * cos3) * td3
    cos4 = cos1 - (h * sin3) * td3
    ds1, ds2, ds3, ds4 = td1 * sin1, td2 * sin2, td3 * sin3, td4 * sin4  # κ̇ of each stage
    # the last stage's term added last: the next sample waits on it alone
    x[1] = (sin1 + sixth * (td1 * cos1 + 2.0 * td2 * cos2 + 2.0 * td3 * cos3)
            ) + sixth * (td4 * cos4)
    x[2] = (kap + sixth * (ds1 + 2.0 * ds2 + 2.0 * ds3)) + sixth * ds4
    x[3] = (mom + sixth * ((mgL * sin1 - mL * w1 * ds1) + 2.0 * (mgL * sin2 - mL * w2 * ds2)
                           + 2.0 * (mgL * sin3 - mL * w3 * ds3))
            ) + sixth * (mgL * sin4 - (mL * w4) * ds4)  # ṗ = (mgL − mL ṙ θ̇) σ
    x[4] = (theta + sixth * (td1 + 2.0 * td2 + 2.0 * td3)) + sixth * td4
    c6 = sixth * c  # μ̇ = c σ μ² θ̇ = c κ̇ μ²
    x[5] = (mu1 + c6 * (ds1 * (mu1 * mu1) + 2.0 * ds2 * (mu2 * mu2) + 2.0 * ds3 * (mu3 * mu3))
            ) + c6 * (ds4 * (mu4 * mu4))


@njit(PLANT_FUNCTION, cache=True)
def two_wheel_output(x, u, p, y):
    y[0] = x[0]
    y[1] = x[1] if p[6] > 0.5 else x[4]


def two_wheel(T: float, params: TwoWheelParams = APPARATUS, linear: bool = False,
              theta0: float = 0.0, substeps: int = 1, wheel_gain: float = 1.0) -> PlantModel:
    """The robot of fig. 16.2 with the wheel loop ``1/(Ts + 1)``: ``v → [r, θ]``.

    Parameters
    ----------
    T : float
        Time constant of the wheel loop (16.18), s.
    params : TwoWheelParams
        Masses, lengths and inertias (ch. 16.3).
    linear : bool
        Simulate (16.9), (16.10) instead of (16.7), (16.8).
    theta0 : float
        Initial body angle, rad (at rest: ``p = a(θ_0)·0``).
    wheel_gain : float
        ``κ``: the wheel loop's DC gain (1 as designed).
    """
    m, M, L, R, I, J, g = params.m, params.M, params.L, params.R, params.I, params.J, params.g
    a_1, b_1, c = m * L**2 + I, (M + m) * R**2 + J, m * L * R
    p = np.array([1.0 / T, (b_1 + c) / R, c / R, c, m * g * L, m * L, 1.0 if linear else 0.0,
                  wheel_gain, 1.0 / (a_1 + c)])
    if linear:
        k = (b_1 + c) / (R * T * (a_1 + c))  # θ̇ = p/(a_1 + c) + k r − k κ v
        A = np.array([[-1.0 / T, 0.0, 0.0], [k, 0.0, 1.0 / (a_1 + c)], [0.0, m * g * L, 0.0]])
        B = np.array([[wheel_gain / T], [-k * wheel_gain], [0.0]])
        return PlantModel("two_wheel", two_wheel_rhs, two_wheel_output, p,
                          np.array([0.0, theta0, 0.0]), True, A, B, substeps,
                          np.array([TRAVEL_LIMIT, FALLEN_ANGLE, 1e3]), ("r", "theta", "p"),
                          ("v",), ("r", "theta"), two_wheel_rk4_step)
    x0 = np.array([0.0, math.sin(theta0), 1.0 - math.cos(theta0), 0.0, theta0,
                   1.0 / (a_1 + c * math.cos(theta0))])
    return PlantModel("two_wheel", two_wheel_rhs, two_wheel_output, p, x0, False, None, None,
                      substeps, np.array([TRAVEL_LIMIT, 1.0, 1.0, 1e3, 1e3, 1e6]),
                      ("r", "sin_theta", "one_minus_cos_theta", "p", "theta", "inv_a"),
                      ("v",), ("r", "theta"), two_wheel_rk4_step)
