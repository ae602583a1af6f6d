"""Lecture ch. 6 facts: cart with input dead time, mode decomposition + IMC vs SIMC PI."""

import math

import control
import numpy as np
import pytest

from sims import run
from sims.design.mode_decomposition import mode_decomposition
from sims.plants.delay import with_input_pade


def test_fig6_4_identifies_k_013():  # (6.24)
    # the apparatus moves 0.518 m in 10 s, as the lecture's record: k = 0.1295 ≃ 0.13
    r = run("fig6.4", plant={"preset": "apparatus"})
    assert r.design["y_10"] == pytest.approx(0.518, abs=1e-5)  # the encoder's counts
    assert r.design["k_identified"] == pytest.approx(0.518 / 4.0, abs=1e-6)
    assert round(r.design["k_identified"], 2) == 0.13
    # the lecture's model, k = 0.13, is what the identification reads off its own run
    assert run("fig6.4").design["k_identified"] == pytest.approx(0.13, abs=1e-12)
    # a dead zone makes the same test identify a smaller gain
    assert run("fig6.4", plant={"dead_zone": 0.1}).design["k_identified"] < 0.1


@pytest.mark.parametrize("L", [0.5, 1.0, 3.0])
def test_state_model_and_transform_6_7_to_6_11(L):
    k = 0.13
    A, B, C = with_input_pade([[0.0]], [[1.0]], [[k]], L, 1)
    assert np.allclose(A, [[0, 4 / L], [0, -2 / L]]) and np.allclose(B.ravel(), [-1, 1])
    assert np.allclose(C, [[k, 0]])  # (6.7), (6.8)
    # the state model is G_1 G_2 = k/s · Padé (6.1), (6.2)
    g = control.ss(A, B, C, 0)
    s = 0.3 + 0.7j
    assert complex(g(s)) == pytest.approx(k / s * (1 - L * s / 2) / (1 + L * s / 2))
    md = mode_decomposition(A, B, C, -0.6)
    assert np.allclose(md.gains["S"], [[1, 2], [0, 1]])  # (6.9)
    assert np.allclose(md.extra["A_tilde"], [[0, 0], [0, -2 / L]])  # (6.10)
    assert np.allclose(md.extra["B_tilde"], [1, 1])
    assert np.allclose(md.extra["C_tilde"], [k, -2 * k])  # (6.11)


@pytest.mark.parametrize("p1", [-0.2, -0.6, -1.5])
def test_z1_pole_lands_at_p1_and_pade_pole_stays(p1):  # (6.12)
    r = run("fig6.5", p1=p1, max_points=10)
    assert r.design["F_1"] == pytest.approx(p1)
    poles = sorted(p[0] for p in r.design["closed_loop_poles"])
    assert poles == pytest.approx(sorted([p1, -2.0 / 1.0, -1 / 0.2]))
    z = np.array([complex(*p) for p in r.design["sampled_closed_loop_poles"]])
    for s_pole in (p1, -2.0, -5.0):
        # sampled at Δt = 0.01 s: z = e^{pΔt} up to O((pΔt)²) (the z_1 loop is Euler-exact)
        assert np.min(np.abs(z - math.exp(s_pole * 0.01))) < (s_pole * 0.01) ** 2


@pytest.mark.parametrize("L,r_f", [(1.0, 0.2), (2.0, 0.1)])
def test_v0_makes_the_output_settle_at_r_f(L, r_f):  # (6.18)
    r = run("fig6.5", L=L, r_f=r_f, imc=False, v_max=3.3, duration=40)
    assert r.design["v_0"] == pytest.approx(r_f / r.design["T_y_v0_0"])
    assert r.signals["y"][-1] == pytest.approx(r_f, abs=1e-4)


def test_fig6_5_no_overshoot_although_v_saturates():
    r = run("fig6.5")
    assert r.metrics["saturated_fraction"] > 0.1
    assert r.metrics["overshoot_pct"] < 1.0
    assert abs(r.metrics["steady_state_error"]) < 1e-3  # "1 mm 以下"
    # the true delay: the output does not move for t < L
    t, y = np.asarray(r.t), np.asarray(r.signals["y"])
    assert np.all(y[t < 1.0 - 1e-9] == 0.0)


def test_fig6_8_simc_pi_winds_up():  # (6.26), (6.27), fig. 6.8
    r = run("fig6.8")
    k, L = 0.13, 1.0  # the k the lecture designs with, "≃ 0.13" (6.24)
    assert r.design["K_P"] == pytest.approx(1 / (k * (L + L)))
    assert r.design["K_P"] == pytest.approx(3.846, abs=5e-4)
    assert r.design["T_I"] == pytest.approx(4 * (L + L))
    assert r.metrics["overshoot_pct"] > 20
    assert run("fig6.5").metrics["overshoot_pct"] < 1.0
    # SIMC on an integrator overshoots by itself (≈28 %); the input limit's windup adds
    # far more on top of it
    linear = run("fig6.8", v_max=3.3)
    assert linear.metrics["saturated_fraction"] == 0.0
    assert r.metrics["overshoot_pct"] > linear.metrics["overshoot_pct"] + 15


@pytest.mark.parametrize("T_c", [0.5, 2.0])
def test_simc_gains_follow_the_formula(T_c):
    r = run("fig6.8", T_c=T_c, max_points=10)
    k = 0.13
    assert r.design["K_P"] == pytest.approx(1 / (k * (T_c + 1.0)))
    assert r.design["T_I"] == pytest.approx(4 * (T_c + 1.0))


def test_pade_models_agree_with_the_true_delay_closely():
    true = run("fig6.5", max_points=None)
    pade = run("fig6.5", dead_time="pade2", max_points=None)
    assert np.max(np.abs(np.asarray(true.signals["y"]) - np.asarray(pade.signals["y"]))) < 0.01
