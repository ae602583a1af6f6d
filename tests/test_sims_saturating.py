"""Ch. 10's saturating laws: the transform (10.5)–(10.8), the ``z_u`` subsystem (10.17), the
laws (10.18), (10.19), (10.22) and their linear parts (10.20), (10.23), and the defining
inequality ``|v| ≤ a`` (10.16) at every sample, with ``|θ| ≤ a`` (10.4) following."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sims
from sims.controllers import ball_beam_sf
from sims.design import ball_beam as bb
from sims.design import saturating as sd
from sims.design.state_feedback import DesignError
from sims.engine import simulate
from sims.plants.ball_beam import M0, ball_beam
from sims.references import ReferenceSpec

DT = 0.001
M0g = M0 * 9.81


@pytest.mark.parametrize("T", [0.05, 0.2, 1.3])
def test_S_block_diagonalizes_the_compensated_ball_and_beam(T: float) -> None:  # (10.7), (10.8)
    A, B, C = bb.method1_model(T)
    S = sd.mode_transform(T)
    A_bar = S @ A @ np.linalg.inv(S)
    assert A_bar[:2, 2:] == pytest.approx(np.zeros((2, 2)), abs=1e-12)  # decoupled
    assert A_bar[2:, :2] == pytest.approx(np.zeros((2, 2)), abs=1e-12)
    assert A_bar[:2, :2] == pytest.approx(sd.zu_subsystem()[0], abs=1e-12)  # (10.17)
    assert A_bar[2:, 2:] == pytest.approx(A[2:, 2:], abs=1e-12)  # A_22, the drive
    assert np.ravel(S @ B) == pytest.approx([1.0, 1.0, 0.0, 1.0 / T**2], rel=1e-12)  # B̄
    C_bar = C @ np.linalg.inv(S)  # the printed C̄ of (10.8)
    assert np.ravel(C_bar) == pytest.approx(
        [M0g, -M0g * (1 + 2 * T), -M0g * T**2, 2 * M0g * T**3], rel=1e-12)


def test_f0_and_the_near_origin_poles_of_the_lecture() -> None:  # (10.21), (10.23), ch. 10.3
    f_0 = sd.max_speed_f0(0.05, 0.1)
    assert round(f_0, 2) == 3.50
    A_u, B_u = sd.zu_subsystem()
    for law, want in (("teel", [-1.0, -1.0]), ("max_speed", [-f_0, -2.0])):
        F_u = sd.near_origin_gain(law, f_0, 2.0).reshape(1, 2)
        got = np.sort(np.linalg.eigvals(A_u - B_u @ F_u).real)
        assert got == pytest.approx(sorted(want), abs=1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_10_23_places_minus_f0_minus_f1(seed: int) -> None:
    """For any positive ``f_0, f_1`` (not only the lecture's): the characteristic polynomial
    of ``A_11 − B̄_1 F_u`` is ``(s + f_0)(s + f_1)``."""
    f_0, f_1 = np.random.default_rng(seed).uniform(0.1, 20.0, size=2)
    A_u, B_u = sd.zu_subsystem()
    closed = A_u - B_u @ sd.near_origin_gain("max_speed", f_0, f_1).reshape(1, 2)
    assert np.poly(closed) == pytest.approx([1.0, f_0 + f_1, f_0 * f_1], rel=1e-12)


def _law(law: str) -> dict:
    if law == "max_speed":
        return {"f_0": sd.max_speed_f0(0.05, 0.1), "f_1": 2.0}
    return {"inner": 0.025 - 1e-6 if law == "teel" else sd.inner_limit_bound("sussmann", 0.05)}


def _run(law: str, push: float = 0.0, a0: float = 0.0, T_0: float = 0.5, rate: float = 0.05,
         duration: float = 30.0, linear: bool = False, a: float = 0.05):
    d = sd.saturating_design(law, 0.2, a, (-5.0, -5.0), **_law(law))
    ctrl = ball_beam_sf.saturating_controller(law, d.gains["S_u"], d.gains["K"], 0.2, DT, T_0,
                                              rate, a, **_law(law))
    ref = ReferenceSpec("square", a0, 0.2).sampled(duration, DT)
    return simulate(ball_beam(linear, r0=push), ctrl, ref, DT), ctrl


@pytest.mark.parametrize("law", sd.LAWS)
def test_v_and_theta_stay_within_a_at_every_sample_under_a_hard_push(law: str) -> None:
    """A push the linear law could not take within the bound: 0.3 m, the reference fixed.
    The bound is reached (so it is the saturation that holds it), ``|v| ≤ a`` at every
    sample (10.16), ``|θ| ≤ a`` (10.4) follows, and the ball comes back (the law stabilizes
    ``z_u`` globally)."""
    sim, ctrl = _run(law, push=0.3, duration=60.0, linear=True)
    v = sim.log[:, ctrl.log_names.index("v")]
    assert np.max(np.abs(v)) <= 0.05  # exactly: the saturation is the step's
    assert np.count_nonzero(np.abs(v) == 0.05) > 100  # saturated for over 0.1 s
    assert np.max(np.abs(sim.y[:, 1])) <= 0.05 * (1 + 1e-9)
    assert sim.diverged_at is None and abs(sim.y[-1, 0]) < 2e-3


def test_teel_and_sussmann_differ_only_when_saturated() -> None:
    """The same law near the origin (10.20); a hard push tells the inner levels apart."""
    small = [_run(law, push=0.01, duration=10.0)[0].y[:, 0] for law in ("teel", "sussmann")]
    assert np.max(np.abs(small[0] - small[1])) < 1e-15
    hard = [_run(law, push=0.3, duration=20.0, linear=True)[0].y[:, 0]
            for law in ("teel", "sussmann")]
    assert np.max(np.abs(hard[0] - hard[1])) > 1e-3


@pytest.mark.parametrize("law", sd.LAWS)
def test_near_the_origin_the_law_is_its_linear_part(law: str) -> None:  # (10.20), (10.23)
    """A small push keeps every saturation inactive: the run equals ch. 9's linear state
    feedback with ``F = F_u S_u`` (computed here, an independent path through the code)."""
    sim, _ = _run(law, push=0.002, duration=10.0)
    d = sd.saturating_design(law, 0.2, 0.05, (-5.0, -5.0), **_law(law))
    F = d.gains["F_u"] @ d.gains["S_u"]
    linear = ball_beam_sf.controller(F, d.gains["K"], 0.2, DT, 0.5, 0.05, None)
    ref = ReferenceSpec("square", 0.0, 0.2).sampled(10.0, DT)
    other = simulate(ball_beam(False, r0=0.002), linear, ref, DT)
    assert np.max(np.abs(sim.y - other.y)) < 1e-12


def test_the_inner_level_is_refused_outside_its_range() -> None:
    for law, bad in (("teel", 0.025), ("teel", 0.0), ("sussmann", 0.014)):
        with pytest.raises(DesignError, match="inner level"):
            sd.saturating_design(law, 0.2, 0.05, (-5.0, -5.0), inner=bad)
    sd.saturating_design("sussmann", 0.2, 0.05, (-5.0, -5.0),
                         inner=(2 - math.sqrt(3)) * 0.05)  # the bound itself is allowed
    with pytest.raises(sims.ParamError) as err:
        sims.run("fig10.6", a_1_over_a=0.6)
    assert err.value.errors[0]["field"] == "a_1_over_a" and "0.4999" in str(err.value)
    for a in (0.005, 0.2):  # any a the slider allows keeps the inner levels valid
        for law in ("teel", "sussmann"):
            assert sims.run("fig10.8", a=a, law=law, duration=1.0).design["a"] == a


def test_the_scenarios_run_each_law() -> None:
    """Teel's scenario runs Sussmann's law on request (its own inner level a_2)."""
    teel = sims.run("fig10.8", push=0.2, linear=True, duration=20.0)
    suss = sims.run("fig10.8", push=0.2, linear=True, duration=20.0, law="sussmann")
    assert teel.design["a1"] == pytest.approx(0.025 - 1e-6) and "a2" not in teel.design
    assert suss.design["a2"] == pytest.approx((2 - math.sqrt(3)) * 0.05)
    assert np.max(np.abs(teel.signals["v"])) <= 0.05 and np.max(np.abs(suss.signals["v"])) <= 0.05


def test_the_exercise_key_and_the_scenario_use_the_same_S() -> None:  # exercise 10.1
    """The symbolic S of the exercises (its inverse is ex10.1's key) at numbers is the
    numeric S the scenarios transform with."""
    from exercises.bank import ch10 as bank

    T = 0.37
    symbolic = bank.S_matrix().subs({bank.M0: M0, bank.g: 9.81, bank.T: T})
    assert np.array(symbolic, dtype=float) == pytest.approx(sd.mode_transform(T), rel=1e-14)
    inverse = np.array(bank.S_inverse().subs({bank.M0: M0, bank.g: 9.81, bank.T: T}),
                       dtype=float)
    assert inverse @ sd.mode_transform(T) == pytest.approx(np.eye(4), abs=1e-12)
