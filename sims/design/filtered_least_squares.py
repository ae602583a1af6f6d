"""Identification by least squares on filtered derivatives (seed 000, sec. 4, (15)–(23)).

The encoders give angles only. The paper takes their central differences for the first
and second derivatives and passes every signal of ``h(t) = [φ, φ̇, φ̈, θ, θ̇, θ̈, u]``
through one transfer function ``F(s)``; a linear equation of motion holds for the
filtered signals as it does for the raw ones, so the unknowns solve a least-squares
problem ``ψ = (RᵀR)⁻¹RᵀZ`` (19):

- the arm alone (15)–(19): ``J_a h̃_3 + b_a h̃_2 = τ̃`` for ``ψ = [J_a, b_a]``;
- a pendulum alone (20)–(23): ``r_9 h̃_6 + b_p1 h̃_5 = r_7 F[sin θ]`` for ``ψ = [r_9, b_p1]``.

Three readings, each derived from the paper's own equations (see the functions):

- ``F`` is not given for sec. 4: a binomial low-pass ``(ω_f/(s + ω_f))ⁿ`` discretized
  by Tustin's rule (ASSUMED; the derivation needs only that the same ``F`` filters every
  signal);
- (15)'s ``nK_dc u`` is the motor torque of (10), ``τ = t_b u − t_a φ̇`` (``K_dc`` is
  not defined; (24) writes the arm with ``t_b u − t_a φ̇``), so ``b_a`` is the arm's
  own friction as in (11);
- (21) writes ``sin h̃_4``, the sine of the filtered angle; ``F[sin θ]`` is what the
  filtered (20) has (``F`` is linear, ``sin`` is not), used here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter


@dataclass(frozen=True)
class LeastSquares:
    """The solution ``ψ`` of (19) and what it rests on."""

    psi: np.ndarray  # the unknowns, in the order of the regressor's columns
    residual_rms: float  # rms of Z − Rψ
    samples: int


def lowpass(x: np.ndarray, omega_f: float, dt: float, order: int = 3) -> np.ndarray:
    """``(ω_f/(s + ω_f))ⁿ`` applied to the samples ``x`` from rest (Tustin's rule)."""
    a = omega_f * dt / 2
    b = np.array([a, a]) / (1 + a)
    den = np.array([1.0, -(1 - a) / (1 + a)])
    out = np.asarray(x, float)
    for _ in range(order):
        out = lfilter(b, den, out)
    return out


def central_differences(y: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """First and second central differences of ``y`` at its inner samples ``1 … n−2``."""
    return (y[2:] - y[:-2]) / (2 * dt), (y[2:] - 2 * y[1:-1] + y[:-2]) / dt**2


def solve(R: np.ndarray, Z: np.ndarray) -> LeastSquares:
    """``ψ = (RᵀR)⁻¹RᵀZ`` (19), by an orthogonal factorization (the same minimizer)."""
    psi = np.linalg.lstsq(R, Z, rcond=None)[0]
    return LeastSquares(psi, float(np.sqrt(np.mean((Z - R @ psi) ** 2))), len(Z))


def identify_arm(phi: np.ndarray, u: np.ndarray, dt: float, omega_f: float, t_a: float,
                 t_b: float, align_input: bool = True) -> LeastSquares:
    """``[J_a, b_a]`` from the arm's angles and the voltages applied, (15)–(19).

    ``u[k]`` is held over ``[t_k, t_{k+1})`` (a zero-order hold): a central difference at
    ``t_k`` sees, on average, the input half a sample earlier, ``(u[k−1] + u[k])/2``;
    ``align_input`` uses that (without it ``J_a`` comes out high by about
    ``Δt (b_a + t_a)/(2 J_a)``, 3 % here).
    """
    rate, accel = central_differences(np.asarray(phi, float), dt)
    u = np.asarray(u, float)
    drive = 0.5 * (u[1:-1] + u[:-2]) if align_input else u[1:-1]
    h2, h3 = lowpass(rate, omega_f, dt), lowpass(accel, omega_f, dt)
    R = np.column_stack([h3, h2])  # (18)
    Z = t_b * lowpass(drive, omega_f, dt) - t_a * h2  # (18) with (10)
    return solve(R, Z)


def identify_pendulum(theta: np.ndarray, dt: float, omega_f: float, r_7: float
                      ) -> LeastSquares:
    """``[r_9, b_p1]`` from a pendulum's free response, (20)–(23) (``θ`` from upright)."""
    theta = np.asarray(theta, float)
    rate, accel = central_differences(theta, dt)
    R = np.column_stack([lowpass(accel, omega_f, dt), lowpass(rate, omega_f, dt)])  # (23)
    Z = r_7 * lowpass(np.sin(theta[1:-1]), omega_f, dt)  # (23), F[sin θ]
    return solve(R, Z)
