"""Lecture ch. 2 facts: mode decomposition + IMC for the RC circuit, (2.1)–(2.22)."""

import math

import control
import numpy as np
import pytest

from sims import ParamError, run
from sims.design.mode_decomposition import first_order_closed_forms, mode_decomposition
from sims.design.simc import half_rule
from sims.plants import rc

FAST = {"max_points": None}
DT = 0.1
DESIGN_PLANT = {"plant_model": "half_rule", "dead_time": "pade1"}  # plant = design model


def _poles(design, key="closed_loop_poles"):
    return np.array([complex(a, b) for a, b in design[key]])


def test_half_rule_of_the_lecture():  # (2.22)
    r = run("fig2.4", max_points=10)
    assert r.design["T"] == pytest.approx(3.275, abs=1e-12)
    assert r.design["L"] == pytest.approx(2.065, abs=1e-12)


@pytest.mark.parametrize("T1,T2,L0", [(2.21, 2.13, 1.0), (5.0, 1.0, 0.3), (1.0, 3.0, 2.0)])
def test_half_rule_gives_half_of_the_smaller_time_constant(T1, T2, L0):  # (2.22)
    r = run("fig2.4", T1=T1, T2=T2, L0=L0, max_points=10)
    big, small = max(T1, T2), min(T1, T2)
    assert r.design["T"] == pytest.approx(big + small / 2)
    assert r.design["L"] == pytest.approx(L0 + small / 2)


def test_design_model_is_2_5_2_6():
    k, T, L = 0.983, 3.275, 2.065
    A, B, C = rc.design_model(k, T, L)
    assert A == pytest.approx(np.array([[-1 / T, 4 / L], [0, -2 / L]]))
    assert B.ravel() == pytest.approx([-1.0, 1.0])
    assert C.ravel() == pytest.approx([k / T, 0.0])
    g = control.ss2tf(A, B, C, 0.0)
    ref = control.tf([k], [T, 1]) * control.tf([-L / 2, 1], [L / 2, 1])  # (2.1)
    w = np.array([0.01, 0.2, 1.0, 5.0])
    assert np.allclose(g(1j * w), ref(1j * w))


@pytest.mark.parametrize("T,L", [(3.275, 2.065), (1.0, 0.5), (5.0, 8.0), (2.0, 0.1)])
@pytest.mark.parametrize("p1", [-0.2, -0.4, -1.0])
def test_mode_decomposition_equals_the_closed_forms(T, L, p1):  # (2.7)-(2.10)
    k = 0.983
    md = mode_decomposition(*rc.design_model(k, T, L), p1)
    closed = first_order_closed_forms(k, T, L, p1)
    assert md.gains["X"][0] == pytest.approx(4 * T / (2 * T - L))  # (2.7)
    assert md.gains["X"][0] == pytest.approx(closed["X"])
    assert md.gains["F_1"] == pytest.approx((2 * T - L) / (2 * T + L) * (p1 + 1 / T))  # (2.10)
    assert md.gains["F_1"] == pytest.approx(closed["F_1"])
    assert np.array(md.extra["A_tilde"]) == pytest.approx(np.diag([-1 / T, -2 / L]), abs=1e-12)
    assert md.extra["B_tilde"] == pytest.approx([(2 * T + L) / (2 * T - L), 1.0])  # (2.8)
    assert md.extra["C_tilde"] == pytest.approx([k / T, -4 * k / (2 * T - L)])  # (2.9)


@pytest.mark.parametrize("p1", [-0.2, -0.4, -1.0])
def test_z1_pole_moves_to_p1_and_the_pade_pole_stays(p1):  # (2.10)
    r = run("fig2.4", p1=p1, max_points=10, **DESIGN_PLANT)
    T, L, T_f = r.design["T"], r.design["L"], r.design["T_f"]
    poles = sorted(_poles(r.design).real)
    assert poles == pytest.approx(sorted([p1, -2 / L, -1 / T_f]))
    # u_0 = r_f / T_{y,u0}(0) with T_{y,u0}(s) of (2.16), checked with python-control
    At, Bt = np.array(r.design["A_tilde"]), np.array(r.design["B_tilde"]).reshape(2, 1)
    Ct = np.array(r.design["C_tilde"]).reshape(1, 2)
    F = np.array([[r.design["F_1"], 0.0]])
    T0 = control.ss(At + Bt @ F, Bt, Ct, 0).dcgain()
    assert r.design["u_0"] == pytest.approx(1.0 / T0)
    # the sampled loop on the design model: the Padé mode is untouched by the feedback
    # (exactly e^{-2Δt/L}), and the z_1 mode is the exact sampled-data pole of
    # z_1[n+1] = e^{-Δt/T} z_1 + T(1 - e^{-Δt/T}) b_1 F_1 z_1 with b_1 F_1 = p_1 + 1/T
    z = _poles(r.design, "sampled_closed_loop_poles")
    a = math.exp(-DT / T)
    a_d = a + T * (p1 + 1 / T) * (1 - a)
    for expected in (math.exp(-2 * DT / L), a_d, math.exp(-DT / T_f)):
        assert np.min(np.abs(z - expected)) < 1e-4
    assert math.log(a_d) / DT == pytest.approx(p1, rel=0.05)  # → p_1 as Δt → 0


@pytest.mark.parametrize("p1", [-0.2, -0.4, -1.0])
def test_state_feedback_in_plant_coordinates_places_p1_and_keeps_the_pade_pole(p1):
    # u = F_1 z_1 = F_1 (x_1 + X x_2) (2.7), (2.10) on (2.5): eig(A + B F_x), independent of
    # the z coordinates the design solves in
    r = run("fig2.4", p1=p1, max_points=10)
    k, T, L = r.design["k"], r.design["T"], r.design["L"]
    A, B, _C = rc.design_model(k, T, L)
    F_x = r.design["F_1"] * np.array([[1.0, r.design["X"][0]]])
    expected = np.sort(np.linalg.eigvals(A + B @ F_x).real)
    assert expected == pytest.approx(sorted([p1, -2 / L]))
    assert sorted(_poles(r.design, "state_feedback_poles").real) == pytest.approx(expected)
    assert r.design["pade_pole_open_loop"] == pytest.approx(-2 / L)
    assert r.design["pade_pole_shift"] < 1e-9


@pytest.mark.parametrize("p1", [-0.2, -0.4, -1.0])
def test_simulation_follows_the_linear_closed_loop(p1):  # figs. 2.2, 2.3
    r = run("fig2.4", p1=p1, duration=60.0, **DESIGN_PLANT, **FAST)
    d = r.design
    At, Bt = np.array(d["A_tilde"]), np.array(d["B_tilde"]).reshape(2, 1)
    Ct = np.array(d["C_tilde"]).reshape(1, 2)
    F = np.array([[d["F_1"], 0.0]])
    # P = P_M: y = C_0(s) T_{y,u0}(s)/T_{y,u0}(0) r_f, poles p_1, -2/L, -1/T_f
    P = control.ss(At + Bt @ F, Bt, Ct, 0) * (1 / d["T_y_v0_0"])
    closed = P * control.tf([1.0], [d["T_f"], 1.0])
    assert sorted(np.real(closed.poles())) == pytest.approx(sorted(_poles(d).real))
    _, yc = control.step_response(closed, r.t)
    err = np.max(np.abs(r.signals["y"] - yc))
    # the Arduino holds u over Δt (about Δt/2 of extra lag) and samples the z_1 pole:
    # the gap stays below what y moves in one sample at its fastest
    slope = np.max(np.abs(np.diff(yc))) / DT
    assert err < slope * DT
    assert err < 0.03
    assert r.signals["y"][-1] == pytest.approx(1.0, abs=1e-3)


def test_imc_converges_with_small_overshoot_at_the_lecture_values():  # fig. 2.4
    r = run("fig2.4")
    assert abs(r.metrics["steady_state_error"]) < 1e-3
    assert r.metrics["overshoot_pct"] < 2.0
    assert r.metrics["stable"]
    # the IMC filter output x_f is the reference of P and also settles at r_f
    assert r.signals["x_f"][-1] == pytest.approx(1.0, abs=2e-3)


def test_model_error_is_fed_back_and_removed():  # (2.19), fig. 2.3
    # the plant (2.20) differs from the design model (2.21): y and the model output y_M
    # differ during the transient, and the IMC's integral action removes the difference
    r = run("fig2.4", **FAST)
    assert np.max(np.abs(r.signals["y"] - r.signals["y_m"])) > 0.01
    assert abs(r.signals["y"][-1] - r.signals["y_m"][-1]) < 2e-3


def test_slower_filter_slows_the_response():  # (2.18)
    rise = [run("fig2.4", T_f=T_f).metrics["rise_time"] for T_f in (0.2, 1.0, 3.0)]
    assert rise[0] < rise[1] < rise[2]


def test_dead_time_models_give_similar_closed_loops():
    base = run("fig2.4", **FAST).signals["y"]
    for m in ("pade1", "pade2"):
        y = run("fig2.4", dead_time=m, **FAST).signals["y"]
        assert 1e-4 < np.max(np.abs(y - base)) < 0.05


def test_input_limit_saturates_u():
    r = run("fig2.4", p1=-2.0, plant={"u_max": 1.0})
    assert r.metrics["max_abs_u"] <= 1.0 + 1e-12
    assert r.metrics["saturated_fraction"] > 0.0
    assert run("fig2.4", p1=-2.0).metrics["max_abs_u"] > 1.0


def test_singular_design_is_a_param_error():  # 2T = L in (2.7), (2.10)
    T1 = T2 = 1.0
    L0 = 2 * (T1 + T2 / 2) - T2 / 2  # L = L0 + T2/2 = 2T
    T, L = half_rule(T1, T2, L0)
    assert 2 * T == pytest.approx(L)
    with pytest.raises(ParamError, match="L0"):
        run("fig2.4", T1=T1, T2=T2, L0=L0)
