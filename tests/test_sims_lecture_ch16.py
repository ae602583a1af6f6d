"""Lecture ch. 16 (figs. 16.5–16.12): the two-wheeled inverted pendulum.

The printed numbers are facts (``sims/scenarios/ch16.py``, checked by test_sims_facts.py);
here the plant against the lecture's own equations, the gains at other poles against
python-control, and what the text says in words.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import sims
from sims.design import two_wheel as tw
from sims.engine import simulate
from sims.params import ParamError
from sims.plants.two_wheel import two_wheel
from sims.poles import as_complex

P = tw.APPARATUS
W = tw.natural_frequency(P)
L1 = tw.length_L1(P)


def test_the_linear_plant_is_g1_times_g2() -> None:  # (16.17), (16.18)
    """From v to q = r + L_1θ the linearized plant (16.9), (16.10) behind the wheel loop is
    −ω_n²/((s² − ω_n²)(Ts + 1)): L_0, L_1 of (16.12), (16.13) are the right ones."""
    T = 1 / W
    plant = two_wheel(T, linear=True)
    got = control.ss(plant.A, plant.B, [[1.0, L1, 0.0]], 0)
    want = control.tf([-W**2], np.polymul([1, 0, -W**2], [T, 1]))
    for s in (0.3j, 1.0 + 2.0j, 7.0j, 20.0):
        assert complex(got(s)) == pytest.approx(complex(want(s)), rel=1e-10)


def test_the_nonlinear_plant_is_the_sum_of_16_7_and_16_8() -> None:
    """The momentum form against (16.7) + (16.8) (τ eliminated) integrated directly, with
    a smooth v so r̈ = (v̇ − ṙ)/T exists: θ̈ (a_1 + c cos θ) = mgL sin θ + c θ̇² sin θ
    − (r̈/R)(b_1 + c cos θ)."""
    m, M, L, R, I, J, g = P.m, P.M, P.L, P.R, P.I, P.J, P.g
    a_1, b_1, c = m * L**2 + I, (M + m) * R**2 + J, m * L * R
    T = 0.2

    def v(t):
        return 0.05 * np.sin(3 * t)

    def rhs(t, x):
        r, theta, theta_dot = x
        r_dot = (v(t) - r) / T
        r_ddot = (0.15 * np.cos(3 * t) - r_dot) / T
        theta_ddot = (m * g * L * np.sin(theta) + c * theta_dot**2 * np.sin(theta)
                      - r_ddot / R * (b_1 + c * np.cos(theta))) / (a_1 + c * np.cos(theta))
        return [r_dot, theta_dot, theta_ddot]

    from sims.controllers.feedforward import controller as open_loop

    def error(dt: float) -> float:
        t = np.arange(int(round(0.5 / dt)) + 1) * dt  # 0.5 s of the unstable open loop
        direct = solve_ivp(rhs, (0, t[-1]), [0.0, 0.05, 0.0], t_eval=t, rtol=1e-11,
                           atol=1e-13)
        sim = simulate(two_wheel(T, theta0=0.05, substeps=2), open_loop(),
                       v(t).reshape(-1, 1), dt)
        return float(np.max(np.abs(sim.y[:, 1] - direct.y[1])) / np.max(np.abs(direct.y[1])))

    # the engine holds v over each Δt (the smooth v of the direct integration does not
    # jump): the gap is O(Δt), so it shrinks with Δt; it is not a model difference
    coarse, fine = error(0.002), error(0.0005)
    assert fine < 0.3 * coarse and fine < 0.02


@pytest.mark.parametrize("seed", range(6))
def test_gains_at_other_poles_are_python_controls(seed: int) -> None:
    rng = np.random.default_rng(400 + seed)
    re = -rng.uniform(0.5, 12.0, 4)
    imc_poles = [[re[0], 0.0], [re[1], 0.0], [re[1], 0.0]]
    ip_poles = [[re[0], 0.0], [re[1], 0.0], [re[2], 0.0], [re[3], 0.0]]
    if seed % 2:
        im = float(rng.uniform(0.5, 4.0))
        imc_poles[1:] = [[re[1], im], [re[1], -im]]
        ip_poles[2:] = [[re[2], im], [re[2], -im]]
    T = float(rng.uniform(0.1, 0.4))
    imc = sims.run("fig16.5", poles=imc_poles, T=T, duration=1.0)
    A, B, C = tw.model(W, T)
    F = np.asarray(control.acker(A, B, as_complex(imc_poles))).ravel()
    assert np.allclose(imc.design["F"], F, rtol=1e-8, atol=1e-8 * np.abs(F).max())
    k0 = -(C @ np.linalg.solve(A - B @ F.reshape(1, 3), B))[0, 0]  # (16.24)
    assert imc.design["k0"] == pytest.approx(k0, rel=1e-8)
    ip = sims.run("fig16.9", poles=ip_poles, T=T, duration=1.0)
    A_a, B_a = tw.augmented_model(W, T)
    F_a = np.asarray(control.acker(A_a, B_a, as_complex(ip_poles))).ravel()
    assert np.allclose(ip.design["F_a"], F_a, rtol=1e-8, atol=1e-8 * np.abs(F_a).max())
    K = np.asarray(control.acker(np.array([[0, 1], [W**2, 0]]).T, np.array([[1.0], [0.0]]),
                                 [-W, -2 * W])).ravel()
    assert np.allclose(imc.design["K"], K, rtol=1e-8)


@pytest.mark.parametrize("sid", ["fig16.5", "fig16.7", "fig16.9", "fig16.11"])
def test_the_robot_stays_up_and_tracks(sid: str) -> None:
    run = sims.run(sid, max_points=None)
    assert run.metrics["stable"] is True and run.diverged_at is None
    assert run.design["theta_max_abs"] < 0.1
    assert abs(run.design["settled_error_mean"]) < 1e-3 * 0.15


def test_the_ip_type_is_slower_and_rejects_the_disturbance_worse() -> None:  # ch. 16.3
    """"(1) の方法に比べ, 目標値追従性, 外乱抑制特性, 速応性とも悪くなった"."""
    imc, ip = sims.run("fig16.5", max_points=None), sims.run("fig16.9", max_points=None)
    assert ip.metrics["settling_time"] > 1.5 * imc.metrics["settling_time"]
    imc_d = sims.run("fig16.7", max_points=None)
    ip_d = sims.run("fig16.11", max_points=None)

    def iae_after_the_disturbance(run) -> float:  # ∫|r_0 − q| dt over 10 s after it enters
        t = run.t
        k = (t > 10.0) & (t < 20.0)  # r_0 constant there (ω = 0.1: switch at 31.4 s)
        return float(np.sum(np.abs(run.signals["r_0"][k] - run.signals["q"][k])) * 0.001)

    assert iae_after_the_disturbance(ip_d) > 1.1 * iae_after_the_disturbance(imc_d)
    assert imc_d.design["settled_error_rms"] < ip_d.design["settled_error_rms"]


def test_the_disturbance_is_16_32() -> None:
    from sims.scenarios.ch16 import disturbance

    t = np.array([0.0, 9.999, 10.0, 10.5, 41.999, 42.0, 43.0])
    want = [0, 0, 0, 0.05 * (1 - np.exp(-1.0)), 0.05 * (1 - np.exp(-2 * 31.999)), 0.05,
            0.05 * np.exp(-2.0)]
    assert disturbance(t) == pytest.approx(want, rel=1e-12, abs=1e-15)
    run = sims.run("fig16.7", max_points=None)
    assert run.signals["d"][np.searchsorted(run.t, 30.0)] == pytest.approx(0.05, rel=1e-9)


def test_a_right_half_plane_pole_makes_it_fall() -> None:
    run = sims.run("fig16.5", poles=[[-W, 0.0], [-W, 0.0], [0.5, 0.0]], theta0=0.02)
    assert run.metrics["stable"] is False and run.diverged_at is not None


def test_a_pole_at_0_is_a_422_naming_poles() -> None:  # no k_0 (16.24)
    with pytest.raises(ParamError) as err:
        sims.run("fig16.5", poles=[[-W, 0.0], [-W, 0.0], [0.0, 0.0]])
    assert err.value.errors[0]["field"] == "poles"


def test_the_lecture_numbers_from_the_data() -> None:
    """L_0, ω_n, L_1, T from the data: the lecture's 0.305 and 5.67 are the rounding of
    L_0 (the known gaps of the facts), its 0.224 and 0.176 hold."""
    assert tw.length_L0(P) == pytest.approx(0.304096, abs=1e-6)
    assert np.sqrt(9.81 / 0.305) == pytest.approx(5.67, abs=5e-3)  # the lecture's ω_n
    assert W == pytest.approx(5.680, abs=5e-4)
    assert L1 == pytest.approx(0.224, abs=5e-4) and 1 / W == pytest.approx(0.176, abs=5e-4)


def test_the_exercise_keys_and_the_scenarios_share_one_model() -> None:
    """Ex. 16 derives L_1, (16.20), F of (16.22) and k_0 symbolically from (16.7)–(16.10);
    the scenarios build them numerically: at the apparatus' numbers they agree."""
    from exercises.bank import ch16

    data = {ch16.m: P.m, ch16.M: P.M, ch16.L: P.L, ch16.R: P.R, ch16.I: P.I, ch16.J: P.J}
    assert float(ch16.q_relation()["L1"].subs(data)) == pytest.approx(L1, rel=1e-12)
    T, eps = 1 / W, 0.2 * W
    at = {ch16.omega_n: W, ch16.T: T, ch16.eps: eps}
    for sym, num in zip(ch16.ss_1620(), tw.model(W, T), strict=True):
        assert np.allclose(np.array(sym.subs(at), dtype=float).reshape(num.shape), num,
                           rtol=1e-14)
    d = tw.imc_state_feedback(W, T, tw.imc_poles(W, T, eps), [-W, -2 * W], eps, 0.2)
    F = np.array(ch16.place_poles().subs(at), dtype=float).ravel()
    assert np.allclose(F, d.gains["F"], rtol=1e-10)
    assert float(ch16.k0_placed().subs(at)) == pytest.approx(d.gains["k0"], rel=1e-10)


def test_the_identified_k0_is_the_apparatus_model_error() -> None:  # ch. 16.3
    """The apparatus preset's wheel gain κ makes (16.24) on the plant the experiment's
    k_0 = −3.5 for the lecture's F; there the computed k_0 = −5 leaves P(0) = 0.7 and a
    slower response, the identified one restores P(0) = 1."""
    from sims.design.state_feedback import closed_loop_dc_gain
    from sims.scenarios import ch16

    T, eps = 1 / W, 0.2 * W
    A, B, C = tw.model(W, T)
    d = tw.imc_state_feedback(W, T, tw.imc_poles(W, T, eps), [-W, -2 * W], eps, 0.2)
    F = np.asarray(d.gains["F"]).reshape(1, 3)
    assert closed_loop_dc_gain(A, ch16.KAPPA * B, C, F) == pytest.approx(-3.5, rel=1e-9)
    assert ch16.P0_COMPUTED_K0 == pytest.approx(0.7, rel=1e-9)
    computed = sims.run("fig16.5", plant={"preset": "apparatus"})
    identified = sims.run("fig16.5", k0_source="experiment", plant={"preset": "apparatus"})
    # rise time and IAE, not the settling time: under the apparatus's encoder quantization
    # the ±2 % band's last exit moves by a second with a rounding-level change of the plant
    assert identified.metrics["rise_time"] < 0.8 * computed.metrics["rise_time"]
    assert identified.metrics["iae"] < 0.9 * computed.metrics["iae"]
    assert identified.metrics["stable"] and computed.metrics["stable"]
    # the model P_M keeps P_M(0) = 1 either way: the IMC still integrates
    assert identified.design["P_M_dc"] == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("k0", [-6.0, -4.2, -3.5])
def test_the_wheel_gain_for_an_identified_k0_on_either_side(k0: float) -> None:
    """κ with (16.24) on the plant κ/(Ts + 1) equal to an identified k_0 below (κ < 1) or
    above (κ > 1) the model's k_0 = −5."""
    from sims.design.state_feedback import ackermann, closed_loop_dc_gain

    w = tw.natural_frequency(tw.APPARATUS)
    T, eps = 1 / w, 0.2 * w
    poles = tw.imc_poles(w, T, eps)
    kappa = tw.wheel_gain_for_k0(k0, w, T, poles)
    A, B, C = tw.model(w, T)
    F = ackermann(A, B, poles)
    assert closed_loop_dc_gain(A, kappa * B, C, F) == pytest.approx(k0, rel=1e-9)
    assert (kappa < 1.0) == (k0 < closed_loop_dc_gain(A, B, C, F))


def test_the_ip_type_gains_split_f_a() -> None:  # (16.28)
    """F_a = [F, F_i]: F the three state gains, F_i the integrator's."""
    w = tw.natural_frequency(tw.APPARATUS)
    T, eps = 1 / w, 0.2 * w
    d = tw.ip_state_feedback(w, T, tw.ip_poles(w, T, eps, -eps), [-w, -2 * w], eps)
    assert len(d.gains["F"]) == 3 and len(d.gains["F_a"]) == 4
    assert list(d.gains["F"]) == list(d.gains["F_a"][:3])
    assert d.gains["F_i"] == d.gains["F_a"][3]
