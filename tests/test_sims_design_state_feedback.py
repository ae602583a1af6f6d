"""Pole placement, observers and LQR (``sims/design/state_feedback.py``, ch. 7 designs of
``sims/design/pendulum.py``) against python-control and the lecture's closed forms."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from sims.design import pendulum as pd
from sims.design.state_feedback import (
    DesignError,
    ackermann,
    characteristic_polynomial,
    closed_loop_dc_gain,
    controllability_matrix,
    lqr,
    observer_gain,
)
from sims.poles import conjugate_closed

REL = 1e-8


def _random_system(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    while True:
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, 1))
        if np.linalg.cond(controllability_matrix(A, B)) < 1e4:
            return A, B


def _random_poles(rng: np.random.Generator, n: int, repeated: bool) -> list[complex]:
    poles: list[complex] = []
    if repeated and n >= 2:  # a double real pole, as (7.22) has
        poles = [complex(-rng.uniform(0.2, 4))] * 2
    while len(poles) < n:
        if n - len(poles) >= 2 and rng.random() < 0.4:
            p = complex(-rng.uniform(0.2, 4), rng.uniform(0.1, 3))
            poles += [p, p.conjugate()]
        else:
            poles.append(complex(-rng.uniform(0.2, 4)))
    return poles


def _same_multiset(got, want, rel: float) -> None:
    got, want = sorted(got, key=lambda z: (z.real, z.imag)), sorted(
        want, key=lambda z: (z.real, z.imag))
    scale = max(1.0, max(abs(z) for z in want))
    assert np.allclose(got, want, rtol=0, atol=rel * scale), (got, want)


@pytest.mark.parametrize("seed", range(30))
def test_ackermann_is_python_controls_acker(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    A, B = _random_system(rng, n)
    poles = _random_poles(rng, n, repeated=seed % 2 == 0)
    F = ackermann(A, B, poles)
    want = np.asarray(control.acker(A, B, poles))
    assert F.shape == (1, n)
    assert np.allclose(F, want, rtol=REL, atol=REL * np.abs(want).max())


@pytest.mark.parametrize("seed", range(20))
def test_ackermann_places_distinct_poles_as_place_does(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(2, 6))
    A, B = _random_system(rng, n)
    poles = sorted(set(_random_poles(rng, n, repeated=False)), key=abs)
    if len(poles) != n:
        pytest.skip("drew a repeated pole")
    want = np.asarray(control.place(A, B, poles))
    assert np.allclose(ackermann(A, B, poles), want, rtol=1e-7, atol=1e-7 * np.abs(want).max())


def test_repeated_poles_are_placed() -> None:
    """The lecture's double poles (7.22): exactly what place_poles refuses."""
    A, B, _C = pd.cart_pendulum_model(pd.OMEGA_N, pd.T_CART)
    poles = pd.method1_poles(pd.OMEGA_N, pd.T_CART)
    F = ackermann(A, B, poles)
    coeffs = np.real(np.poly(A - B @ F))
    assert np.allclose(coeffs, characteristic_polynomial(poles), rtol=1e-10)


def test_observer_gain_places_the_observer_poles() -> None:  # (7.30), ex. 7.4
    A_u, _B_u, C_u = pd.pendulum_subsystem(pd.OMEGA_N)
    K = observer_gain(A_u, C_u, [-pd.OMEGA_N, -pd.OMEGA_N])
    w = pd.OMEGA_N
    # eig(A_u − K C_u) = {−ω_n, −ω_n}: s² + k_1 s + (k_2 − ω_n²) = (s + ω_n)² → K = [2ω_n, 2ω_n²]
    assert K[:, 0] == pytest.approx([2 * w, 2 * w**2], rel=1e-12)
    want = np.asarray(control.acker(A_u.T, C_u.T, [-w, -w])).reshape(2, 1)
    assert np.allclose(K, want, rtol=REL)


@pytest.mark.parametrize("bad, why", [
    ([-1.0, -2.0, -3.0], "3 poles given for 4 states"),
    ([-1.0, -2.0, -3.0 + 1j, -3.0 + 1j], "not closed under complex conjugation"),
])
def test_pole_requests_that_cannot_be_placed(bad, why) -> None:
    A, B, _C = pd.cart_pendulum_model(pd.OMEGA_N, pd.T_CART)
    with pytest.raises(DesignError, match=why):
        ackermann(A, B, bad)


def test_an_uncontrollable_pair_is_refused() -> None:
    A = np.diag([1.0, 2.0])
    with pytest.raises(DesignError, match="not controllable"):
        ackermann(A, np.array([[1.0], [0.0]]), [-1, -2])
    with pytest.raises(DesignError, match="not observable"):
        observer_gain(A, np.array([[1.0, 0.0]]), [-1, -2])
    # no input at all: every singular value of W_c is 0 (the bound's equality case)
    with pytest.raises(DesignError, match="not controllable"):
        ackermann(A, np.zeros((2, 1)), [-1, -2])


@pytest.mark.parametrize("k", [1, 2, 3, 4, 6, 8, 12, 20, 40])
def test_controllable_only_to_rounding_is_refused_as_matrix_rank_says(k: int) -> None:
    """Two modes δ = k·ε apart, both driven: W_c's singular values are about δ/4 relative
    apart, around the rank tolerance n·ε; refused exactly when np.linalg.matrix_rank
    finds W_c singular."""
    delta = k * np.finfo(float).eps
    A, B = np.diag([1.0, 1.0 + delta]), np.array([[1.0], [1.0]])
    singular = np.linalg.matrix_rank(controllability_matrix(A, B)) < 2
    if singular:
        with pytest.raises(DesignError, match="not controllable"):
            ackermann(A, B, [-1.0, -2.0])
    else:
        F = ackermann(A, B, [-1.0, -2.0])
        assert np.all(np.isfinite(F))


@pytest.mark.parametrize("seed", range(6))
def test_the_imc_model_is_the_loop_at_any_poles(seed: int) -> None:  # (8.8)–(8.10)
    """P_M = (A − BF, B·v0_gain, C) with C = [1, 0, 0, 0] picking q (7.12): P_M(0) = 1 at
    poles where v0_gain (7.32) is not ±1 (at the lecture's it is −1)."""
    rng = np.random.default_rng(80 + seed)
    w, T = 6.22, float(rng.uniform(0.1, 0.5))
    poles = sorted(-rng.uniform(0.5, 12.0, size=4))
    d = pd.imc_state_feedback(w, T, poles, [-w, -w])
    assert abs(abs(d.gains["v0_gain"]) - 1.0) > 1e-3
    A_M, B_M, C_M = pd.imc_model(d)
    assert C_M.tolist() == [[1.0, 0.0, 0.0, 0.0]]
    A, B = np.asarray(d.extra["A"]), np.asarray(d.extra["B"]).reshape(4, 1)
    np.testing.assert_allclose(A_M, A - B @ np.asarray(d.gains["F"]).reshape(1, 4))
    np.testing.assert_allclose(B_M, B * d.gains["v0_gain"])
    assert d.extra["P_M_dc"] == pytest.approx(1.0, rel=1e-9)


def test_conjugate_closure() -> None:
    assert conjugate_closed([])
    assert conjugate_closed([-1 + 1j, -1 - 1j, -1 + 1j, -1 - 1j])
    assert not conjugate_closed([-1 + 1j, -1 - 1j, -1 + 1j])
    assert conjugate_closed([-2 + 1e-13j])  # real within rounding
    assert not conjugate_closed([-2 + 1e-6j])


@pytest.mark.parametrize("seed", range(20))
def test_lqr_is_python_controls(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    n = int(rng.integers(1, 6))
    A, B = _random_system(rng, n)
    Q = np.diag(rng.uniform(0.01, 10, n))
    R = np.array([[rng.uniform(0.01, 10)]])
    F, P, poles = lqr(A, B, Q, R)
    K_want, S_want, E_want = control.lqr(A, B, Q, R)
    assert np.allclose(F, K_want, rtol=REL, atol=REL * np.abs(K_want).max())
    assert np.allclose(P, S_want, rtol=REL, atol=REL * np.abs(S_want).max())
    _same_multiset(poles, E_want, 1e-8)


@pytest.mark.parametrize("rho", [1e-6, 0.1, 1.0, 30.0, 1e4])
def test_the_pendulum_lqr_closed_form_is_the_riccati_solution(rho: float) -> None:  # (7.18)
    A_u, B_u, C_u = pd.pendulum_subsystem(pd.OMEGA_N)
    F, _P, _poles = lqr(A_u, B_u, rho * C_u.T @ C_u, np.eye(1))  # (7.14), (7.19)
    assert np.allclose(pd.subsystem_lqr_gain(pd.OMEGA_N, rho), F, rtol=1e-9)


def test_the_cheap_control_limit_has_poles_at_minus_omega_n() -> None:  # (7.20), (7.21)
    w = pd.OMEGA_N
    F_0 = pd.subsystem_lqr_gain(w, 0.0)
    assert F_0[0] == pytest.approx([-2.0, -2.0 / w])
    A_u, B_u, _ = pd.pendulum_subsystem(w)
    assert np.allclose(A_u - B_u @ F_0, [[0.0, 1.0], [-w**2, -2 * w]])
    _same_multiset(np.linalg.eigvals(A_u - B_u @ F_0), [-w, -w], 1e-6)


def test_lqr_without_a_stabilizing_solution_is_a_design_error() -> None:
    with pytest.raises(DesignError, match="no stabilizing solution"):
        lqr(np.array([[1.0]]), np.array([[0.0]]), np.eye(1), np.eye(1))  # unreachable
    with pytest.raises(DesignError, match="R must be positive definite"):
        lqr(np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)))
    with pytest.raises(DesignError, match="Q must be positive semidefinite"):
        lqr(np.eye(1), np.eye(1), -np.eye(1), np.eye(1))


def test_the_mode_transform_diagonalizes_the_pendulum() -> None:  # (7.23), (7.24)
    w = pd.OMEGA_N
    S = pd.mode_transform(w)
    A_u, B_u, _ = pd.pendulum_subsystem(w)
    assert np.linalg.inv(S) == pytest.approx(np.array([[1.0, 1.0], [w, -w]]))
    assert np.allclose(S @ A_u @ np.linalg.inv(S), np.diag([w, -w]))
    assert (S @ B_u)[:, 0] == pytest.approx([-w / 2, w / 2])


@pytest.mark.parametrize("mu", [0.1, 1.244, 5.0])
def test_moving_only_the_unstable_mode(mu: float) -> None:  # (7.25), (7.26)
    w = pd.OMEGA_N
    A_u, B_u, _ = pd.pendulum_subsystem(w)
    F_u = -(2.0 / w) * (w + mu) * pd.mode_transform(w)[:1, :]  # r = −F_u x_u (7.25)
    _same_multiset(np.linalg.eigvals(A_u - B_u @ F_u), [-mu, -w], 1e-9)
    assert np.allclose(F_u, ackermann(A_u, B_u, [-mu, -w]), rtol=1e-10)


def test_the_state_space_model_is_exercise_7_2s() -> None:  # (7.11), A.7 ex. 2
    from exercises.bank import ch07

    A_sym, B_sym, C_sym = ch07.pendulum_state_space()
    by_name = {"omega_n": pd.OMEGA_N, "T": pd.T_CART}
    subs = {sym: by_name[sym.name] for sym in A_sym.free_symbols | B_sym.free_symbols}
    A, B, C = pd.cart_pendulum_model(pd.OMEGA_N, pd.T_CART)
    assert np.allclose(np.array(A_sym.subs(subs), float), A)
    assert np.allclose(np.array(B_sym.subs(subs), float), B)
    assert np.allclose(np.array(C_sym, float), C)


def test_lecture_facts_of_ch7() -> None:  # ch. 7.3
    assert pd.pendulum_length(pd.OMEGA_N) == pytest.approx(0.254, abs=5e-4)
    assert [p.real for p in pd.method1_poles(pd.OMEGA_N, pd.T_CART)] == \
        pytest.approx([-5, -5, -6.22, -6.22])
    eps = 0.2 * pd.OMEGA_N
    assert [p.real for p in pd.method2_poles(pd.OMEGA_N, pd.T_CART, eps)] == \
        pytest.approx([-5, -5, -6.22, -1.244])


@pytest.mark.parametrize("method", [1, 2])
def test_pendulum_design_places_both_and_tracks(method: int) -> None:  # (7.13), (7.30)–(7.33)
    w, T = pd.OMEGA_N, pd.T_CART
    poles = pd.method1_poles(w, T) if method == 1 else pd.method2_poles(w, T, 0.2 * w)
    d = pd.pendulum_state_feedback(w, T, poles, [-w, -w])
    A, B, C = pd.cart_pendulum_model(w, T)
    F = np.asarray(d.gains["F"]).reshape(1, 4)
    _same_multiset(np.linalg.eigvals(A - B @ F), list(poles), 1e-5)
    # v = −Fx + v0_gain·r_f drives q to r_f: the closed loop's end value is 1 per unit r_f
    sys = control.ss(A - B @ F, B * d.gains["v0_gain"], C, 0)
    assert float(control.dcgain(sys)) == pytest.approx(1.0, rel=1e-10)
    assert d.extra["T_qv0"] == pytest.approx(closed_loop_dc_gain(A, B, C, F))
    assert math.isfinite(d.gains["v0_gain"])


@pytest.mark.parametrize("rho", [0.0, 0.5, 7.0])
def test_the_numeric_designs_are_the_exercise_keys(rho: float) -> None:  # ex. 7.3, 7.4
    """The sympy keys of exercises 7.3 and 7.4 at numbers are the scenario's designs."""
    from exercises.bank import ch07

    F_sym = ch07.lqr_gain_limit() if rho == 0.0 else ch07.lqr_gain()
    subs = {sym: {"omega_n": pd.OMEGA_N, "rho": rho}[sym.name] for sym in F_sym.free_symbols}
    assert np.allclose(np.array(F_sym.subs(subs), float), pd.subsystem_lqr_gain(pd.OMEGA_N, rho),
                       rtol=1e-12)
    K_sym = ch07.observer_gain()
    A_u, _B_u, C_u = pd.pendulum_subsystem(pd.OMEGA_N)
    K = observer_gain(A_u, C_u, [-pd.OMEGA_N, -pd.OMEGA_N])
    subs = {sym: pd.OMEGA_N for sym in K_sym.free_symbols}
    assert np.allclose(np.array(K_sym.subs(subs), float), K, rtol=1e-12)


def test_an_undamped_mode_q_does_not_see_is_no_stabilizing_solution() -> None:
    """Riccati returns P = 0 on an undamped oscillator Q ignores: its poles stay at ±j
    (real part ~1e-17), which is refused as 'no stabilizing solution'."""
    oscillator = np.array([[0.0, 1.0], [-1.0, 0.0]])
    with pytest.raises(DesignError, match="no stabilizing solution"):
        lqr(oscillator, np.array([[0.0], [1.0]]), np.zeros((2, 2)), np.eye(1))
    A = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    with pytest.raises(DesignError, match="no stabilizing solution"):  # one mode stable
        lqr(A, np.array([[1.0], [0.0], [1.0]]), np.diag([1.0, 0.0, 0.0]), np.eye(1))


@pytest.mark.parametrize("Q, ok", [
    (np.diag([1.0, -0.5]), False),  # one negative eigenvalue is enough to refuse
    (np.diag([1e3, -1e-10]), True),  # rounding, relative to the largest weight: accepted
    (np.diag([0.5, -1.5e-12]), False),  # small weights: relative to 1, not to 0.5
    (np.diag([1.0, -1e-12]), True),  # exactly at the tolerance: accepted
])
def test_q_must_be_positive_semidefinite_up_to_rounding(Q, ok: bool) -> None:
    if ok:
        lqr(np.eye(2), np.eye(2), Q, np.eye(2))
    else:
        with pytest.raises(DesignError, match="Q must be positive semidefinite"):
            lqr(np.eye(2), np.eye(2), Q, np.eye(2))


def test_r_must_be_positive_definite_in_every_direction() -> None:
    with pytest.raises(DesignError, match="R must be positive definite"):
        lqr(np.eye(2), np.eye(2), np.eye(2), np.diag([1.0, 0.0]))
    F, _P, _poles = lqr(np.eye(2), np.eye(2), np.eye(2), np.diag([1.0, 2.0]))
    assert F.shape == (2, 2)


def test_the_single_input_steps_refuse_several_inputs() -> None:
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    B2 = np.array([[1.0, 0.0], [0.0, 1.0]])
    W = controllability_matrix(A, B2)
    assert W.shape == (2, 4) and np.allclose(W, np.hstack([B2, A @ B2]))
    with pytest.raises(DesignError, match="single-input"):
        ackermann(A, B2, [-1.0, -2.0])
    with pytest.raises(DesignError, match="single input"):
        closed_loop_dc_gain(A, B2, np.array([[1.0, 0.0]]), np.zeros((2, 2)))
    with pytest.raises(DesignError, match="pole at 0"):
        closed_loop_dc_gain(np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)))


def test_the_dc_gain_of_a_first_order_loop() -> None:  # (7.33) by hand
    # ẋ = −x + 2v, q = 3x, v = −0.5x + v0: A − BF = −2, T(0) = 3·2/2 = 3
    assert closed_loop_dc_gain(np.array([[-1.0]]), np.array([[2.0]]), np.array([[3.0]]),
                               np.array([[0.5]])) == pytest.approx(3.0)


def test_the_imaginary_axis_tolerance_is_relative_to_the_fastest_pole() -> None:
    """LQR of ẋ = v with weight q puts the pole at −√q. A pole within 1e-9·max(1, max|p|)
    of the axis is no stabilizing solution: with a fast pole at −100 beside it, −1e-8 is
    too close and −1e-6 is not; alone, −1.5e-9 is far enough (the scale is at least 1)."""
    A, B, R = np.diag([0.0, -100.0]), np.eye(2), np.eye(2)
    with pytest.raises(DesignError, match="no stabilizing solution"):
        lqr(A, B, np.diag([1e-16, 1.0]), R)  # poles −1e-8, −100.005
    _F, _P, poles = lqr(A, B, np.diag([1e-12, 1.0]), R)  # −1e-6 is stable enough
    assert min(abs(poles)) == pytest.approx(1e-6, rel=1e-4)
    _F, _P, poles = lqr(np.zeros((1, 1)), np.eye(1), np.array([[2.25e-18]]), np.eye(1))
    assert poles[0].real == pytest.approx(-1.5e-9, rel=1e-4)
    with pytest.raises(DesignError, match="no stabilizing solution"):
        lqr(np.zeros((1, 1)), np.eye(1), np.array([[1e-24]]), np.eye(1))  # −1e-12


def test_a_placed_pole_at_0_has_no_dc_gain() -> None:  # (7.32) needs T_{q,v0}(0) ≠ 0, finite
    A, B, C = pd.cart_pendulum_model(pd.OMEGA_N, pd.T_CART)
    F = ackermann(A, B, [-5.0, -5.0, -6.22, 0.0])  # singular only up to rounding
    with pytest.raises(DesignError, match="pole at 0"):
        closed_loop_dc_gain(A, B, C, F)
    F = ackermann(A, B, [-5.0, -5.0, -6.22, -1e-3])  # the slowest pole the page allows
    assert np.isfinite(closed_loop_dc_gain(A, B, C, F))


def test_the_fast_riccati_path_is_scipys_solution() -> None:
    """Laub's Schur method (the live path) against scipy's balanced solver on random
    stabilizable problems, Q semidefinite with zeros on its diagonal: where it answers it
    agrees; it declines (and lqr falls back to scipy) only on ill-conditioned ones."""
    from scipy.linalg import solve_continuous_are

    from sims.design.state_feedback import _riccati_schur

    answered = 0
    for seed in range(24):
        rng = np.random.default_rng(300 + seed)
        n = int(rng.integers(2, 6))
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, 1))
        Q = np.diag(rng.uniform(0, 10, n) * (rng.random(n) < 0.7))
        Q[0, 0] += 1.0
        R = np.array([[10.0 ** rng.uniform(-2, 2)]])
        P = _riccati_schur(A, B, Q, R)
        want = solve_continuous_are(A, B, Q, R)
        if P is None:
            assert np.abs(want).max() > 1e4, seed  # declined: an ill-conditioned problem
            continue
        answered += 1
        assert np.allclose(P, want, rtol=1e-8, atol=1e-10 * np.abs(want).max()), seed
    assert answered >= 20


def test_the_fast_riccati_path_declines_an_unstabilizable_problem() -> None:
    from sims.design.state_feedback import _riccati_schur

    A = np.array([[0.0, 1.0], [-1.0, 0.0]])  # undamped, and Q does not see it
    assert _riccati_schur(A, np.array([[0.0], [0.0]]), np.zeros((2, 2)), np.eye(1)) is None
