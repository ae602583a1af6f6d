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
