"""Plants' own RK4 steps (``PlantModel.rk4_step``) are RK4 of their ``rhs``, to rounding.

Each is the classical RK4 step written out for one plant with its algebra rearranged
(``sims/plants/pendulum.py``, ``sims/plants/two_wheel.py``): checked here against the
textbook four stages of the plant's ``rhs`` at random states, inputs and step sizes, and
through the engine against a run with the generic step.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sims.controllers import feedforward
from sims.design import pendulum as pd
from sims.engine import simulate
from sims.plants.base import PlantModel
from sims.plants.pendulum import cart_pendulum
from sims.plants.two_wheel import two_wheel

#: step-to-step agreement: the rearranged sums round differently, nothing else
REL = 1e-13


def textbook_rk4(plant: PlantModel, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """``x`` after one classical RK4 step of ``plant.rhs`` over ``h`` with ``u`` held."""
    def f(state: np.ndarray) -> np.ndarray:
        dx = np.zeros_like(state)
        plant.rhs(np.ascontiguousarray(state), u, plant.p, dx)
        return dx

    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def own_rk4(plant: PlantModel, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    out = np.array(x, float)
    assert plant.rk4_step is not None
    plant.rk4_step(out, u, plant.p, h)
    return out


def _angle_state(theta: float, r: float, momentum: float, extra: tuple[float, ...] = ()
                 ) -> np.ndarray:
    return np.array([r, math.sin(theta), 1.0 - math.cos(theta), momentum, theta, *extra])


def _pendulum_states(rng: np.random.Generator, plant: PlantModel) -> np.ndarray:
    if plant.nx == 3:
        return rng.normal(scale=[0.2, 0.3, 0.5])
    return _angle_state(rng.uniform(-1.5, 1.5), rng.normal(scale=0.2), rng.normal(scale=0.5))


def _two_wheel_states(rng: np.random.Generator, plant: PlantModel) -> np.ndarray:
    if plant.nx == 3:
        return rng.normal(scale=[0.2, 0.3, 0.01])
    theta = rng.uniform(-1.5, 1.5)
    m, L, R, I_b = 0.770, 0.099, 0.028, 0.0135
    a = m * L**2 + I_b + m * L * R * math.cos(theta)  # μ = 1/a(θ) consistent with θ
    return _angle_state(theta, rng.normal(scale=0.2), rng.normal(scale=0.01), (1.0 / a,))


PLANTS = {
    "pendulum": (lambda: cart_pendulum(pd.pendulum_length(pd.OMEGA_N)), _pendulum_states),
    "pendulum_linear_dead_zone": (
        lambda: cart_pendulum(pd.pendulum_length(pd.OMEGA_N), linear=True, dead_zone_V=0.1),
        _pendulum_states),
    "pendulum_dead_zone": (
        lambda: cart_pendulum(pd.pendulum_length(pd.OMEGA_N), dead_zone_V=0.1),
        _pendulum_states),
    "two_wheel": (lambda: two_wheel(0.1), _two_wheel_states),
    "two_wheel_gain": (lambda: two_wheel(0.1, wheel_gain=0.7), _two_wheel_states),
    "two_wheel_linear": (lambda: two_wheel(0.1, linear=True), _two_wheel_states),
}


@pytest.mark.parametrize("name", PLANTS)
def test_the_own_step_is_rk4_of_the_rhs(name: str) -> None:
    make, states = PLANTS[name]
    plant = make()
    rng = np.random.default_rng(7)
    for _ in range(300):
        x = states(rng, plant)
        u = np.array([rng.normal(scale=0.5)])
        h = float(rng.choice([1e-4, 1e-3, 1e-2, 5e-2]))
        want, got = textbook_rk4(plant, x, u, h), own_rk4(plant, x, u, h)
        scale = np.maximum(np.abs(x), np.abs(want - x) / h * 1e-3 + 1e-300)
        assert np.all(np.abs(got - want) <= REL * np.maximum(scale, 1e-3)), (x, u, h)


@pytest.mark.parametrize("name", PLANTS)
def test_a_wrong_stage_would_show(name: str) -> None:
    """The comparison can fail: an Euler step instead of RK4 is far outside ``REL``."""
    make, states = PLANTS[name]
    plant = make()
    rng = np.random.default_rng(8)
    x, u, h = states(rng, plant), np.array([0.3]), 1e-2
    dx = np.zeros_like(x)
    plant.rhs(x, u, plant.p, dx)
    euler = x + h * dx
    want = textbook_rk4(plant, x, u, h)
    assert np.max(np.abs(euler - want)) > 1e3 * REL * np.max(np.abs(x))
    assert np.max(np.abs(own_rk4(plant, x, u, h) - want)) <= REL * np.max(np.abs(x))


@pytest.mark.parametrize(("name", "duration"), [("pendulum", 1.0), ("two_wheel", 0.4)])
def test_the_engine_runs_the_own_step(name: str, duration: float) -> None:
    """A run with the plant's own step and one with the generic step: the same trajectory
    to rounding (a released body falling, the input a swept sine)."""
    make, _ = PLANTS[name]
    own = make()
    theta0 = 0.05
    own = dataclasses.replace(own, x0=np.array(own.x0, float))
    if own.nx >= 5:
        own.x0[1], own.x0[2], own.x0[4] = math.sin(theta0), 1.0 - math.cos(theta0), theta0
        if own.nx == 6:
            own.x0[5] = 1.0 / (1.0 / own.p[8] - own.p[3] * (1.0 - math.cos(theta0)))
    generic = dataclasses.replace(own, rk4_step=None)
    t = np.arange(0.0, duration, 1e-3)
    ref = 0.2 * np.sin(2.0 * np.pi * t * (1.0 + t))
    a = simulate(own, feedforward.controller(), ref, 1e-3)
    b = simulate(generic, feedforward.controller(), ref, 1e-3)
    assert a.diverged_at is None and b.diverged_at is None
    assert not np.array_equal(a.x, b.x)  # two different arrangements ran
    assert np.allclose(a.x, b.x, rtol=1e-10, atol=1e-12)
    assert abs(a.x[-1, 4]) > 10 * theta0  # it fell noticeably: the nonlinear terms mattered
