"""Lecture ch. 3 facts: SIMC PI for the RC circuit, (3.10)–(3.18), figs. 3.4–3.8."""

import math

import control
import numpy as np
import pytest

from sims import run

FAST = {"max_points": None}
DT = 0.1
DESIGN_PLANT = {"plant_model": "half_rule", "dead_time": "pade1"}  # plant = design model
k, T, L = 0.983, 3.275, 2.065  # (3.14), (3.16)


def _independent_open_loop(K_P, T_I, k=k, T=T, L=L):
    """L(s) of exercise 3 built from python-control's own Padé."""
    num, den = control.pade(L, 1)
    return (control.tf([K_P * T_I, K_P], [T_I, 0]) * control.tf([k], [T, 1])
            * control.tf(num, den))


def test_lecture_gains_and_margins():  # (3.17), (3.18)
    d = run("fig3.4", max_points=10).design
    assert round(d["K_P"], 3) == 0.807
    assert d["T_I"] == pytest.approx(3.275)  # = T, printed 3.28 (3.275 rounded half up)
    assert abs(d["T_I"] - 3.28) <= 0.005 + 1e-12
    assert d["T_c"] == pytest.approx(2.065)
    assert round(d["omega_P"], 3) == 0.242
    assert round(d["phi_M_deg"], 1) == 61.9
    assert round(d["omega_Q"], 3) == 0.969
    assert round(d["G_M"], 3) == 4.0
    assert d["margins"]["gain_margin"] == pytest.approx(d["G_M"])


@pytest.mark.parametrize("T_c", [0.5, 1.0, 2.065, 4.0, 8.0])
@pytest.mark.parametrize("rule", ["simc", "imc"])
def test_simc_formulas(T_c, rule):  # (3.11), (3.12)
    d = run("fig3.4", T_c=T_c, T_I_rule=rule, max_points=10).design
    assert d["K_P"] == pytest.approx(T / (k * (T_c + L)))
    expected_TI = T if rule == "imc" else min(T, 4 * (T_c + L))
    assert d["T_I"] == pytest.approx(expected_TI)


def test_simc_integral_time_rule_bites_for_a_slow_plant():  # (3.12)
    # T = 20 + 0.25 = 20.25, L = 0.2 + 0.25 = 0.45: 4(T_c + L) = 3.8 < T
    kw = {"T1": 20.0, "T2": 0.5, "L0": 0.2, "T_c": 0.5, "max_points": 10}
    simc = run("fig3.4", T_I_rule="simc", **kw).design
    imc = run("fig3.4", T_I_rule="imc", **kw).design
    assert simc["T_I"] == pytest.approx(4 * (0.5 + 0.45))
    assert imc["T_I"] == pytest.approx(20.25)
    assert simc["K_P"] == pytest.approx(imc["K_P"])


@pytest.mark.parametrize("T_c", [0.5, 1.0, 2.065, 4.0, 8.0])
def test_margins_follow_the_formula(T_c):  # (3.18), exercise 3
    d = run("fig3.4", T_c=T_c, max_points=10).design
    # with T_I = T the PI zero cancels the lag: L(s) = Padé_1(L)/((T_c + L)s), so
    # ω_Q = 2/L, G_M = 2(T_c + L)/L, ω_P = 1/(T_c + L), φ_M = 90° - 2 atan(ω_P L/2)
    assert d["T_I"] == pytest.approx(T)
    assert d["omega_Q"] == pytest.approx(2 / L, rel=1e-6)
    assert d["G_M"] == pytest.approx(2 * (T_c + L) / L, rel=1e-6)
    assert d["omega_P"] == pytest.approx(1 / (T_c + L), rel=1e-6)
    assert d["phi_M_deg"] == pytest.approx(
        90 - 2 * math.degrees(math.atan(L / (2 * (T_c + L)))), rel=1e-6)
    # and python-control, from its own Padé, agrees
    gm, pm, _, w_pc, w_gc, _ = control.stability_margins(
        _independent_open_loop(d["K_P"], d["T_I"]))
    assert (d["G_M"], d["phi_M_deg"], d["omega_Q"], d["omega_P"]) == (
        pytest.approx(gm), pytest.approx(pm), pytest.approx(w_pc), pytest.approx(w_gc))


def test_margins_grow_with_T_c():  # ch. 3.2: larger T_c, more robust, slower
    ds = [run("fig3.4", T_c=T_c, max_points=10).design for T_c in (1.0, 2.065, 4.0)]
    assert ds[0]["G_M"] < ds[1]["G_M"] < ds[2]["G_M"]
    assert ds[0]["phi_M_deg"] < ds[1]["phi_M_deg"] < ds[2]["phi_M_deg"]
    assert ds[0]["omega_P"] > ds[1]["omega_P"] > ds[2]["omega_P"]


@pytest.mark.parametrize("T_c", [1.0, 2.065, 4.0])
def test_closed_loop_poles_and_simulation(T_c):
    r = run("fig3.4", T_c=T_c, **DESIGN_PLANT, **FAST)
    d = r.design
    closed = control.feedback(_independent_open_loop(d["K_P"], d["T_I"]), 1)
    got = np.sort_complex(np.array([complex(a, b) for a, b in d["closed_loop_poles"]]))
    assert got == pytest.approx(np.sort_complex(closed.poles()), abs=1e-8)
    _, yc = control.step_response(closed, r.t)
    err = np.max(np.abs(r.signals["y"] - yc))
    # sampled PI (held u, forward-Euler integral) vs the continuous loop: below what y
    # moves in one sample at its fastest
    slope = np.max(np.abs(np.diff(yc))) / DT
    assert err < slope * DT
    assert err < 0.03


def test_frequency_data_marks_the_margins():  # exercise 3
    r = run("fig3.4", max_points=10)
    f = r.frequency
    assert {"omega", "magnitude_db", "phase_deg", "re", "im", "margins"} <= set(f)
    w, mag, ph = (np.asarray(f[k]) for k in ("omega", "magnitude_db", "phase_deg"))
    m = f["margins"]
    assert np.interp(m["w_gain_crossover"], w, mag) == pytest.approx(0.0, abs=0.05)
    assert np.interp(m["w_phase_crossover"], w, ph) == pytest.approx(-180.0, abs=0.5)
    assert np.interp(m["w_phase_crossover"], w, mag) == pytest.approx(
        -20 * math.log10(m["gain_margin"]), abs=0.05)


def test_fig_3_4_converges_with_moderate_overshoot():  # fig. 3.4
    r = run("fig3.4")
    assert abs(r.metrics["steady_state_error"]) < 1e-3
    assert r.metrics["overshoot_pct"] < 12.0
    assert r.metrics["stable"]
    # u starts at K_P r_f (proportional kick) and ends at r_f/k
    u = np.asarray(run("fig3.4", **FAST).signals["u"])
    assert u[0] == pytest.approx(0.807 * 1.0, abs=1e-3)
    assert u[-1] == pytest.approx(1 / 0.983, abs=2e-3)


def test_smaller_T_c_is_faster_and_more_oscillatory():  # ch. 3.2
    fast, slow = run("fig3.4", T_c=1.0), run("fig3.4", T_c=4.0)
    assert fast.metrics["overshoot_pct"] > slow.metrics["overshoot_pct"]
    assert fast.metrics["rise_time"] < slow.metrics["rise_time"]


@pytest.mark.parametrize("kind", ["output", "input"])
def test_fig_3_7_disturbance_is_rejected(kind):  # figs. 3.7, 3.8
    r = run("fig3.7", disturbance_type=kind, **FAST)
    t, y, u = r.t, r.signals["y"], r.signals["u"]
    assert abs(y[-1] - 1.0) < 2e-3  # integral action
    # u settles where it cancels d: G_d = 1 → u = (r_f - d)/k; G_d = G → u = r_f/k - d
    expected_u = (1.0 - 0.5) / 0.983 if kind == "output" else 1 / 0.983 - 0.5
    assert u[-1] == pytest.approx(expected_u, abs=3e-3)
    before = y[(t > 25) & (t < 30 - 1e-9)]
    assert np.all(np.abs(before - 1.0) < 5e-3)


def test_output_and_input_disturbances_differ():  # fig. 3.6
    out = run("fig3.7", disturbance_type="output", **FAST)
    inp = run("fig3.7", disturbance_type="input", **FAST)
    t = out.t
    i30 = int(round(30 / DT))
    # the output disturbance shows at once; the input one only after the dead time L_0
    assert out.signals["y"][i30] - out.signals["y"][i30 - 1] == pytest.approx(0.5, abs=1e-3)
    window = (t >= 30) & (t <= 31 + 1e-9)
    base = run("fig3.4", duration=60.0, **FAST).signals["y"]
    assert np.max(np.abs(inp.signals["y"][window] - base[window])) < 1e-12
    assert np.max(out.signals["y"]) > np.max(inp.signals["y"]) + 0.1
    assert np.max(np.abs(out.signals["y"] - inp.signals["y"])) > 0.1
