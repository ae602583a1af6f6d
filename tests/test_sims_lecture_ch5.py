"""Lecture ch. 5 facts: P, PI, IP, windup and IMC on the compensated cart."""

import math

import numpy as np
import pytest

from sims import run

FAST = {"max_points": None}


def _first_step(r, T_window):
    t, y = np.asarray(r.t), np.asarray(r.signals["y"])
    sel = t <= T_window
    return t[sel], y[sel]


@pytest.mark.parametrize("T", [0.2, 0.5, 1.5])
def test_p_control_is_first_order_with_pole_minus_1_over_T(T):  # (5.3), (5.4)
    r = run("fig5.3", T=T, omega=0.05, duration=12 * T, **FAST)
    assert r.design["F_1"] == pytest.approx(1 / T)
    assert r.design["closed_loop_poles"] == [[pytest.approx(-1 / T), 0.0]]
    t, y = _first_step(r, 10 * T)
    expected = 0.02 * (1 - np.exp(-(t - 0.001) / T))
    assert np.max(np.abs(y[1:] - expected[1:])) < 0.02 * 0.01


@pytest.mark.parametrize("T", [0.3, 0.5, 1.0])
def test_pi_overshoots_by_exp_minus_2(T):  # (5.11), (5.12)
    r = run("fig5.6", T=T, omega=math.pi / (12 * T), **FAST)
    assert r.design["F_0"] == pytest.approx(1 / T**2)
    assert r.design["F_1"] == pytest.approx(2 / T)
    assert r.design["zeros"] == [[pytest.approx(-1 / (2 * T)), 0.0]]
    # step response of (2Ts+1)/(Ts+1)^2 peaks at t = 2T with 1 + e^-2
    assert r.metrics["overshoot_pct"] == pytest.approx(100 * math.exp(-2), rel=0.01)


@pytest.mark.parametrize("T", [0.3, 0.5, 1.0])
def test_ip_is_critically_damped_second_order(T):  # (5.15), (5.16)
    r = run("fig5.8", T=T, omega=math.pi / (12 * T), **FAST)
    poles = r.design["closed_loop_poles"]
    assert all(p[0] == pytest.approx(-1 / T, rel=1e-6) for p in poles)
    assert r.metrics["overshoot_pct"] < 1e-6
    t, y = _first_step(r, 10 * T)
    expected = 0.02 * (1 - (1 + (t - 0.001) / T) * np.exp(-(t - 0.001) / T))
    assert np.max(np.abs(y[1:] - expected[1:])) < 0.02 * 0.01


def test_pi_overshoots_and_ip_does_not_at_lecture_values():  # figs. 5.6 vs 5.8
    assert run("fig5.6").metrics["overshoot_pct"] > 10
    assert run("fig5.8").metrics["overshoot_pct"] < 0.1


def test_windup_overshoot_only_with_the_integrator():  # figs. 5.10, 5.12, 5.14
    ip = run("fig5.10")
    assert ip.metrics["overshoot_pct"] > 10
    assert ip.metrics["saturated_fraction"] > 0.05
    assert run("fig5.12").metrics["overshoot_pct"] < 0.1
    imc = run("fig5.14")
    assert imc.metrics["overshoot_pct"] < 0.1
    # without the saturation the IP loop does not overshoot: the overshoot is windup
    assert run("fig5.10", saturate=False).metrics["overshoot_pct"] < 0.1


def test_imc_tracks_each_reference_level():  # fig. 5.14
    r = run("fig5.14")
    assert len(r.steps) >= 3
    for step in r.steps:
        assert abs(step["steady_state_error"]) < 1e-5
        assert step["overshoot_pct"] < 0.1
    assert r.metrics["max_abs_u"] == pytest.approx(0.015)


@pytest.mark.parametrize("T_f", [0.2, 1.0, 3.0])
def test_imc_linear_regime_is_C0_times_P(T_f):  # (5.22)-(5.24)
    T = 0.5
    r = run("fig5.14", T_f=T_f, a0=0.001, omega=math.pi / (15 * (T + T_f)), **FAST)
    assert r.metrics["saturated_fraction"] == 0.0
    poles = sorted(p[0] for p in r.design["closed_loop_poles"])
    assert poles == pytest.approx(sorted([-1 / T_f, -1 / T]))
    t, y = _first_step(r, 8 * (T + T_f))
    tt = t - 0.001
    if abs(T_f - T) < 1e-9:
        s = 1 - (1 + tt / T) * np.exp(-tt / T)
    else:
        s = 1 - (T_f * np.exp(-tt / T_f) - T * np.exp(-tt / T)) / (T_f - T)
    assert np.max(np.abs(y[1:] - 0.001 * s[1:])) < 0.001 * 0.01


def test_apparatus_preset_reproduces_the_experimental_offsets():
    p = run("fig5.3", plant={"preset": "apparatus"})
    offsets = [abs(s["steady_state_error"]) for s in p.steps]
    assert all(1.1e-3 < e < 1.5e-3 for e in offsets)  # "1.3 mm 程度" (fig. 5.3)
    for fid in ("fig5.6", "fig5.8"):
        r = run(fid, plant={"preset": "apparatus"})
        assert max(abs(s["steady_state_error"]) for s in r.steps) < 0.15e-3  # ≈0.1 mm
    sat_p = run("fig5.12", plant={"preset": "apparatus"})
    assert abs(sat_p.metrics["steady_state_error"]) > 1e-3  # offset remains (fig. 5.12)
    imc = run("fig5.14", plant={"preset": "apparatus"})
    assert abs(imc.metrics["steady_state_error"]) < 0.15e-3


def test_destabilizing_choice_is_simulated_not_raised():
    r = run("fig5.3", T=1e-4, max_points=100)
    assert r.metrics["stable"] is False
    assert r.diverged_at is not None
    d = r.to_dict()
    assert d["metrics"]["stable"] is False and d["diverged_at"] == r.diverged_at


def test_sampled_loop_poles_reported_inside_unit_circle():
    r = run("fig5.14", max_points=10)
    zs = r.design["sampled_closed_loop_poles"]
    assert zs and all(math.hypot(*z) < 1 for z in zs)
    assert r.metrics["stable"] is True


def test_reference_is_the_lecture_design():
    r = run("fig5.14", T_f=2.0, with_reference=True, max_points=200)
    assert r.reference is not None
    assert r.reference.params["T_f"] == 0.5
    assert r.params["T_f"] == 2.0
    assert not np.allclose(r.signals["y"], r.reference.signals["y"])


def test_python_use_without_server():
    from sims import run as run_again
    r = run_again("fig5.14", T_f=0.3)
    assert r.params["T_f"] == 0.3 and r.metrics["stable"]
