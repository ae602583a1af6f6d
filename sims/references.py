"""Reference and input signals sampled at Δt (open loop, so computed up front)."""

from __future__ import annotations

import numpy as np
from numba import njit

from .blocks import rate_limited_lag_step


def times(duration: float, dt: float) -> np.ndarray:
    """Sample instants ``0, Δt, …`` up to and including ``duration`` (rounded)."""
    n = int(round(duration / dt)) + 1
    return np.arange(n) * dt


def square_wave(t: np.ndarray, a0: float, omega: float) -> np.ndarray:
    """``a0·sgn(sin ωt)`` of (5.6)/(5.19); sgn as (5.7), so 0 at ``sin ωt = 0``."""
    return a0 * np.sign(np.sin(omega * t))


def sine(t: np.ndarray, a0: float, omega: float) -> np.ndarray:
    """``a0·sin ωt``, e.g. (4.5), (4.20)."""
    return a0 * np.sin(omega * t)


def constant(t: np.ndarray, value: float) -> np.ndarray:
    """``value`` for all t, e.g. (4.21)."""
    return np.full_like(t, float(value), dtype=float)


def step(t: np.ndarray, size: float, at: float = 0.0) -> np.ndarray:
    """``size`` from ``t >= at`` on, 0 before."""
    return np.where(t >= at - 1e-12, float(size), 0.0)


@njit(cache=True)
def rate_limited_lag_series(r0: np.ndarray, T0: float, rate: float, dt: float) -> np.ndarray:
    """Apply the rate-limited lag of fig. 7.5 to a whole sequence."""
    out = np.empty_like(r0)
    state = np.zeros(1)
    for i in range(r0.shape[0]):
        out[i] = rate_limited_lag_step(state, 0, r0[i], T0, rate, dt)
    return out
