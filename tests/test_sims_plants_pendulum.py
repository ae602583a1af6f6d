"""The pendulum on the cart (``sims/plants/pendulum.py``) against (7.1), (7.3)–(7.6)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sims.controllers import feedforward
from sims.design import pendulum as pd
from sims.engine import simulate
from sims.plants.pendulum import FALLEN_ANGLE, cart_pendulum

L = pd.pendulum_length(pd.OMEGA_N)
G = 9.81


def _rhs(plant, x, w) -> np.ndarray:
    dx = np.zeros(plant.nx)
    plant.rhs(np.asarray(x, float), np.array([float(w)]), plant.p, dx)
    return dx


def test_the_linear_model_is_its_A_and_B() -> None:
    plant = cart_pendulum(L, G, linear=True)
    assert plant.linear
    rng = np.random.default_rng(1)
    for _ in range(20):
        x, w = rng.normal(size=3), rng.normal()
        assert _rhs(plant, x, w) == pytest.approx(plant.A @ x + plant.B[:, 0] * w, abs=1e-12)


def test_the_linear_model_is_the_design_model_in_q() -> None:  # (7.4), (7.6)
    """With q = r + Lθ: q̇ = φ and φ̇ = ω_n²(q − r), whatever the cart velocity."""
    plant = cart_pendulum(L, G, linear=True)
    rng = np.random.default_rng(2)
    for _ in range(20):
        r, theta, phi = x = rng.normal(size=3)
        w = rng.normal()
        dr, dtheta, dphi = _rhs(plant, x, w)
        q = r + L * theta
        assert dr + L * dtheta == pytest.approx(phi, abs=1e-12)  # q̇ = φ
        assert dphi == pytest.approx(pd.OMEGA_N**2 * (q - r), rel=1e-12)  # (7.6)


def _nonlinear_state(r: float, theta: float, phi: float) -> np.ndarray:
    return np.array([r, math.sin(theta), 1.0 - math.cos(theta), phi, theta])


def test_small_angles_are_the_linearization() -> None:  # (7.3)
    nonlinear, linear = cart_pendulum(L, G), cart_pendulum(L, G, linear=True)
    r, theta, phi, w = 0.1, 1e-4, 2e-3, 1e-3
    d_r, d_sin, d_kappa, d_phi, d_theta = _rhs(nonlinear, _nonlinear_state(r, theta, phi), w)
    want = _rhs(linear, [r, theta, phi], w)
    # σ̇ = θ̇ cos θ ≈ θ̇ and κ̇ = θ̇ sin θ ≈ 0 at small angles
    assert [d_r, d_sin, d_phi] == pytest.approx(want, rel=1e-6, abs=1e-12)
    assert abs(d_kappa) < 1e-6
    assert d_theta == pytest.approx(want[1], rel=1e-6)
    big = _nonlinear_state(0.0, 0.5, 0.0)
    assert _rhs(nonlinear, big, 0.0)[3] == pytest.approx(G * math.sin(0.5))


def test_the_output_is_the_angle() -> None:
    plant = cart_pendulum(L, G)
    for theta in (-1.2, -0.3, 0.0, 0.2, 1.5):
        y = np.zeros(3)
        plant.output(_nonlinear_state(0.3, theta, 0.0), np.zeros(1), plant.p, y)
        assert y[:2] == pytest.approx([0.3, theta], abs=1e-15)


def test_the_state_phi_integrates_equation_7_1() -> None:  # (7.1)
    """A smooth cart motion r = a sin Ωt: θ from the plant's [r, θ, φ] equals θ of
    Lθ̈ = g sin θ − r̈ cos θ integrated directly."""
    plant = cart_pendulum(L, G)
    a, omega = 0.05, 3.0

    def r_dot(t: float) -> float:
        return a * omega * math.cos(omega * t)

    def plant_ode(t, x):
        return _rhs(plant, x, r_dot(t))

    def direct(t, z):
        theta, theta_dot = z
        r_ddot = -a * omega**2 * math.sin(omega * t)
        return [theta_dot, (G * math.sin(theta) - r_ddot * math.cos(theta)) / L]

    theta0 = 0.05
    # φ(0) = Lθ̇(0) + ṙ(0) cos θ(0) with θ̇(0) = 0
    x0 = _nonlinear_state(0.0, theta0, r_dot(0.0) * math.cos(theta0))
    ts = np.linspace(0.0, 0.6, 61)
    ours = solve_ivp(plant_ode, (0, 0.6), x0, t_eval=ts, rtol=1e-10, atol=1e-12)
    want = solve_ivp(direct, (0, 0.6), [theta0, 0.0], t_eval=ts, rtol=1e-10, atol=1e-12)
    assert np.arctan2(ours.y[1], 1.0 - ours.y[2]) == pytest.approx(want.y[0], abs=1e-7)
    assert ours.y[4] == pytest.approx(want.y[0], abs=1e-7)  # θ carried along agrees
    assert ours.y[1] ** 2 + (1.0 - ours.y[2]) ** 2 == pytest.approx(1.0, abs=1e-9)
    assert abs(want.y[0][-1]) > 0.3  # it did swing far from upright: the nonlinear range


def test_a_released_pendulum_falls_and_the_run_stops() -> None:
    """No control: energy ½θ̇² + (g/L) cos θ is kept while it falls; the run stops at π/2."""
    plant = cart_pendulum(L, G, theta0=0.05)
    dt = 0.001
    sim = simulate(plant, feedforward.controller(), np.zeros((3000, 1)), dt)
    assert sim.diverged_at is not None and sim.diverged_at < 3.0
    finite = np.all(np.isfinite(sim.x), axis=1)
    theta = sim.y[finite, 1]
    theta_dot = sim.x[finite, 3] / L  # φ = Lθ̇ when the cart stands still
    energy = 0.5 * theta_dot**2 + G / L * np.cos(theta)
    assert np.ptp(energy) < 1e-6 * abs(energy[0])
    assert np.max(np.abs(theta)) >= FALLEN_ANGLE * 0.9
