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


def _positive_real_roots(poly: np.ndarray, include_zero: bool) -> np.ndarray:
    """The real roots ``ω > 0`` (``ω >= 0`` with ``include_zero``) of ``poly``."""
    w = np.roots(poly)
    w = np.real(w[np.isreal(w)])
    return w[w >= 0.0] if include_zero else w[w > 0.0]


def _abs_squared(p_iw: np.ndarray) -> np.ndarray:
    """``|p(jω)|²`` as a real polynomial in ``ω``."""
    return np.real(np.polymul(p_iw, p_iw.conj()))


def margins(num, den) -> dict[str, float]:
    """Gain margin (ratio), phase margin [deg] and both crossover frequencies (3.18).

    The polynomial method of python-control's ``stability_margins`` for a continuous
    ``L(s) = num/den`` (the tests hold the two equal), without building its transfer
    function objects and without the stability margin it computes too: the design is
    re-measured on every slider move. The phase crossover solves ``Im L(jω) = 0`` on the
    negative real axis, the gain crossover ``|L(jω)| = 1``; of several, the gain margin
    closest to 1 in log and the phase margin smallest in magnitude are given. The keys are
    the ``design.margins`` keys of api.md; a margin that does not exist is ``inf`` and its
    frequency NaN.
    """
    num = np.trim_zeros(np.asarray(num, float), "f")
    den = np.trim_zeros(np.asarray(den, float), "f")
    num_iw = num * 1j ** np.arange(len(num) - 1, -1, -1)  # num(jω) as a polynomial in ω
    den_iw = den * 1j ** np.arange(len(den) - 1, -1, -1)
    w_180 = _positive_real_roots(np.polysub(np.polymul(num_iw.imag, den_iw.real),
                                            np.polymul(num_iw.real, den_iw.imag)), True)
    w_c = np.sort(_positive_real_roots(np.polysub(_abs_squared(num_iw),
                                                  _abs_squared(den_iw)), False))
    with np.errstate(divide="ignore", invalid="ignore"):  # den(j0) = 0 of an integrator
        l_180 = polyval_tf(num, den, 1j * w_180)
        on_negative_axis = l_180 <= 0.0  # complex order: real part first, as control does
        order = np.argsort(w_180[on_negative_axis])
        w_180, l_180 = w_180[on_negative_axis][order], l_180[on_negative_axis][order]
        gm = 1.0 / np.abs(l_180)
        log_gm = np.abs(np.log(gm))
    pm = np.remainder(np.angle(polyval_tf(num, den, 1j * w_c), deg=True), 360.0) - 180.0
    if len(gm) and not np.isinf(gm).all():
        i = int(np.flatnonzero(log_gm == np.min(log_gm))[0])
        gain_margin, w_phase_crossover = float(gm[i]), float(w_180[i])
    else:
        gain_margin, w_phase_crossover = math.inf, math.nan
    if len(pm):
        i = int(np.flatnonzero(np.abs(pm) == np.min(np.abs(pm)))[0])
        phase_margin, w_gain_crossover = float(pm[i]), float(w_c[i])
    else:
        phase_margin, w_gain_crossover = math.inf, math.nan
    return {"gain_margin": gain_margin, "phase_margin_deg": phase_margin,
            "w_gain_crossover": w_gain_crossover, "w_phase_crossover": w_phase_crossover}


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
