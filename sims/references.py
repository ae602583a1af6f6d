"""Reference and input signals sampled at Δt (open loop, so computed up front)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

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
    a, limit = math.exp(-dt / T0), rate * dt
    for i in range(r0.shape[0]):
        out[i] = rate_limited_lag_step(state, 0, r0[i], a, limit)
    return out


def sine_sweep_phase(t: np.ndarray, omega_0: float, rate: float) -> np.ndarray:
    """Phase ``(ω_0/d)(e^{dt} − 1)`` of the exponential sine sweep, whose angular frequency
    is ``ω(t) = ω_0 e^{dt}`` (``d = 0``: ``ω_0 t``). Computed as the firmware's SWEEP
    generator writes it (``exp``, not ``expm1``), so the host and device agree."""
    if rate == 0.0:
        return omega_0 * t
    return (omega_0 / rate) * (np.exp(rate * t) - 1.0)


def sine_sweep(t: np.ndarray, a0: float, omega_0: float, rate: float) -> np.ndarray:
    """``a0·sin((ω_0/d)(e^{dt} − 1))``: a sine whose frequency rises from ``ω_0`` by the
    factor ``e^{d}`` each second (the frequency-response experiment of fig. 4.16)."""
    return a0 * np.sin(sine_sweep_phase(t, omega_0, rate))


def sweep_rate(omega_0: float, omega_1: float, duration: float) -> float:
    """The rate ``d`` [1/s] of a sweep from ``ω_0`` to ``ω_1`` in ``duration`` seconds."""
    return math.log(omega_1 / omega_0) / duration


#: waveforms a :class:`ReferenceSpec` can name (the firmware's SET_REFERENCE generators)
REFERENCE_KINDS = ("constant", "step", "square", "sine", "sweep")


@dataclass(frozen=True)
class ReferenceSpec:
    """A reference declared by its generator instead of its samples.

    ``constant``: ``a`` (4.21); ``step``: ``a`` from ``t >= b`` on, 0 before;
    ``square``: ``a·sgn(sin bt)`` (5.6)/(5.19); ``sine``: ``a·sin bt`` (4.5), (4.20);
    ``sweep``: ``a·sin((b/d)(e^{dt} − 1))``, angular frequency ``b e^{dt}`` (fig. 4.16's
    experiment; ``d`` is used by the sweep only).
    A scenario whose reference is one of these says so in ``Setup.reference_spec`` and
    builds its samples with :meth:`samples`, so a device that generates the reference
    itself (SET_REFERENCE) is told what the scenario means, not what it sampled.

    Examples
    --------
    >>> ReferenceSpec("square", 0.02, 0.25).samples(times(4.0, 1.0)).tolist()
    [0.0, 0.02, 0.02, 0.02, 0.02]
    """

    kind: str
    a: float
    b: float = 0.0
    d: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in REFERENCE_KINDS:
            raise ValueError(f"reference kind {self.kind!r} not in {REFERENCE_KINDS}")
        object.__setattr__(self, "a", float(self.a))
        object.__setattr__(self, "b", float(self.b))
        object.__setattr__(self, "d", float(self.d))
        if self.kind == "sweep" and not (self.b > 0.0 and self.d >= 0.0):
            raise ValueError(f"a sweep needs b > 0 and d >= 0 (got b={self.b}, d={self.d})")
        if self.kind != "sweep" and self.d != 0.0:
            raise ValueError(f"d (the sweep rate) is for a sweep, not a {self.kind}")

    def sampled(self, duration: float, dt: float) -> np.ndarray:
        """``samples(times(duration, dt))``, remembered: a slider that moves a gain
        re-runs the same 50 k-sample square wave; read-only, as it is shared."""
        return _sampled(self, float(duration), float(dt))

    def samples(self, t: np.ndarray) -> np.ndarray:
        """The reference at the instants ``t`` (the functions above, so the same bits)."""
        if self.kind == "constant":
            return constant(t, self.a)
        if self.kind == "step":
            return step(t, self.a, self.b)
        if self.kind == "square":
            return square_wave(t, self.a, self.b)
        if self.kind == "sweep":
            return sine_sweep(t, self.a, self.b, self.d)
        return sine(t, self.a, self.b)


@lru_cache(maxsize=32)
def _sampled(spec: ReferenceSpec, duration: float, dt: float) -> np.ndarray:
    out = spec.samples(times(duration, dt))
    out.flags.writeable = False
    return out
