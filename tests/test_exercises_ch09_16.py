"""Exercise bank, lecture ch. 9–16: every exercise exists, computed keys agree with appendix A
(written here as sympy objects from the printed results), equivalent student forms are
accepted, plausible slips rejected, per-student variants, free text and self-check parts.
"""

from __future__ import annotations

import random
from typing import Any

import numpy as np
import pytest
import sympy as sp

from exercises.bank import ch10, ch13, ch14, ch15, ch16, get_exercise, list_exercises
from exercises.bank.ch09 import ss_fig96
from exercises.kinds import FreeTextAnswer, SelfCheckAnswer

# ids found in the lecture text (ch. 9.4, 10.4, 11.4, 12.2, 13.4, 14.4, 15.4, 16.5)
EXPECTED_IDS = (
    [f"ex9.{n}" for n in (1, 2, 3)] + [f"ex10.{n}" for n in (1, 2, 3, 4)]
    + [f"ex11.{n}" for n in (1, 2, 3)] + [f"ex12.{n}" for n in (1, 2)]
    + [f"ex13.{n}" for n in (1, 2, 3)] + [f"ex14.{n}" for n in (1, 2, 3)]
    + [f"ex15.{n}" for n in range(1, 8)] + [f"ex16.{n}" for n in range(1, 8)]
)

S = sp.Symbol
M0, g, T, L, k, s, t, mu1 = (S(n) for n in ("M_0", "g", "T", "L", "k", "s", "t", "mu_1"))
m, M, R, I, J = (S(n) for n in ("m", "M", "R", "I", "J"))
th, thd, thdd, rdd, Ld, Ldd = (S(n) for n in ("theta", "theta_d", "theta_dd", "r_dd", "L_d",
                                              "L_dd"))
phdd, tau, f_r, f_L = S("phi_dd"), S("tau"), S("f_r"), S("f_L")  # noqa: N816
wm, zeta, Tr, Td = S("omega_m"), S("zeta"), S("T_r"), S("T_d")
wn, eps, L0, L1, q, r = (S(n) for n in ("omega_n", "epsilon", "L_0", "L_1", "q", "r"))
alpha, alpha_d, dq, dq_d, Lm = (S(n) for n in ("alpha", "alpha_d", "dq", "dq_d", "L_m"))
f1, f3 = S("f_1"), S("f_3")
X2 = 12 * L / (12 * T**2 - 6 * T * L + L**2)  # (14.11)
X1 = 12 * T / L**2 * X2

# (exercise, part, appendix A / printed result or None, two equivalent forms, two slips)
CASES: list[tuple[str, str, Any, tuple[str, str], tuple[str, str]]] = [
    ("ex9.1", "A", sp.Matrix([[0, 1, 0, 0], [0, 0, M0 * g, 0], [0, 0, -2 / T, 1],
                              [0, 0, -1 / T**2, 0]]),
     ("[0 1 0 0; 0 0 M0g 0; 0 0 -2/T 1; 0 0 -1/T^2 0]",
      "[[0,1,0,0],[0,0,M_0*g,0],[0,0,-2/T,1],[0,0,-T^-2,0]]"),
     ("[0 1 0 0; 0 0 M0g 0; 0 0 2/T 1; 0 0 -1/T^2 0]",
      "[0 1 0 0; 0 0 M0g 0; 0 0 -2/T 1; 0 0 -1/T 0]")),
    ("ex9.1", "B", sp.Matrix([0, 0, 0, 1 / T**2]), ("[0;0;0;1/T^2]", "[0, 0, 0, T^(-2)]"),
     ("[0;0;0;1/T]", "[0;0;1/T^2;0]")),
    ("ex9.1", "C", sp.Matrix([[1, 0, 0, 0]]), ("[1 0 0 0]", "[1;0;0;0]"),
     ("[0 1 0 0]", "[0 0 0 1]")),
    ("ex9.2", "A", sp.Matrix(4, 4, lambda i, j: 1 if j == i + 1 else 0),
     ("[[0,1,0,0],[0,0,1,0],[0,0,0,1],[0,0,0,0]]", "[0 1 0 0; 0 0 1 0; 0 0 0 1; 0 0 0 0]"),
     ("[[0,0,0,0],[1,0,0,0],[0,1,0,0],[0,0,1,0]]", "[[0,1,0,0],[0,0,M0g,0],[0,0,0,1],[0,0,0,0]]")),
    ("ex9.2", "B", sp.Matrix([0, 0, 0, M0 * g]), ("[0;0;0;M0g]", "[0, 0, 0, M_0 g]"),
     ("[0;0;0;1]", "[0;0;0;g]")),
    ("ex9.2", "C", sp.Matrix([[1, 0, 0, 0]]), ("[1, 0, 0, 0]", "[1;0;0;0]"),
     ("[M0g 0 0 0]", "[0 0 1 0]")),
    ("ex9.3", "K", sp.Matrix([2 * mu1, mu1**2]), ("[2μ1; μ1²]", "[2mu_1, mu_1^2]"),
     ("[mu_1^2; 2mu_1]", "[-2mu_1; mu_1^2]")),
    ("ex10.1", "Sinv", sp.Matrix([
        [M0 * g, -M0 * g * (1 + 2 * T), -M0 * g * T**2, 2 * M0 * g * T**3],
        [0, M0 * g, 0, -M0 * g * T**2], [0, 0, 1, 0], [0, 0, 0, 1]]),
     ("[M0g, -M0g(1+2T), -M0gT^2, 2M0gT^3; 0, M0g, 0, -M0gT^2; 0,0,1,0; 0,0,0,1]",
      "[[M_0 g, -M_0 g - 2 M_0 g T, -M_0 g T^2, 2 M_0 g T^3], [0, M_0 g, 0, -M_0 g T^2],"
      " [0,0,1,0], [0,0,0,1]]"),
     ("[M0g, -M0g(1+2T), -M0gT^2, -2M0gT^3; 0, M0g, 0, -M0gT^2; 0,0,1,0; 0,0,0,1]",
      "[1/(M0g), (1+2T)/(M0g), T^2, T^2; 0, 1/(M0g), 0, T^2; 0,0,1,0; 0,0,0,1]")),
    ("ex10.2", "Abar", sp.Matrix([[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, -2 / T, 1],
                                  [0, 0, -1 / T**2, 0]]),
     ("[0 1 0 0; 0 0 0 0; 0 0 -2/T 1; 0 0 -1/T^2 0]",
      "[[0,1,0,0],[0,0,0,0],[0,0,-2/T,1],[0,0,-1/T^2,0]]"),
     ("[0 1 0 0; 0 0 M0g 0; 0 0 -2/T 1; 0 0 -1/T^2 0]",
      "[0 0 0 0; 1 0 0 0; 0 0 -2/T -1/T^2; 0 0 1 0]")),
    ("ex10.2", "Bbar", sp.Matrix([1, 1, 0, 1 / T**2]), ("[1;1;0;1/T^2]", "[1, 1, 0, T^-2]"),
     ("[0;0;0;1/T^2]", "[1;0;0;1/T^2]")),
    ("ex10.2", "Cbar", sp.Matrix([[M0 * g, -M0 * g * (1 + 2 * T), -M0 * g * T**2,
                                   2 * M0 * g * T**3]]),
     ("[M0g, -M0g(1+2T), -M0gT^2, 2M0gT^3]", "[M0g; -M0g - 2M0gT; -M0gT^2; 2M0gT^3]"),
     ("[M0g, M0g(1+2T), -M0gT^2, 2M0gT^3]", "[1, 0, 0, 0]")),
    ("ex10.3", "G1bar", M0 * g * (1 - 2 * T * s) / s**2,
     ("M0g(1-2Ts)/s^2", "M_0 g/s^2 - 2 M_0 g T/s"),
     ("M0g(1+2Ts)/s^2", "M0g(1-2Ts)/s")),
    ("ex10.3", "G2bar", M0 * g * T**2 * (2 * T * s + 3) / (T * s + 1) ** 2,
     ("M0gT^2(2Ts+3)/(Ts+1)^2", "M0g(2Ts+3)/(s+1/T)^2"),
     ("M0gT^2(2Ts-3)/(Ts+1)^2", "M0gT(2Ts+3)/(Ts+1)^2")),
    ("ex10.4", "sum", M0 * g / (s**2 * (T * s + 1) ** 2),
     ("M0g/(s^2(Ts+1)^2)", "M_0 g/(T^2 s^4 + 2T s^3 + s^2)"),
     ("M0g/(s^2(Ts+1))", "-M0g/(s^2(Ts+1)^2)")),
    ("ex11.1", "Abar", sp.Matrix([[0, 1], [0, 0]]), ("[0 1; 0 0]", "[[0,1],[0,0]]"),
     ("[0 0; 1 0]", "[1 1; 0 0]")),
    ("ex11.1", "Bbar", sp.Matrix([1, 1]), ("[1;1]", "[1, 1]"), ("[0;1]", "[1;0]")),
    ("ex11.2", "r", M0 * g * T * (-T + t + T * sp.exp(-t / T)),
     ("M0gT(t - T + T e^(-t/T))", "M_0 g T t - M_0 g T^2 + M_0 g T^2 exp(-t/T)"),
     ("M0gT(t - T - T e^(-t/T))", "M0g(t - T + T e^(-t/T))")),
    ("ex11.3", "theta", 1 - sp.exp(-t / T) - t / T * sp.exp(-t / T),
     ("1 - e^(-t/T) - (t/T) e^(-t/T)", "1 - (1 + t/T) exp(-t/T)"),
     ("1 - e^(-t/T) + (t/T) e^(-t/T)", "1 - e^(-t/T) - t e^(-t/T)")),
    ("ex12.1", "T", 216.2, ("216.2", "216.2 s"), ("2.162", "0.004625")),
    ("ex13.1", "A", sp.Matrix([[0, 0, -12 / L], [0, 0, 1], [0, -12 / L**2, -6 / L]]),
     ("[0 0 -12/L; 0 0 1; 0 -12/L^2 -6/L]", "[[0,0,-12/L],[0,0,1],[0,-12L^-2,-6/L]]"),
     ("[0 0 12/L; 0 0 1; 0 -12/L^2 -6/L]", "[0 0 -12/L; 0 0 1; 0 -12/L^2 6/L]")),
    ("ex13.1", "B", sp.Matrix([1, 0, 1]), ("[1;0;1]", "[1,0,1]"), ("[0;0;1]", "[1;1;0]")),
    ("ex13.1", "C", sp.Matrix([[k, 0, 0]]), ("[k 0 0]", "[k;0;0]"), ("[1 0 0]", "[0 0 k]")),
    ("ex13.2", "Atilde", sp.Matrix([[0, 0, 0], [0, 0, 1], [0, -12 / L**2, -6 / L]]),
     ("[0 0 0; 0 0 1; 0 -12/L^2 -6/L]", "[[0,0,0],[0,0,1],[0,-12/L^2,-6/L]]"),
     ("[0 0 -12/L; 0 0 1; 0 -12/L^2 -6/L]", "[0 0 0; 0 0 1; 0 12/L^2 -6/L]")),
    ("ex13.2", "Btilde", sp.Matrix([1, 0, 1]), ("[1;0;1]", "[1, 0, 1]"),
     ("[1+12/L;0;1]", "[0;1;1]")),
    ("ex13.2", "Ctilde", sp.Matrix([[k, -12 * k / L, 0]]),
     ("[k, -12k/L, 0]", "[k; -12k/L; 0]"), ("[k, 12k/L, 0]", "[k, -12/L, 0]")),
    ("ex13.3", "X", sp.Matrix([[12 / L, 0]]), ("[12/L, 0]", "[12/L; 0]"),
     ("[-12/L, 0]", "[0, 12/L]")),
    ("ex14.1", "A", sp.Matrix([[-1 / T, 0, -12 / (T * L)], [0, 0, 1], [0, -12 / L**2, -6 / L]]),
     ("[[-1/T, 0, -12/(TL)], [0,0,1], [0,-12/L^2,-6/L]]",
      "[-1/T, 0, -12/(T*L); 0, 0, 1; 0, -12/L^2, -6/L]"),
     ("[[-1/T, 0, -12/L], [0,0,1], [0,-12/L^2,-6/L]]",
      "[[1/T, 0, -12/(TL)], [0,0,1], [0,-12/L^2,-6/L]]")),
    ("ex14.1", "B", sp.Matrix([1 / T, 0, 1]), ("[1/T;0;1]", "[1/T, 0, 1]"),
     ("[1;0;1]", "[T;0;1]")),
    ("ex14.1", "C", sp.Matrix([[k, 0, 0]]), ("[k, 0, 0]", "[k;0;0]"), ("[k/T, 0, 0]", "[0,k,0]")),
    ("ex14.2", "Atilde", sp.Matrix([[-1 / T, 0, 0], [0, 0, 1], [0, -12 / L**2, -6 / L]]),
     ("[-1/T, 0, 0; 0, 0, 1; 0, -12/L^2, -6/L]", "[[-T^-1,0,0],[0,0,1],[0,-12/L^2,-6/L]]"),
     ("[0, 0, 0; 0, 0, 1; 0, -12/L^2, -6/L]", "[-1/T, 0, -12/(TL); 0, 0, 1; 0, -12/L^2, -6/L]")),
    ("ex14.2", "Btilde", sp.Matrix([1 / T + X2, 0, 1]),
     ("[1/T + 12L/(12T^2-6TL+L^2); 0; 1]", "[(L^2+6TL+12T^2)/(T(L^2-6TL+12T^2)), 0, 1]"),
     ("[1/T; 0; 1]", "[1/T - 12L/(12T^2-6TL+L^2); 0; 1]")),
    ("ex14.2", "Ctilde", sp.Matrix([[k, -k * X1, -k * X2]]),
     ("[k, -144kT/(L(12T^2-6TL+L^2)), -12kL/(12T^2-6TL+L^2)]",
      "[k; -12kT/L^2 * 12L/(12T^2-6TL+L^2); -12kL/(L^2-6LT+12T^2)]"),
     ("[k, 144kT/(L(12T^2-6TL+L^2)), 12kL/(12T^2-6TL+L^2)]",
      "[k, -12kL/(12T^2-6TL+L^2), -144kT/(L(12T^2-6TL+L^2))]")),
    ("ex14.3", "X", sp.Matrix([[X1, X2]]),
     ("[144T/(L(12T^2-6TL+L^2)), 12L/(12T^2-6TL+L^2)]",
      "[12T/L^2 * 12L/(12T^2-6TL+L^2); 12L/(L^2-6LT+12T^2)]"),
     ("[12L/(12T^2-6TL+L^2), 144T/(L(12T^2-6TL+L^2))]",
      "[144T/(L(12T^2+6TL+L^2)), 12L/(12T^2+6TL+L^2)]")),
    # (15.1)–(15.3) as printed (A.15 derives them by Lagrange's equations)
    ("ex15.1", "theta", sp.Eq(m * L**2 * thdd + 2 * m * L * Ld * thd + m * g * L * sp.sin(th)
                              - m * L * rdd * sp.cos(th), 0),
     ("m L^2 theta_dd + 2 m L L_d theta_d + m g L sin(theta) - m L r_dd cos(theta) = 0",
      "2 m L^2 θ_dd + 4 m L L_d θ_d = 2 m L r_dd cos(θ) - 2 m g L sin(θ)"),
     ("m L^2 theta_dd + 2 m L L_d theta_d + m g L sin(theta) + m L r_dd cos(theta) = 0",
      "m L^2 theta_dd + m L L_d theta_d + m g L sin(theta) - m L r_dd cos(theta) = 0")),
    ("ex15.1", "r", sp.Eq((M + m) * rdd - m * L * thdd * sp.cos(th) - m * Ldd * sp.sin(th)
                          - 2 * m * Ld * thd * sp.cos(th) + m * L * thd**2 * sp.sin(th), f_r),
     ("(M+m) r_dd - m L theta_dd cos(theta) - m L_dd sin(theta) - 2 m L_d theta_d cos(theta)"
      " + m L theta_d^2 sin(theta) = f_r",
      "f_r + mLθ_dd cos(θ) + mL_dd sin(θ) + 2mL_dθ_d cos(θ) = (M+m)r_dd + mLθ_d² sin(θ)"),
     ("(M+m) r_dd - m L theta_dd cos(theta) - m L_dd sin(theta) - 2 m L_d theta_d cos(theta)"
      " - m L theta_d^2 sin(theta) = f_r",
      "M r_dd - m L theta_dd cos(theta) - m L_dd sin(theta) - 2 m L_d theta_d cos(theta)"
      " + m L theta_d^2 sin(theta) = f_r")),
    ("ex15.1", "L", sp.Eq(m * Ldd - m * rdd * sp.sin(th) - m * L * thd**2
                          - m * g * sp.cos(th), f_L),
     ("m L_dd - m r_dd sin(theta) - m L theta_d^2 - m g cos(theta) = f_L",
      "mL_dd = f_L + m r_dd sin(θ) + mLθ_d² + mg cos(θ)"),
     ("m L_dd - m r_dd sin(theta) - m L theta_d^2 + m g cos(theta) = f_L",
      "m L_dd - m r_dd sin(theta) + m L theta_d^2 - m g cos(theta) = f_L")),
    ("ex15.2", "exact", alpha_d * dq**2 / 2 - 2 * zeta * alpha * sp.sqrt(Lm / g) * dq_d**2,
     ("-2 zeta alpha sqrt(L_m/g) dq_d^2 + alpha_d dq^2/2",
      "alpha_d*dq^2/2 - 2*zeta*alpha*sqrt(L_m)*dq_d^2/sqrt(g)"),
     ("-2 zeta alpha sqrt(L_m/g) dq_d^2", "-2 zeta alpha sqrt(L_m/g) dq_d^2 + alpha_d dq^2")),
    ("ex15.2", "approx", -2 * zeta * alpha * sp.sqrt(Lm / g) * dq_d**2,
     ("-2 zeta alpha sqrt(L_m/g) dq_d^2", "-2ζα√(L_m/g) δq_d²"),
     ("-2 zeta alpha sqrt(g/L_m) dq_d^2", "2 zeta alpha sqrt(L_m/g) dq_d^2")),
    ("ex15.3", "xu", None, ("1/(T_d s + 1)", "(1/T_d)/(s + 1/T_d)"),
     ("s/(T_d s+1)", "T_d s + 1")),
    ("ex15.3", "yu", s / (Td * s + 1), ("s/(T_d s+1)", "(1/T_d)(1 - 1/(T_d s+1))"),
     ("1/(T_d s+1)", "-s/(T_d s + 1)")),
    # A.15 item 3: ẋ = (u - x)/T_d, y = (u - x)/T_d
    ("ex15.4", "a", -1 / Td, ("-1/T_d", "-T_d^(-1)"), ("1/T_d", "-T_d")),
    ("ex15.4", "b", 1 / Td, ("1/T_d", "T_d^-1"), ("-1/T_d", "T_d")),
    ("ex15.4", "c", -1 / Td, ("-1/T_d", "-1/Td"), ("1/T_d", "-1")),
    ("ex15.4", "d", 1 / Td, ("1/T_d", "1/Td"), ("0", "-1/T_d")),
    # (15.25) as printed (the appendix says 省略)
    ("ex15.5", "char", sp.Eq(s**3 + (2 * zeta * wm + 1 / Tr) * s**2 + wm**2 * s + wm**2 / Tr, 0),
     ("s^3 + (2 zeta omega_m + 1/T_r) s^2 + omega_m^2 s + omega_m^2/T_r = 0",
      "s³+(2ζω_m+1/T_r)s²+ω_m²s+ω_m²/T_r"),
     ("s^3 + (2 zeta omega_m - 1/T_r) s^2 + omega_m^2 s + omega_m^2/T_r = 0",
      "s^3 + (2 zeta omega_m + 1/T_r) s^2 + omega_m^2/T_r = 0")),
    # a2 a1 - a0 from the printed (15.25); (15.26): T_r > 0, ζω_m > 0
    ("ex15.6", "H2", (2 * zeta * wm + 1 / Tr) * wm**2 - wm**2 / Tr,
     ("2 zeta omega_m^3", "(2ζω_m + 1/T_r)ω_m² - ω_m²/T_r"),
     ("2 zeta omega_m^2", "-2 zeta omega_m^3")),
    ("ex15.6", "conditions", ("a", "b"), ("a, b", "b,a"), ("a", "a, b, c")),
    ("ex15.7", "poles", [0, -2 + 1j * np.sqrt(21), -2 - 1j * np.sqrt(21)],
     ("0, -2+j sqrt(21), -2-j sqrt(21)", "-2 ± 4.5826j, 0"),
     ("0, 2 ± j sqrt(21)", "-2 ± j sqrt(21)")),
    ("ex15.7", "zeros", [5j, -5j], ("5j, -5j", "-5i, 5i"), ("5, -5", "5j")),
    ("ex15.7", "asymptote", np.pi, ("pi", "3.1416"), ("pi/2", "0")),
    ("ex16.1", "theta", sp.Eq((m * L**2 + I) * thdd + m * L * R * phdd * sp.cos(th)
                              - m * g * L * sp.sin(th), -tau),
     ("(m L^2 + I) theta_dd + m L R phi_dd cos(theta) - m g L sin(theta) = -tau",
      "(mL² + I)θ_dd + τ = mgL sin(θ) - mLRφ_dd cos(θ)"),
     ("(m L^2 + I) theta_dd + m L R phi_dd cos(theta) - m g L sin(theta) = tau",
      "(m L^2 + I) theta_dd + m L R phi_dd - m g L sin(theta) = -tau")),
    ("ex16.1", "phi", sp.Eq(((M + m) * R**2 + J) * phdd + m * L * R * thdd * sp.cos(th)
                            - m * L * R * thd**2 * sp.sin(th), tau),
     ("((M+m)R^2 + J) phi_dd + m L R theta_dd cos(theta) - m L R theta_d^2 sin(theta) = tau",
      "((M+m)R²+J)φ_dd + mLRθ_dd cos(θ) - τ = mLRθ_d² sin(θ)"),
     ("((M+m)R^2 + J) phi_dd + m L R theta_dd cos(theta) + m L R theta_d^2 sin(theta) = tau",
      "((M+m)R^2 + J) phi_dd + m L R theta_dd cos(theta) - m L R theta_d^2 sin(theta) = -tau")),
    # (16.13), (16.15)
    ("ex16.2", "L1", (1 + I / (m * L**2) + R / L) / (1 / L + ((M + m) * R**2 + J) / (m * L**2 * R)),
     ("R(I + mL^2 + mLR)/((M+m)R^2 + J + mLR)",
      "(1 + I/(mL^2) + R/L)/(1/L + ((M+m)R^2+J)/(mL^2 R))"),
     ("((M+m)R^2 + J + mLR)/(R(I + mL^2 + mLR))", "(I + mL^2 + mLR)/((M+m)R^2 + J + mLR)")),
    ("ex16.2", "qdd_theta", L1 / L0 * g * th, ("L_1 g theta/L_0", "g L₁ θ/L₀"),
     ("L_0 g theta/L_1", "g theta/L_0")),
    ("ex16.2", "qdd_qr", g / L0 * (q - r), ("g(q-r)/L_0", "g q/L_0 - g r/L_0"),
     ("g(r-q)/L_0", "g(q-r) L_0")),
    ("ex16.3", "k0", 1 / (1 + f1 + f3), ("1/(1+f_1+f_3)", "1/(f1 + f3 + 1)"),
     ("1/(1+f_1+f_2)", "-1/(1+f1+f3)")),
    ("ex16.3", "k0_placed", None, ("-omega_n/epsilon", "-ωn/ε"),
     ("omega_n/epsilon", "-epsilon/omega_n")),
    ("ex16.3", "k0_value", -5, ("-5", "-5.0"), ("5", "-0.2")),
    ("ex16.4", "det", wn**2 / (L1**2 * R**2), ("omega_n^2/(L_1^2 R^2)", "(ω_n/(L₁R))²"),
     ("-omega_n^2/(L_1^2 R^2)", "omega_n^2/(L_1^2 R)")),
    ("ex16.5", "Mc", sp.Matrix([[0, 0, -wn**2 / T], [0, -wn**2 / T, wn**2 / T**2],
                                [1 / T, -1 / T**2, 1 / T**3]]),
     ("[0, 0, -wn^2/T; 0, -wn^2/T, wn^2/T^2; 1/T, -1/T^2, 1/T^3]",
      "[[0,0,-ω_n²/T],[0,-ω_n²/T,ω_n²/T²],[T^-1,-T^-2,T^-3]]"),
     ("[0, 0, 1/T; 0, -wn^2/T, -1/T^2; -wn^2/T, wn^2/T^2, 1/T^3]",
      "[0, 0, wn^2/T; 0, wn^2/T, wn^2/T^2; 1/T, -1/T^2, 1/T^3]")),
    ("ex16.5", "controllable", True, ("true", "はい"), ("false", "×")),
    ("ex16.5", "Mo", sp.Matrix([[1, 0, 0], [0, 1, 0], [wn**2, 0, -wn**2]]),
     ("[1 0 0; 0 1 0; wn^2 0 -wn^2]", "[[1,0,0],[0,1,0],[ω_n²,0,-ω_n²]]"),
     ("[1 0 0; 0 1 0; wn^2 0 wn^2]", "[1 0 wn^2; 0 1 0; 0 0 -wn^2]")),
    ("ex16.5", "observable", True, ("yes", "○"), ("no", "0")),
    # A.16.6 prints (ω_n + ε)/(s − ω): a typo for s − ω_n (the pole of Ã at ω_n)
    ("ex16.6", "GF", (wn + eps) / (s - wn),
     ("(omega_n + epsilon)/(s - omega_n)", "-(ωn+ε)/(ωn - s)"),
     ("(omega_n + epsilon)/(s + omega_n)", "(omega_n - epsilon)/(s - omega_n)")),
    # fig. A.5 only: G_F(0) = -(ω_n + ε)/ω_n, one encirclement, stable
    ("ex16.7", "G0_1", -(1 + 0.2), ("-1.2", "-6/5"), ("1.2", "-0.8333")),
    ("ex16.7", "G0_2", -(1 + 0.01), ("-1.01", "-101/100"), ("-1", "1.01")),
    ("ex16.7", "N", 1, ("1", "1.0"), ("-1", "0")),
    ("ex16.7", "Z", 0, ("0", "0.0"), ("1", "2")),
]


def _num(e: Any, vals: dict[str, float]) -> complex:
    if isinstance(e, (int, float)):
        return complex(e)
    return complex(e.subs({x: vals[x.name] for x in e.free_symbols}).evalf())


def _points(n: int = 3) -> list[dict[str, float]]:
    rnd = random.Random(916)
    names = {x.name for x in (M0, g, T, L, k, s, t, mu1, m, M, R, I, J, th, thd, thdd, rdd, Ld,
                              Ldd, phdd, tau, f_r, f_L, wm, zeta, Tr, Td, wn, eps, L0, L1, q,
                              r, alpha, alpha_d, dq, dq_d, Lm, f1, f3, S("f_2"))}
    return [{nm: rnd.uniform(0.6, 2.5) for nm in names} for _ in range(n)]


def _agrees(key: Any, app: Any) -> bool:
    pts = _points()
    if isinstance(app, sp.MatrixBase):
        key = sp.Matrix(key)
        return key.shape == app.shape and all(
            abs(_num(a, p) - _num(b, p)) < 1e-9 * (1 + abs(_num(b, p)))
            for a, b in zip(key, app, strict=True) for p in pts)
    if isinstance(app, sp.Equality):
        ka, aa = key.lhs - key.rhs, app.lhs - app.rhs
        ratios = [_num(ka, p) / _num(aa, p) for p in pts]
        return all(abs(x - 1) < 1e-9 for x in ratios)  # same form as printed
    if isinstance(app, (bool, tuple)):
        return key == app
    if isinstance(app, list):
        def order(zs: Any) -> list[complex]:
            return sorted(np.round(np.asarray(zs, complex), 9).tolist(),
                          key=lambda z: (z.real, z.imag))

        return order(key) == order(app)
    if isinstance(app, (int, float)):
        return abs(complex(key) - app) <= 1e-3 * abs(app) + 1e-9
    return all(abs(_num(key, p) - _num(app, p)) < 1e-9 * (1 + abs(_num(app, p))) for p in pts)


def _lecture(ex_id: str) -> dict[str, float]:
    return get_exercise(ex_id).variant_for(None)


def test_every_exercise_of_ch9_to_16_exists() -> None:
    found = [ex.id for ex in list_exercises() if ex.chapter is not None and 9 <= ex.chapter <= 16]
    assert found == EXPECTED_IDS
    for ex in list_exercises():
        if ex.chapter is not None and ex.chapter >= 9:
            assert ex.statement.ja and ex.statement.en and ex.parts
            assert len({p.id for p in ex.parts}) == len(ex.parts)


def test_every_autograded_part_has_a_case() -> None:
    cased = {(e, p) for e, p, *_ in CASES}
    for ex in list_exercises():
        if ex.chapter is None or ex.chapter < 9:  # the papers' own test checks theirs
            continue
        for p in ex.parts:
            if not isinstance(p.kind, (FreeTextAnswer, SelfCheckAnswer)):
                assert (ex.id, p.id) in cased, (ex.id, p.id)


@pytest.mark.parametrize(("ex_id", "part_id", "app", "goods", "bads"), CASES,
                         ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_key_agrees_with_appendix_and_grades(ex_id: str, part_id: str, app: Any,
                                             goods: tuple[str, str],
                                             bads: tuple[str, str]) -> None:
    ex = get_exercise(ex_id)
    v = _lecture(ex_id)
    key = ex.part(part_id).key(v)
    if app is not None:
        assert _agrees(key, app), (key, app)
    for a in goods:
        res = ex.grade(part_id, a, v)
        assert res.verdict == "correct", (a, res)
    for a in bads:
        res = ex.grade(part_id, a, v)
        assert res.verdict != "correct", (a, res)
        assert res.correct is not True


# ------------------------------------------------------------------ keys vs the models


def test_state_equations_realize_the_transfer_functions() -> None:
    A, B, C = ss_fig96()
    G = sp.cancel((C * (s * sp.eye(4) - A).inv() * B)[0])
    g1, g2 = ch10.g_bar()
    assert sp.simplify(G - (g1 + g2)) == 0  # (10.13)
    kk, LL, TT = ch13.k, ch13.L, ch13.T
    pade = (LL**2 * s**2 - 6 * LL * s + 12) / (LL**2 * s**2 + 6 * LL * s + 12)  # (13.2)
    for (A, B, C), G1 in ((ch13.ss13(), kk / s), (ch14.ss14(), kk / (TT * s + 1))):
        Gs = (C * (s * sp.eye(3) - A).inv() * B)[0]
        assert sp.simplify(Gs - G1 * pade) == 0
    # the decoupled forms keep the transfer function
    for ss, sst in ((ch13.ss13(), ch13.ss13_tilde()), (ch14.ss14(), ch14.ss14_tilde())):
        G_a = (ss[2] * (s * sp.eye(3) - ss[0]).inv() * ss[1])[0]
        G_b = (sst[2] * (s * sp.eye(3) - sst[0]).inv() * sst[1])[0]
        assert sp.simplify(G_a - G_b) == 0
        assert sst[0][0, 1:] == sp.zeros(1, 2)


def test_ch15_models() -> None:
    d = ch15.differentiator()
    TdS = next(iter(d["A"].free_symbols))
    assert sp.simplify(d["C"] * d["B"] / (s - d["A"]) + d["D"] - s / (TdS * s + 1)) == 0
    # 1 + K G_0 = 0 with K = 1/T_r is (15.25) times s(s^2 + 2ζω_m s + ω_m^2)/… (15.46)
    p = ch15.char_poly_1524()
    w, z, Trs = ch15.omega_m, ch15.zeta, ch15.T_r
    G0 = (s**2 + w**2) / (s * (s**2 + 2 * z * w * s + w**2))
    assert sp.simplify(p - s * (s**2 + 2 * z * w * s + w**2) * (1 + G0 / Trs)) == 0
    rl = ch15.root_locus_data(5.0, 0.4)
    assert rl["max_real"] < 0


def test_ch16_models() -> None:
    A, B, C = ch16.ss_1620()
    # (16.20) realizes G_1 G_2 of (16.17), (16.18)
    G = (C * (s * sp.eye(3) - A).inv() * B)[0]
    G12 = -ch16.omega_n**2 / (s**2 - ch16.omega_n**2) / (ch16.T * s + 1)
    assert sp.simplify(G - G12) == 0
    # the closed-loop poles of F are (16.22)
    F = ch16.place_poles()
    cp = sp.factor((s * sp.eye(3) - (A - B * F)).det())
    want = (s + 1 / ch16.T) * (s + ch16.omega_n) * (s + ch16.eps)
    assert sp.simplify(cp - sp.expand(want)) == 0
    # exercise 16.6 also by the route of the text: F~ (sI - A~)^{-1} B~
    At = sp.Matrix([[ch16.omega_n, 0, 0], [0, -ch16.omega_n, 1], [0, 0, -1 / ch16.T]])
    Bt = sp.Matrix([1, 0, 1])
    Ft = sp.Matrix([[ch16.omega_n + ch16.eps, 0, 0]])
    assert sp.simplify((Ft * (s * sp.eye(3) - At).inv() * Bt)[0] - ch16.G_F()) == 0
    # ch. 16.3: "(16.24) 式による計算値は k_0 = -5" for ε = 0.2 ω_n
    assert get_exercise("ex16.3").part("k0_value").key({}) == -5


def test_ch12_key_matches_the_tank_model() -> None:
    from sims.plants.tank import orifice_time_constant

    for h0, f in ((0.12, 0.9), (0.08, 0.7)):
        key = get_exercise("ex12.1").part("T").key({"h0": h0, "f": f})
        assert key == pytest.approx(orifice_time_constant(h0, f=f), rel=1e-12)


# ------------------------------------------------------------------ variants


@pytest.mark.parametrize("ex_id", ["ex12.1", "ex15.7", "ex16.7"])
def test_variants_per_student(ex_id: str) -> None:
    ex = get_exercise(ex_id)
    va, vb = ex.variant_for("alice@example.jp"), ex.variant_for("bob@example.jp")
    assert va != vb
    assert ex.variant_for("alice@example.jp") == va
    assert ex.variant_for(None) == ex.lecture_variant
    rendered = ex.render(va)
    assert "{" + next(iter(va)) + "}" not in rendered["statement"]["ja"]
    if ex_id == "ex12.1":
        ka, kb = (f"{ex.part('T').key(v):.6g}" for v in (va, vb))
        assert ex.grade("T", ka, va).verdict == "correct"
        assert ex.grade("T", kb, vb).verdict == "correct"
        assert ex.grade("T", kb, va).verdict != "correct"
        assert ex.grade("T", ka, vb).verdict != "correct"
        assert f"{va['h0']:g}" in rendered["statement"]["ja"]
    elif ex_id == "ex15.7":
        fmt = ", ".join
        ka, kb = (fmt(f"{z.real:.6f}{z.imag:+.6f}j" for z in ex.part("poles").key(v))
                  for v in (va, vb))
        assert ex.grade("poles", ka, va).verdict == "correct"
        assert ex.grade("poles", kb, va).verdict != "correct"
        assert ex.grade("poles", kb, vb).verdict == "correct"
    else:
        ka, kb = (f"{ex.part('G0_1').key(v):.6g}" for v in (va, vb))
        assert ex.grade("G0_1", ka, va).verdict == "correct"
        assert ex.grade("G0_1", kb, va).verdict != "correct"


# ------------------------------------------------------------------ free text, self-check


def test_free_text_parts_are_pending() -> None:
    ex = get_exercise("ex12.2")
    assert [p.id for p in ex.parts] == ["1", "2", "3", "4"]
    for p in ex.parts:
        assert isinstance(p.kind, FreeTextAnswer) and p.model_answer is not None
        res = ex.grade(p.id, "歯車で液体を送るポンプ", {})
        assert res.verdict == "pending" and res.correct is None


@pytest.mark.parametrize(("ex_id", "part_id", "shown"), [
    ("ex15.3", "why", "T_d"), ("ex15.7", "sketch", "4.58"), ("ex16.7", "plot", "-1.2")])
def test_self_check_shows_the_model_answer(ex_id: str, part_id: str, shown: str) -> None:
    ex = get_exercise(ex_id)
    res = ex.grade(part_id, "my sketch", ex.variant_for(None))
    assert res.verdict == "self_check" and res.show_model_answer
    assert shown in res.model_answer
    assert ex.part(part_id).model_answer is not None


def test_render_never_contains_a_key() -> None:
    for ex in list_exercises():
        if ex.chapter is None or ex.chapter < 9:  # the papers' own test checks theirs
            continue
        out = ex.render(ex.variant_for(None))
        assert set(out) == {"id", "chapter", "number", "title", "source", "statement",
                            "variant", "parts"}
        for part, rendered in zip(ex.parts, out["parts"], strict=True):
            extra = set(rendered) - {"id", "prompt", "kind", "max_score"}
            # a choice part shows its options (the question), never which are right
            assert extra <= {"choices", "multiple"}
            if extra:
                assert rendered["choices"] == list(part.kind.choices)
