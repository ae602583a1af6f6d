"""Ch. 11: integral action under ``|v| ≤ a`` — the IP type (11.4)–(11.9), IMC around the
maximum-speed law (fig. 11.5) and the modified IMC (fig. 11.20); the lecture's claims on
stability under saturation, offsets and undershoot."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

import sims
from sims.controllers import ball_beam_sf
from sims.design import saturating as sd
from sims.engine import simulate
from sims.plants.ball_beam import ball_beam
from sims.plants.base import Sensor
from sims.references import ReferenceSpec

DT, T, A = 0.001, 0.2, 0.05


def test_the_augmented_model_is_11_6() -> None:
    A_a, B_a, B_r, C_a = sd.ip_model(T)
    x = np.array([0.1, -0.2, 0.03, 0.4, 0.7])
    r_f = 0.25
    dx = A_a @ x + B_r[:, 0] * r_f
    assert dx[4] == pytest.approx(r_f - x[0])  # ẋ_i = r_f − r (11.4)
    assert dx[1] == pytest.approx(5 / 7 * 9.81 * x[2])
    assert np.ravel(B_a)[3] == pytest.approx(1 / T**2) and np.ravel(C_a)[0] == 1.0


@pytest.mark.parametrize("seed", range(4))
def test_F_a_agrees_with_python_control(seed: int) -> None:
    poles = list(-np.random.default_rng(seed).uniform(0.5, 9.0, size=5))
    d = sd.ip_state_feedback(T, A, poles, (-5.0, -5.0))
    A_a, B_a, _B_r, _C_a = sd.ip_model(T)
    assert d.gains["F_a"] == pytest.approx(np.ravel(ct.place(A_a, B_a, poles)), rel=1e-7)


def _ip(poles=None):
    d = sd.ip_state_feedback(T, A, poles or sd.ip_poles(T), (-5.0, -5.0))
    return ball_beam_sf.ip_controller(d.gains["F"], d.gains["F_i"], d.gains["K"], T, DT, 0.5,
                                      0.05, A)


def _imc(feedback_limit: float | None = None):
    d = sd.saturating_design("max_speed", T, A, (-5.0, -5.0), f_0=sd.max_speed_f0(A, 0.1),
                             f_1=2.0)
    return ball_beam_sf.imc_controller(d.gains["S_u"], d.gains["K"], T, DT, 0.5, 0.05, A,
                                       d.gains["f0"], d.gains["f1"], feedback_limit)


def _push(ctrl, push: float, duration: float = 60.0, linear: bool = True,
          theta_offset: float = 0.0, a0: float = 0.0):
    sensor = Sensor(offset=np.array([0.0, theta_offset]), quantization=np.zeros(2),
                    noise_std=np.zeros(2))
    ref = ReferenceSpec("square", a0, 0.2).sampled(duration, DT)
    return simulate(ball_beam(linear, r0=push), ctrl, ref, DT, sensor=sensor)


@pytest.mark.parametrize("linear", [True, False])
def test_a_push_that_keeps_v_saturated_makes_the_ip_type_unstable(linear: bool) -> None:
    """ch. 11.3: "制御入力 v(t) が長時間飽和する外乱を与えた場合、制御系が不安定になった". A
    5 cm push is recovered; a 30 cm one keeps v at its bound for seconds, and the ball runs
    off the beam (reset windup: the two poles of G(s) at 0)."""
    ctrl = _ip()
    small = _push(ctrl, 0.05, linear=linear)
    assert small.diverged_at is None and abs(small.y[-1, 0]) < 1e-3
    big = _push(ctrl, 0.3, linear=linear)
    v = big.log[:, ctrl.log_names.index("v")]
    assert big.diverged_at is not None
    assert np.count_nonzero(np.abs(v) == A) * DT > 2.0  # saturated for over 2 s first
    assert np.max(np.abs(v)) <= A  # the bound held all the while


def test_faster_poles_make_the_ip_type_less_robust_to_saturation() -> None:
    """ch. 11.3: "指定極をより速くすると入力飽和に対するロバスト安定性がより低下する". A 15 cm push
    the lecture's poles recover from throws the ball off the beam with faster ones."""
    assert _push(_ip(), 0.15).diverged_at is None
    assert _push(_ip([-5.0, -5.0, -6.0, -6.0, -1.5]), 0.15).diverged_at is not None


@pytest.mark.parametrize("push", [0.05, 0.3, 0.4])
def test_imc_stays_stable_where_the_ip_type_does_not(push: float) -> None:
    """ch. 11.3: with IMC "制御入力に飽和する外乱に対しても、制御系が安定に動作し" — even the pushes
    that make the IP type unstable; |v| ≤ a and |θ| ≤ a at every sample."""
    ctrl = _imc()
    sim = _push(ctrl, push)
    v = sim.log[:, ctrl.log_names.index("v")]
    assert sim.diverged_at is None and abs(sim.y[-1, 0]) < 1e-3
    assert np.max(np.abs(v)) <= A and np.max(np.abs(sim.y[:, 1])) <= A * (1 + 1e-9)
    if push >= 0.3:
        assert np.count_nonzero(np.abs(v) == A) > 100  # and it did saturate


def test_the_model_follows_the_plant_when_they_agree() -> None:  # fig. 11.5, P = P_M
    """Linear ball, no disturbance: r_M tracks r (the controller's drive loop is Euler, P_M's
    the exact ZOH: agreement to O(Δt)), so x_f is C_0(r_0) as in ch. 11 (1)."""
    ctrl = _imc()
    sim = _push(ctrl, 0.0, duration=40.0, a0=0.15)
    r_M = sim.log[:, ctrl.log_names.index("r_M")]
    assert np.max(np.abs(sim.y[:, 0] - r_M)) < 2e-3 * 0.15


def test_integral_action_removes_the_offset_of_the_theta_zero_error() -> None:
    """ch. 10's laws keep an offset under a θ zero error (5 mm with the maximum-speed law);
    with the IP type or IMC it goes (the lecture: 1 mm 程度 or less)."""
    for ctrl in (_ip(), _imc(), _imc(0.02)):
        sim = _push(ctrl, 0.05, duration=40.0, linear=False, theta_offset=0.00075)
        assert abs(sim.y[-1, 0]) < 1e-3
    no_integral = sims.run("fig10.12", plant={"preset": "apparatus"}).design
    assert abs(no_integral["settled_error_mean"]) > 4e-3


@pytest.mark.parametrize("push", [0.05, 0.15])
def test_the_modified_imc_undershoots_less(push: float) -> None:  # figs. 11.17 vs 11.21
    """"アンダーシュートが小さく抑えられ、しかも、定常偏差が同様に小さく抑えられている"."""
    under = []
    for ctrl in (_imc(), _imc(0.02)):
        sim = _push(ctrl, push, linear=False)
        under.append(float(np.max(-sim.y[:, 0])))
        assert abs(sim.y[-1, 0]) < 1e-3
    assert 0.005 < under[1] < 0.9 * under[0]


def test_the_modified_imc_with_a_wide_limit_is_the_imc() -> None:
    """Its lag is written in the step's rows (the saturated feedback must enter before the
    lag): with a limit never reached it is the step's own lag, to rounding."""
    a, b = (_push(ctrl, 0.1, duration=20.0, linear=False) for ctrl in (_imc(), _imc(10.0)))
    assert np.max(np.abs(a.y - b.y)) < 1e-12


def test_the_scenarios_report_the_undershoot() -> None:
    r = sims.run("fig11.21")
    assert r.design["undershoot"] > 0.005
    assert sims.run("fig11.17").design["undershoot"] > r.design["undershoot"]
    assert "undershoot" not in sims.run("fig11.7").design


def test_the_threshold_the_description_names() -> None:
    """fig11.10's description: unstable from a push of about 0.25 m (its own run, nonlinear
    ball): 0.2 m is recovered, 0.25 m is not; IMC (fig11.17) recovers both."""
    assert sims.run("fig11.10", push=0.2).diverged_at is None
    assert sims.run("fig11.10", push=0.25).diverged_at is not None
    for push in (0.2, 0.25):
        assert sims.run("fig11.17", push=push).diverged_at is None
