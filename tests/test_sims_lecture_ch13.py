"""Lecture ch. 13 facts: closed tank + dead time, mode decomposition (13.9)–(13.23) in the
modified IMC (fig. 13.4), SIMC PI (13.31) with back-calculation anti-windup (fig. 13.9)."""

import numpy as np
import pytest

from sims import run
from sims.plants.delay import with_input_pade

FAST = {"max_points": None}
DT = 0.1


def _pade_poles(L):
    return np.roots([L**2, 6 * L, 12])  # denominator of G_2 (13.2)


def test_design_model_is_13_9():
    L, k = 10.0, 0.0012
    A, B, C = with_input_pade([[0.0]], [[1.0]], [[k]], L, 2)
    assert np.allclose(A, [[0, 0, -12 / L], [0, 0, 1], [0, -12 / L**2, -6 / L]])
    assert np.allclose(B.ravel(), [1, 0, 1]) and np.allclose(C, [[k, 0, 0]])


@pytest.mark.parametrize("p1,L,k", [(-0.05, 10.0, 0.0012), (-0.02, 5.0, 0.002),
                                    (-0.1, 20.0, 0.0006)])
def test_mode_decomposition_by_the_formulas(p1, L, k):  # (13.11), (13.16), (13.22)
    r = run("fig13.5", p1=p1, L=L, k=k, duration=20.0, **FAST)
    d = r.design
    assert d["X"] == pytest.approx([12 / L, 0.0], abs=1e-9)
    assert d["F_1"] == pytest.approx(p1, rel=1e-9)
    assert np.allclose(d["S"], [[1, 12 / L, 0], [0, 1, 0], [0, 0, 1]], atol=1e-9)
    assert d["C_tilde"] == pytest.approx([k, -12 * k / L, 0.0], abs=1e-12)  # (13.15)
    # T_{y,v0}(0): z_1 settles at -v0/p1 with v = 0, so y = k z_1
    assert d["T_y_v0_0"] == pytest.approx(k / abs(p1), rel=1e-9)
    assert d["v_0"] == pytest.approx(0.06 * abs(p1) / k, rel=1e-9)


@pytest.mark.parametrize("p1,L", [(-0.05, 10.0), (-0.03, 25.0)])
def test_z1_pole_lands_at_p1_and_the_pade_poles_stay(p1, L):
    r = run("fig13.5", p1=p1, L=L, duration=20.0, **FAST)
    key = lambda z: (round(z.real, 9), z.imag)  # noqa: E731
    poles = sorted((complex(*p) for p in r.design["closed_loop_poles"]), key=key)
    expected = sorted([complex(p1), *_pade_poles(L)], key=key)
    assert np.allclose(poles, expected, atol=1e-9)
    z = np.array([complex(*p) for p in r.design["sampled_closed_loop_poles"]])
    for s in _pade_poles(L):  # the sampled loop keeps exp(s Δt) of the Padé poles
        assert np.min(np.abs(z - np.exp(s * DT))) < 1e-5
    # the z_1 loop, sampled: 1 + p_1 Δt ≈ exp(p_1 Δt)
    assert np.min(np.abs(z - (1 + p1 * DT))) < 1e-6
    assert np.min(np.abs(z - np.exp(-DT / 0.4))) < 1e-9  # the IMC filter C_0
    assert r.metrics["stable"]


def test_fig13_5_no_overshoot_although_v_saturates():
    r = run("fig13.5", **FAST)
    m = r.metrics
    assert m["overshoot_pct"] < 0.5
    assert m["saturated_fraction"] > 0.05
    assert m["max_abs_u"] == pytest.approx(0.8)
    assert abs(m["steady_state_error"]) < 1e-4
    v = np.asarray(r.signals["v"])
    # saturated once the IMC filter has let x_f rise: v_l = v_0 x_f/r_f, v_0 = 2.5 V
    assert np.all(v[(r.t > 1.0) & (r.t < 30.0)] == pytest.approx(0.8))


def test_true_dead_time_holds_the_level_for_L():
    r = run("fig13.5", duration=30.0, **FAST)
    t, y = np.asarray(r.t), np.asarray(r.signals["y"])
    assert np.all(np.abs(y[t <= 10.0 + 1e-9]) < 1e-12)
    assert y[-1] > 0.005
    pade = run("fig13.5", dead_time="pade2", duration=30.0, **FAST)
    yp = np.asarray(pade.signals["y"])
    assert np.min(yp[t < 10.0]) < -1e-5  # the Padé model is non-minimum phase instead


def test_injection_raises_the_level_by_d_size_in_one_sample():
    r = run("fig13.7", **FAST)
    y = np.asarray(r.signals["y"])
    i = int(round(250.0 / DT))
    assert y[i + 1] - y[i] == pytest.approx(0.04, abs=0.001)
    assert r.metrics["stable"]


def test_fig13_7_modified_imc_reduces_the_undershoot():
    r = run("fig13.7", **FAST)
    d = r.design
    assert d["undershoot_imc"] > 0.005
    assert d["undershoot_modified"] < 0.6 * d["undershoot_imc"]
    assert d["undershoot_main"] == pytest.approx(d["undershoot_modified"])
    y, y_imc = np.asarray(r.signals["y"]), np.asarray(r.signals["y_imc"])
    assert np.min(y[r.t >= 250]) > np.min(y_imc[r.t >= 250])
    # both recover to the target (integral action of the IMC)
    assert abs(y[-1] - 0.06) < 5e-4 and abs(y_imc[-1] - 0.06) < 5e-4
    plain = run("fig13.7", modified=False, **FAST)
    assert plain.design["undershoot_main"] == pytest.approx(d["undershoot_imc"])
    # a saturation that never acts is the plain IMC
    wide = run("fig13.7", e_max=0.2, **FAST)
    assert wide.design["undershoot_modified"] == pytest.approx(d["undershoot_imc"], rel=1e-6)


@pytest.mark.parametrize("k,L,T_c", [(0.0012, 10.0, 10.0), (0.002, 5.0, 15.0),
                                     (0.0006, 20.0, 20.0)])
def test_simc_pi_by_13_31(k, L, T_c):
    r = run("fig13.10", k=k, L=L, T_c=T_c, duration=20.0, **FAST)
    assert r.design["K_P"] == pytest.approx(1 / (k * (T_c + L)), rel=1e-12)
    assert r.design["T_I"] == pytest.approx(4 * (T_c + L), rel=1e-12)
    assert r.design["T_t"] == 18.0


def test_fig13_10_frequency_data_and_margins():
    r = run("fig13.10", duration=20.0, **FAST)
    f = r.frequency
    assert {"omega", "magnitude_db", "phase_deg", "re", "im", "margins"} <= set(f)
    m = r.design["margins"]
    assert m["phase_margin_deg"] > 30 and m["gain_margin"] > 2
    # |L(jω_gc)| = 1 at the gain crossover
    w = np.asarray(f["omega"])
    mag = np.interp(m["w_gain_crossover"], w, np.asarray(f["magnitude_db"]))
    assert abs(mag) < 0.1
    # the integrating plant and the PI give -180° at low frequency
    assert f["phase_deg"][0] == pytest.approx(-180.0, abs=2.0)


def test_fig13_10_anti_windup_removes_the_windup_overshoot():
    aw = run("fig13.10", **FAST)
    assert aw.metrics["overshoot_pct"] < 1.0
    assert aw.metrics["saturated_fraction"] > 0.05
    assert abs(aw.metrics["steady_state_error"]) < 1e-3
    plain = run("fig13.10", anti_windup=False, **FAST)
    assert plain.metrics["overshoot_pct"] > 20.0
    # without saturation the SIMC PI overshoots by its zero (~28 %); windup adds ~20 points
    linear = run("fig13.10", anti_windup=False, v_max=5.0, r_f=0.02, **FAST)
    assert linear.metrics["saturated_fraction"] == 0.0
    assert 15.0 < linear.metrics["overshoot_pct"] < plain.metrics["overshoot_pct"] - 10.0


def test_fig13_12_with_and_without_anti_windup():
    r = run("fig13.12", **FAST)
    d = r.design
    assert d["overshoot_aw"] < 1.0 < 20.0 < d["overshoot_noaw"]
    assert d["undershoot_aw"] < 0.5 * d["undershoot_noaw"]
    assert "y_noaw" in r.signals and "v_noaw" in r.signals


def test_imc_integral_action_rejects_a_gain_error():
    # k changed with the 0.15 V compensation (note 1): the IMC still reaches r_f
    r = run("fig13.5", plant={"k_true": 0.0015}, **FAST)
    assert abs(r.metrics["steady_state_error"]) < 5e-4
    assert r.metrics["stable"]


def test_apparatus_and_limits_keep_the_loop_working():
    r = run("fig13.7", plant={"preset": "apparatus", "level_limits": True}, **FAST)
    assert r.metrics["stable"]
    y = np.asarray(r.signals["y"])
    assert abs(np.mean(y[-200:]) - 0.06) < 0.003
