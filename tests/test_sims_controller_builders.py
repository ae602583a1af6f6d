"""The controller builders: the packed parameters and initial state each one hands the
engine, against the formulas in their docstrings and the controller cards.

``test_controller_steps.py`` checks the steps themselves against the firmware bit for bit;
this pins what goes *into* a step (``a_f = e^{−Δt/T_f}``, an absent limit as +inf, a state
of the card's size) — a wrong packing would give the firmware and sims the same wrong
numbers and pass the bit-equality test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sims.controllers import cart_velocity, imc


def test_imc_packs_the_filter_pole_and_the_limit() -> None:
    m = imc.controller(F_1=2.0, T_f=0.5, v_max=0.015, dt=0.001)
    F_1, v_max, a_f, dt = m.params
    assert (F_1, v_max, dt) == (2.0, 0.015, 0.001)
    assert a_f == pytest.approx(math.exp(-0.001 / 0.5), rel=1e-15)  # C_0 discretized (5.24)
    assert m.state0.tolist() == [0.0, 0.0]  # [x_f, y_M] at rest
    assert m.log_names == imc.LOG_NAMES
    # no limit: +inf, so saturation() passes everything
    assert imc.controller(F_1=2.0, T_f=0.5, v_max=None, dt=0.001).params[1] == math.inf


def test_imc_state_size_is_the_cards() -> None:
    (card,) = imc.CARDS
    m = imc.controller(F_1=2.0, T_f=0.5, v_max=0.015, dt=0.001)
    assert len(m.state0) == card.state_size(m.params)
    assert card.n_params[0] <= len(m.params) <= card.n_params[1]


def test_cart_velocity_packs_gain_loop_gain_and_step() -> None:
    m = cart_velocity.controller(F_v=1.5, K_a=0.8, dt=0.002)
    assert m.params.tolist() == [1.5, 0.8, 0.002]
    (card,) = cart_velocity.CARDS
    assert len(m.state0) == card.state_size(m.params) == 2
    assert np.all(m.state0 == 0.0)  # not primed: ẏ = 0 at the first sample (4.6)


def test_mode_imc_packs_head_gains_and_exact_discrete_models() -> None:
    from scipy.linalg import expm

    from sims.controllers import mode_imc

    # a third-order design model x = [x_1; x_2] with C = [C_1, 0, 0], as (2.11)–(2.13)
    A = np.array([[0.0, 1.2, 0.0], [0.0, -2.0, 1.0], [0.0, 0.0, -5.0]])
    B = np.array([0.0, 0.0, 5.0])
    C = np.array([0.0012, 0.0, 0.0])
    X, F_1, T0, dt = [1.2, 0.3], -0.05, 0.024, 0.1
    p = mode_imc.pack(A, B, C, X, F_1, T0, v_max=0.8, dt=dt, T_f=4.0, e_max=0.015)
    n2, n = 2, 3
    assert p[:9].tolist() == pytest.approx(
        [n2, F_1, 1.0 / T0, 0.8, math.exp(-dt / 4.0), 1.0, 0.015, 1.0 / 0.0012, n],
        rel=1e-15)
    assert p[9:11].tolist() == X
    assert len(p) == mode_imc.n_params(n2)

    def zoh(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = a.shape[0]
        M = np.zeros((k + 1, k + 1))
        M[:k, :k], M[:k, k:] = a, b.reshape(k, 1)
        E = expm(M * dt)
        return E[:k, :k], E[:k, k]

    Ad22, Bd2 = zoh(A[1:, 1:], B[1:])  # the reduced observer's model, exact at Δt
    Adm, Bdm = zoh(A, B)  # the IMC model P_M
    rest = p[11:]
    np.testing.assert_allclose(rest[:4], Ad22.ravel(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rest[4:6], Bd2, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rest[6:15], Adm.ravel(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rest[15:18], Bdm, rtol=1e-12, atol=1e-15)
    assert rest[18:].tolist() == C.tolist()
    # without IMC and limits: a_f = 0, use_imc = 0, v_max = e_max = +inf
    q = mode_imc.pack(A, B, C, X, F_1, T0, v_max=None, dt=dt)
    assert q[3:7].tolist() == [math.inf, 0.0, 0.0, math.inf]


def test_mode_imc_state_is_the_observer_alone_without_imc() -> None:
    from sims.controllers import mode_imc

    A = np.array([[0.0, 1.2], [0.0, -2.0]])
    B, C = np.array([0.0, 2.0]), np.array([0.5, 0.0])
    loop_p = mode_imc.controller(A, B, C, [1.2], -0.05, 0.024, None, 0.1)
    assert loop_p.state0.tolist() == [0.0]  # x̂_2 only
    imc_loop = mode_imc.controller(A, B, C, [1.2], -0.05, 0.024, None, 0.1, T_f=4.0)
    assert len(imc_loop.state0) == 1 + 1 + 2  # x̂_2, x_f, x_M
    (card,) = mode_imc.CARDS
    assert card.state_size(loop_p.params) == 1 and card.state_size(imc_loop.params) == 4


def test_pi_aw_packs_the_anti_windup_gain_as_1_over_T_t() -> None:
    from sims.controllers import pi_aw

    m = pi_aw.controller(K_P=2.0, T_I=0.5, dt=0.01, v_max=1.0, T_t=0.25)
    assert m.params.tolist() == [2.0, 0.5, 1.0, 4.0, 0.01]  # [K_P, T_I, v_max, 1/T_t, Δt]
    # no limit: +inf; no anti-windup: 1/T_t = 0 (3.10)
    assert pi_aw.controller(K_P=2.0, T_I=0.5, dt=0.01).params.tolist() == [
        2.0, 0.5, math.inf, 0.0, 0.01]
    assert m.state0.tolist() == [0.0]


def test_pid_packs_gains_limit_and_step_with_the_documented_defaults() -> None:
    from sims.controllers import pid

    m = pid.controller("pi", F_1=2.0, F_0=3.0, v_max=0.015, dt=0.002)
    assert m.params.tolist() == [2.0, 3.0, 0.015, 0.002]  # [F_1, F_0, v_max, Δt]
    # defaults: F_0 = 0 (a P controller), no limit (+inf), Δt = 1 ms
    assert pid.controller("p", F_1=2.0).params.tolist() == [2.0, 0.0, math.inf, 0.001]
    assert m.state0.tolist() == [0.0]
