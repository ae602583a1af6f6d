"""Lecture ch. 8 (figs. 8.7–8.12): integral action for the inverted pendulum.

The printed numbers are facts (``sims/scenarios/ch8.py``, checked by test_sims_facts.py);
here the gains at poles and weights the lecture does not use against python-control, the
errors a design cannot realize, and what the text says in words about the responses.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

import sims
from sims.controllers import pendulum_sf
from sims.design import pendulum as pd
from sims.params import ParamError
from sims.poles import as_complex

W, T = pd.OMEGA_N, pd.T_CART


@pytest.mark.parametrize("seed", range(6))
def test_ip_type_gains_at_other_poles_are_python_controls(seed: int) -> None:
    """Hidden check: five random poles (a pair, a double pole) give acker's F_a to 1e-8."""
    rng = np.random.default_rng(100 + seed)
    re = -rng.uniform(0.5, 12.0, 4)
    poles = [[re[0], 0.0], [re[0], 0.0], [re[1], 0.0], [re[2], 0.0], [re[3], 0.0]]
    if seed % 2:
        im = rng.uniform(0.5, 5.0)
        poles[:2] = [[re[0], im], [re[0], -im]]
    T_ = float(rng.uniform(0.1, 0.5))
    run = sims.run("fig8.7", poles=poles, T=T_, duration=2.0)
    A_a, B_a, _B_r, _C_a = pd.augmented_model(W, T_)
    want = np.asarray(control.acker(A_a, B_a, as_complex(poles))).ravel()
    assert np.allclose(run.design["F_a"], want, rtol=1e-8, atol=1e-8 * np.abs(want).max())
    assert run.design["F_i"] == pytest.approx(want[4], rel=1e-8)


@pytest.mark.parametrize("seed", range(6))
def test_lqr_gains_at_other_weights_are_python_controls(seed: int) -> None:
    """Hidden check: random Q (some entries 0) and R give control.lqr's F_a and poles."""
    rng = np.random.default_rng(200 + seed)
    Q = list(10.0 ** rng.uniform(-3, 3, 5))
    Q[int(rng.integers(0, 4))] = 0.0
    R = float(10.0 ** rng.uniform(-2, 2))
    run = sims.run("fig8.9", Q=Q, R=R, duration=2.0)
    A_a, B_a, _B_r, _C_a = pd.augmented_model(W, T)
    K, _S, E = control.lqr(A_a, B_a, np.diag(Q), R)
    want = np.asarray(K).ravel()
    assert np.allclose(run.design["F_a"], want, rtol=1e-8, atol=1e-8 * np.abs(want).max())
    got = np.sort_complex(as_complex(run.design["closed_loop_poles"]))
    assert np.allclose(got, np.sort_complex(E), rtol=1e-8)
    # the keys the facts read: real parts and |imaginary parts| of the same poles
    assert run.design["pole_real_parts"] == pytest.approx([p.real for p in got], rel=1e-12)
    assert run.design["pole_imag_parts_abs"] == pytest.approx(
        [abs(p.imag) for p in got], rel=1e-12, abs=1e-12)


def test_the_lecture_lqr_is_the_riccati_solution_of_8_13() -> None:
    run = sims.run("fig8.9", duration=1.0)
    assert run.params["Q"] == [0.0, 0.0, 0.0, 0.0, 1.0] and run.params["R"] == 1.0
    A_a, B_a, _B_r, _C_a = pd.augmented_model(W, T)
    F_a = np.asarray(run.design["F_a"]).reshape(1, 5)
    want = [-5.822 + 0.927j, -5.822 - 0.927j, -6.755, -3.808, -1.082]  # ch. 8.3
    got = np.sort_complex(np.linalg.eigvals(A_a - B_a @ F_a))
    assert np.allclose(got, np.sort_complex(want), atol=5e-4)
    imag = run.design["pole_imag_parts_abs"]  # the pair −5.822 ± j0.927: both 0.927
    assert sorted(imag) == pytest.approx([0, 0, 0, 0.927, 0.927], abs=5e-4)


@pytest.mark.parametrize("Q, why", [
    ([0.0, 0.0, 1.0, 1.0, 0.0], "no stabilizing solution"),  # r, u_1 do not see θ's mode
    ([0.0, 0.0, 0.0, 0.0, 0.0], "no stabilizing solution"),
])
def test_an_lqr_without_stabilizing_solution_is_a_422_naming_q(Q, why: str) -> None:
    with pytest.raises(ParamError) as err:
        sims.run("fig8.9", Q=Q)
    (e,) = err.value.errors
    assert e["field"] == "Q" and why in e["msg"]


@pytest.mark.parametrize("Q, words", [
    ([1.0, 1.0], "exactly 5 entries"), ([1.0, 0.0, 0.0, 0.0, -1.0], "between 0.0 and"),
    ("diag(1)", "list of numbers"), ([1.0, 0.0, 0.0, 0.0, True], "list of numbers"),
])
def test_a_bad_q_is_a_422_naming_the_field_and_its_range(Q, words: str) -> None:
    with pytest.raises(ParamError) as err:
        sims.run("fig8.9", Q=Q)
    (e,) = err.value.errors
    assert e["field"] == "Q" and words in e["msg"] and e["allowed"]["count"] == 5


def test_r_must_be_positive() -> None:
    with pytest.raises(ParamError) as err:
        sims.run("fig8.9", R=0.0)
    assert err.value.errors[0]["field"] == "R"


@pytest.mark.parametrize("sid", ["fig8.7", "fig8.9", "fig8.11"])
def test_the_loop_tracks_the_square_wave_without_error(sid: str) -> None:
    run = sims.run(sid, max_points=None)
    assert run.metrics["stable"] is True and run.diverged_at is None
    assert abs(run.design["settled_error_mean"]) < 1e-3 * 0.15


def test_integral_action_removes_the_offset_ch7_leaves() -> None:  # ch. 8 intro, 8.3
    """Under the apparatus' θ offset and dead zone ch. 7's loop keeps an error; the IP type
    and the IMC structure integrate it away (what is left is L·δ of the offset itself)."""
    ch7 = sims.run("fig7.6", plant={"preset": "apparatus"})
    for sid in ("fig8.7", "fig8.9", "fig8.11"):
        ch8 = sims.run(sid, plant={"preset": "apparatus"})
        assert abs(ch8.design["settled_error_mean"]) < abs(ch7.design["settled_error_mean"]) / 4
    offset = 0.005
    ip = sims.run("fig8.7", plant={"theta_offset": offset})
    L = pd.pendulum_length(W)
    assert ip.design["settled_error_mean"] == pytest.approx(L * offset, rel=0.05)


def test_imc_is_faster_than_the_ip_type_but_its_error_is_larger() -> None:  # ch. 8.3
    """"0 極の追加がないので、速応性の優れた制御系が設計できたが、偏差は IP 制御系ほど小さく
    抑えることができなかった"."""
    ip, imc = sims.run("fig8.7"), sims.run("fig8.11")
    assert imc.metrics["settling_time"] < 0.75 * ip.metrics["settling_time"]
    ip_a = sims.run("fig8.7", plant={"preset": "apparatus"})
    imc_a = sims.run("fig8.11", plant={"preset": "apparatus"})
    assert imc_a.design["settled_error_rms"] > ip_a.design["settled_error_rms"]


def test_the_imc_model_follows_the_loop_it_models() -> None:  # (8.8), (8.9)
    """Linear plant, no sensor error: q − q_M is the O(Δt) gap of the sampled loop, so
    x_f is the lag of r_0 alone."""
    run = sims.run("fig8.11", linear=True, max_points=None)
    gap = run.signals["q"] - run.signals["q_M"]
    assert np.max(np.abs(gap)) < 0.01 * 0.15
    assert np.max(np.abs(run.signals["x_f"])) == pytest.approx(0.15, rel=0.02)


def test_one_step_of_the_ip_and_imc_laws_by_hand() -> None:
    """(8.2), (8.6) and fig. 8.5 in one step: x_i integrates r_f − q; under IMC the lag
    takes r_0 − (q − q_M) and the model advances by its ZOH matrices."""
    d = pd.ip_type_state_feedback(W, T, pd.ip_type_poles(W, T, 0.2 * W), [-W, -W])
    A_u, B_u, C_u = pd.pendulum_subsystem(W)
    L, dt = pd.pendulum_length(W), 0.001
    ip = pendulum_sf.controller(d.gains["F"], 0.0, A_u, B_u, C_u, d.gains["K"], L, T, dt,
                                0.2, 1e9, F_i=d.gains["F_i"])
    s = ip.state0.copy()
    s[:5] = [0.05, 0.0, 0.2, 0.3, 0.01]  # r_f; w = [q̂, q̂̇, x_c, x_i]
    y, r = np.array([0.05, 0.02, 0.0]), np.array([0.1])
    u, log = np.zeros(1), np.zeros(len(ip.log_names))
    ip.step(s, ip.params, y, r, 0.0, u, log)
    logged = dict(zip(ip.log_names, log, strict=True))
    q = 0.05 + L * 0.02
    r_f = 0.05 + (1 - np.exp(-dt / 0.2)) * (0.1 - 0.05)
    v = -(d.gains["F"] @ [q, 0.2, 0.05, 0.3 / T**2]) - d.gains["F_i"] * 0.01  # (8.6)
    assert logged["v"] == pytest.approx(v, rel=1e-12) and logged["x_i"] == 0.01
    assert s[4] == pytest.approx(0.01 + dt * (r_f - q), rel=1e-12)  # (8.2)

    m = pd.imc_state_feedback(W, T, pd.method1_poles(W, T), [-W, -W])
    A_M, B_M, _C = pd.imc_model(m)
    imc = pendulum_sf.controller(m.gains["F"], m.gains["v0_gain"], A_u, B_u, C_u,
                                 m.gains["K"], L, T, dt, 0.2, 1e9, model=(A_M, B_M))
    s = imc.state0.copy()
    s[4:8] = [0.04, 0.1, 0.03, 0.5]  # x_M after r_f, q̂, q̂̇, x_c
    log = np.zeros(len(imc.log_names))
    imc.step(s, imc.params, y, r, 0.0, u, log)
    logged = dict(zip(imc.log_names, log, strict=True))
    x_f = (1 - np.exp(-dt / 0.2)) * (0.1 - (q - 0.04))  # C_0(r_0 − (q − q_M))
    assert logged["r_f"] == pytest.approx(x_f, rel=1e-12) and logged["q_M"] == 0.04
    Md, Nd = sims.blocks.zoh(A_M, B_M, dt)
    assert s[4:8] == pytest.approx(Md @ [0.04, 0.1, 0.03, 0.5] + Nd[:, 0] * x_f, rel=1e-12)
    assert "x_i" not in imc.log_names


def test_the_exercise_keys_and_the_scenarios_share_one_model() -> None:
    """Ex. 8.1, 8.2 derive (7.11) and (8.4) symbolically from (7.3); the scenarios build
    them numerically: at the lecture's ω_n, T they are the same matrices, and (8.14)'s
    determinant ω_n²/T² is the numeric one."""
    import sympy as sp

    from exercises.bank import ch07, ch08

    subs = {ch07.omega_n: sp.Rational(622, 100), ch07.T: sp.Rational(2, 10)}
    for sym, num in zip(ch08.augmented_system(), pd.augmented_model(W, T), strict=True):
        assert np.allclose(np.array(sym.subs(subs), dtype=float), num, rtol=1e-14)
    A, B, C = pd.cart_pendulum_model(W, T)
    det = np.linalg.det(np.block([[A, B], [-C, np.zeros((1, 1))]]))
    assert float(ch08.servo_determinant().subs(subs)) == pytest.approx(det, rel=1e-12)
