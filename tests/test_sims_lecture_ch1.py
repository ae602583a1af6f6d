"""Lecture ch. 1 facts: RC circuit step responses, (1.1)–(1.12)."""

import math

import control
import numpy as np
import pytest

from sims import run
from sims.plants import rc
from sims.plants.delay import pade_state_space, pade_tf

FAST = {"max_points": None}


def _normalized(num, den):
    """Coefficients scaled so that the constant term of the denominator is 1."""
    num, den = np.atleast_1d(np.squeeze(num)), np.atleast_1d(np.squeeze(den))
    return np.asarray(num, float) / den[-1], np.asarray(den, float) / den[-1]


def test_first_order_time_constant_is_RC():  # (1.1), ch. 1.1
    assert rc.first_order_time_constant(2.0, 1000.0) == pytest.approx(2.0)
    assert rc.first_order_time_constant(4.0, 500.0) == pytest.approx(2.0)


def test_lecture_nominal_second_order_uses_the_plus_root():  # (1.5)-(1.8), ch. 1.2
    T1, T2, alpha = rc.second_order_time_constants(2.0, 200.0, 1000.0, 10.0, "+")
    assert (round(T1, 2), round(T2, 2)) == (2.21, 1.81)
    assert alpha == pytest.approx(1.1051, abs=1e-4)
    # the minus root only swaps T_1 and T_2
    T1m, T2m, alpha_m = rc.second_order_time_constants(2.0, 200.0, 1000.0, 10.0, "-")
    assert (T1m, T2m) == (pytest.approx(T2), pytest.approx(T1))
    # both roots solve (1.6)
    T11, T22, T12 = 2.0, 2.0, 0.02
    for a in (alpha, alpha_m):
        assert T11 * a**2 - (T11 + T22 + T12) * a + T22 == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("R1,R2,C1,C2", [(2.0, 200.0, 1000.0, 10.0), (2.0, 2.0, 1000.0, 1000.0),
                                         (10.0, 1.0, 47.0, 2200.0)])
def test_T1_T2_reproduce_the_coefficients_of_1_3(R1, R2, C1, C2):  # (1.3) = (1.4)
    T11, T22, T12 = R1 * C1 * 1e-3, R2 * C2 * 1e-3, R1 * C2 * 1e-3
    T1, T2, _ = rc.second_order_time_constants(R1, R2, C1, C2)
    assert T1 * T2 == pytest.approx(T11 * T22)
    assert T1 + T2 == pytest.approx(T11 + T22 + T12)
    assert T1 >= T2


def test_exercise_1_4():  # R1 = R2 = 2 kΩ, C1 = C2 = 1000 µF
    T1, T2, _ = rc.second_order_time_constants(2.0, 2.0, 1000.0, 1000.0)
    assert T1 == pytest.approx(3 + math.sqrt(5), abs=1e-12)  # 5.236
    assert T2 == pytest.approx(3 - math.sqrt(5), abs=1e-12)  # 0.764
    assert (round(T1, 3), round(T2, 3)) == (5.236, 0.764)


def test_circuit_node_equations_are_1_3_and_the_load_lowers_the_gain():
    A, B, C = rc.circuit_state_space((2.0, 200.0), (1000.0, 10.0))
    num, den = control.ss2tf(A, B, C, 0.0).num[0][0], control.ss2tf(A, B, C, 0.0).den[0][0]
    num, den = _normalized(num, den)
    assert den == pytest.approx([2.0 * 2.0, 2.0 + 2.0 + 0.02, 1.0])
    assert num[-1] == pytest.approx(1.0)
    A, B, C = rc.circuit_state_space((2.0,), (1000.0,), R_in=140.0)
    gain = float(-(C @ np.linalg.solve(A, B))[0, 0])
    assert gain == pytest.approx(140.0 / 142.0)


def test_fig_1_2_nominal_and_fitted_step_responses():  # (1.1), (1.2)
    r = run("fig1.2", **FAST)
    t = r.t
    # ZOH of a held step is exact: the samples are the continuous step response
    assert np.max(np.abs(r.signals["e_o"] - (1 - np.exp(-t / 2.0)))) < 1e-9
    assert np.max(np.abs(r.signals["e_o_fit"] - 0.986 * (1 - np.exp(-t / 2.2)))) < 1e-9
    assert r.design["T"] == pytest.approx(2.0)
    # the curves differ (as in fig. 1.2) by several per cent
    assert np.max(np.abs(r.signals["e_o"] - r.signals["e_o_fit"])) > 0.02


def test_fig_1_2_apparatus_preset_explains_the_fitted_model():
    r = run("fig1.2", plant={"preset": "apparatus"}, **FAST)
    assert np.max(np.abs(r.signals["e_o"] - r.signals["e_o_fit"])) < 1e-9
    R_in, c_dev = rc.fit_first_order_load()
    assert abs(c_dev) <= rc.C_TOLERANCE_PCT  # within the electrolytic's ±20 %
    assert R_in == pytest.approx(0.986 * 2 / 0.014)
    # the ADC floors to a multiple of 3.3/4096 V, within one count below the voltage
    meas, true = r.signals["e_o_meas"], r.signals["e_o"]
    assert np.all(true - meas >= -1e-12) and np.all(true - meas < rc.ADC_LSB)
    assert np.allclose(meas / rc.ADC_LSB, np.round(meas / rc.ADC_LSB), atol=1e-6)


def test_fig_1_4_circuit_is_the_nominal_second_order_lag():  # (1.4), (1.9)
    r = run("fig1.4", **FAST)
    T1, T2 = r.design["T1"], r.design["T2"]
    assert (round(T1, 2), round(T2, 2)) == (2.21, 1.81)
    t = r.t
    _, y = control.step_response(control.tf([1.0], np.polymul([T1, 1], [T2, 1])), t)
    assert np.max(np.abs(r.signals["e_o"] - y)) < 1e-9
    _, yf = control.step_response(control.tf([0.983], np.polymul([2.21, 1], [2.13, 1])), t)
    assert np.max(np.abs(r.signals["e_o_fit"] - yf)) < 1e-9


def test_fig_1_4_component_deviation_changes_the_response():
    base = run("fig1.4", **FAST).signals["e_o"]
    slow = run("fig1.4", plant={"C1_dev_pct": 20.0}, **FAST).signals["e_o"]
    assert np.all(slow[1:] < base[1:])


def test_fig_1_5_true_delay_is_exactly_zero_before_L_and_close_to_pade():  # fig. 1.5
    r = run("fig1.5", **FAST)
    assert r.design["N"] == 10
    t, y, yp = r.t, r.signals["y"], r.signals["y_pade1"]
    assert np.all(y[t <= 1.0 + 1e-9] == 0.0)
    assert y[t > 1.0 + 1e-9][0] > 0.0
    # "両者はほぼ重なっている": the only visible difference is the Padé model's initial
    # undershoot (the all-pass (1 - Ls/2)/(1 + Ls/2) starts at -1), which the lags of
    # (1.9) filter down to about 1.2 % of the 1 V step; 2 % is less than a line width
    diff = np.max(np.abs(y - yp))
    assert 0.005 < diff < 0.02
    assert np.min(yp) < 0.0  # the undershoot is there
    # and the responses agree after the transient
    assert abs(y[-1] - yp[-1]) < 1e-3


def test_fig_1_5_second_order_pade_is_closer_to_the_true_delay():  # (1.12)
    true = run("fig1.5", **FAST).signals["y"]
    p1 = run("fig1.5", dead_time="pade1", **FAST).signals["y"]
    p2 = run("fig1.5", dead_time="pade2", **FAST).signals["y"]
    assert np.max(np.abs(p2 - true)) < np.max(np.abs(p1 - true))
    assert np.max(np.abs(p1 - run("fig1.5", **FAST).signals["y_pade1"])) < 1e-12


@pytest.mark.parametrize("L", [0.5, 1.0, 2.065])
@pytest.mark.parametrize("order", [1, 2])
def test_pade_forms_match_python_control(L, order):  # (1.11), (1.12)
    num, den = _normalized(*pade_tf(L, order))
    cnum, cden = _normalized(*control.pade(L, order))
    assert num == pytest.approx(cnum)
    assert den == pytest.approx(cden)
    A, B, C, D = pade_state_space(L, order)
    g = control.ss2tf(A, B, C, D)
    snum, sden = _normalized(g.num[0][0], g.den[0][0])
    assert snum == pytest.approx(cnum)
    assert sden == pytest.approx(cden)


def test_plant_with_pade_is_the_series_connection():
    A, B, C = rc.with_dead_time(*rc.lag2_state_space(0.983, 2.21, 2.13), 1.0, "pade1")
    g = control.ss2tf(A, B, C, 0.0)
    ref = control.tf([0.983], np.polymul([2.21, 1], [2.13, 1])) * control.tf(*pade_tf(1.0, 1))
    w = np.array([0.05, 0.3, 1.0, 3.0])
    assert np.allclose(g(1j * w), ref(1j * w))


def test_input_limit_clips_the_applied_voltage():
    r = run("fig1.5", plant={"u_max": 0.5}, duration=40.0, **FAST)
    assert r.signals["y"][-1] == pytest.approx(0.983 * 0.5, rel=1e-3)
    assert run("fig1.5", duration=40.0, **FAST).signals["y"][-1] == pytest.approx(0.983,
                                                                                  rel=1e-3)


def test_fig_1_2_identification_reads_1_2_off_the_apparatus_record():  # (1.2)
    r = run("fig1.2", plant={"preset": "apparatus"}, **FAST)
    # final value and 63 % time of the ADC record (counts taken at their midpoint)
    assert round(r.design["k_identified"], 3) == 0.986
    assert round(r.design["T_identified"], 1) == 2.2
    # the ideal circuit is the nominal 1/(2s+1): its record reads k = 1, T = 2
    ideal = run("fig1.2", **FAST)
    assert ideal.design["k_identified"] == pytest.approx(1 - math.exp(-10), abs=1e-3)
    assert ideal.design["T_identified"] == pytest.approx(2.0, abs=0.02)
    # without the half-count correction the truncating ADC reads one count low
    y = r.signals["e_o_meas"]
    assert np.mean(y[-len(y) // 50:]) < r.design["k_identified"] - 0.4 * rc.ADC_LSB


def test_fig_1_5_overlap_is_measured():
    r = run("fig1.5", **FAST)
    gap = np.max(np.abs(r.signals["y"] - r.signals["y_pade1"]))
    assert r.design["max_gap_pade1"] == pytest.approx(gap)
    assert run("fig1.5", dead_time="pade1", **FAST).design["max_gap_pade1"] < 1e-12
