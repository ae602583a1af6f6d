"""The parallel rotary inverted pendulum of seed 000 (Nanzan Univ.): one arm, two pendulums.

An arm (inertia ``J_a``, half-length ``l_a``) turns in the horizontal plane (``φ``); at
its two ends pendulums of masses ``m_pk``, centres of mass ``l_pk`` from their pivots and
inertias ``J_pk`` about their centres of mass swing in the vertical planes (``θ_k``, 0
upright). Lagrange's equations of (1)–(6) with viscous friction are (7)–(9), in matrix
form (11):

    [[r_11 + r_1 sin²θ_1 + r_2 sin²θ_2, r_5 cos θ_1, r_6 cos θ_2],
     [r_5 cos θ_1, r_9, 0], [r_6 cos θ_2, 0, r_10]] [φ̈, θ̈_1, θ̈_2]ᵀ = [R_1, R_2, R_3]ᵀ,

    R_1 = −θ̇_1(2r_1 φ̇ cos θ_1 sin θ_1 − r_5 θ̇_1 sin θ_1)
          − θ̇_2(2r_2 φ̇ cos θ_2 sin θ_2 − r_6 θ̇_2 sin θ_2) − (b_a + t_a)φ̇ + t_b u,
    R_2 = r_7 sin θ_1 + r_1 φ̇² cos θ_1 sin θ_1 − b_p1 θ̇_1,   R_3 likewise,

with the motor (10) ``τ = −t_a φ̇ + t_b u``, ``t_a = n²K_T K_E/R_a``, ``t_b = nK_T/R_a``, and
``r_1 … r_11`` as the paper defines them (``r_9 = J_p1 + r_1``: the pendulum's inertia
about its pivot). The printed (11) has ``[φ̈, θ̇_1, θ̇_2]`` on its left: a typo for the
accelerations, as (7)–(9) show; ``tests/test_sims_paper_parallel.py`` derives (7)–(9)
from (1)–(6) with sympy.

State (12) ``x = [φ, θ_1, θ_2, φ̇, θ̇_1, θ̇_2]``, input ``u`` [V]. Outputs: the three
angles (the encoders, (36)), then the three velocities (a simulation may feed them back).
The linearization (14) is computed from this model (:func:`linearization`), not typed in.

Packed parameters ``[r_1, r_2, r_5, r_6, r_7, r_8, r_9, r_10, r_11, b_a + t_a, b_p1, b_p2,
t_b, linear]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from ..signatures import PLANT_FUNCTION
from .base import PlantModel

FALLEN_ANGLE = 0.5 * math.pi


@dataclass(frozen=True)
class ParallelParams:
    """Table 5 of seed 000, with the motor of table 2 and (10).

    ``J_p1``, ``J_p2`` are the inertias about the centres of mass that (5) uses. Table 5
    prints ``r_9``, ``r_10`` instead (the inertias about the pivots identified in table 4:
    7.34×10⁻⁴ is the 25 cm rod's, 2.11×10⁻³ the 35 cm rod's), so
    :func:`from_table5` subtracts ``m l²``.
    """

    J_a: float = 7.03e-3  # kg·m², arm (identified, table 3)
    J_p1: float = 7.34e-4 - 0.03 * 0.1**2  # kg·m² about the centre of mass
    J_p2: float = 2.11e-3 - 0.053 * 0.175**2
    m_p1: float = 0.03  # kg
    m_p2: float = 0.053
    l_a: float = 0.175  # m
    l_p1: float = 0.1  # m, pivot to the centre of mass
    l_p2: float = 0.175
    b_a: float = 5.32e-2  # N·m·s/rad
    b_p1: float = 3.48e-4
    b_p2: float = 5.50e-4
    R_a: float = 0.165  # Ω (table 5 prints kg·m²: a slip)
    K_E: float = 0.1179  # V·s/rad
    K_T: float = 19.5e-3  # N·m/A
    g: float = 9.8
    n: float = 5.0  # gear "1 : 5": ASSUMED the arm turns once for five motor turns

    @property
    def t_a(self) -> float:
        """``n²K_T K_E/R_a`` of (10)."""
        return self.n**2 * self.K_T * self.K_E / self.R_a

    @property
    def t_b(self) -> float:
        """``nK_T/R_a`` of (10)."""
        return self.n * self.K_T / self.R_a

    def r(self) -> dict[str, float]:
        """``r_1 … r_11`` of (7)–(9)."""
        r1, r2 = self.l_p1**2 * self.m_p1, self.l_p2**2 * self.m_p2
        r3, r4 = self.l_a**2 * self.m_p1, self.l_a**2 * self.m_p2
        return {"r1": r1, "r2": r2, "r3": r3, "r4": r4,
                "r5": self.l_a * self.l_p1 * self.m_p1, "r6": self.l_a * self.l_p2 * self.m_p2,
                "r7": self.g * self.l_p1 * self.m_p1, "r8": self.g * self.l_p2 * self.m_p2,
                "r9": self.J_p1 + r1, "r10": self.J_p2 + r2, "r11": self.J_a + r3 + r4}


TABLE5 = ParallelParams()


#: linear density of the rods [kg/m]: table 5's 20 cm rod (0.03 kg; its 35 cm rod gives 0.151)
ROD_DENSITY = TABLE5.m_p1 / (2 * TABLE5.l_p1)
#: how the pendulums change with their lengths (Fig. 10): see :func:`with_lengths`
LENGTH_ASSUMPTIONS = ("identical", "scaled", "table5")


def uniform_rod(l_p: float) -> tuple[float, float]:
    """Mass and inertia about the centre of mass of a uniform rod of length ``2 l_p``."""
    m = ROD_DENSITY * 2 * l_p
    return m, m * (2 * l_p) ** 2 / 12


def with_lengths(params: ParallelParams, l_p1: float, l_p2: float, assumption: str
                 ) -> ParallelParams:
    """``params`` with pendulums whose centres of mass are ``l_p1``, ``l_p2`` from the pivots.

    ``assumption`` says what else changes with the length:

    - ``"identical"``: both are uniform rods of :data:`ROD_DENSITY` with the same friction
      (``b_p2 = b_p1``): at ``l_p1 = l_p2`` they are the same pendulum;
    - ``"scaled"``: uniform rods, each keeping its own friction of table 5;
    - ``"table5"``: masses and inertias (about the centres of mass) fixed at table 5's.
    """
    if assumption == "table5":
        return replace(params, l_p1=l_p1, l_p2=l_p2)
    (m1, J1), (m2, J2) = uniform_rod(l_p1), uniform_rod(l_p2)
    out = replace(params, l_p1=l_p1, l_p2=l_p2, m_p1=m1, m_p2=m2, J_p1=J1, J_p2=J2)
    if assumption == "identical":
        return replace(out, b_p2=params.b_p1)
    if assumption == "scaled":
        return out
    raise ValueError(f"assumption {assumption!r} not in {LENGTH_ASSUMPTIONS}")


def with_pivot_inertias(params: ParallelParams, r9: float, r10: float) -> ParallelParams:
    """``params`` whose pendulums have the inertias ``r_9``, ``r_10`` about their pivots."""
    return replace(params, J_p1=r9 - params.m_p1 * params.l_p1**2,
                   J_p2=r10 - params.m_p2 * params.l_p2**2)


@njit(PLANT_FUNCTION, cache=True)
def parallel_rhs(x, u, p, dx):
    r1, r2, r5, r6, r7, r8, r9, r10, r11 = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8]
    d_a, b1, b2, t_b = p[9], p[10], p[11], p[12]
    w, w1, w2 = x[3], x[4], x[5]
    if p[13] > 0.5:  # the linearization at the origin
        s1, c1, s2, c2 = x[1], 1.0, x[2], 1.0
        m11 = r11
        R1 = -d_a * w + t_b * u[0]
        R2 = r7 * s1 - b1 * w1
        R3 = r8 * s2 - b2 * w2
    else:  # (11)
        s1, c1, s2, c2 = math.sin(x[1]), math.cos(x[1]), math.sin(x[2]), math.cos(x[2])
        m11 = r11 + r1 * s1 * s1 + r2 * s2 * s2
        R1 = (-w1 * (2.0 * r1 * w * c1 * s1 - r5 * w1 * s1)
              - w2 * (2.0 * r2 * w * c2 * s2 - r6 * w2 * s2) - d_a * w + t_b * u[0])
        R2 = r7 * s1 + r1 * w * w * c1 * s1 - b1 * w1
        R3 = r8 * s2 + r2 * w * w * c2 * s2 - b2 * w2
    m12, m13 = r5 * c1, r6 * c2
    # the two pendulum rows give θ̈_k = (R_k − m_1k φ̈)/r_k: eliminate them from the first
    phi_dd = (R1 - m12 * R2 / r9 - m13 * R3 / r10) / (m11 - m12 * m12 / r9 - m13 * m13 / r10)
    dx[0] = w
    dx[1] = w1
    dx[2] = w2
    dx[3] = phi_dd
    dx[4] = (R2 - m12 * phi_dd) / r9
    dx[5] = (R3 - m13 * phi_dd) / r10


@njit(PLANT_FUNCTION, cache=True)
def parallel_output(x, u, p, y):
    for i in range(6):
        y[i] = x[i]


def packed(params: ParallelParams = TABLE5, linear: bool = False) -> np.ndarray:
    """The packed parameters of the module docstring."""
    r = params.r()
    return np.array([r["r1"], r["r2"], r["r5"], r["r6"], r["r7"], r["r8"], r["r9"], r["r10"],
                     r["r11"], params.b_a + params.t_a, params.b_p1, params.b_p2, params.t_b,
                     float(linear)])


def linearization(params: ParallelParams = TABLE5, h: float = 1e-6
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``A``, ``B`` of (14): central differences of the nonlinear model (11) at the origin.

    The model is a polynomial in the velocities and smooth in the angles: the differences
    are exact to about ``h²`` relative (``tests`` compare them with sympy's Jacobian).
    """
    p = packed(params, linear=False)
    dx_plus, dx_minus = np.zeros(6), np.zeros(6)
    A = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        parallel_rhs(e, np.zeros(1), p, dx_plus)
        parallel_rhs(-e, np.zeros(1), p, dx_minus)
        A[:, j] = (dx_plus - dx_minus) / (2 * h)
    parallel_rhs(np.zeros(6), np.array([h]), p, dx_plus)
    parallel_rhs(np.zeros(6), np.array([-h]), p, dx_minus)
    B = ((dx_plus - dx_minus) / (2 * h)).reshape(6, 1)
    A[:3] = np.hstack([np.zeros((3, 3)), np.eye(3)])  # the kinematic rows are exact
    B[:3] = 0.0
    return A, B


def parallel_rotary(params: ParallelParams = TABLE5, linear: bool = False,
                    x0: tuple[float, ...] = (0.0,) * 6) -> PlantModel:
    """The plant for the engine, from ``x0`` (12)."""
    A, B = linearization(params)
    return PlantModel(
        "parallel_rotary", parallel_rhs, parallel_output, packed(params, linear),
        np.asarray(x0, float), linear, A, B, 1,
        np.array([1e3, FALLEN_ANGLE, FALLEN_ANGLE, 1e4, 1e4, 1e4]),
        ("phi", "theta_1", "theta_2", "phi_dot", "theta_1_dot", "theta_2_dot"), ("u",),
        ("phi", "theta_1", "theta_2", "phi_dot", "theta_1_dot", "theta_2_dot"))


# ------------------------------------------------- the identification experiments (sec. 4)


def arm_alone(J_a: float, b_a: float, params: ParallelParams = TABLE5) -> PlantModel:
    """The arm with its pendulums removed, (15) with the motor (10):
    ``J_a φ̈ = −(b_a + t_a) φ̇ + t_b u`` (state ``[φ, φ̇]``, output ``φ``)."""
    from .lti import lti

    return lti([[0.0, 1.0], [0.0, -(b_a + params.t_a) / J_a]], [[0.0], [params.t_b / J_a]],
               [[1.0, 0.0]], name="parallel_arm", state_names=("phi", "phi_dot"),
               input_names=("u",), output_names=("phi",), divergence_limit=1e4)


@njit(PLANT_FUNCTION, cache=True)
def free_pendulum_rhs(x, u, p, dx):
    # (20): r_9 θ̈ − r_7 sin θ + b_p θ̇ = 0, p = [r_9, r_7, b_p]
    dx[0] = x[1]
    dx[1] = (p[1] * math.sin(x[0]) - p[2] * x[1]) / p[0]


@njit(PLANT_FUNCTION, cache=True)
def angle_output(x, u, p, y):
    y[0] = x[0]


def free_pendulum(r_9: float, r_7: float, b_p: float, theta0: float) -> PlantModel:
    """A pendulum on a pivot held still, released at rest from ``θ(0) = theta0`` (from
    upright), (20)."""
    return PlantModel(
        "parallel_pendulum", free_pendulum_rhs, angle_output, np.array([r_9, r_7, b_p]),
        np.array([theta0, 0.0]), False, None, None, 1, np.array([1e3, 1e4]),
        ("theta", "theta_dot"), ("u",), ("theta",))
