"""Lecture ch. 14 facts: leaky tank k/(Ts+1) (14.28) + dead time, mode decomposition
(14.11)/(14.16) in the modified IMC, SIMC PI (14.31) with anti-windup, the Torricelli model
behind (12.5) and exercise 12.1."""

import math
import warnings

import numpy as np
import pytest

from sims import run
from sims.design import calibration as cal
from sims.plants import tank, tank_fit
from sims.scenarios import tank_loops

FAST = {"max_points": None}
DT = 1.0


def _X_closed_form(T, L):  # (14.11)
    X2 = 12 * L / (12 * T**2 - 6 * T * L + L**2)
    return [12 * T / L**2 * X2, X2]


@pytest.mark.parametrize("p1,T,L", [(-0.015, 230.0, 50.0), (-0.03, 100.0, 20.0),
                                    (-0.01, 500.0, 80.0)])
def test_mode_decomposition_by_14_11_and_14_16(p1, T, L):
    r = run("fig14.6", p1=p1, T=T, L=L, duration=20.0, **FAST)
    d = r.design
    X = _X_closed_form(T, L)
    assert d["X"] == pytest.approx(X, rel=1e-9)
    assert d["F_1"] == pytest.approx((1 + T * p1) / (1 + T * X[1]), rel=1e-9)  # (14.16)
    assert d["B_tilde"] == pytest.approx([1 / T + X[1], 0.0, 1.0], rel=1e-9)  # (14.14)
    k = 0.2267
    assert d["C_tilde"] == pytest.approx([k, -k * X[0], -k * X[1]], rel=1e-9)  # (14.15)
    key = lambda z: (round(z.real, 9), z.imag)  # noqa: E731
    poles = sorted((complex(*q) for q in d["closed_loop_poles"]), key=key)
    expected = sorted([complex(p1), *np.roots([L**2, 6 * L, 12])], key=key)
    assert np.allclose(poles, expected, atol=1e-9)
    assert d["v_0"] == pytest.approx(0.02 / d["T_y_v0_0"])


def test_sampled_loop_keeps_the_pade_poles_and_places_z1():
    r = run("fig14.6", duration=20.0, **FAST)
    z = np.array([complex(*p) for p in r.design["sampled_closed_loop_poles"]])
    for s in np.roots([50.0**2, 6 * 50.0, 12]):
        assert np.min(np.abs(z - np.exp(s * DT))) < 1e-5
    assert np.min(np.abs(z - np.exp(-0.015 * DT))) < 2e-4  # z_1 at p_1, sampled
    assert r.metrics["stable"]


def test_fig14_6_no_overshoot_although_v_saturates():
    r = run("fig14.6", **FAST)
    m = r.metrics
    assert m["overshoot_pct"] < 0.5
    assert m["saturated_fraction"] > 0.02
    assert m["max_abs_u"] == pytest.approx(0.2)
    assert abs(m["steady_state_error"]) < 1e-4


def test_fig14_8_modified_imc_reduces_the_undershoot():
    r = run("fig14.8", **FAST)
    d = r.design
    assert d["undershoot_imc"] > 0.003
    assert d["undershoot_modified"] < 0.6 * d["undershoot_imc"]
    wide = run("fig14.8", e_max=0.1, **FAST)
    assert wide.design["undershoot_modified"] == pytest.approx(d["undershoot_imc"], rel=1e-6)


@pytest.mark.parametrize("k,T,L,T_c", [(0.2267, 230.0, 50.0, 50.0), (0.5, 100.0, 20.0, 20.0),
                                       (0.1, 1000.0, 30.0, 10.0)])
def test_simc_pi_by_14_31(k, T, L, T_c):
    r = run("fig14.11", k=k, T=T, L=L, T_c=T_c, duration=20.0, **FAST)
    assert r.design["K_P"] == pytest.approx(T / (k * (T_c + L)), rel=1e-12)
    assert r.design["T_I"] == pytest.approx(min(T, 4 * (T_c + L)), rel=1e-12)
    assert r.design["T_t"] == 40.0


def test_fig14_11_small_overshoot_and_convergence():
    r = run("fig14.11", **FAST)
    assert r.metrics["overshoot_pct"] < 5.0
    assert r.metrics["saturated_fraction"] > 0.02
    assert abs(r.metrics["steady_state_error"]) < 5e-4
    assert r.design["margins"]["phase_margin_deg"] > 30
    windup = run("fig14.11", anti_windup=False, **FAST)
    assert windup.metrics["overshoot_pct"] > r.metrics["overshoot_pct"] + 5.0


def test_fig14_13_pi_undershoots_a_little_more_than_the_modified_imc():
    r = run("fig14.13", **FAST)
    d = r.design
    assert d["undershoot_imc"] < d["undershoot_main"] < 4 * d["undershoot_imc"]
    imc = run("fig14.8", **FAST)
    assert d["undershoot_imc"] == pytest.approx(imc.design["undershoot_modified"], rel=1e-9)


def test_a_pour_spreads_the_same_volume_and_one_sample_is_the_pulse():
    n, dt = 100, 1.0
    pulse = tank.injection(n, dt, 0.02, 10.0)
    assert np.array_equal(tank_loops.pour(n, dt, 0.02, 10.0), pulse)
    assert np.array_equal(tank_loops.pour(n, dt, 0.02, 10.0, over=dt), pulse)
    d = tank_loops.pour(n, dt, 0.02, 10.0, over=30.0)
    assert np.count_nonzero(d[:, 1]) == 30 and d[10, 1] == d[39, 1] > 0.0
    assert d[:, 1].sum() * dt == pytest.approx(0.02, rel=1e-12)  # the whole volume
    assert not tank_loops.pour(n, dt, 0.0, 10.0, over=30.0).any()
    default = run("fig14.13", **FAST).design
    assert run("fig14.13", t_pour=1.0, **FAST).design == default  # the default: one sample


def _ratio(plant=None, **params):
    d = run("fig14.13", plant=plant or {}, **params, **FAST).design
    return d["undershoot_main"], d["undershoot_imc"], d["undershoot_main"] / d["undershoot_imc"]


def test_fig14_13_known_gap_the_ratio_is_set_by_the_injection_size():
    """The numbers of ``pi_undershoot_little``'s known gap (ch14._LITTLE_GAP)."""
    pi, imc, q = _ratio()
    assert (round(pi * 1e3, 1), round(imc * 1e3, 1), round(q, 2)) == (5.5, 2.8, 1.97)
    r = run("fig14.13", **FAST)
    t, v = np.asarray(r.t), np.asarray(r.signals["v"])
    assert v[t >= 800.0].min() > -0.12  # the PI does not saturate after the injection
    # the PI's undershoot is proportional to the injection, the modified IMC's capped
    for size in (0.01, 0.025):
        pi_s, imc_s, _ = _ratio(d_size=size)
        assert pi_s / size == pytest.approx(pi / 0.02, rel=0.01)
        assert 0.0024 <= imc_s <= 0.0029
    assert round(pi / 0.02, 2) == 0.27
    # ≤ 1.5 only for an injection of ≈1.4 cm (Torricelli: ≈1.5 cm) or e_max ≈ 0.007 m
    assert _ratio(d_size=0.014)[2] <= 1.5 < _ratio(d_size=0.0145)[2]
    torricelli = {"model": "torricelli", "f": tank_fit.fitted()["f_true"]}
    assert _ratio(torricelli, d_size=0.015)[2] <= 1.5 < _ratio(torricelli, d_size=0.0155)[2]
    assert _ratio(e_max=0.007)[2] <= 1.5 < _ratio(e_max=0.0068)[2]
    # what the text leaves open does not close the gap
    assert round(_ratio(t_pour=30.0)[2], 2) == 1.91
    assert round(_ratio(torricelli)[2], 2) == 1.89
    assert round(_ratio({"noise_std": 0.0015, "quantization": 0.0006})[2], 2) == 2.43
    assert round(_ratio(t_d=400.0, duration=1200.0)[2], 2) == 2.05
    assert round(_ratio(t_d=1200.0, duration=2000.0)[2], 2) == 1.95
    assert round(_ratio(T_t=10.0)[2], 2) == 1.98
    assert round(_ratio(anti_windup=False)[2], 2) == 1.94


def test_fig14_5_identifies_k_and_reproduces_exercise_12_1():
    r = run("fig14.5", **FAST)
    d = r.design
    assert d["h_start"] == pytest.approx(0.07, abs=1e-9)
    assert d["h_end"] == pytest.approx(0.104, abs=1e-4)
    assert d["k"] == pytest.approx(0.2267, abs=5e-4)
    assert d["T_orifice"] == pytest.approx(216.2, abs=0.05)
    # the fitted pump is the closed tank's: k_p/A close to k = 0.0012 of (12.4)
    assert d["k_pump_per_area"] == pytest.approx(0.0012, rel=0.05)
    # T of the linearization at h: 2 A h/(f a √(2 g h)) = 2 A √h/c
    c = tank.orifice_coefficient()
    assert d["T_local"] == pytest.approx(2 * tank.P.area * math.sqrt(0.07) / c, rel=1e-9)
    assert d["T_local"] < d["T_63"] < 230.0


@pytest.mark.parametrize("h0,f", [(0.05, 0.9), (0.12, 0.6), (0.2, 1.0)])
def test_orifice_time_constant_formula(h0, f):
    r = run("fig14.5", h0_ex=h0, f=f, duration=20.0, **FAST)
    a = math.pi * 0.0016**2 / 4
    R = math.sqrt(2 * h0 / 9.8) / (f * a)  # (12.5)
    assert r.design["T_orifice"] == pytest.approx(0.0025 * R, rel=1e-12)  # (12.6)


def test_linear_model_holds_for_small_steps_only():
    def deviation(du, duration):
        r = run("fig14.5", du=du, duration=duration, **FAST)
        h0 = r.design["h_start"]
        t, y = np.asarray(r.t), np.asarray(r.signals["y"])
        # the linearization at h0: gain dh/du = 2h0/(u0 − u_d), time constant T_local
        k_loc = 2 * h0 / (0.8 - r.design["u_d"])
        y_lin = h0 + k_loc * du * (1 - np.exp(-t / r.design["T_local"]))
        return np.max(np.abs(y - y_lin)) / abs(k_loc * du)

    assert deviation(0.005, 1000.0) < 0.01
    assert deviation(0.4, 1000.0) > 0.08


def test_torricelli_tank_in_the_loop():
    for sid in ("fig14.8", "fig14.13"):
        r = run(sid, plant={"model": "torricelli"}, **FAST)
        assert r.metrics["stable"]
        assert abs(r.metrics["steady_state_error"]) < 1e-3
    assert run("fig14.8", plant={"model": "torricelli"}).design["undershoot_modified"] > 0


def test_true_dead_time_holds_the_level_for_L():
    r = run("fig14.6", duration=80.0, **FAST)
    t, y = np.asarray(r.t), np.asarray(r.signals["y"])
    assert np.all(np.abs(y[t <= 50.0 + 1e-9]) < 1e-12)
    assert y[-1] > 1e-4


def test_fig14_5_step_test_without_a_step_is_nan_with_a_reason():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning on the way
        r = run("fig14.5", du=0.0, duration=200.0, **FAST)
        small = run("fig14.5", du=1e-6, duration=20.0, **FAST)
    d = r.design
    assert d["k"] is None and d["T_63"] is None
    assert "Δu = 0" in d["identification_notes"]["k"]
    assert "no level change" in d["identification_notes"]["T_63"]
    assert small.design["k"] is not None  # a tiny step is still a step


def test_step_fit_reads_k_and_the_63_percent_time():
    t = np.linspace(0.0, 2000.0, 2001)
    y = 0.07 + 0.034 * (1 - np.exp(-t / 230.0))
    fit = cal.step_fit(t, y, 0.15, tail=0.0)
    assert fit.k == pytest.approx(0.034 / 0.15, rel=1e-3)
    assert fit.T == pytest.approx(230.0, abs=0.5)
    assert not fit.notes
    flat = cal.step_fit(t, np.full_like(t, 0.07), 0.15)
    assert flat.k == 0.0 and math.isnan(flat.T) and "no level change" in flat.notes["T"]
    assert math.isnan(cal.step_fit(t, y, 0.0).k)
