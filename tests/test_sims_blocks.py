"""Unit tests of sims.blocks: each block against its defining equation."""

import math

import numpy as np
import pytest

from sims import blocks


def test_saturation_clips_both_sides():  # (5.18)
    sat = blocks.Saturation(0.015)
    assert sat.step(0.1) == 0.015
    assert sat.step(-0.1) == -0.015
    assert sat.step(0.01) == 0.01


def test_dead_zone_and_sgn():
    assert blocks.dead_zone(0.05, 0.1) == 0.0
    assert blocks.dead_zone(0.3, 0.1) == pytest.approx(0.2)
    assert blocks.dead_zone(-0.3, 0.1) == pytest.approx(-0.2)
    assert [blocks.sgn(x) for x in (-2.0, 0.0, 3.0)] == [-1.0, 0.0, 1.0]  # (5.7)
    # the sign of any magnitude, tiny and below one included
    assert [blocks.sgn(x) for x in (-1e-300, -0.5, 0.5, 1e-300)] == [-1.0, -1.0, 1.0, 1.0]


def test_quantize_floors_to_counts():
    q = 1e-3
    assert blocks.quantize(0.0025, q) == pytest.approx(0.002)
    assert blocks.quantize(-0.0005, q) == pytest.approx(-0.001)
    assert blocks.quantize(0.123, 0.0) == 0.123


def test_integrator_is_forward_euler():
    integ = blocks.Integrator(0.1)
    outs = [integ.step(1.0) for _ in range(3)]
    assert outs == pytest.approx([0.0, 0.1, 0.2])
    integ.reset()
    assert integ.step(2.0) == 0.0


def test_first_order_lag_matches_exact_step_response():
    T, dt = 0.5, 0.001
    lag = blocks.FirstOrderLag(T, dt)
    ys = np.array([lag.step(1.0) for _ in range(2000)])
    t = (np.arange(2000) + 1) * dt
    assert np.max(np.abs(ys - (1 - np.exp(-t / T)))) < 1e-12


def test_rate_limited_lag_respects_rate_and_converges():
    T0, rate, dt = 0.2, 0.04, 0.001  # fig. 7.5 values
    rl = blocks.RateLimitedLag(T0, rate, dt)
    ys = np.array([rl.step(0.15) for _ in range(10000)])
    assert np.max(np.diff(ys)) <= rate * dt + 1e-15
    assert ys[-1] == pytest.approx(0.15, abs=1e-6)
    # far from the target the ramp is exactly the rate limit
    assert ys[999] == pytest.approx(rate * 1.0, rel=1e-9)


def test_rate_limited_lag_is_plain_lag_for_small_steps():
    rl = blocks.RateLimitedLag(0.2, 10.0, 0.001)
    lag = blocks.FirstOrderLag(0.2, 0.001)
    for _ in range(500):
        assert rl.step(0.01) == pytest.approx(lag.step(0.01), abs=1e-15)


@pytest.mark.parametrize("n", [0, 1, 7])
def test_delay_line_delays_n_samples(n):
    d = blocks.DelayLine(n)
    seq = np.arange(1.0, 21.0)
    out = np.array([d.step(x) for x in seq])
    expected = np.concatenate([np.zeros(n), seq[: len(seq) - n]])
    assert np.array_equal(out, expected)


def test_zoh_matches_analytic_first_order():
    T, dt = 2.0, 0.1
    Ad, Bd = blocks.zoh(np.array([[-1 / T]]), np.array([[1 / T]]), dt)
    assert Ad[0, 0] == pytest.approx(math.exp(-dt / T))
    assert Bd[0, 0] == pytest.approx(1 - math.exp(-dt / T))


def test_discrete_state_space_double_integrator():
    ss = blocks.DiscreteStateSpace([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [[0]], 0.1)
    for _ in range(10):
        y = ss.step(1.0)
    # after 10 steps of unit acceleration the position output (before update) is t²/2
    assert y[0] == pytest.approx(0.5 * 0.9**2)
    assert ss.x[0] == pytest.approx(0.5 * 1.0**2)


def test_rate_limited_lag_limits_falling_steps_too():
    rl = blocks.RateLimitedLag(0.2, 0.04, 0.01, initial=1.0)
    assert rl.step(0.0) == pytest.approx(1.0 - 0.04 * 0.01, rel=1e-15)  # -rate·Δt
    assert rl.step(0.0) == pytest.approx(1.0 - 2 * 0.04 * 0.01, rel=1e-15)


def test_block_wrappers_refuse_non_positive_constants():
    for T in (0.0, -1.0):
        with pytest.raises(ValueError):
            blocks.FirstOrderLag(T, 0.01)
        with pytest.raises(ValueError):
            blocks.RateLimitedLag(T, 0.04, 0.01)
        with pytest.raises(ValueError):
            blocks.RateLimitedLag(0.2, T, 0.01)
    with pytest.raises(ValueError):
        blocks.DelayLine(-1)


def test_block_wrappers_reset_to_their_initial_state():
    lag = blocks.FirstOrderLag(0.2, 0.01, initial=0.5)
    first = lag.step(1.0)
    lag.step(1.0)
    lag.reset()
    assert lag.step(1.0) == first
    rl = blocks.RateLimitedLag(0.2, 0.04, 0.01, initial=0.5)
    first = rl.step(1.0)
    rl.step(1.0)
    rl.reset()
    assert rl.step(1.0) == first
    d = blocks.DelayLine(3)
    for x in (1.0, 2.0, 3.0, 4.0):
        d.step(x)
    d.reset()
    assert [d.step(9.0) for _ in range(3)] == [0.0, 0.0, 0.0]
    ss = blocks.DiscreteStateSpace([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [[0]], 0.1)
    ss.step(1.0)
    ss.step(1.0)
    ss.reset()
    assert ss.x.tolist() == [0.0, 0.0]


def test_state_space_input_and_feedthrough():
    # x[k+1] = Ad x + Bd u with u = 2 (not 1, where u and 1/u agree); y = C x + D u
    ss = blocks.DiscreteStateSpace([[-1.0]], [[1.0]], [[1.0]], [[0.5]], 0.1)
    assert ss.step(2.0)[0] == pytest.approx(0.5 * 2.0)
    assert ss.x[0] == pytest.approx(2.0 * (1 - math.exp(-0.1)), rel=1e-12)
    x = np.zeros(1)
    Ad, Bd = blocks.zoh(np.array([[-1.0]]), np.array([[1.0]]), 0.1)
    blocks.ss_step(x, Ad, Bd, np.array([2.0]))
    assert x[0] == pytest.approx(2.0 * Bd[0, 0], rel=1e-15)
