"""Sensor calibrations — the tank's level sensor (12.1)/(12.2), the ball's laser sensor
(table 9.1, (9.29)) — and the identifications of the lecture: first-order
step response (1.2), (14.28), integrator slope (12.4), drive gain and dead zone (4.7).

An identification that cannot be done on the given record returns NaN (with the reason in
:class:`StepFit`), never a numpy warning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DRAIN_TIME = 120.0  # s, length of the draining experiment (12.1)
N_SAMPLES = 41  # equally spaced samples of (12.1)


def draining_level(t: np.ndarray, h0: float = 0.169, h1: float = 0.048,
                   t1: float = DRAIN_TIME) -> np.ndarray:
    """Level ``y(t) = h_0 + (h_1 − h_0) t/120`` interpolated linearly (12.1)."""
    return h0 + (h1 - h0) / t1 * np.asarray(t, float)


def sample_times(n: int = N_SAMPLES, t1: float = DRAIN_TIME) -> np.ndarray:
    """``n`` equally spaced instants over ``[0, t1]`` (41 over 120 s: every 3 s)."""
    return np.linspace(0.0, t1, n)


@dataclass(frozen=True)
class PolyFit:
    """Least-squares polynomial ``y = a_0 + a_1 x + … + a_n xⁿ`` (9.30): the cubic (12.2),
    the quartic (9.29)."""

    coefficients: tuple[float, ...]  # ascending powers a_0 … a_n
    residuals: np.ndarray  # y − fit(x) at the samples
    max_error: float  # max |residual|

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """``y`` from ``x`` through the fitted polynomial."""
        return np.polyval(np.asarray(self.coefficients)[::-1], np.asarray(x, float))


def fit_polynomial(x: np.ndarray, y: np.ndarray, n: int) -> PolyFit:
    """The ``n``-th order least-squares polynomial of ``m > n`` points (9.30)–(9.38).

    ``a`` solves the normal equations ``X'X a = X'y`` (9.38), ``X_i = [1, x_i, …, x_iⁿ]``
    (9.34) — by a least-squares solver on ``X`` itself (the same ``a``, without squaring
    the condition number of ``X``).

    Raises
    ------
    ValueError
        Not more points than the order (``m ≤ n``): (9.38) has no unique solution.

    Examples
    --------
    >>> x = np.linspace(0.66, 1.02, 41)
    >>> y = 0.160 + 0.369 * x - 0.664 * x**2 + 0.190 * x**3
    >>> [round(c, 3) for c in fit_polynomial(x, y, 3).coefficients]
    [0.16, 0.369, -0.664, 0.19]
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if not 0 <= n < len(x):
        raise ValueError(f"order {n} needs more than {n} points, got {len(x)}")
    X = np.vander(x, n + 1, increasing=True)  # (9.34)
    a = np.linalg.lstsq(X, y, rcond=None)[0]  # the a of (9.38)
    res = y - X @ a
    return PolyFit(tuple(float(c) for c in a), res, float(np.max(np.abs(res))))


def fit_cubic(x: np.ndarray, y: np.ndarray) -> PolyFit:
    """Fit (12.2) by least squares: :func:`fit_polynomial` of order 3."""
    return fit_polynomial(x, y, 3)


def integrator_gain(y0: float, y1: float, t1: float, u: float) -> float:
    """``k = (y(t_1) − y(0)) / (t_1 u)`` (12.4): slope of the ramp per volt.

    Examples
    --------
    >>> round(integrator_gain(0.045, 0.160, 120.0, 0.8), 4)
    0.0012
    """
    return (y1 - y0) / (t1 * u)


def static_gain(y_before: float, y_after: float, du: float) -> float:
    """``k = Δy(∞) / Δu`` (14.28); NaN for ``Δu = 0`` (see :func:`step_fit` for why).

    Examples
    --------
    >>> round(static_gain(0.07, 0.104, 0.15), 4)
    0.2267
    """
    if du == 0.0 or not math.isfinite(du):
        return math.nan
    return (y_after - y_before) / du


#: relative level change below which a step test shows "no change" (rounding only)
_NO_CHANGE = 1e-9


def no_change(y_before: float, y_after: float) -> bool:
    """Whether a step test moved the level by nothing but rounding (or not finitely)."""
    span = y_after - y_before
    if not (math.isfinite(span) and math.isfinite(y_before)):
        return True
    return abs(span) <= _NO_CHANGE * max(abs(y_before), abs(y_after)) or span == 0.0


def time_constant_63(t: np.ndarray, y: np.ndarray, y_before: float, y_after: float) -> float:
    """Time for the step response to cover 63.2 % of ``y_after − y_before``.

    NaN when there is no level change to cover (``y_after = y_before``) or the response
    never gets there; :func:`step_fit` says which.
    """
    if no_change(y_before, y_after):
        return math.nan
    z = (np.asarray(y, float) - y_before) / (y_after - y_before)
    target = 1.0 - math.exp(-1.0)
    idx = np.flatnonzero(z >= target)
    if not len(idx):
        return math.nan
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    # linear interpolation between the samples around the crossing
    z0, z1 = z[i - 1], z[i]
    return float(t[i - 1] + (t[i] - t[i - 1]) * (target - z0) / (z1 - z0))


@dataclass(frozen=True)
class StepFit:
    """First-order model ``k/(Ts+1)`` read off a step response.

    ``k = Δy(∞)/Δu`` ((1.2), (14.28): "the final value"), ``T`` the time to 63.2 % of
    ``Δy(∞)``; ``notes`` says why a value is NaN (``{"k": "...", "T": "..."}``).
    """

    k: float
    T: float
    y_before: float
    y_final: float
    notes: dict[str, str]


def step_fit(t: np.ndarray, y: np.ndarray, du: float, y_before: float | None = None,
             tail: float = 0.02) -> StepFit:
    """Identify ``k, T`` from a recorded step response the way ch. 1 and ch. 14 do.

    Parameters
    ----------
    t, y : ndarray
        The record, the step applied at ``t[0]``.
    du : float
        Size of the input step.
    y_before : float, optional
        Level before the step (``y[0]`` by default).
    tail : float
        Fraction of the record averaged for the final value (the last 2 %).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    notes: dict[str, str] = {}
    if len(y) < 2:
        return StepFit(math.nan, math.nan, math.nan, math.nan,
                       {"k": "fewer than two samples", "T": "fewer than two samples"})
    y0 = float(y[0]) if y_before is None else float(y_before)
    n_tail = max(1, int(len(y) * tail))
    y_end = float(np.mean(y[-n_tail:]))
    k = static_gain(y0, y_end, du)
    if math.isnan(k):
        notes["k"] = "no input step (Δu = 0): k = Δy/Δu is undefined"
    T = time_constant_63(t, y, y0, y_end)
    if math.isnan(T):
        if no_change(y0, y_end):
            notes["T"] = "no level change in the record: no 63 % point to read"
        else:
            notes["T"] = "the response never reaches 63 % of its final change"
    return StepFit(k, T, y0, y_end, notes)


def floor_adc_midpoint(y_meas: np.ndarray, q: float) -> np.ndarray:
    """Best estimate of a voltage read by a truncating ADC of step ``q``.

    A reading ``n q`` of the floor quantizer means the voltage lies in ``[n q, (n+1) q)``;
    the midpoint ``n q + q/2`` is the unbiased estimate. ``q = 0``: the reading itself.
    """
    y = np.asarray(y_meas, float)
    return y + 0.5 * q if q > 0.0 else y


def least_squares_gain(x: np.ndarray, y: np.ndarray) -> float:
    """``k`` minimizing ``Σ (y − k x)²``: "adjust k until k u lies on ẏ" (ch. 4, (4.7)).

    NaN when ``x`` is identically zero (no input, nothing to fit).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    # plain sums, not BLAS ddot: a threaded BLAS on a busy machine costs ms per call
    xx = float(np.sum(x * x))
    if xx == 0.0 or not math.isfinite(xx):
        return math.nan
    return float(np.sum(x * y)) / xx


def dead_zone_from_stops(u: np.ndarray, y: np.ndarray, window: int) -> float:
    """Largest ``|u|`` at which the measured position stands still (fig. 4.7).

    "|u| < 0.1 V でモータが止まる": the motor counts as stopped over ``2 window + 1``
    samples whose first and last recorded positions are equal (long enough that a
    quantized encoder that just has not ticked yet is not mistaken for a stop unless the
    motor barely moves). Returns 0 when the record never stands still (no dead zone seen),
    NaN when it is too short to tell.
    """
    u = np.asarray(u, float)
    y = np.asarray(y, float)
    if len(y) <= 2 * window:
        return math.nan
    still = (y[2 * window:] == y[:-2 * window]).astype(float)  # window i..i+2w stands still
    # every sample inside a still window saw the motor stopped
    covered = np.convolve(still, np.ones(2 * window + 1))[: len(u)] > 0.0
    return float(np.max(np.abs(u[covered]))) if np.any(covered) else 0.0


def lag2_step(t: np.ndarray, k: float, T1: float, T2: float, du: float = 1.0) -> np.ndarray:
    """Step response of ``k/((T_1 s + 1)(T_2 s + 1))`` to a step ``du`` at ``t = 0`` (1.9).

    ``du k (1 − (T_1 e^{−t/T_1} − T_2 e^{−t/T_2})/(T_1 − T_2))``; the repeated root
    ``T_1 = T_2 = T`` by its limit ``du k (1 − (1 + t/T) e^{−t/T})``.

    Examples
    --------
    >>> round(float(lag2_step(np.array([2.0]), 1.0, 2.0, 1.0)[0]), 4)
    0.3996
    """
    t = np.maximum(np.asarray(t, float), 0.0)
    if abs(T1 - T2) <= 1e-9 * max(T1, T2):
        T = 0.5 * (T1 + T2)
        return du * k * (1.0 - (1.0 + t / T) * np.exp(-t / T))
    return du * k * (1.0 - (T1 * np.exp(-t / T1) - T2 * np.exp(-t / T2)) / (T1 - T2))


@dataclass(frozen=True)
class Lag2Fit:
    """``k/((T_1 s+1)(T_2 s+1))`` fitted to a step response, ``T_1 ≥ T_2``; ``notes`` says
    why a value is NaN."""

    k: float
    T1: float
    T2: float
    rms_error: float
    notes: dict[str, str]


def lag2_step_fit(t: np.ndarray, y: np.ndarray, du: float) -> Lag2Fit:
    """Fit (1.9) to a recorded step response by least squares.

    The lecture adjusts ``k, T_1, T_2`` "by trial and error" until the simulation lies on the
    experiment (ch. 1.2): ASSUMED here as the least-squares fit of :func:`lag2_step` to the
    record (the step at ``t[0]``, starting from rest), started from the first-order reading
    (final value, 63 % time) split into two equal lags.
    """
    from scipy.optimize import least_squares

    t = np.asarray(t, float) - float(t[0])
    y = np.asarray(y, float)
    nan = {"k": "", "T1": "", "T2": ""}
    if len(y) < 4 or du == 0.0 or not math.isfinite(du):
        why = ("no input step (Δu = 0): k = Δy/Δu is undefined" if len(y) >= 4
               else "fewer than four samples")
        return Lag2Fit(math.nan, math.nan, math.nan, math.nan, {k: why for k in nan})
    first = step_fit(t, y, du, y_before=0.0)
    if not (math.isfinite(first.k) and math.isfinite(first.T) and first.T > 0.0):
        why = "the record shows no step response to fit"
        return Lag2Fit(math.nan, math.nan, math.nan, math.nan, {k: why for k in nan})
    T0 = max(first.T / 1.68, 1e-3 * float(t[-1]) + 1e-9)  # two equal lags reach 63 % at 1.68 T

    def residual(p: np.ndarray) -> np.ndarray:
        return lag2_step(t, p[0], p[1], p[2], du) - y

    sol = least_squares(residual, [first.k, 1.3 * T0, 0.7 * T0],
                        bounds=([-np.inf, 1e-6, 1e-6], [np.inf, np.inf, np.inf]))
    k, T1, T2 = (float(v) for v in sol.x)
    T1, T2 = max(T1, T2), min(T1, T2)
    return Lag2Fit(k, T1, T2, float(np.sqrt(np.mean(sol.fun ** 2))), {})


def stop_voltage_from_stops(u: np.ndarray, y: np.ndarray, window: int) -> float:
    """The ``|u|`` at which the running motor comes to rest (fig. 4.7: "|u| < 0.1 V で
    モータが止まる").

    A stop is detected as in :func:`dead_zone_from_stops` (``2 window + 1`` samples whose
    recorded positions are equal); the value is the largest ``|u|`` at the first sample of a
    stop that follows motion. A motor with a plain dead zone starts and stops at the same
    ``|u|``; one with static friction starts higher (its breakaway) and stops here. When the
    record shows no motor coming to rest (it never moved, or never stopped), this is
    :func:`dead_zone_from_stops`: 0 if it never stands still, the largest ``|u|`` it
    stood still at if it never ran; NaN when the record is too short to tell.

    Examples
    --------
    >>> y = np.array([0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 3.0])
    >>> u = np.array([0.3, 0.2, 0.1, 0.09, 0.05, 0.08, 0.12, 0.3])
    >>> stop_voltage_from_stops(u, y, 1)
    0.1
    """
    u = np.asarray(u, float)
    y = np.asarray(y, float)
    if len(y) <= 2 * window:
        return math.nan
    still = (y[2 * window:] == y[:-2 * window]).astype(float)
    covered = np.convolve(still, np.ones(2 * window + 1))[: len(u)] > 0.0
    starts = np.flatnonzero(covered[1:] & ~covered[:-1]) + 1  # a stop after motion
    if not len(starts):
        return dead_zone_from_stops(u, y, window)
    return float(np.max(np.abs(u[starts])))


def stopped_fraction(y: np.ndarray, window: int) -> float:
    """Fraction of a record during which the measured position stands still (fig. 4.13:
    "モータが止まる時間"), stops detected as in :func:`dead_zone_from_stops`; NaN when the
    record is too short to tell.

    Examples
    --------
    >>> stopped_fraction(np.array([0.0, 1.0, 1.0, 1.0, 2.0, 3.0]), 1)
    0.5
    """
    y = np.asarray(y, float)
    if len(y) <= 2 * window:
        return math.nan
    still = (y[2 * window:] == y[:-2 * window]).astype(float)
    covered = np.convolve(still, np.ones(2 * window + 1))[: len(y)] > 0.0
    return float(np.mean(covered))
