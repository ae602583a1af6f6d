"""Cart driven by a geared DC motor (lecture ch. 4–5).

Three views of the same apparatus, each the model a chapter designs with:

* :func:`drive` — driver + motor, ``ẏ = k·u`` (4.1) with ``k = 0.083`` m/(s·V) (4.7);
* :func:`velocity_loop` — the drive inside the velocity feedback of fig. 4.11,
  ``u = F_v(v_1 - ẏ)`` (4.9)(4.10), ``v_1 = v_0/K_a`` (4.16);
  with ``k`` matching the design this is exactly ``ẏ = v_0`` (5.1), the plant ch. 5
  designs for; a dead zone or a gain mismatch shows where (5.1) stops holding, and the
  Stribeck friction of ch. 5's apparatus preset (:func:`friction_speed`, fitted in
  :mod:`sims.plants.positioning_fit`) how the real cart does.

The velocity loop is solved as the lecture's block diagram (4.8)–(4.10) states it, an
algebraic loop around the static gain ``k``. A discrete loop with the difference
derivative (4.6) around a pure gain would have its pole at ``z = -F_v k ≈ -2.9``; the real
loop is stable only thanks to motor inertia the lecture's model (4.1) leaves out, so
simulating it sample by sample would invent a time constant the text never gives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..blocks import dead_zone
from ..params import Param, Text
from ..signatures import PLANT_FUNCTION
from .base import NOISE_SEED, PlantModel, realism_param


@dataclass(frozen=True)
class CartParams:
    """Cart apparatus constants."""

    k: float = 0.083  # m/(s·V), drive gain identified from fig. 4.7 (4.7)
    F_v: float = 35.0  # velocity feedback gain (4.14)
    # V, what the lecture adds to |u| to cancel it (ch. 6, note 2); ch. 5's fitted
    # breakaway is 0.122 V (positioning_fit.json)
    drive_dead_zone: float = 0.12
    counts_per_rev: int = 2000  # encoder counts per motor-shaft revolution (ex. 4.3)
    gear_ratio: float = 50.0  # motor : wheel (ex. 4.3)
    wheel_diameter: float = 0.0545  # m (ex. 4.3)
    dt: float = 0.001  # s, sample period of the Arduino program (4.6)


def encoder_resolution(counts_per_rev: int = 2000, gear_ratio: float = 50.0,
                       wheel_diameter: float = 0.0545) -> float:
    """Cart displacement per encoder count, exercise 4.3: ``π·D / (counts·gear)``.

    Examples
    --------
    >>> round(encoder_resolution() * 1e3, 5)  # mm
    0.00171
    """
    return math.pi * wheel_diameter / (counts_per_rev * gear_ratio)


def velocity_loop_gain(F_v: float, k: float) -> float:
    """``K_a = F_v k / (1 + F_v k)`` of (4.15): ``y/v_1 = K_a/s``.

    (4.13) as printed, ``F_v k / (1 + F_v k s)``, is a typo: substituting ``G = k/s``
    (4.4) into (4.11) gives ``F_v k / ((1 + F_v k) s)``, which is what (4.15) uses.

    Examples
    --------
    >>> round(velocity_loop_gain(35.0, 0.083), 3)
    0.744
    """
    return F_v * k / (1.0 + F_v * k)


def equivalent_velocity_dead_zone(drive_dead_zone: float, F_v: float, k: float) -> float:
    """Dead zone on ``v_0`` [m/s] that a drive dead zone ``d`` [V] becomes through fig. 4.11.

    At standstill ``u = F_v v_0 / K_a``, so the cart starts only for
    ``|v_0| > K_a d / F_v``; beyond it ``ẏ = v_0 - K_a d / F_v`` exactly (solve
    (4.8)–(4.10) with ``ẏ = k·dz(u, d)``). A P loop (5.2) therefore stops
    ``K_a d T / F_v`` short of the target (fig. 5.3: ≈1.3 mm).
    """
    return velocity_loop_gain(F_v, k) * drive_dead_zone / F_v


# ------------------------------------------------------------------------- kernels


@njit(PLANT_FUNCTION, cache=True)
def drive_rhs(x, u, p, dx):
    # p = [k, dead_zone]; (4.1) with the drive's dead zone
    dx[0] = p[0] * dead_zone(u[0], p[1])


@njit(PLANT_FUNCTION, cache=True)
def drive_output(x, u, p, y):
    y[0] = x[0]


@njit(cache=True, inline="always")
def loop_voltage(v0, p):
    """Driver voltage of fig. 4.11 for the command ``v0``, ``p[:4] = [k, d, F_v, K_a]``.

    Solves the algebraic loop ``u = F_v (v0/K_a − k dz(u, d))`` (4.8)–(4.10), (4.16).
    """
    k, d, F_v, K_a = p[0], p[1], p[2], p[3]
    g = F_v * v0 / K_a
    if g > d:
        return (g + F_v * k * d) / (1.0 + F_v * k)
    if g < -d:
        return (g - F_v * k * d) / (1.0 + F_v * k)
    return g


@njit(PLANT_FUNCTION, cache=True)
def velocity_loop_rhs(x, u, p, dx):
    dx[0] = p[0] * dead_zone(loop_voltage(u[0], p), p[1])


@njit(PLANT_FUNCTION, cache=True)
def velocity_loop_output(x, u, p, y):
    volt = loop_voltage(u[0], p)
    y[0] = x[0]
    y[1] = p[0] * dead_zone(volt, p[1])
    y[2] = volt


@njit(cache=True, inline="always")
def friction_speed(g, p):
    """Cart speed ``|ẏ|`` of fig. 4.11 with Stribeck friction, ``p[:6] = [k, d, F_v, K_a,
    d_r, v_s]``, for the standstill voltage ``g = F_v v_0/K_a`` ((4.9), (4.16)).

    The friction, in driver volts, is :func:`stribeck_friction` at the speed ``w = |ẏ|``:
    the breakaway ``d`` at rest falling to the running ``d_r``. The cart sticks while
    ``|g| ≤ d``; else ``w = k(|g| − F_v w − f(w))`` ((4.1), (4.8)–(4.10)), whose left side
    minus right side is convex and increasing in ``w`` (:func:`closed_loop_is_monotone`):
    Newton's method from the upper bound ``k(|g| − d_r)/(1 + F_v k)`` falls monotonically
    to the root.
    """
    k, d, F_v, d_r, v_s = p[0], p[1], p[2], p[4], p[5]
    a = abs(g)
    if a <= d:
        return 0.0
    c = 1.0 + F_v * k
    lift = k * (d - d_r)
    w = k * (a - d_r) / c
    for _ in range(60):
        e = lift * math.exp(-w / v_s)
        step = (c * w + k * d_r + e - k * a) / (c - e / v_s)
        w -= step
        if abs(step) <= 1e-15 + 1e-12 * w:
            break
    return max(w, 0.0)


@njit(PLANT_FUNCTION, cache=True)
def friction_loop_rhs(x, u, p, dx):
    g = p[2] * u[0] / p[3]  # the voltage at standstill, F_v v_1 (4.9), (4.16)
    dx[0] = math.copysign(friction_speed(g, p), g)


@njit(PLANT_FUNCTION, cache=True)
def friction_loop_output(x, u, p, y):
    g = p[2] * u[0] / p[3]
    v = math.copysign(friction_speed(g, p), g)
    y[0] = x[0]
    y[1] = v
    y[2] = g - p[2] * v  # u = F_v (v_1 − ẏ) (4.9), (4.10)


def stribeck_friction(w: float, breakaway: float, running: float, v_s: float) -> float:
    """Friction of the drive in volts at the speed ``w = |ẏ| > 0``:
    ``f(w) = d_r + (d − d_r) e^{−w/v_s}``, the breakaway ``d`` at rest, ``d_r`` running.

    Examples
    --------
    >>> stribeck_friction(0.0, 0.12, 0.0, 0.005)
    0.12
    """
    return running + (breakaway - running) * math.exp(-w / v_s)


def open_loop_stop_voltage(breakaway: float, running: float, v_s: float,
                           k: float = CartParams.k) -> float:
    """The lowest ``|u|`` at which the motor driven open loop (fig. 4.7) keeps running.

    A running cart has ``ẏ = k(u − f(ẏ))`` ((4.1) with :func:`stribeck_friction`), so
    ``u = w/k + f(w)``; as ``u`` falls the motor stops at the minimum of that over
    ``w ≥ 0``. With ``Δ = d − d_r`` the minimum is at ``w* = v_s ln(kΔ/v_s)`` when
    ``v_s < kΔ``, giving ``d_r + (v_s/k)(1 + ln(kΔ/v_s))``, else at ``w = 0`` (``d``).

    Examples
    --------
    >>> round(open_loop_stop_voltage(0.12, 0.0, 1.0), 3)  # no Stribeck dip: the breakaway
    0.12
    """
    lift = k * (breakaway - running)
    if v_s <= 0.0 or v_s >= lift:
        return breakaway
    return running + v_s / k * (1.0 + math.log(lift / v_s))


def closed_loop_is_monotone(breakaway: float, running: float, v_s: float,
                            F_v: float = CartParams.F_v, k: float = CartParams.k) -> bool:
    """Whether fig. 4.11's loop gives one speed per command: ``1 + F_v k > k(d − d_r)/v_s``.

    The velocity feedback steepens the speed–voltage relation by ``F_v`` (4.9), so the loop
    stays free of stick-slip even where the open-loop motor (fig. 4.7) is not.
    """
    return v_s > 0.0 and 1.0 + F_v * k > k * (breakaway - running) / v_s


#: the motor's mechanical time constant [s] of the open-loop drive with friction: ASSUMED
#: (the lecture's drive is the static gain (4.1)); it only carries the stick/run memory
MOTOR_TIME_CONSTANT = 0.005
#: |ẏ| below which the open-loop drive counts as at rest [m/s]: Karnopp's band, wider than
#: the speed one RK4 substep of the friction can change (else it chatters across 0)
REST_SPEED = 1e-3


@njit(PLANT_FUNCTION, cache=True)
def friction_drive_rhs(x, u, p, dx):
    # p = [k, d, d_r, v_s, τ]; x = [y, ẏ]: τ ÿ = k(u − friction) − ẏ (4.1) with a lag
    k, d, d_r, v_s, tau = p[0], p[1], p[2], p[3], p[4]
    w, v = x[1], u[0]
    if abs(w) < REST_SPEED:  # at rest the friction holds the drive up to the breakaway d
        fr = min(max(v, -d), d)
    else:  # running: Stribeck's friction, falling from d to d_r
        fr = math.copysign(d_r + (d - d_r) * math.exp(-abs(w) / v_s), w)
    dx[0] = w
    dx[1] = (k * (v - fr) - w) / tau


@njit(PLANT_FUNCTION, cache=True)
def friction_drive_output(x, u, p, y):
    y[0] = x[0]


# ------------------------------------------------------------------- constructors

_TRACK = np.array([100.0])  # m; far beyond the real track, only to stop a blown-up run


def drive(k: float = CartParams.k, dead_zone_V: float = 0.0,
          running_friction_V: float = 0.0, stribeck_speed: float = 0.0) -> PlantModel:
    """Driver + motor ``u → y``: ``ẏ = k·dz(u)`` (4.1).

    With Stribeck friction (``stribeck_speed > 0``, ``running_friction_V < dead_zone_V``:
    ch. 5's fitted friction, :mod:`sims.plants.positioning_fit`) the motor sticks until
    ``|u|`` exceeds the breakaway ``d``, and once running the friction falls to ``d_r``:
    ``τ ÿ = k(u − f(ẏ)) − ẏ`` with the motor lag :data:`MOTOR_TIME_CONSTANT` (ASSUMED),
    at rest (``|ẏ| <`` :data:`REST_SPEED`) the friction balancing ``u`` up to ``d``
    (Karnopp). It therefore stops at a lower ``|u|`` than it starts
    (:func:`open_loop_stop_voltage`): fig. 4.7's 0.1 V.
    """
    if stribeck_speed > 0.0 and running_friction_V < dead_zone_V:
        p = np.array([k, dead_zone_V, running_friction_V, stribeck_speed,
                      MOTOR_TIME_CONSTANT])
        A = np.array([[0.0, 1.0], [0.0, -1.0 / MOTOR_TIME_CONSTANT]])
        B = np.array([[0.0], [k / MOTOR_TIME_CONSTANT]])
        return PlantModel("cart_drive_friction", friction_drive_rhs, friction_drive_output, p,
                          np.zeros(2), False, A, B, 4, np.array([100.0, 100.0]),
                          ("y", "ydot"), ("u",), ("y",))
    linear = dead_zone_V == 0.0
    return PlantModel(
        "cart_drive", drive_rhs, drive_output, np.array([k, dead_zone_V]), np.zeros(1),
        linear, np.zeros((1, 1)), np.array([[k]]), 1, _TRACK, ("y",), ("u",), ("y",),
    )


def velocity_loop(F_v: float = CartParams.F_v, k: float = CartParams.k,
                  k_true: float | None = None, dead_zone_V: float = 0.0,
                  running_friction_V: float = 0.0, stribeck_speed: float = 0.0
                  ) -> PlantModel:
    """Drive inside the velocity loop and gain compensation of fig. 4.11: ``v_0 → y``.

    The compensation ``1/K_a`` is designed with ``k``; the drive has ``k_true``
    (defaults to ``k``), so a mismatch shows the robustness of (4.12).
    Outputs are ``y``, ``ẏ`` and the driver voltage ``u``.

    Parameters
    ----------
    dead_zone_V : float
        The drive's dead zone ``d`` [V]: a cart at rest stays there while ``|u| ≤ d``.
    running_friction_V, stribeck_speed : float
        Stribeck friction (:func:`friction_speed`): once moving, the friction falls from
        the breakaway ``d`` to the running ``d_r`` [V] over the speed ``v_s`` [m/s]. Off
        unless ``v_s > 0`` and ``d_r < d``: then the friction is ``d`` at any speed.
    """
    k_true = k if k_true is None else k_true
    K_a = velocity_loop_gain(F_v, k)
    gain = k_true * F_v / (1.0 + F_v * k_true) / K_a
    if stribeck_speed > 0.0 and running_friction_V < dead_zone_V:
        p = np.array([k_true, dead_zone_V, F_v, K_a, running_friction_V, stribeck_speed])
        rhs, output, linear = friction_loop_rhs, friction_loop_output, False
    else:
        p = np.array([k_true, dead_zone_V, F_v, K_a])
        rhs, output, linear = velocity_loop_rhs, velocity_loop_output, dead_zone_V == 0.0
    return PlantModel(
        "cart_velocity_loop", rhs, output, p, np.zeros(1), linear,
        np.zeros((1, 1)), np.array([[gain]]), 1, _TRACK, ("y",), ("v0",),
        ("y", "ydot", "u"),
    )


# ------------------------------------------------------------- realism settings

QUANTIZATION = realism_param(
    "quantization", "m", 1e-3, "エンコーダ分解能 (0 で理想)", "encoder resolution (0 = ideal)",
    "ex. 4.3: 0.00171 mm")
SENSOR_OFFSET = realism_param("sensor_offset", "m", 0.05, "位置センサの零点ずれ",
                              "position sensor zero offset", lo=-0.05)
NOISE_STD = realism_param("noise_std", "m", 0.01, "位置計測ノイズの標準偏差",
                          "position noise standard deviation")

DRIVE_REALISM: tuple[Param, ...] = (
    realism_param("dead_zone", "V", 1.0, "駆動系の不感帯 |u| < d", "drive dead zone |u| < d",
                  "fig. 4.7: 0.1 V"),
    Param("k_true", 0.0, 0.0, 1.0, "m/(s·V)",
          Text("実際の駆動ゲイン k (0 で設計値)", "actual drive gain k (0 = design value)")),
    QUANTIZATION, SENSOR_OFFSET, NOISE_STD, NOISE_SEED,
)

#: Stribeck friction of the cart's drive (:func:`friction_speed`), for ch. 5's positioning
FRICTION_REALISM: tuple[Param, ...] = (
    realism_param("running_friction", "V", 1.0, "走行中の摩擦 d_r (静止摩擦は不感帯 d)",
                  "running friction d_r (the breakaway is the dead zone d)",
                  "ch. 4.1"),
    realism_param("stribeck_speed", "m/s", 0.05,
                  "摩擦が d から d_r に下がる速さ v_s (0 で摩擦は d のまま)",
                  "speed v_s over which the friction falls from d to d_r (0 = stays d)",
                  "fig. 4.7"),
)
POSITIONING_REALISM: tuple[Param, ...] = DRIVE_REALISM + FRICTION_REALISM

# The apparatus presets of ch. 4 and ch. 5 (one cart) live in
# :func:`sims.plants.positioning_fit.apparatus_preset`: the fit runs the scenarios, which a
# module of compiled kernels must not import (its cache digest would follow them).
