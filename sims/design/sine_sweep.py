"""Frequency response from a sine-sweep record (the experiment behind fig. 4.16).

A sweep ``r = a·sin φ(t)``, ``φ = (ω_0/d)(e^{dt} − 1)`` (:func:`sims.references.sine_sweep`),
passes each frequency ``ω(t) = ω_0 e^{dt}`` once. An LTI system answers with
``|H(jω(t))|·a·sin(φ + ∠H(jω(t)))`` while the sweep is slow against its dynamics, so a
least-squares fit over a few cycles around the instant ``t_i`` where ``ω(t_i) = ω_i``
reads ``H(jω_i)`` off the record: the same fit of the input and of the output, their
complex amplitudes divided. The fit lets the amplitude vary linearly over its window (the
sweep changes ``|H|`` across it) and absorbs an offset and a drift (a cart integrates
``v_0``: its position carries the start's offset ``a/ω_0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..references import sine_sweep_phase

#: cycles of the sweep one estimate fits (more: less noise, more smearing across ω)
CYCLES = 2.0
#: samples per cycle below which a frequency is not estimated (the record cannot show it)
MIN_SAMPLES_PER_CYCLE = 10


@dataclass(frozen=True)
class SweepResponse:
    """``H(jω)`` estimated at ``omega`` [rad/s] (NaN where the record has no window)."""

    omega: np.ndarray
    response: np.ndarray  # complex H(jω)

    @property
    def magnitude_db(self) -> np.ndarray:
        return 20.0 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.unwrap(np.angle(self.response)))

    def to_dict(self) -> dict[str, list[float]]:
        """``{"omega", "magnitude_db", "phase_deg"}``: a frequency object as api.md's."""
        return {"omega": self.omega.tolist(), "magnitude_db": self.magnitude_db.tolist(),
                "phase_deg": self.phase_deg.tolist()}


def sweep_frequencies(omega_0: float, rate: float, duration: float, dt: float,
                      per_decade: int = 10, cycles: float = CYCLES) -> np.ndarray:
    """Log-spaced frequencies (``per_decade`` a decade) whose whole fit window of
    ``cycles`` lies inside a sweep of ``duration`` seconds sampled at ``dt``."""
    phase_end = float(sine_sweep_phase(np.array([duration]), omega_0, rate)[0])
    half = math.pi * cycles
    # ω = ω_0 + dφ: the first window starts at φ = 0, the last ends at the record's end
    omega_lo = omega_0 + rate * half
    omega_hi = omega_0 + rate * (phase_end - half)
    omega_hi = min(omega_hi, 2.0 * math.pi / (MIN_SAMPLES_PER_CYCLE * dt))
    if not omega_hi > omega_lo:
        return np.zeros(0)
    n = max(2, int(math.ceil(per_decade * math.log10(omega_hi / omega_lo))) + 1)
    return np.logspace(math.log10(omega_lo), math.log10(omega_hi), n)


def _amplitude(basis: np.ndarray, x: np.ndarray) -> complex:
    """The complex amplitude ``A e^{jθ}`` of ``x ≈ A sin(φ + θ)`` at the window's centre."""
    coef = np.linalg.lstsq(basis, x, rcond=None)[0]
    return complex(coef[0], coef[1])  # A sin(φ + θ) = A cos θ sin φ + A sin θ cos φ


def sweep_response(t: np.ndarray, r: np.ndarray, y: np.ndarray, omega_0: float, rate: float,
                   omega: np.ndarray | None = None, cycles: float = CYCLES) -> SweepResponse:
    """Estimate ``H = y/r`` from a record of the sweep ``r`` and the response ``y``.

    Parameters
    ----------
    t, r, y : array
        Sample instants [s] from the sweep's start, its input and the measured output.
    omega_0, rate : float
        The sweep's start frequency ``ω_0`` [rad/s] and rate ``d`` [1/s] (``d > 0``).
    omega : array, optional
        Frequencies to estimate at; :func:`sweep_frequencies` by default.
    cycles : float
        Width of each fit window in cycles of the sweep.

    Returns
    -------
    SweepResponse

    Examples
    --------
    >>> from sims.references import sine_sweep
    >>> t = np.arange(60001) * 1e-3
    >>> r = sine_sweep(t, 1.0, 1.0, 0.05)
    >>> h = sweep_response(t, r, 0.5 * r, 1.0, 0.05, np.array([5.0]))
    >>> round(float(abs(h.response[0])), 6)
    0.5
    """
    if not rate > 0.0:
        raise ValueError(f"a frequency response needs a sweep (rate d > 0, got {rate})")
    t, r, y = (np.asarray(v, float) for v in (t, r, y))
    if omega is None:
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
        omega = sweep_frequencies(omega_0, rate, float(t[-1]) if len(t) else 0.0, dt,
                                  cycles=cycles)
    omega = np.asarray(omega, float)
    phase = sine_sweep_phase(t, omega_0, rate)
    half = math.pi * cycles  # the window: φ_i ± π·cycles
    out = np.full(len(omega), complex(math.nan, math.nan))
    for i, w in enumerate(omega):
        t_i = math.log(w / omega_0) / rate  # ω(t_i) = ω_0 e^{d t_i} = ω_i
        phi_i = (w - omega_0) / rate  # φ = (ω − ω_0)/d
        inside = (phase >= phi_i - half) & (phase <= phi_i + half) & np.isfinite(y)
        slack = 1e-9 * (phase[-1] + half)  # the last window ends at the record's end
        if phi_i - half < -slack or phi_i + half > phase[-1] + slack or inside.sum() < 8:
            continue
        tau = t[inside] - t_i
        s, c = np.sin(phase[inside]), np.cos(phase[inside])
        basis = np.column_stack([s, c, np.ones_like(tau), tau, tau * s, tau * c])
        out[i] = _amplitude(basis, y[inside]) / _amplitude(basis, r[inside])
    return SweepResponse(omega, out)
