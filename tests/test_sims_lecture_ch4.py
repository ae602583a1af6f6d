"""Lecture ch. 4 facts: drive identification and velocity feedback."""

import numpy as np
import pytest

from sims import get_scenario, run
from sims.design import cart as cart_design
from sims.plants import cart


def test_K_a_is_0_744():  # (4.15)
    assert round(cart_design.velocity_feedback(35, 0.083).gains["K_a"], 3) == 0.744
    assert round(run("fig4.12", max_points=10).design["K_a"], 3) == 0.744


@pytest.mark.parametrize("F_v,k", [(10.0, 0.083), (35.0, 0.2), (100.0, 0.05)])
def test_K_a_follows_the_formula_for_other_values(F_v, k):
    r = run("fig4.14", F_v=F_v, k=k, max_points=10)
    assert r.design["K_a"] == pytest.approx(F_v * k / (1 + F_v * k))
    # whatever F_v and k, the compensated cart integrates v_0: y = 0.03 t (4.17)-(4.19)
    assert r.signals["y"][-1] == pytest.approx(0.03 * 10.0, rel=1e-9)


def test_encoder_resolution_exercise_4_3():
    assert round(cart.encoder_resolution() * 1e3, 5) == 0.00171  # mm


def test_fig4_7_ideal_drive_is_k_times_u():
    r = run("fig4.7", max_points=None)
    assert np.max(np.abs(r.signals["ydot"][1:] - r.signals["ku"][:-1])) < 1e-9


def test_fig4_7_apparatus_stops_inside_dead_zone():
    r = run("fig4.7", plant={"preset": "apparatus"}, max_points=None)
    u, ydot = r.signals["u"], r.signals["ydot"]
    inside = np.abs(u[:-1]) < 0.1 - 1e-3
    assert np.all(np.abs(ydot[1:][inside]) < 2e-3)  # within one encoder count per Δt
    assert get_scenario("fig4.7").presets["apparatus"]()["dead_zone"] == 0.1


def test_fig4_12_velocity_tracks_v0_and_compensation_raises_low_speed_voltage():
    ideal = run("fig4.12", max_points=None)
    assert np.max(np.abs(ideal.signals["ydot"][1:] - ideal.signals["v0"][:-1])) < 1e-9
    r = run("fig4.13", plant={"preset": "apparatus"}, max_points=None)
    v0, abs_u, abs_u_open = r.signals["v0"], r.signals["abs_u"], r.signals["abs_u_open"]
    slow = (np.abs(v0) > 1e-4) & (np.abs(v0) < 0.005)
    # fig. 4.13: with compensation the driver gets a higher voltage at low speed
    assert np.all(abs_u[slow] > abs_u_open[slow])
    # and the velocity still follows v_0 far better than the uncompensated drive
    drive = run("fig4.7", plant={"preset": "apparatus"}, max_points=None)
    err_comp = np.max(np.abs(r.signals["ydot"][1:] - v0[:-1]))
    err_open = np.max(np.abs(drive.signals["ydot"][1:] - drive.signals["ku"][:-1]))
    assert err_comp < 0.5 * err_open


def test_fig4_16_crossover_is_the_bandwidth():
    r = run("fig4.16")
    assert r.metrics["condition_4_23"] is True
    assert r.metrics["w_gain_crossover"] == pytest.approx(35 * 0.083, rel=0.05)
    r2 = run("fig4.16", omega_b=1.0, T_1=5.0, T_2=0.1)
    assert r2.metrics["w_gain_crossover"] == pytest.approx(1.0, rel=0.05)
    mag = r.frequency["magnitude_db"]
    pi_lpf, const = mag["F_v(s)k/s"], mag["F_v k/s (F_v const)"]
    assert pi_lpf[0] > const[0] + 10  # more gain at low frequency
    assert pi_lpf[-1] < const[-1] - 10  # less at high frequency


def test_fig4_7_identifies_k_and_the_dead_zone_from_the_record():  # (4.6), (4.7)
    ideal = run("fig4.7", max_points=10)
    assert ideal.design["k_identified"] == pytest.approx(0.083, rel=1e-4)
    assert ideal.design["dead_zone_identified"] < 0.01  # the motor never stands still
    app = run("fig4.7", plant={"preset": "apparatus"}, max_points=10)
    # the encoder (0.00171 mm) does not tick for the first ≈20 ms after the motor starts:
    # the stop reads a few mV above the dead zone
    assert 0.1 <= app.design["dead_zone_identified"] < 0.1 + 5e-3
    # the twin's dead zone shifts the characteristic, so the least-squares k drops
    assert app.design["k_identified"] < 0.075
    wide = run("fig4.7", plant={"dead_zone": 0.2}, max_points=10)
    assert wide.design["dead_zone_identified"] == pytest.approx(0.2, abs=2e-4)  # no encoder
