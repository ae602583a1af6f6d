"""Cart driven by a geared DC motor (lecture ch. 4–5).

Three views of the same apparatus, each the model a chapter designs with:

* :func:`drive` — driver + motor, ``ẏ = k·u`` (4.1) with ``k = 0.083`` m/(s·V) (4.7);
* :func:`velocity_loop` — the drive inside the velocity feedback of fig. 4.11,
  ``u = F_v(v_1 - ẏ)`` (4.9)(4.10), ``v_1 = v_0/K_a`` (4.16);
  with ``k`` matching the design this is exactly ``ẏ = v_0`` (5.1), the plant ch. 5
  designs for; a dead zone or a gain mismatch shows where (5.1) stops holding.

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
    drive_dead_zone: float = 0.12  # V, what the lecture adds to |u| to cancel it (ch. 6, note 2)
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


# ------------------------------------------------------------------- constructors

_TRACK = np.array([100.0])  # m; far beyond the real track, only to stop a blown-up run


def drive(k: float = CartParams.k, dead_zone_V: float = 0.0) -> PlantModel:
    """Driver + motor ``u → y``: ``ẏ = k·dz(u)`` (4.1)."""
    linear = dead_zone_V == 0.0
    return PlantModel(
        "cart_drive", drive_rhs, drive_output, np.array([k, dead_zone_V]), np.zeros(1),
        linear, np.zeros((1, 1)), np.array([[k]]), 1, _TRACK, ("y",), ("u",), ("y",),
    )


def velocity_loop(F_v: float = CartParams.F_v, k: float = CartParams.k,
                  k_true: float | None = None, dead_zone_V: float = 0.0) -> PlantModel:
    """Drive inside the velocity loop and gain compensation of fig. 4.11: ``v_0 → y``.

    The compensation ``1/K_a`` is designed with ``k``; the drive has ``k_true``
    (defaults to ``k``), so a mismatch shows the robustness of (4.12).
    Outputs are ``y``, ``ẏ`` and the driver voltage ``u``.
    """
    k_true = k if k_true is None else k_true
    K_a = velocity_loop_gain(F_v, k)
    p = np.array([k_true, dead_zone_V, F_v, K_a])
    linear = dead_zone_V == 0.0
    gain = k_true * F_v / (1.0 + F_v * k_true) / K_a
    return PlantModel(
        "cart_velocity_loop", velocity_loop_rhs, velocity_loop_output, p, np.zeros(1), linear,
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

def apparatus_preset_positioning(params: CartParams = CartParams()) -> dict[str, float]:
    """Realism that reproduces the lecture's cart experiments in ch. 5.

    The drive dead zone the lecture cancels with +0.12 V (ch. 6, note 2) and the encoder
    resolution of exercise 4.3. Through the velocity loop the dead zone stops a P loop
    ``K_a d T / F_v`` ≈ 1.3 mm short (fig. 5.3); see :func:`equivalent_velocity_dead_zone`.
    """
    return {
        "dead_zone": params.drive_dead_zone,
        "quantization": encoder_resolution(params.counts_per_rev, params.gear_ratio,
                                           params.wheel_diameter),
    }


def apparatus_preset_drive(params: CartParams = CartParams()) -> dict[str, float]:
    """Realism for the ch. 4 drive experiments: dead zone 0.1 V (fig. 4.7), encoder."""
    return {
        "dead_zone": 0.1,
        "quantization": encoder_resolution(params.counts_per_rev, params.gear_ratio,
                                           params.wheel_diameter),
    }
