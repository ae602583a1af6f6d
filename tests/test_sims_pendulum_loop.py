"""The ch. 7 loop: ``sims/controllers/pendulum_sf.py`` on ``sims/plants/pendulum.py``.

At Δt = 1 ms the sampled loop must follow the continuous design of (7.11), (7.13),
(7.30)–(7.32) (python-control simulates it), reach ``r_f`` exactly in the linear model,
and hold the pendulum up in the nonlinear one.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from sims.controllers import pendulum_sf
from sims.design import pendulum as pd
from sims.engine import simulate
from sims.plants.pendulum import cart_pendulum

DT = 0.001
W, T = pd.OMEGA_N, pd.T_CART
L = pd.pendulum_length(W)
T_0 = 0.2


def _controller(design, rate: float = 1e9):
    A_u, B_u, C_u = pd.pendulum_subsystem(W)
    return pendulum_sf.controller(np.asarray(design.gains["F"]), design.gains["v0_gain"], A_u,
                                  B_u, C_u, np.asarray(design.gains["K"]), L, T, DT, T_0, rate)


def _continuous_q(design, t: np.ndarray, r0: float) -> np.ndarray:
    """q(t) of the continuous loop: plant (7.11), observer (7.30), v = −F x̂ + v_0 (7.31),
    r_f = r_0 through 1/(T_0 s + 1); state [q, q̇, r, u_1, q̂, q̂̇, r_f]."""
    A, B, _C = pd.cart_pendulum_model(W, T)
    A_u, B_u, C_u = pd.pendulum_subsystem(W)
    F = np.asarray(design.gains["F"]).reshape(1, 4)
    K = np.asarray(design.gains["K"]).reshape(2, 1)
    n = 7
    M = np.zeros((n, n))
    # v uses measured q, r, u_1 and the estimate q̂̇
    v_row = np.zeros(n)
    v_row[[0, 5, 2, 3]] = -F[0]
    v_row[6] = design.gains["v0_gain"]
    M[:4, :4] = A
    M[:4, :] += B @ v_row.reshape(1, n)
    M[4:6, 4:6] = A_u - K @ C_u
    M[4:6, 2] += B_u[:, 0]  # input r
    M[4:6, 0] += K[:, 0]  # measured q
    M[6, 6] = -1.0 / T_0
    Bc = np.zeros((n, 1))
    Bc[6, 0] = 1.0 / T_0
    Cc = np.zeros((1, n))
    Cc[0, 0] = 1.0
    resp = control.forced_response(control.ss(M, Bc, Cc, 0), t, np.full(len(t), r0))
    return np.asarray(resp.outputs)


@pytest.mark.parametrize("method", [1, 2])
def test_the_sampled_loop_is_the_continuous_design(method: int) -> None:
    poles = pd.method1_poles(W, T) if method == 1 else pd.method2_poles(W, T, 0.2 * W)
    design = pd.pendulum_state_feedback(W, T, poles, [-W, -W])
    n = 10001
    r0 = 0.1
    sim = simulate(cart_pendulum(L, linear=True), _controller(design), np.full((n, 1), r0), DT)
    assert sim.diverged_at is None
    q = sim.log[:, sim.log_names.index("q")]
    want = _continuous_q(design, sim.t, r0)
    assert np.max(np.abs(q - want)) < 0.005 * r0  # O(Δt) of the sampled loop (0.27 %)
    assert q[-1] == pytest.approx(r0, rel=1e-3)  # (7.32): q reaches r_f


def test_the_nonlinear_pendulum_is_held_up() -> None:  # fig. 7.6, 7.7
    design = pd.pendulum_state_feedback(W, T, pd.method1_poles(W, T), [-W, -W])
    n = 20001
    plant = cart_pendulum(L, theta0=0.05, substeps=2)
    sim = simulate(plant, _controller(design, rate=0.04), np.full((n, 1), 0.15), DT)
    assert sim.diverged_at is None
    theta = sim.y[:, 1]
    assert np.max(np.abs(theta[5000:])) < 0.01  # upright after the release
    q = sim.log[:, sim.log_names.index("q")]
    assert q[-1] == pytest.approx(0.15, abs=2e-3)


def test_a_pole_in_the_right_half_plane_lets_it_fall() -> None:
    poles = (-5.0, -5.0, -6.22, 0.5)
    design = pd.pendulum_state_feedback(W, T, poles, [-W, -W])
    plant = cart_pendulum(L, theta0=0.01)
    sim = simulate(plant, _controller(design), np.zeros((20001, 1)), DT)
    assert sim.diverged_at is not None


def test_the_step_logs_what_it_computed_and_limits_what_it_sends() -> None:
    """One step by hand: q (7.4), the observer's q̂̇, v (7.31), r_f (fig. 7.5), u_1; the
    velocity command saturated at v_max (5.17); r_f limited to rate·Δt per sample."""
    design = pd.pendulum_state_feedback(W, T, pd.method1_poles(W, T), [-W, -W])
    A_u, B_u, C_u = pd.pendulum_subsystem(W)
    F = np.asarray(design.gains["F"])
    rate, v_max = 0.04, 0.01
    ctrl = pendulum_sf.controller(F, design.gains["v0_gain"], A_u, B_u, C_u,
                                  np.asarray(design.gains["K"]), L, T, DT, T_0, rate, v_max)
    s = ctrl.state0.copy()
    s[:4] = [0.0, 0.01, 0.2, 0.3]  # r_f, then w = [q̂, q̂̇, x_c]
    y, r = np.array([0.05, 0.02, 0.0]), np.array([1.0])
    u, log = np.zeros(1), np.zeros(len(ctrl.log_names))
    ctrl.step(s, ctrl.params, y, r, 0.0, u, log)
    q = 0.05 + L * 0.02
    r_f = rate * DT  # the lag asks for (1 − e^{−Δt/T_0})·1 ≫ rate·Δt: limited
    u_1 = 0.3 / T**2
    v = -(F @ [q, 0.2, 0.05, u_1]) + design.gains["v0_gain"] * r_f
    assert ctrl.log_names == pendulum_sf.LOG_NAMES
    assert dict(zip(ctrl.log_names, log, strict=True)) == pytest.approx(
        {"q": q, "qdot_hat": 0.2, "v": v, "r_f": r_f, "u_1": u_1}, rel=1e-12)
    assert abs(u_1 - 2.0 / T * 0.05) > v_max and u[0] == pytest.approx(v_max)
    assert s[3] == pytest.approx(0.3 + DT * (v - 0.05), rel=1e-12)  # u̇_1 = F_0 (v − r)
    assert ctrl.state0.shape == (4,)  # r_f, w = [q̂, q̂̇, x_c]
