"""Compiled single passes over a run's samples, for :mod:`sims.metrics`.

Each pass computes in one loop what a few numpy expressions would in as many temporaries
(a 50 000-sample run is re-measured on every slider move);
``tests/test_sims_metrics_passes.py`` holds those expressions as the oracle. A NaN
behaves as in ``np.max``: it sticks. Kept apart from ``metrics.py`` so that editing the
metrics' messages does not invalidate the compiled kernels (``sims._numba_cache``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def jumps(r: np.ndarray, tol: float, max_jumps: int) -> np.ndarray:
    """Indices ``i`` where ``|r[i] − r[i−1]| > tol``; ``[-1]`` once more than ``max_jumps``."""
    found = np.empty(max_jumps + 1, np.int64)
    count = 0
    for i in range(1, len(r)):
        if abs(r[i] - r[i - 1]) > tol:
            if count == max_jumps:
                found[0] = -1
                return found[:1]
            found[count] = i
            count += 1
    return found[:count]


@njit(cache=True)
def max_abs(x: np.ndarray) -> float:
    """``max |x|`` of a non-empty ``x``; NaN if ``x`` holds a NaN (as ``np.max``)."""
    peak = 0.0
    for i in range(len(x)):
        a = abs(x[i])
        if a != a:
            return a
        if a > peak:
            peak = a
    return peak


@njit(cache=True)
def step_pass(y: np.ndarray, start: float, size: float, band: float
              ) -> tuple[float, float, int, int, int, float]:
    """One pass over a step response normalized to ``z = (y − start)/size``.

    Returns ``max z`` and ``min z`` (NaN if ``z`` holds a NaN, as ``np.max``), the first
    indices where ``z >= 0.1`` and ``z >= 0.9`` (−1: never), the last index where
    ``|z − 1| > band`` (−1: never) and the mean of ``y`` over its last 2 %.
    """
    n = len(y)
    z_max = -math.inf
    z_min = math.inf
    i10 = i90 = last_out = -1
    for i in range(n):
        z = (y[i] - start) / size
        if z > z_max or z != z:  # a NaN sticks: nothing compares greater than it
            z_max = z
        if z < z_min or z != z:
            z_min = z
        if i90 < 0 and z >= 0.9:
            i90 = i
        if i10 < 0 and z >= 0.1:
            i10 = i
        if abs(z - 1.0) > band:
            last_out = i
    tail = max(1, n // 50)
    total = 0.0
    for i in range(n - tail, n):
        total += y[i]
    return z_max, z_min, i10, i90, last_out, total / tail


@njit(cache=True)
def error_pass(t: np.ndarray, r: np.ndarray, y: np.ndarray
               ) -> tuple[float, float, float, bool]:
    """IAE, ISE and ``max |e|`` of ``e = r − y``, and whether every ``y`` is finite.

    The integrals weight each sample by the interval after it (the last sample by the
    one before it); ``max |e|`` is NaN if ``e`` holds a NaN (as ``np.max``). Written
    without a branch per sample (a NaN is remembered, not tested for): the pass is
    bound by the branches it takes, not by its arithmetic.
    """
    n = len(t)
    iae = ise = peak = 0.0
    nan_seen = False
    finite = True
    for i in range(n):
        if i < n - 1:
            dt = t[i + 1] - t[i]
        else:
            dt = (t[n - 1] + (t[n - 1] - t[n - 2])) - t[n - 1]
        e = r[i] - y[i]
        a = abs(e)
        iae += a * dt
        ise += e * e * dt
        peak = a if a > peak else peak
        nan_seen |= e != e
        finite &= math.isfinite(y[i])
    return iae, ise, math.nan if nan_seen else peak, finite


@njit(cache=True)
def input_pass(u: np.ndarray, limit: float) -> tuple[float, int, int]:
    """``max |u|`` over the finite samples, how many are finite, how many ``|u| >= limit``."""
    peak = 0.0
    n_finite = n_saturated = 0
    for i in range(len(u)):
        a = abs(u[i])
        if math.isfinite(a):
            n_finite += 1
            if a > peak:
                peak = a
        if a >= limit:
            n_saturated += 1
    return peak, n_finite, n_saturated


@njit(cache=True)
def settled_error_pass(t: np.ndarray, ref: np.ndarray, y: np.ndarray, L: float,
                       half_period: float, settle: float, first: int
                       ) -> tuple[int, float, float, float]:
    """One pass for the state-feedback scenarios' derived values (:mod:`sims.scenarios.ch7`).

    ``e = ref[:, 0] − y[:, 0] − L·y[:, 1]`` over the samples with ``k·h + settle ≤ t <
    (k + 1)·h`` for some ``k`` (``h = half_period``: the square wave switches at ``k·h``):
    returns their count, ``Σ e``, ``Σ e²``, and ``max |y[i, 1]|`` over ``i ≥ first`` (NaN
    sticks, as in ``np.max``; 0 when there is no such sample).
    """
    n = 0
    total = 0.0
    square = 0.0
    peak = 0.0
    # k = floor(t/h) is recomputed only near the next switch: t increases, so below
    # (k + 1)h(1 − 1e-12) the quotient cannot round up to k + 1 (nor drop below k) and the
    # division per sample (a third of the pass) is not needed
    k = -1.0
    lo = hi = near = -math.inf
    for i in range(len(t)):
        if i >= first and peak == peak:
            a = abs(y[i, 1])
            if a != a or a > peak:
                peak = a
        ti = t[i]
        if ti >= near or ti < lo - settle:
            k = math.floor(ti / half_period)
            lo = k * half_period + settle
            hi = (k + 1) * half_period
            near = hi * (1.0 - 1e-12) if hi > 0 else hi * (1.0 + 1e-12)
        if ti >= lo and ti < hi:
            e = ref[i, 0] - y[i, 0] - L * y[i, 1]
            n += 1
            total += e
            square += e * e
    return n, total, square, peak


@njit(cache=True)
def disturbance_pass(r: np.ndarray, y: np.ndarray, frac: float) -> tuple[int, int]:
    """``i = argmax |e|`` of ``e = r − y`` (the first NaN if any, as ``np.argmax``) and the
    last index where ``|e| > frac·|e[i]|`` (−1: none, or ``|e[i]|`` not finite)."""
    peak_i = 0
    peak = -1.0
    for i in range(len(r)):
        a = abs(r[i] - y[i])
        if a != a:
            return i, -1
        if a > peak:
            peak, peak_i = a, i
    last = -1
    if math.isfinite(peak):
        bound = frac * peak
        for i in range(len(r) - 1, -1, -1):
            if abs(r[i] - y[i]) > bound:
                last = i
                break
    return peak_i, last
