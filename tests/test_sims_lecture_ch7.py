"""Lecture ch. 7 (figs. 7.6–7.9): what the text says about the pendulum's state feedback.

The printed numbers are facts (``sims/scenarios/ch7.py``, checked by test_sims_facts.py);
here the behaviour the text describes in words, and the gains at poles the lecture does not
use against python-control.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

import sims
from sims.design import pendulum as pd
from sims.poles import as_complex

W = pd.OMEGA_N


def _poles(run) -> list[complex]:
    return list(as_complex(run.params["poles"]))


@pytest.mark.parametrize("seed", range(8))
def test_gains_at_other_poles_are_python_controls(seed: int) -> None:
    """Hidden check: random pole sets (pairs and repeated poles) give acker's F to 1e-8."""
    rng = np.random.default_rng(seed)
    re = -rng.uniform(0.5, 12.0, 4)
    poles = [[re[0], 0.0], [re[0], 0.0], [re[1], 0.0], [re[2], 0.0]]
    if seed % 2:
        im = rng.uniform(0.5, 5.0)
        poles = [[re[0], im], [re[0], -im], [re[1], 0.0], [re[1], 0.0]]
    T = float(rng.uniform(0.1, 0.5))
    run = sims.run("fig7.6", poles=poles, T=T, duration=2.0)
    A, B, _C = pd.cart_pendulum_model(W, T)
    want = np.asarray(control.acker(A, B, _poles(run))).ravel()
    assert np.allclose(run.design["F"], want, rtol=1e-8, atol=1e-8 * np.abs(want).max())
    observer = np.asarray(control.acker(*[m.T for m in pd.pendulum_subsystem(W)[::2]],
                                        [-W, -W])).ravel()
    assert np.allclose(run.design["K"], observer, rtol=1e-8)


def test_method_1_poles_are_the_subsystem_lqr_poles() -> None:  # (7.20)–(7.22)
    A_u, B_u, _ = pd.pendulum_subsystem(W)
    lqr_poles = np.linalg.eigvals(A_u - B_u @ pd.subsystem_lqr_gain(W, 0.0))
    placed = sorted(p.real for p in pd.method1_poles(W, pd.T_CART))
    assert sorted(lqr_poles.real) == pytest.approx(placed[:2], abs=1e-6)  # −ω_n, −ω_n
    assert placed[2:] == pytest.approx([-1 / pd.T_CART] * 2)


@pytest.mark.parametrize("sid", ["fig7.6", "fig7.8"])
def test_the_pendulum_is_held_up_and_q_reaches_the_reference(sid: str) -> None:
    """ "θ はほぼ真上に保たれ": and, without sensor errors, q reaches r_f (7.32)."""
    run = sims.run(sid, max_points=None)
    assert run.metrics["stable"] is True and run.diverged_at is None
    assert run.design["theta_max_abs"] < np.radians(1.0)
    assert abs(run.metrics["steady_state_error"]) < 1e-4 * 0.15


def test_the_linearization_is_the_nonlinear_run_at_small_angles() -> None:  # (7.3)
    nonlinear = sims.run("fig7.6", max_points=None)
    linear = sims.run("fig7.6", linear=True, max_points=None)
    q_n, q_l = nonlinear.signals["q"], linear.signals["q"]
    assert np.max(np.abs(q_n - q_l)) < 1e-3 * 0.15


def test_without_integral_action_the_theta_offset_leaves_an_error() -> None:  # ch. 7.3
    ideal = sims.run("fig7.6")
    apparatus = sims.run("fig7.6", plant={"preset": "apparatus"})
    assert abs(ideal.metrics["steady_state_error"]) < 1e-6
    assert abs(apparatus.metrics["steady_state_error"]) > 0.01 * 0.15
    # and a θ offset alone does it: the offset of q is about the static gain times L·δ
    offset_only = sims.run("fig7.6", plant={"theta_offset": 0.005})
    assert abs(offset_only.metrics["steady_state_error"]) > 0.01 * 0.15


def test_a_fourth_pole_nearer_0_is_more_fragile_on_the_apparatus() -> None:  # ch. 7.3
    """Method (2): moving the 4th pole towards 0 makes q more oscillatory under the
    apparatus' θ offset and resolution, and near 0 the apparatus loop is lost, while the
    ideal model stays stable and without overshoot."""
    overshoot = {}
    for fraction in (0.2, 0.1, 0.05):
        poles = [-5.0, -5.0, -W, -fraction * W]
        ideal = sims.run("fig7.8", poles=poles, duration=80.0)
        real = sims.run("fig7.8", poles=poles, duration=80.0, plant={"preset": "apparatus"})
        assert ideal.metrics["stable"] and ideal.metrics["overshoot_pct"] < 0.5
        assert real.metrics["stable"]
        overshoot[fraction] = real.metrics["overshoot_pct"]
    assert overshoot[0.2] < overshoot[0.1] < overshoot[0.05]
    near_zero = sims.run("fig7.8", poles=[-5.0, -5.0, -W, -0.01 * W], duration=80.0,
                         plant={"preset": "apparatus"})
    assert near_zero.metrics["stable"] is False and near_zero.diverged_at is not None


def test_a_right_half_plane_pole_is_a_result_not_an_error() -> None:
    run = sims.run("fig7.6", poles=[-5.0, -5.0, -W, 0.5])
    assert run.metrics["stable"] is False
    assert run.diverged_at is not None and run.diverged_at < run.duration


def test_bad_poles_are_refused_naming_the_field() -> None:
    with pytest.raises(sims.ParamError) as err:
        sims.run("fig7.6", poles=[-5.0, -5.0, [-1.0, 2.0], -3.0])
    (e,) = err.value.errors
    assert e["field"] == "poles" and "conjugate" in e["msg"]
    with pytest.raises(sims.ParamError) as err:
        sims.run("fig7.6", observer_poles=[-6.0])
    assert err.value.errors[0]["field"] == "observer_poles"


def test_a_pole_at_0_is_refused_naming_the_field() -> None:  # (7.32): no v_0 reaches r_f
    with pytest.raises(sims.ParamError) as err:
        sims.run("fig7.6", poles=[-5.0, -5.0, -W, 0.0])
    (e,) = err.value.errors
    assert e["field"] == "poles" and "pole at 0" in e["msg"] and "when" in e["allowed"]
