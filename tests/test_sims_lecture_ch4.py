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
    """The apparatus's motor stops below about 0.1 V ("|u| < 0.1 V でモータが止まる") and
    starts again only above its breakaway (static friction, ch. 5's fit)."""
    r = run("fig4.7", plant={"preset": "apparatus"}, max_points=None)
    u, ydot = r.signals["u"], r.signals["ydot"]
    inside = np.abs(u[:-1]) < 0.09  # the motor's 5 ms lag: it stops just below 0.1 V
    assert np.all(np.abs(ydot[1:][inside]) < 2e-3)  # within one encoder count per Δt
    preset = get_scenario("fig4.7").presets["apparatus"]()
    rising = (np.abs(u[:-1]) < preset["dead_zone"] - 1e-3) & (np.abs(u[1:]) > np.abs(u[:-1]))
    assert np.all(np.abs(ydot[1:][rising]) < 2e-3)  # at rest until the breakaway
    assert preset["dead_zone"] > 0.12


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
    # the running motor (5 ms lag) comes to rest a few mV below its static 0.1 V
    assert 0.09 < app.design["dead_zone_identified"] < 0.1
    # the friction stops it around the zero crossings, so least squares reads less than
    # its running gain: the fitted k_true makes that reading the lecture's 0.083
    assert app.design["k_identified"] == pytest.approx(0.083, abs=1e-6)
    assert app.design["k_true"] > app.design["k_identified"]
    # a plain dead zone: starts and stops at the same |u|
    wide = run("fig4.7", plant={"dead_zone": 0.2}, max_points=10)
    assert wide.design["dead_zone_identified"] == pytest.approx(0.2, abs=2e-4)  # no encoder
    assert wide.design["k_identified"] < 0.05  # the shifted characteristic: a smaller k


def test_fig4_13_velocity_feedback_shortens_the_stops():
    """Fig. 4.13: "モータが止まる時間が短くなっている" — on the apparatus (static friction)
    the compensated cart stands still for a fraction of the uncompensated drive's time under
    fig. 4.7's input; the ideal drive never stands still."""
    app = run("fig4.12", plant={"preset": "apparatus"}, max_points=10).design
    assert 0.0 < app["stopped_fraction"] < 0.5 * app["stopped_fraction_open"]
    assert app["stopped_fraction_open"] > 0.1  # about a sixth of fig. 4.7's record
    ideal = run("fig4.12", max_points=10).design
    assert ideal["stopped_fraction"] == ideal["stopped_fraction_open"] == 0.0
