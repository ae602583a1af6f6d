"""The ball & beam of ch. 9: plant (9.1)–(9.5), design (9.8)–(9.13), (9.22), (9.23) and the
controller with the IP loop of fig. 9.5 and ``|v| ≤ 0.05`` (9.7); method (2) (9.14)–(9.21)
with its ``C⁴`` reference."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

import sims
from sims.blocks import zoh
from sims.controllers import ball_beam_sf
from sims.design import ball_beam as bb
from sims.engine import simulate
from sims.plants.ball_beam import M0, ball_beam
from sims.references import ReferenceSpec

DT = 0.001


def test_M0_is_five_sevenths_from_the_ball() -> None:  # ch. 9.1
    M, R = 0.05, 0.01  # any ball: J_b = (2/5) M R²
    J_b = 2.0 / 5.0 * M * R**2
    assert M / (J_b / R**2 + M) == pytest.approx(5.0 / 7.0, rel=1e-15) == M0


def test_the_model_is_G1_times_G2() -> None:  # (9.4), (9.6), (9.9)
    """``C(sI − A)⁻¹B = M_0 g / (s² (Ts + 1)²)`` at a few complex frequencies."""
    T = bb.T_DRIVE
    A, B, C = bb.method1_model(T)
    for s in (0.3 + 1.0j, 2.0 - 0.5j, 7.0j, -1.0 + 3.0j):
        got = (C @ np.linalg.solve(s * np.eye(4) - A, B))[0, 0]
        assert got == pytest.approx(M0 * 9.81 / (s**2 * (T * s + 1.0) ** 2), rel=1e-12)


def test_the_lecture_poles_are_placed() -> None:  # (9.12), ch. 9.3
    d = bb.method1_state_feedback(bb.T_DRIVE, bb.placed_poles(bb.T_DRIVE, bb.MU),
                                  (bb.OBSERVER_POLE, bb.OBSERVER_POLE))
    assert d.closed_loop_poles == (-5, -5, -2.5, -2.5)
    A, B = np.asarray(d.extra["A"]), np.asarray(d.extra["B"]).reshape(4, 1)
    eig = np.sort(np.linalg.eigvals(A - B @ d.gains["F"].reshape(1, 4)).real)
    assert eig == pytest.approx([-5, -5, -2.5, -2.5], abs=1e-5)  # double poles: √ε
    assert d.gains["K"] == pytest.approx([16.0, 64.0], rel=1e-12)  # exercise 9.3, μ_1 = 8


@pytest.mark.parametrize("mu_1", [0.5, 3.0, 8.0, 40.0])
def test_the_observer_gain_is_the_exercise_key(mu_1: float) -> None:  # exercise 9.3
    assert bb.observer_gain_double_pole(mu_1) == pytest.approx([2 * mu_1, mu_1**2],
                                                               rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_gains_at_other_poles_agree_with_python_control(seed: int) -> None:
    """Distinct poles (a conjugate pair sometimes): ``F`` equals ``control.place`` to
    1e-8 relative; ``control.acker`` too."""
    rng = np.random.default_rng(seed)
    T = float(rng.uniform(0.05, 0.5))
    re = -rng.uniform(0.5, 12.0, size=4)
    poles = [complex(x) for x in re]
    if seed % 2:
        poles[2], poles[3] = complex(re[2], 1.5), complex(re[2], -1.5)
    d = bb.method1_state_feedback(T, poles, (-8.0, -8.0))
    A, B, _C = bb.method1_model(T)
    want = ct.place(A, B, poles)
    assert d.gains["F"] == pytest.approx(np.ravel(want), rel=1e-8)
    assert d.gains["F"] == pytest.approx(np.ravel(ct.acker(A, B, poles)), rel=1e-8)


def _run(linear: bool, v_max: float | None, a0: float = 0.15, duration: float = 40.0,
         disturbance: float = 0.0, T_0: float = 0.5, rate: float = 0.05):
    T = bb.T_DRIVE
    d = bb.method1_state_feedback(T, bb.placed_poles(T, bb.MU),
                                  (bb.OBSERVER_POLE, bb.OBSERVER_POLE))
    ctrl = ball_beam_sf.controller(d.gains["F"], d.gains["K"], T, DT, T_0, rate, v_max)
    ref = ReferenceSpec("square", a0, 0.2).sampled(duration, DT)  # (9.39)
    plant = ball_beam(linear=linear, r0=disturbance)
    return simulate(plant, ctrl, ref, DT), ctrl


def test_the_ball_follows_the_square_wave_within_the_beam_limit() -> None:  # figs. 9.11, 9.12
    """Nonlinear (9.1), the reference of fig. 9.10 (0.05 m/s, T_0 = 0.5 s): the ball settles
    at ±0.15 m after each switch of r_0 (at 0 and π/0.2 s), θ within 0.05 rad."""
    sim, ctrl = _run(False, bb.V_MAX)
    assert sim.diverged_at is None
    r, theta = sim.y[:, 0], sim.y[:, 1]
    assert np.max(np.abs(theta)) <= bb.V_MAX
    switch = int(round(math.pi / 0.2 / DT))  # r_0 switches at kπ/ω (15.7 s, 31.4 s)
    assert r[switch - 1] == pytest.approx(0.15, abs=2e-3)  # settled before each switch
    assert r[2 * switch - 1] == pytest.approx(-0.15, abs=2e-3)
    rdot_hat = sim.log[:, ctrl.log_names.index("rdot_hat")]
    assert np.max(np.abs(rdot_hat[2000:] - sim.x[2000:, 1])) < 1e-3  # (9.23) converged


def test_the_limit_on_v_bounds_the_beam_angle() -> None:  # (9.7), ch. 9.3
    """A fast reference (no rate limit to speak of): with ``|v| ≤ 0.05`` the bound is reached
    and ``|θ| ≤ 0.05`` at every sample; without it the beam tilts beyond (so the bound is
    the saturation's doing)."""
    fast = {"a0": 0.15, "duration": 20.0, "T_0": 0.01, "rate": 10.0}
    sim, ctrl = _run(False, bb.V_MAX, **fast)
    v = sim.log[:, ctrl.log_names.index("v")]
    assert np.max(np.abs(v)) == bb.V_MAX and np.mean(np.abs(v) == bb.V_MAX) > 0.01
    assert np.max(np.abs(sim.y[:, 1])) <= bb.V_MAX
    free, _ = _run(False, None, **fast)
    assert np.max(np.abs(free.y[:, 1])) > 1.2 * bb.V_MAX


def test_small_motions_are_the_linear_model() -> None:  # (9.3)
    a, b = _run(False, None, a0=0.01, duration=10.0)[0], _run(True, None, a0=0.01,
                                                           duration=10.0)[0]
    assert np.max(np.abs(a.y[:, 0] - b.y[:, 0])) < 1e-3 * 0.01 * 10


def test_a_push_returns_to_the_reference() -> None:  # figs. 9.13, 9.14
    """The ball pushed 5 cm off with r_f = 0: back without overshoot beyond a few mm."""
    sim, _ = _run(False, bb.V_MAX, a0=0.0, duration=15.0, disturbance=0.05)
    r = sim.y[:, 0]
    assert abs(r[-1]) < 1e-3 and np.min(r) > -0.01


def test_the_plant_rhs_is_equation_9_1() -> None:
    plant = ball_beam()
    x = np.array([0.1, 0.2, math.sin(0.03), 1 - math.cos(0.03), 0.03])
    dx = np.zeros(5)
    plant.rhs(x, np.array([0.4]), plant.p, dx)
    assert dx[1] == pytest.approx(M0 * (9.81 * math.sin(0.03) + 0.1 * 0.4**2), rel=1e-14)
    assert dx[2] == pytest.approx(0.4 * math.cos(0.03), rel=1e-14)
    assert dx[3] == pytest.approx(0.4 * math.sin(0.03), rel=1e-14) and dx[4] == 0.4


# --- method (2): reference derivatives (9.14)–(9.21) ---------------------------------


def test_method2_model_is_the_chain_of_fig_9_7() -> None:  # (9.15), (9.16)
    """``r/v = M_0 g/s⁴`` (the ball ``M_0g/s²`` behind the drive ``θ̈ = v``)."""
    A, B, C = bb.method2_model()
    for s in (0.3 + 1.0j, 2.0 - 0.5j, 7.0j):
        got = (C @ np.linalg.solve(s * np.eye(4) - A, B))[0, 0]
        assert got == pytest.approx(M0 * 9.81 / s**4, rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_method2_places_the_error_dynamics_derived_from_9_19_and_9_20(seed: int) -> None:
    """``ė`` is (9.19) minus (9.20) computed here from the law (9.17) itself, not from the
    printed (9.21): its eigenvalues are the placed poles; ``F`` agrees with
    ``control.place`` for ``(A, B/(M_0g))``."""
    rng = np.random.default_rng(seed)
    poles = [complex(x) for x in -rng.uniform(0.5, 12.0, size=4)]
    if seed % 2:
        poles[0], poles[1] = complex(poles[0].real, 2.0), complex(poles[0].real, -2.0)
    d = bb.method2_state_feedback(poles, (-8.0, -8.0))
    A, B, _C = bb.method2_model()
    M0g = M0 * 9.81
    F = d.gains["F"].reshape(1, 4)
    # ẋ = Ax + B(r⁽⁴⁾ − F(x − x_d))/(M_0g), ẋ_d = Ax_d + B r⁽⁴⁾/(M_0g) ⇒ ė = (A − BF/M_0g)e
    error_matrix = A - B @ F / M0g
    got = np.sort_complex(np.linalg.eigvals(error_matrix))
    assert got == pytest.approx(np.sort_complex(np.array(poles)), abs=1e-6)
    assert np.ravel(F) == pytest.approx(np.ravel(ct.place(A, B / M0g, poles)), rel=1e-8)


def test_the_lecture_poles_give_the_characteristic_polynomial() -> None:  # (9.21)
    """``{−5, −5, −2.5, −2.5}``: ``F = [156.25, 187.5, 81.25, 15]``, the coefficients of
    ``(s + 5)²(s + 2.5)²`` (A is a chain of integrators)."""
    d = bb.method2_state_feedback(bb.placed_poles(bb.T_DRIVE, bb.MU), (-8.0, -8.0))
    want = np.poly([-5.0, -5.0, -2.5, -2.5])[::-1][:4]
    assert d.gains["F"] == pytest.approx(want, rel=1e-12)


def test_the_smoother_gives_the_derivatives_of_r_f() -> None:  # (9.17), (9.18)
    """Its state is ``[r_f, ṙ_f, r̈_f, r_f⁽³⁾]``, and ``c z + d w`` is ``r_f⁽⁴⁾``: checked
    against finite differences of a simulated step through it."""
    T_s, h = 0.2, 1e-4
    A, B, c, d = bb.reference_smoother(T_s)
    Ad, Bd = zoh(A, B, h)
    z = np.zeros((4, 1))
    rows = []
    for _ in range(6000):
        rows.append(np.append(z[:, 0], (c @ z)[0, 0] + d * 1.0))
        z = Ad @ z + Bd * 1.0
    rows = np.array(rows)
    for k in range(4):  # each derivative is the difference quotient of the one before
        diff = np.gradient(rows[:, k], h)
        assert np.max(np.abs(diff[5:-5] - rows[5:-5, k + 1])) < 1e-3 * np.max(
            np.abs(rows[:, k + 1]))
    t = (len(rows) - 1) * h / T_s  # the step response of 1/(T_s s+1)⁴ at the last row
    assert rows[-1, 0] == pytest.approx(1.0 - math.exp(-t) * sum(
        t**k / math.factorial(k) for k in range(4)), rel=1e-9)


def _run2(linear: bool, a0: float = 0.15, duration: float = 40.0, push: float = 0.0):
    d = bb.method2_state_feedback(bb.placed_poles(bb.T_DRIVE, bb.MU),
                                  (bb.OBSERVER_POLE, bb.OBSERVER_POLE))
    ctrl = ball_beam_sf.method2_controller(d.gains["F"], d.gains["K"], DT, 0.5, 0.05,
                                           bb.T_SMOOTH)
    ref = ReferenceSpec("square", a0, 0.2).sampled(duration, DT)  # (9.39)
    return simulate(ball_beam(linear=linear, r0=push), ctrl, ref, DT), ctrl


def test_method2_tracks_better_than_method1() -> None:  # ch. 9.3, figs. 9.15 vs 9.11
    """"目標値が変化するときの出力の目標値追従性が (1) の場合よりも優れている": the largest
    ``|r − r_f|`` over the run (after the first second), each against its own ``r_f``."""
    one, c1 = _run(False, bb.V_MAX)
    two, c2 = _run2(False)
    gap = [np.max(np.abs(s.y[1000:, 0] - s.log[1000:, c.log_names.index("r_f")]))
           for s, c in ((one, c1), (two, c2))]
    assert gap[1] < 0.05 * gap[0]
    assert two.diverged_at is None


def test_method2_offset_is_the_same_as_method1() -> None:  # ch. 9.3 "同様の偏差"
    """With the θ zero error of the apparatus preset both laws settle the pushed ball off
    its place by the same ~1 cm; without it, on it."""
    apparatus = {"preset": "apparatus"}
    one, two = (sims.run(sid, plant=apparatus).design["settled_error_mean"]
                for sid in ("fig9.13", "fig9.17"))
    assert two == pytest.approx(one, rel=0.05) and 0.005 < abs(two) < 0.015
    assert abs(sims.run("fig9.17").design["settled_error_mean"]) < 1e-4


def test_method2_push_returns() -> None:  # figs. 9.17, 9.18
    sim, _ = _run2(False, a0=0.0, duration=15.0, push=0.05)
    assert sim.diverged_at is None and abs(sim.y[-1, 0]) < 1e-3


# --- example 9.2: the laser sensor's calibration (table 9.1 → (9.29)) -----------------


def test_the_calibration_solves_the_normal_equations() -> None:  # (9.34)–(9.38)
    """The coefficients solve ``X'Xa = X'y`` (9.38) built here from table 9.1, and round to
    the printed (9.29)."""
    x = np.array(bb.TABLE_9_1_DATA) / 1000.0
    y = np.array(bb.TABLE_9_1_POSITION_MM) / 1000.0
    X = np.column_stack([x**k for k in range(5)])  # (9.34)
    a = np.linalg.solve(X.T @ X, X.T @ y)  # (9.38)
    d = bb.laser_calibration(4)
    got = np.array([d.gains[f"a{k}"] for k in range(5)])
    assert got == pytest.approx(a, rel=1e-9, abs=1e-12)
    assert np.round(got, 3).tolist() == [-0.237, 0.464, 0.94, -1.394, 0.664]  # (9.29)


@pytest.mark.parametrize("order", range(1, 8))
def test_every_order_is_the_least_squares_fit(order: int) -> None:
    """Against numpy's polyfit; the residual is orthogonal to the columns of X (9.37)."""
    x = np.array(bb.TABLE_9_1_DATA) / 1000.0
    y = np.array(bb.TABLE_9_1_POSITION_MM) / 1000.0
    d = bb.laser_calibration(order)
    a = np.array(d.extra["calibration_coefficients"])
    assert a == pytest.approx(np.polyfit(x, y, order)[::-1], rel=1e-7, abs=1e-9)
    X = np.column_stack([x**k for k in range(order + 1)])
    assert np.max(np.abs(X.T @ (X @ a - y))) < 1e-10  # ∂E/∂a = 0 (9.37)
    if order == 7:  # 8 points: the polynomial passes through each
        assert d.extra["max_fit_error"] < 1e-10


def test_an_order_the_table_cannot_fit_is_refused_by_name() -> None:
    with pytest.raises(sims.ParamError) as err:
        sims.run("fig9.9", order=8)
    assert err.value.errors[0]["field"] == "order" and "between 1 and 7" in str(err.value)
