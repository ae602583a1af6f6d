"""The lecture's numbered equations that exercise statements cite, as the lecture prints them.

An exercise that says "(3.2), (3.5) 式を代入し" shows those equations under its statement
(:attr:`Exercise.equations <exercises.bank.base.Exercise.equations>`). The TeX here is
copied from the lecture text (its ``$$ … (N.M)$$`` displays, the number dropped; the
unnumbered "ただし …" displays printed right after an equation are its ``where``). Only
equations an exercise is *given* are cited — never the ones it asks to derive (a test
checks the titles and "導出せよ / 示せ / 確認せよ" clauses).

The papers' exercises cite the papers' own equations (:data:`PAPER_EQUATIONS`, numbered
as each paper numbers them: ``"18"`` is (18) of that paper), through :func:`cite_paper`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["LECTURE_EQUATIONS", "PAPER_EQUATIONS", "CitedEquation", "cite", "cite_paper"]


@dataclass(frozen=True)
class CitedEquation:
    """One numbered lecture equation.

    Parameters
    ----------
    number : str
        ``"3.2"`` (shown as ``(3.2)``).
    tex : str
        The display, as the lecture prints it, without its number.
    where : tuple of str
        The unnumbered displays printed with it (definitions of its symbols).
    """

    number: str
    tex: str
    where: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"number": self.number, "tex": self.tex, "where": list(self.where)}


LECTURE_EQUATIONS: dict[str, CitedEquation] = {
    "1.3": CitedEquation(
        "1.3",
        r"\frac{E_o(s)}{E_i(s)} = \frac{1}{T_{11}T_{22}s^2 + (T_{11} + T_{22} + T_{12})s + 1}"),
    "1.4": CitedEquation(
        "1.4",
        r"\frac{E_o(s)}{E_i(s)} = \frac{1}{(T_1s + 1)(T_2s + 1)}"),
    "2.2": CitedEquation(
        "2.2",
        r"G_2(s) = \frac{Y_2(s)}{U(s)} = \frac{b_0}{s + a_0} + d"),
    "2.3": CitedEquation(
        "2.3",
        r"\dot{x}_2(t) = -a_0 x_2(t) + u(t)"),
    "2.4": CitedEquation(
        "2.4",
        r"y_2(t) = b_0 x_2(t) + du(t)"),
    "2.5": CitedEquation(
        "2.5",
        r"\dot{x}(t) = \begin{bmatrix} -\frac{1}{T} & \frac{4}{L} \\ 0 & -\frac{2}{L} "
        r"\end{bmatrix} x(t) + \begin{bmatrix} -1 \\ 1 \end{bmatrix} u(t), \quad x(t) = "
        r"\begin{bmatrix} x_1(t) \\ x_2(t) \end{bmatrix}"),
    "2.6": CitedEquation(
        "2.6",
        r"y(t) = \begin{bmatrix} \frac{k}{T} & 0 \end{bmatrix} x(t)"),
    "2.8": CitedEquation(
        "2.8",
        r"\dot{z}(t) = \begin{bmatrix} -\frac{1}{T} & 0 \\ 0 & -\frac{2}{L} \end{bmatrix} z(t) + "
        r"\begin{bmatrix} \frac{2T+L}{2T-L} \\ 1 \end{bmatrix} u(t), \quad z(t) = \begin{bmatrix} "
        r"z_1(t) \\ z_2(t) \end{bmatrix}"),
    "3.2": CitedEquation(
        "3.2",
        r"G(s) = G_1(s)G_2(s)",
        where=(
            r"G_1(s) = \frac{k}{Ts + 1}, \quad G_2(s) = e^{-Ls}",
        )),
    "3.4": CitedEquation(
        "3.4",
        r"f(s) = \frac{1}{T_c s + 1}"),
    "3.5": CitedEquation(
        "3.5",
        r"K(s) = f(s)G_1(s)^{-1}"),
    "5.11": CitedEquation(
        "5.11",
        r"F_0 = \frac{1}{T^2}, \quad F_1 = \frac{2}{T}"),
    "5.15": CitedEquation(
        "5.15",
        r"F_0 = \frac{1}{T^2}, \quad F_1 = \frac{2}{T}"),
    "6.4": CitedEquation(
        "6.4",
        r"G_2(s) = \frac{u(s)}{v(s)} = \frac{b_0}{s + a_0} + d"),
    "6.5": CitedEquation(
        "6.5",
        r"\dot{x}_2(t) = -a_0 x_2(t) + v(t)"),
    "6.6": CitedEquation(
        "6.6",
        r"u(t) = b_0 x_2(t) + d v(t)"),
    "6.7": CitedEquation(
        "6.7",
        r"\dot{x}(t) = \begin{bmatrix} 0 & \frac{4}{L} \\ 0 & -\frac{2}{L} \end{bmatrix} x(t) + "
        r"\begin{bmatrix} -1 \\ 1 \end{bmatrix} v(t), \quad x(t) = \begin{bmatrix} x_1(t) \\ "
        r"x_2(t) \end{bmatrix}"),
    "6.8": CitedEquation(
        "6.8",
        r"y(t) = \begin{bmatrix} k & 0 \end{bmatrix} x(t)"),
    "6.10": CitedEquation(
        "6.10",
        r"\dot{z}(t) = \begin{bmatrix} 0 & 0 \\ 0 & -\frac{2}{L} \end{bmatrix} z(t) + "
        r"\begin{bmatrix} 1 \\ 1 \end{bmatrix} v(t), \quad z(t) = \begin{bmatrix} z_1(t) \\ "
        r"z_2(t) \end{bmatrix}"),
    "8.3": CitedEquation(
        "8.3",
        r"x_a = \begin{bmatrix} x \\ x_i \end{bmatrix} = \left[ \begin{array}{cccc|c} q & \dot{q} "
        r"& r & u_1 & x_i \end{array} \right]' = \left[ \begin{array}{cccc|c} x_1 & x_2 & x_3 & "
        r"x_4 & x_i \end{array} \right]'"),
    "8.4": CitedEquation(
        "8.4",
        r"\dot{x}_a(t) = A_a x_a(t) + B_a v(t) + B_r r_f"),
    "8.5": CitedEquation(
        "8.5",
        r"q(t) = C_a x_a(t)",
        where=(
            r"A_a = \begin{bmatrix} A & 0 \\ -C & 0 \end{bmatrix} = \left[ \begin{array}{cccc|c} "
            r"0 & 1 & 0 & 0 & 0 \\ \omega_n^2 & 0 & -\omega_n^2 & 0 & 0 \\ 0 & 0 & -\frac{2}{T} & "
            r"1 & 0 \\ 0 & 0 & -\frac{1}{T^2} & 0 & 0 \\ -1 & 0 & 0 & 0 & 0 \end{array} \right], "
            r"\quad B_a = \begin{bmatrix} B \\ 0 \end{bmatrix} = \begin{bmatrix} 0 \\ 0 \\ 0 \\ "
            r"\frac{1}{T^2} \\ 0 \end{bmatrix}",
            r"B_r = \begin{bmatrix} 0 \\ 1 \end{bmatrix} = \begin{bmatrix} 0 \\ 0 \\ 0 \\ 0 \\ 1 "
            r"\end{bmatrix}, \quad C_a = \begin{bmatrix} C & 0 \end{bmatrix} = \left[ "
            r"\begin{array}{cccc|c} 1 & 0 & 0 & 0 & 0 \end{array} \right]",
        )),
    "9.22": CitedEquation(
        "9.22",
        r"\dot{x}_b(t) = A_b x_b + B_b \theta(t), \quad r(t) = C_b x_b(t)",
        where=(
            r"A_b = \begin{bmatrix} 0 & 1 \\ 0 & 0 \end{bmatrix}, \quad B_b = \begin{bmatrix} 0 "
            r"\\ M_0 g \end{bmatrix}, \quad C_b = \begin{bmatrix} 1 & 0 \end{bmatrix}, \quad x_b "
            r"= \begin{bmatrix} r \\ \dot{r} \end{bmatrix}",
        )),
    "9.23": CitedEquation(
        "9.23",
        r"\dot{\hat{x}}_b(t) = (A_b - K C_b) \hat{x}_b(t) + B_b \theta(t) + K r(t)"),
    "10.2": CitedEquation(
        "10.2",
        r"\dot{x}(t) = Ax(t) + Bv(t)"),
    "10.3": CitedEquation(
        "10.3",
        r"r(t) = Cx(t)",
        where=(
            r"x = \begin{bmatrix} r \\ \dot{r} \\ \theta \\ u_1 \end{bmatrix}, \quad A = \left[ "
            r"\begin{array}{cc|cc} 0 & 1 & 0 & 0 \\ 0 & 0 & M_0g & 0 \\ \hline 0 & 0 & "
            r"-\frac{2}{T} & 1 \\ 0 & 0 & -\frac{1}{T^2} & 0 \end{array} \right] = "
            r"\begin{bmatrix} A_{11} & A_{12} \\ 0 & A_{22} \end{bmatrix}, \quad B = "
            r"\begin{bmatrix} 0 \\ 0 \\ 0 \\ \frac{1}{T^2} \end{bmatrix}",
            r"C = \begin{bmatrix} 1 & 0 & 0 & 0 \end{bmatrix}",
        )),
    "10.5": CitedEquation(
        "10.5",
        r"z = Sx"),
    "10.6": CitedEquation(
        "10.6",
        r"S = \begin{bmatrix} \frac{1}{M_0g} & \frac{1+2T}{M_0g} & T^2 & T^2 \\ 0 & "
        r"\frac{1}{M_0g} & 0 & T^2 \\ 0 & 0 & 1 & 0 \\ 0 & 0 & 0 & 1 \end{bmatrix}"),
    "10.7": CitedEquation(
        "10.7",
        r"\dot{z}(t) = \bar{A}z(t) + \bar{B}v(t)"),
    "10.8": CitedEquation(
        "10.8",
        r"r(t) = \bar{C}z(t)",
        where=(
            r"\bar{A} = SAS^{-1} = \begin{bmatrix} A_{11} & 0 \\ 0 & A_{22} \end{bmatrix}, \quad "
            r"\bar{B} = SB = \begin{bmatrix} 1 \\ 1 \\ 0 \\ \frac{1}{T^2} \end{bmatrix} = "
            r"\begin{bmatrix} \bar{B}_1 \\ \bar{B}_2 \end{bmatrix}",
            r"\bar{C} = CS^{-1} = \left[ M_0g \quad -M_0g(1+2T) \mid -M_0gT^2 \quad 2M_0gT^3 "
            r"\right] = \left[ \bar{C}_1 \quad \bar{C}_2 \right]",
        )),
    "13.4": CitedEquation(
        "13.4",
        r"G_2(s) = \frac{u(s)}{v(s)} = \frac{b_1s + b_0}{s^2 + a_1s + a_0} + d"),
    "13.5": CitedEquation(
        "13.5",
        r"\dot{x}_2(t) = \begin{bmatrix} 0 & 1 \\ -a_0 & -a_1 \end{bmatrix} x_2(t) + "
        r"\begin{bmatrix} 0 \\ 1 \end{bmatrix} v(t)"),
    "13.6": CitedEquation(
        "13.6",
        r"u(t) = \begin{bmatrix} b_0 & b_1 \end{bmatrix} x_2(t) + dv(t)"),
    "13.9": CitedEquation(
        "13.9",
        r"\dot{x}(t) = \begin{bmatrix} 0 & 0 & -\frac{12}{L} \\ 0 & 0 & 1 \\ 0 & -\frac{12}{L^2} "
        r"& -\frac{6}{L} \end{bmatrix} x(t) + \begin{bmatrix} 1 \\ 0 \\ 1 \end{bmatrix} v(t), "
        r"\quad x(t) = \begin{bmatrix} x_1(t) \\ x_2(t) \end{bmatrix}"),
    "13.10": CitedEquation(
        "13.10",
        r"y(t) = \begin{bmatrix} k & 0 & 0 \end{bmatrix} x(t)"),
    "14.9": CitedEquation(
        "14.9",
        r"\dot{x}(t) = \begin{bmatrix} -\frac{1}{T} & 0 & -\frac{12}{TL} \\ 0 & 0 & 1 \\ 0 & "
        r"-\frac{12}{L^2} & -\frac{6}{L} \end{bmatrix} x(t) + \begin{bmatrix} \frac{1}{T} \\ 0 \\ "
        r"1 \end{bmatrix} v(t), \quad x(t) = \begin{bmatrix} x_1(t) \\ x_2(t) \end{bmatrix}"),
    "14.10": CitedEquation(
        "14.10",
        r"y(t) = \begin{bmatrix} k & 0 & 0 \end{bmatrix} x(t)"),
    "15.25": CitedEquation(
        "15.25",
        r"s^3 + \left(2\zeta\omega_m + \frac{1}{T_r}\right) s^2 + \omega_m^2 s + "
        r"\frac{\omega_m^2}{T_r} = 0"),
    "16.1": CitedEquation(
        "16.1",
        r"x = r + L \sin \theta, \quad y = L \cos \theta"),
    "16.2": CitedEquation(
        "16.2",
        r"\dot{x} = \dot{r} + L\dot{\theta} \cos \theta = R\dot{\varphi} + L\dot{\theta} \cos "
        r"\theta, \quad \dot{y} = -L\dot{\theta} \sin \theta"),
    "16.3": CitedEquation(
        "16.3",
        r"\begin{aligned} T &= \frac{1}{2}M\dot{r}^2 + \frac{1}{2}J\dot{\varphi}^2 + "
        r"\frac{1}{2}mv_G^2 + \frac{1}{2}I\dot{\theta}^2 \\ &= \frac{1}{2}MR^2\dot{\varphi}^2 + "
        r"\frac{1}{2}J\dot{\varphi}^2 + \frac{1}{2}m(\dot{x}^2 + \dot{y}^2) + "
        r"\frac{1}{2}I\dot{\theta}^2 \\ &= \frac{1}{2}\{(M+m)R^2 + J\}\dot{\varphi}^2 + mL "
        r"R\dot{\varphi}\dot{\theta} \cos \theta + \frac{1}{2}(mL^2 + I)\dot{\theta}^2 "
        r"\end{aligned}"),
    "16.4": CitedEquation(
        "16.4",
        r"V = mgL \cos \theta"),
    "16.5": CitedEquation(
        "16.5",
        r"\frac{d}{dt} \left( \frac{\partial T}{\partial \dot{\theta}} \right) - \frac{\partial "
        r"T}{\partial \theta} + \frac{\partial V}{\partial \theta} = -\tau"),
    "16.6": CitedEquation(
        "16.6",
        r"\frac{d}{dt} \left( \frac{\partial T}{\partial \dot{\varphi}} \right) - \frac{\partial "
        r"T}{\partial \varphi} + \frac{\partial V}{\partial \varphi} = \tau"),
    "16.9": CitedEquation(
        "16.9",
        r"(mL^2 + I)\ddot{\theta} + mL R\ddot{\varphi} - mgL\theta = -\tau"),
    "16.10": CitedEquation(
        "16.10",
        r"\{(M+m)R^2 + J\}\ddot{\varphi} + mL R\ddot{\theta} = \tau"),
    "16.20": CitedEquation(
        "16.20",
        r"\dot{x} = Ax + Bv"),
    "16.21": CitedEquation(
        "16.21",
        r"q = Cx",
        where=(
            r"A = \begin{bmatrix} 0 & 1 & 0 \\ \omega_n^2 & 0 & -\omega_n^2 \\ 0 & 0 & "
            r"-\frac{1}{T} \end{bmatrix}, \quad B = \begin{bmatrix} 0 \\ 0 \\ \frac{1}{T} "
            r"\end{bmatrix}, \quad C = \begin{bmatrix} 1 & 0 & 0 \end{bmatrix}",
        )),
    "16.44": CitedEquation(
        "16.44",
        r"\dot{x} = \begin{bmatrix} 0 & 1 & 0 & 0 \\ \omega_n^2 & 0 & -\omega_n^2 & 0 \\ 0 & 0 & "
        r"0 & 1 \\ 0 & 0 & 0 & 0 \end{bmatrix} x + \begin{bmatrix} 0 \\ 0 \\ 0 \\ 1 \end{bmatrix} "
        r"u"),
    "16.45": CitedEquation(
        "16.45",
        r"y = \begin{bmatrix} -\frac{1}{L_1} & 0 & \frac{1}{R} + \frac{1}{L_1} & 0 \\ 0 & "
        r"\frac{1}{L_1} & 0 & -\frac{1}{L_1} \end{bmatrix} x"),
}
"""Lecture equation number → the equation (only the ones some exercise cites)."""


def cite(*numbers: str) -> tuple[CitedEquation, ...]:
    """The cited equations, in the order given (KeyError for an unknown number)."""
    return tuple(LECTURE_EQUATIONS[n] for n in numbers)


PAPER_EQUATIONS: dict[str, dict[str, CitedEquation]] = {
    # seed 000: 並列回転型倒立振子の製作と安定化制御
    "parallel": {
        "10": CitedEquation(
            "10",
            r"\tau = -\frac{n^2 K_T K_E}{R_a} \dot{\phi} + \frac{n K_T}{R_a} u",
            where=(r"t_a = \frac{n^2 K_T K_E}{R_a} \quad t_b = \frac{n K_T}{R_a}",)),
        "30": CitedEquation(
            "30",
            r"M_c = [ B \ AB \ A^2B \cdots A^5B ]"),
    },
    # seed 001: スライディングモード制御による倒立振子のロバスト制御
    "smc": {
        "8": CitedEquation(
            "8",
            r"T = \begin{bmatrix} E_3 & -B_{11}B_{12}^{-1} \\ \mathbf{0}_{1\times3} & 1 "
            r"\end{bmatrix}"),
        "14": CitedEquation(
            "14",
            r"J = \int_{t_s}^{t} z_1^T Q_{11}^* z_1 + v^T Q_{22} v \, dt",
            where=(r"Q_{11}^* = Q_{11} - Q_{12}^T Q_{22}^{-1} Q_{12}",)),
        "15": CitedEquation(
            "15",
            r"\dot{z}_1 = \bar{A}_{11}^* z_1 + \bar{A}_{12} v, \ \bar{A}_{11}^* = \bar{A}_{11} "
            r"- \bar{A}_{12} Q_{22}^{-1} Q_{12}^T"),
        "18": CitedEquation(
            "18",
            r"S = [\bar{A}_{12}^T P + Q_{12}^T \quad Q_{22}]"),
        "26": CitedEquation(
            "26",
            r"u = -(S\bar{B}_1)^{-1}S\bar{A}z - \bar{\rho}\frac{\sigma}{\|\sigma\|}, \ "
            r"\bar{\rho} > 0"),
        "29": CitedEquation(
            "29",
            r"\frac{\sigma}{\|\sigma\|} \to \frac{\sigma}{\|\sigma\| + \delta}, \ \delta > 0"),
    },
}
"""Paper (``Exercise.paper``) → its equation number → the equation, as the paper prints it."""


def cite_paper(paper: str, *numbers: str) -> tuple[CitedEquation, ...]:
    """A paper's cited equations, in the order given (KeyError for an unknown one)."""
    return tuple(PAPER_EQUATIONS[paper][n] for n in numbers)
