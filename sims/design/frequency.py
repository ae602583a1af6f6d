"""Open-loop frequency data: Bode, Nyquist and stability margins (3.18)."""

from __future__ import annotations

import math

import numpy as np


def polyval_tf(num, den, s: np.ndarray) -> np.ndarray:
    """Evaluate ``num(s)/den(s)`` (descending coefficients) at complex ``s``."""
    return np.polyval(np.asarray(num, float), s) / np.polyval(np.asarray(den, float), s)


def series(*tfs: tuple[list[float], list[float]]) -> tuple[list[float], list[float]]:
    """Product of transfer functions given as ``(num, den)``."""
    num, den = np.array([1.0]), np.array([1.0])
    for n, d in tfs:
        num = np.polymul(num, n)
        den = np.polymul(den, d)
    return num.tolist(), den.tolist()


def margins(num, den) -> dict[str, float]:
    """Gain margin (ratio), phase margin [deg] and both crossover frequencies.

    Uses python-control's ``stability_margins`` on ``L(s) = num/den``; the keys are the
    ``design.margins`` keys of api.md. A margin that does not exist is ``inf``.
    """
    import control

    gm, pm, _sm, w_pc, w_gc, _ = control.stability_margins(control.tf(num, den))
    return {"gain_margin": float(gm), "phase_margin_deg": float(pm),
            "w_gain_crossover": float(w_gc), "w_phase_crossover": float(w_pc)}


def bode_nyquist(num, den, omega: np.ndarray | None = None) -> dict[str, list[float]]:
    """Magnitude [dB], unwrapped phase [deg] and the Nyquist locus of ``L(jω)``.

    ``omega`` defaults to 500 log-spaced points from 10⁻³ to 10² rad/s.
    """
    if omega is None:
        omega = np.logspace(-3, 2, 500)
    g = polyval_tf(num, den, 1j * omega)
    phase = np.degrees(np.unwrap(np.angle(g)))
    # integrators start at -90° per pole at 0; keep the branch a control engineer expects
    # (without one, np.unwrap already starts on the principal branch, (-180°, 180°])
    n0 = len(den) - len(np.trim_zeros(np.asarray(den, float), "b"))
    if n0:
        phase -= 360.0 * math.floor((phase[0] + 90.0 * n0 + 180.0) / 360.0)
    return {"omega": omega.tolist(), "magnitude_db": (20 * np.log10(np.abs(g))).tolist(),
            "phase_deg": phase.tolist(), "re": g.real.tolist(), "im": g.imag.tolist()}
