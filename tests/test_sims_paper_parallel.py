"""Seed 000: the parallel rotary pendulum's model, its LQR and observer (Figs. 11–16)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import sympy as sp

import sims
from sims.controllers import parallel_sf
from sims.design import parallel_rotary as pd
from sims.plants import parallel_rotary as pp
from sims.scenarios import parallel

Q = np.diag(parallel.Q_PAPER)


def _rhs(x, u: float, params: pp.ParallelParams = pp.TABLE5) -> np.ndarray:
    dx = np.zeros(6)
    pp.parallel_rhs(np.asarray(x, float), np.array([u]), pp.packed(params), dx)
    return dx


@pytest.fixture(scope="module")
def lagrangian():
    """(7)–(9) from (1)–(6) with Rayleigh friction and the motor (10), by sympy: the
    accelerations as functions of ``(x, u)`` at table 5's numbers."""
    t = sp.symbols("t")
    q = pp.TABLE5
    phi, th1, th2 = (sp.Function(n)(t) for n in ("phi", "theta_1", "theta_2"))
    u = sp.Symbol("u")
    P1 = sp.Matrix([q.l_a * sp.cos(phi) - q.l_p1 * sp.sin(th1) * sp.sin(phi),
                    q.l_a * sp.sin(phi) + q.l_p1 * sp.sin(th1) * sp.cos(phi),
                    q.l_p1 * sp.cos(th1)])  # (1)
    P2 = sp.Matrix([-q.l_a * sp.cos(phi) + q.l_p2 * sp.sin(th2) * sp.sin(phi),
                    -q.l_a * sp.sin(phi) - q.l_p2 * sp.sin(th2) * sp.cos(phi),
                    q.l_p2 * sp.cos(th2)])  # (2)
    d = lambda e: sp.diff(e, t)  # noqa: E731
    T = (q.J_a * d(phi) ** 2 + q.J_p1 * d(th1) ** 2 + q.m_p1 * d(P1).dot(d(P1))
         + q.J_p2 * d(th2) ** 2 + q.m_p2 * d(P2).dot(d(P2))) / 2  # (5)
    U = q.m_p1 * q.g * q.l_p1 * sp.cos(th1) + q.m_p2 * q.g * q.l_p2 * sp.cos(th2)  # (6)
    Lag = T - U
    forces = {phi: -(q.b_a + q.t_a) * d(phi) + q.t_b * u,  # (10) and b_a
              th1: -q.b_p1 * d(th1), th2: -q.b_p2 * d(th2)}
    eqs = [d(sp.diff(Lag, d(c))) - sp.diff(Lag, c) - f for c, f in forces.items()]
    x = sp.symbols("x0:6")
    a = sp.symbols("a0:3")  # the accelerations: the equations are linear in them
    subs = {sp.diff(c, t, 2): a[i] for i, c in enumerate((phi, th1, th2))}
    subs2 = {d(phi): x[3], d(th1): x[4], d(th2): x[5]}
    subs3 = {phi: x[0], th1: x[1], th2: x[2]}
    flat = [e.subs(subs).subs(subs2).subs(subs3) for e in eqs]
    M = sp.Matrix(flat).jacobian(sp.Matrix(a))  # no solving: a numeric solve per point
    rest = sp.Matrix(flat).subs({v: 0 for v in a})
    M_f, rest_f = sp.lambdify((x,), M), sp.lambdify((x, u), rest)

    def f(state, force):
        return np.linalg.solve(np.array(M_f(state), float),
                               -np.array(rest_f(state, force), float).ravel())

    # at the origin q̈ = 0, so ∂q̈/∂(x, u) = −M(0)⁻¹ ∂rest/∂(x, u)
    origin = {**{v: 0 for v in x}, u: 0}
    d_rest = np.array(rest.jacobian(sp.Matrix([*x, u])).subs(origin), float)
    jac = -np.linalg.solve(np.array(M.subs(origin), float), d_rest)
    return f, jac


def test_the_plant_is_the_lagrangian(lagrangian) -> None:
    f, _ = lagrangian
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = rng.uniform(-1.0, 1.0, 6)
        u = float(rng.uniform(-15.0, 15.0))
        dx = _rhs(x, u)
        assert dx[:3] == pytest.approx(x[3:], abs=0.0)
        assert dx[3:] == pytest.approx(f(x, u), rel=1e-10, abs=1e-10)


def test_the_linearization_is_the_jacobian_of_the_model(lagrangian) -> None:
    _, jac = lagrangian
    A, B = pp.linearization()
    assert A[3:] == pytest.approx(jac[:, :6], rel=1e-7, abs=1e-7)
    assert B[3:, 0] == pytest.approx(jac[:, 6], rel=1e-7)
    # (14)'s printed B: [r_9 r_10 t_b, −r_5 r_10 t_b, −r_6 r_9 t_b]/D_2 with D_2 the
    # determinant of M(0); the printed M_1 row 2 and M_2's first column carry sign slips
    r = pp.TABLE5.r()
    D2 = r["r11"] * r["r9"] * r["r10"] - r["r6"] ** 2 * r["r9"] - r["r5"] ** 2 * r["r10"]
    t_b = pp.TABLE5.t_b
    assert B[3:, 0] == pytest.approx(
        [r["r9"] * r["r10"] * t_b / D2, -r["r5"] * r["r10"] * t_b / D2,
         -r["r6"] * r["r9"] * t_b / D2], rel=1e-7)
    # M_1 (14): the gravity columns, −r_5 r_7 r_10/D_2 and −r_6 r_8 r_9/D_2 in row 1
    assert A[3, 1] == pytest.approx(-r["r5"] * r["r7"] * r["r10"] / D2, rel=1e-7)
    assert A[3, 2] == pytest.approx(-r["r6"] * r["r8"] * r["r9"] / D2, rel=1e-7)
    # the paper's D_2 = r_11(r_1 r_2 + J_p1 J_p2 + J_p1 r_2 + J_p2 r_1) − r_6² r_9 − r_5² r_10
    # is the same determinant (r_9 r_10 = r_1 r_2 + J_p1 J_p2 + J_p1 r_2 + J_p2 r_1)
    q = pp.TABLE5
    assert r["r11"] * (r["r1"] * r["r2"] + q.J_p1 * q.J_p2 + q.J_p1 * r["r2"]
                       + q.J_p2 * r["r1"]) - r["r6"] ** 2 * r["r9"] \
        - r["r5"] ** 2 * r["r10"] == pytest.approx(D2, rel=1e-12)


def test_table5_reads_as_pivot_inertias() -> None:
    # J_p1 = 7.34e-4 is r_9 of the 25 cm rod in table 4; J_p2 = 2.11e-3 that of the 35 cm
    r = pp.TABLE5.r()
    assert r["r9"] == pytest.approx(7.34e-4) and r["r10"] == pytest.approx(2.11e-3)
    rod20 = parallel.rods("rod20").r()
    assert rod20["r9"] == pytest.approx(3.73e-4) and rod20["r10"] == pytest.approx(r["r10"])


def test_the_lqr_and_the_observer_are_python_controls() -> None:
    A, B = pp.linearization()
    K, _, _ = control.lqr(A, B, Q, parallel.R_PAPER)
    assert pd.lqr_design(Q, parallel.R_PAPER).gains["K"] == pytest.approx(np.ravel(K),
                                                                             rel=1e-8)
    Q_o, R_o = np.diag(parallel.Q_O), np.diag(parallel.R_O)
    K_o, _, _ = control.lqr(A.T, pd.C_ANGLES.T, Q_o, R_o)  # the dual system (38)
    L, poles = pd.observer_gain(Q_o, R_o)
    assert L == pytest.approx(np.asarray(K_o).T, rel=1e-8)  # (43)
    assert np.sort_complex(np.linalg.eigvals(A - L @ pd.C_ANGLES)) == pytest.approx(poles)
    assert np.all(poles.real < 0)


def test_controllable_and_the_fig10_claim_at_equal_pendulums() -> None:
    assert pd.smallest_singular_value() > 0.1
    # identical pendulums (same length, inertia, friction): M_c loses rank (sec. 5.1)
    twin = pp.ParallelParams(l_p1=0.175, m_p1=0.053, J_p1=pp.TABLE5.J_p2, b_p1=0.00055)
    assert pd.smallest_singular_value(twin) < 1e-6 * pd.smallest_singular_value()


def test_fig11_converges_within_15_volts() -> None:
    r = sims.run("parallel-fig11")
    assert r.diverged_at is None and r.metrics["stable"]
    assert r.design["angles_final_deg"] < parallel.CONVERGED_DEG
    assert 5.0 < r.metrics["max_abs_u"] < parallel.U_MAX  # it works hard, unsaturated
    theta1 = np.asarray(r.signals["theta_1"])
    assert theta1[0] == pytest.approx(parallel.THETA0)


def test_the_observer_estimates_the_velocities_in_about_a_second() -> None:
    small = math.radians(2.0)
    r = sims.run("parallel-fig13", params={"theta1_0": small, "theta2_0": small})
    assert r.diverged_at is None
    assert 0.3 < r.design["estimate_time"] < 1.5
    # from 10° it falls (the facts say why): the full state returns from there
    assert sims.run("parallel-fig13").diverged_at is not None


def test_the_pseudo_differentiator_is_44() -> None:
    w = parallel.OMEGA_C
    ctrl = parallel_sf.differentiator_controller(np.zeros(6), w, 0.001, 15.0, (0.1, 0, 0))
    # at rest at its start: no velocity from the held angle
    s = ctrl.state0.copy()
    u, log = np.zeros(1), np.zeros(3)
    ctrl.step(s, ctrl.params, np.array([0.1, 0.0, 0.0]), np.zeros(1), 0.0, u, log)
    assert log[0] == pytest.approx(0.0, abs=1e-12)
    # a ramp y = t gives a velocity → 1 after a few 1/ω_c (the filter's DC gain)
    s = ctrl.state0.copy()
    s[1:4] = 0.0
    for k in range(400):
        ctrl.step(s, ctrl.params, np.array([k * 0.001, 0.0, 0.0]), np.zeros(1), 0.0, u, log)
    assert log[0] == pytest.approx(1.0, rel=0.05)


# ------------------------------------------------------------------ Fig. 10

def _fig10(assumption: str) -> dict:
    return sims.run("parallel-fig10", {"assumption": assumption}).to_dict()["design"]


def _pbh_sv(params: pp.ParallelParams, lam: float) -> float:
    """Smallest singular value of [A − λI, B] (zero: the mode λ is uncontrollable)."""
    A, B = pp.linearization(params)
    return float(np.linalg.svd(np.hstack([A - lam * np.eye(6), B]), compute_uv=False)[-1])


def test_fig10_the_papers_claim_holds_for_identical_rods() -> None:
    d = _fig10("identical")
    assert d["diagonal_max_ratio"] <= parallel.VANISHING_RATIO  # zero on l_p1 = l_p2
    z = np.array(d["sv_map"]["z"])
    assert z.shape == (parallel.MAP_RESOLUTION, parallel.MAP_RESOLUTION)
    off = ~np.eye(len(z), dtype=bool)
    assert np.median(z[off]) > 1e5 * np.diag(z).max()
    # the short rods' second zero curve (the fact's known gap): real, and only there
    zx, zy = np.array(d["sv_map"]["zero_x"]), np.array(d["sv_map"]["zero_y"])
    unequal = np.abs(zx - zy) > 1e-9
    assert d["off_diagonal_zero_count"] == unequal.sum() > 0
    longest = max(zx[unequal].max(), zy[unequal].max())
    assert longest < 0.08
    assert parallel._SHORT_RODS_CM == pytest.approx(200 * longest)


@pytest.mark.parametrize("assumption", pp.LENGTH_ASSUMPTIONS)
def test_fig10_sigma_vanishes_exactly_where_the_pendulums_share_a_root(assumption) -> None:
    """The red dots: σ_min(M_c) ≈ 0 there, and PBH says the shared root is the lost mode."""
    lengths = np.linspace(*parallel.L_P_RANGE, parallel.MAP_RESOLUTION)
    points = pd.shared_root_points(lengths, assumption)
    assert len(points) > 20
    median = np.median(pd.controllability_map(lengths[::3], assumption))
    for l1, l2 in points[:: max(1, len(points) // 12)]:
        params = pp.with_lengths(pp.TABLE5, l1, l2, assumption)
        assert pd.smallest_singular_value(params) < parallel.VANISHING_RATIO * median
        p1, p2 = pd.pendulum_polynomials(params)
        shared = min(np.roots(p1), key=lambda r: abs(np.polyval(p2, r)))
        assert abs(np.polyval(p2, shared)) < 1e-9 * np.abs(p2).max() * max(1, shared**2)
        assert _pbh_sv(params, float(shared)) < 1e-6 * _pbh_sv(params, float(shared) + 1)
    # and away from them it is not small
    far = pp.with_lengths(pp.TABLE5, 0.08, 0.19, "scaled")
    assert pd.smallest_singular_value(far) > 0.5 * median


def test_fig10_unequal_friction_dips_on_the_diagonal_without_vanishing() -> None:
    d = _fig10("scaled")
    assert parallel.VANISHING_RATIO * 1e3 < d["diagonal_min_ratio"] < 0.1
    zx, zy = np.array(d["sv_map"]["zero_x"]), np.array(d["sv_map"]["zero_y"])
    assert np.all(np.abs(zx - zy) > 1e-4)  # the zero curves sit beside the diagonal
    assert np.median(np.abs(zx - zy)) < 0.02


def test_fig10_table5_inertias_do_not_dip_on_the_diagonal() -> None:
    d = _fig10("table5")
    assert d["diagonal_min_ratio"] > 0.5
    zx, zy = np.array(d["sv_map"]["zero_x"]), np.array(d["sv_map"]["zero_y"])
    assert len(zx) and np.abs(zx - zy).min() > 0.04  # zeros only far from the diagonal


def test_fig10_names_the_field_of_an_empty_grid() -> None:
    with pytest.raises(sims.ParamError) as err:
        sims.run("parallel-fig10", {"l_min": 0.2, "l_max": 0.1})
    assert err.value.errors[0]["field"] == "l_max" and "l_min" in str(err.value)
