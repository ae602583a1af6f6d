"""Level-sensor calibration (12.1)/(12.2) and the step-response identifications (12.4), (14.28)."""

from __future__ import annotations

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
class CubicFit:
    """Least-squares cubic ``y = c_0 + c_1 x + c_2 x² + c_3 x³`` of (12.2)."""

    coefficients: tuple[float, float, float, float]  # ascending powers
    residuals: np.ndarray  # y − fit(x) at the samples
    max_error: float  # max |residual| [m]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Level from sensor voltage through the fitted cubic."""
        return np.polyval(np.asarray(self.coefficients)[::-1], np.asarray(x, float))


def fit_cubic(x: np.ndarray, y: np.ndarray) -> CubicFit:
    """Fit (12.2) by least squares (``numpy.polyfit``, degree 3).

    Examples
    --------
    >>> x = np.linspace(0.66, 1.02, 41)
    >>> y = 0.160 + 0.369 * x - 0.664 * x**2 + 0.190 * x**3
    >>> [round(c, 3) for c in fit_cubic(x, y).coefficients]
    [0.16, 0.369, -0.664, 0.19]
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    desc = np.polyfit(x, y, 3)
    res = y - np.polyval(desc, x)
    return CubicFit(tuple(float(c) for c in desc[::-1]), res, float(np.max(np.abs(res))))


def integrator_gain(y0: float, y1: float, t1: float, u: float) -> float:
    """``k = (y(t_1) − y(0)) / (t_1 u)`` (12.4): slope of the ramp per volt.

    Examples
    --------
    >>> round(integrator_gain(0.045, 0.160, 120.0, 0.8), 4)
    0.0012
    """
    return (y1 - y0) / (t1 * u)


def static_gain(y_before: float, y_after: float, du: float) -> float:
    """``k = Δy(∞) / Δu`` (14.28).

    Examples
    --------
    >>> round(static_gain(0.07, 0.104, 0.15), 4)
    0.2267
    """
    return (y_after - y_before) / du


def time_constant_63(t: np.ndarray, y: np.ndarray, y_before: float, y_after: float) -> float:
    """Time for the step response to cover 63.2 % of ``y_after − y_before``."""
    z = (np.asarray(y, float) - y_before) / (y_after - y_before)
    idx = np.flatnonzero(z >= 1.0 - np.exp(-1.0))
    if not len(idx):
        return float("nan")
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    # linear interpolation between the samples around the crossing
    z0, z1 = z[i - 1], z[i]
    return float(t[i - 1] + (t[i] - t[i - 1]) * ((1.0 - np.exp(-1.0)) - z0) / (z1 - z0))
