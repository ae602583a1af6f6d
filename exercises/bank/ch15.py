"""Exercises of ch. 15 (crane with hoisting): equations of motion, the Lyapunov function
(15.16)/(15.17), the approximate differentiator, the characteristic equation (15.25), its
stability conditions (15.26) and the root locus of (15.46).

Keys are computed with sympy/numpy from the lecture's models: the equations of motion by
Lagrange's equations from the kinetic and potential energy of A.15 (load at
``(r - L sin θ, -L cos θ)``); ``V̇`` by differentiating (15.16) along (15.15); the
differentiator from ``s/(T_d s + 1) = (1/T_d)(1 - 1/(T_d s + 1))``; (15.25) as
``det(sI - A)`` of (15.24), itself built from (15.22), (15.23); the stability conditions by
the Hurwitz test and by sampling parameter sets (numpy eigenvalues); the root-locus numbers
(poles, zeros, asymptote, departure/arrival angles) of ``G_0(s)`` numerically.
"""

from __future__ import annotations

import itertools
import math
from functools import cache

import numpy as np
import sympy as sp

from ..kinds import (
    ChoiceAnswer,
    EquationAnswer,
    ExpressionAnswer,
    NumberAnswer,
    NumberSetAnswer,
    RationalFunctionAnswer,
    SelfCheckAnswer,
    specs,
)
from ..parser import SymbolSpec
from .base import Exercise, Part, Variant
from .ch09 import cached_key, linear_state_space, psym, rsym, s, t
from .equations import cite

#: method (1) (15.11): its linearized loop (15.24)–(15.26) and Lyapunov function (15.16)
METHOD1_SCENARIOS = ("fig15.10", "fig15.14")
#: the approximate differentiator s/(T_d s + 1) (fig. 15.28) runs in methods (2) and (3)
DIFFERENTIATOR_SCENARIOS = ("fig15.16", "fig15.20", "fig15.22", "fig15.26")

__all__ = ["EXERCISES", "char_poly_1524", "crane_eom", "lagrange_equations",
           "root_locus_data", "stability_choice_key"]

tt = sp.Symbol("t", real=True)


def lagrange_equations(Tk: sp.Expr, V: sp.Expr, q: sp.Function, rename: dict[str, str]
                       ) -> sp.Expr:
    """``d/dt(∂T/∂q̇) - ∂T/∂q + ∂V/∂q`` with time derivatives replaced by plain symbols.

    Parameters
    ----------
    Tk, V : sympy expressions
        Kinetic and potential energy in functions of ``t``.
    q : sympy applied function
        The generalized coordinate ``q(t)``.
    rename : dict
        ``name of coordinate → base name`` of the plain symbols (``theta`` → ``theta``,
        ``theta_d``, ``theta_dd``).

    Returns
    -------
    sympy expression
    """
    qd = sp.diff(q, tt)
    expr = sp.diff(sp.diff(Tk, qd), tt) - sp.diff(Tk, q) + sp.diff(V, q)
    return plain(sp.expand(sp.simplify(expr)), rename)


def plain(expr: sp.Expr, rename: dict[str, str]) -> sp.Expr:
    """Replace ``f(t)``, ``ḟ``, ``f̈`` by symbols ``f``, ``f_d``, ``f_dd``.

    All are real symbols except ``L`` (a rope length), which is positive.
    """
    funcs = sorted({a.func for a in expr.atoms(sp.core.function.AppliedUndef)},
                   key=lambda f: f.__name__)
    subs: dict[sp.Expr, sp.Expr] = {}
    for f in funcs:
        base = rename.get(f.__name__, f.__name__)
        subs[sp.diff(f(tt), tt, 2)] = sp.Symbol(f"{base}_dd", real=True)
        subs[sp.diff(f(tt), tt)] = sp.Symbol(f"{base}_d", real=True)
    expr = expr.subs(subs)
    return expr.subs({f(tt): sp.Symbol(rename.get(f.__name__, f.__name__),
                                       **({"positive": True} if f.__name__ == "L"
                                          else {"real": True})) for f in funcs})


m, M, g = psym("m M g")
f_r, f_L = rsym("f_r f_L")  # noqa: N816 (lecture symbols)


@cache
def crane_eom() -> tuple[sp.Eq, sp.Eq, sp.Eq]:
    """(15.1), (15.2), (15.3) by Lagrange's equations (A.15)."""
    th, r, L = (sp.Function(n)(tt) for n in ("theta", "r", "L"))
    x = r - L * sp.sin(th)
    y = -L * sp.cos(th)
    Tk = M * sp.diff(r, tt) ** 2 / 2 + m * (sp.diff(x, tt) ** 2 + sp.diff(y, tt) ** 2) / 2
    V = m * g * y
    names = {"theta": "theta", "r": "r", "L": "L"}
    e_th = lagrange_equations(Tk, V, th, names)
    e_r = lagrange_equations(Tk, V, r, names)
    e_L = lagrange_equations(Tk, V, L, names)
    return sp.Eq(e_th, 0), sp.Eq(e_r, f_r), sp.Eq(e_L, f_L)


_EOM_SYMS = (
    *specs("m", "M", "g", "L", domain="positive"),
    SymbolSpec("theta", domain="real", sample=(-1.2, 1.2)),
    SymbolSpec("theta_d", aliases=("dtheta", "thetadot"), domain="real"),
    SymbolSpec("theta_dd", aliases=("ddtheta", "thetaddot"), domain="real"),
    SymbolSpec("r", domain="real"),
    SymbolSpec("r_d", aliases=("dr", "rdot"), domain="real"),
    SymbolSpec("r_dd", aliases=("ddr", "rddot"), domain="real"),
    SymbolSpec("L_d", aliases=("dL", "Ldot"), domain="real"),
    SymbolSpec("L_dd", aliases=("ddL", "Lddot"), domain="real"),
    SymbolSpec("f_r", domain="real"),
    SymbolSpec("f_L", domain="real"),
)
_EOM = EquationAnswer(symbols=_EOM_SYMS)
_DOTS_JA = ("時間微分は $\\dot\\theta$ → `theta_d`, $\\ddot\\theta$ → `theta_dd`（$r, L$ も同様: "
            "`r_dd`, `L_d`, `L_dd`）と書く。")
_DOTS_EN = ("Write time derivatives as $\\dot\\theta$ → `theta_d`, $\\ddot\\theta$ → "
            "`theta_dd` (likewise `r_dd`, `L_d`, `L_dd`).")

EX15_1 = Exercise(
    15, 1, t("巻上げ式クレーン系の運動方程式", "Equations of motion of the hoisting crane"),
    t("巻上げ式クレーン系の運動方程式 (15.1), (15.2), (15.3) 式を導出せよ（荷の座標 "
      "$x = r - L\\sin\\theta$, $y = -L\\cos\\theta$、ロープの質量と摩擦は無視）。" + _DOTS_JA,
      "Derive the equations of motion (15.1), (15.2), (15.3) of the hoisting crane (load at "
      "$x = r - L\\sin\\theta$, $y = -L\\cos\\theta$; rope mass and friction neglected). "
      + _DOTS_EN),
    (Part("theta", t("$\\theta$ に関する運動方程式 (15.1)", "equation of $\\theta$ (15.1)"),
          _EOM, cached_key(lambda: crane_eom()[0]),
          appendix="(15.1) via Lagrange (A.15)"),
     Part("r", t("$r$ に関する運動方程式 (15.2)（右辺 $f_r$）",
                 "equation of $r$ (15.2) (right side $f_r$)"),
          _EOM, cached_key(lambda: crane_eom()[1]), appendix="(15.2) via Lagrange (A.15)"),
     Part("L", t("$L$ に関する運動方程式 (15.3)（右辺 $f_L$）",
                 "equation of $L$ (15.3) (right side $f_L$)"),
          _EOM, cached_key(lambda: crane_eom()[2]), appendix="(15.3) via Lagrange (A.15)")),
    "ch. 15.4, exercise 1; A.15")

# ----------------------------------------------------------------------------- ex15.2

alpha, zeta, L_m = psym("alpha zeta L_m")
alpha_d, dq, dq_d = rsym("alpha_d dq dq_d")


@cache
def lyapunov_derivative() -> tuple[sp.Expr, sp.Expr]:
    """``V̇`` of (15.16) along (15.15): exact (with ``α̇``) and with ``α̇ δq² ≃ 0`` (15.17)."""
    dq_dd = -alpha * dq - 2 * zeta * alpha * sp.sqrt(L_m / g) * dq_d  # (15.15)
    # V = dq_d²/2 + α dq²/2 (15.16); d/dt by the chain rule over (dq, dq_d, α)
    Vdot = dq_d * dq_dd + alpha_d * dq**2 / 2 + alpha * dq * dq_d
    exact = sp.expand(Vdot)
    approx = sp.simplify(exact.subs(alpha_d, 0))
    return exact, approx


_LYAP = ExpressionAnswer(symbols=(
    *specs("alpha", "zeta", "L_m", "g", domain="positive"),
    SymbolSpec("alpha_d", aliases=("dalpha", "alphadot"), domain="real"),
    SymbolSpec("dq", aliases=("δq",), domain="real"),
    SymbolSpec("dq_d", aliases=("δq_d", "dqdot"), domain="real")))

EX15_2 = Exercise(
    15, 2, t("(15.17) 式の確認", "Checking (15.17)"),
    t("(15.17) 式を確認せよ。すなわち、(15.16) 式 $V = \\frac12\\dot{\\delta q}^2 + "
      "\\frac12\\alpha\\,\\delta q^2$ の (15.15) 式 $\\ddot{\\delta q} = -\\alpha\\,\\delta q - "
      "2\\zeta\\alpha\\sqrt{L_m/g}\\,\\dot{\\delta q}$ に沿った時間微分を計算せよ。"
      "$\\delta q$ → `dq`, $\\dot{\\delta q}$ → `dq_d`, $\\dot\\alpha$ → `alpha_d` と書く。",
      "Check (15.17): compute the time derivative of (15.16) $V = \\frac12\\dot{\\delta q}^2 "
      "+ \\frac12\\alpha\\,\\delta q^2$ along (15.15) $\\ddot{\\delta q} = -\\alpha\\,\\delta q - "
      "2\\zeta\\alpha\\sqrt{L_m/g}\\,\\dot{\\delta q}$. Write $\\delta q$ → `dq`, "
      "$\\dot{\\delta q}$ → `dq_d`, $\\dot\\alpha$ → `alpha_d`."),
    (Part("exact", t("$\\dot V$（$\\dot\\alpha$ の項を含む厳密な式）",
                     "$\\dot V$ (exact, with the $\\dot\\alpha$ term)"),
          _LYAP, cached_key(lambda: lyapunov_derivative()[0]), appendix="省略"),
     Part("approx", t("$\\dot\\alpha\\,\\delta q^2 \\simeq 0$ のときの $\\dot V$",
                      "$\\dot V$ when $\\dot\\alpha\\,\\delta q^2 \\simeq 0$"),
          _LYAP, cached_key(lambda: lyapunov_derivative()[1]),
          appendix="(15.17): -2ζα√(L_m/g) dq_d²")),
    "ch. 15.4, exercise 2; A.15 (省略)", scenarios=METHOD1_SCENARIOS)

# ----------------------------------------------------------------------------- ex15.3/4

T_d = psym("T_d")


@cache
def differentiator() -> dict[str, sp.Expr]:
    """Fig. 15.28 from ``s/(T_d s+1) = (1/T_d)(1 - 1/(T_d s+1))``.

    The lag ``1/(T_d s + 1)`` is an integrator ``x = y/s`` in a loop with ``y = (u - x)/T_d``
    (A.15); then ``ẋ = (u - x)/T_d``, ``y = (u - x)/T_d``.
    """
    u, x, y = sp.symbols("u x y")
    sol = sp.solve([x - y / s, y - (u - x) / T_d], [x, y], dict=True)[0]
    xu, yu = sp.simplify(sol[x] / u), sp.simplify(sol[y] / u)
    xr = rsym("x_r")
    ur = rsym("u_r")
    xdot = (ur - xr) / T_d  # ẋ = y
    yout = (ur - xr) / T_d
    return {"x/u": xu, "y/u": yu, "A": sp.diff(xdot, xr), "B": sp.diff(xdot, ur),
            "C": sp.diff(yout, xr), "D": sp.diff(yout, ur)}


_TD_TF = RationalFunctionAnswer(symbols=specs("T_d", "s", domain="positive"))
_TD = ExpressionAnswer(symbols=specs("T_d", domain="positive"))

EX15_3 = Exercise(
    15, 3, t("近似微分のブロック線図", "Block diagram of the approximate differentiator"),
    t("近似微分の伝達関数は $\\frac{y(s)}{u(s)} = \\frac{s}{T_d s + 1} = \\frac{1}{T_d}"
      "\\left(1 - \\frac{1}{T_d s + 1}\\right)$ と変形できる。この式から図 15.28 のブロック線図"
      "（$u - x$ にゲイン $\\frac{1}{T_d}$ を掛けたものが $y$、$y$ を積分器 $\\frac1s$ に通した"
      "ものが $x$）を得る。このことを確認せよ。",
      "The approximate differentiator $\\frac{y(s)}{u(s)} = \\frac{s}{T_d s + 1}$ can be "
      "written $\\frac{1}{T_d}\\left(1 - \\frac{1}{T_d s + 1}\\right)$, which gives the block "
      "diagram of fig. 15.28 ($y$ is $u - x$ times the gain $\\frac{1}{T_d}$, and $x$ is $y$ "
      "through an integrator $\\frac1s$). Check this."),
    (Part("xu", t("図 15.28 の $x(s)/u(s)$", "$x(s)/u(s)$ of fig. 15.28"), _TD_TF,
          cached_key(lambda: differentiator()["x/u"]), appendix="(from A.15 item 3)"),
     Part("yu", t("図 15.28 の $y(s)/u(s)$", "$y(s)/u(s)$ of fig. 15.28"), _TD_TF,
          cached_key(lambda: differentiator()["y/u"]), appendix="s/(T_d s + 1)"),
     Part("why", t("なぜこの線図になるか説明せよ", "explain why the diagram follows"),
          SelfCheckAnswer(),
          cached_key(lambda: "\\frac{1}{T_d s+1} = \\frac{1/(T_d s)}{1 + 1/(T_d s)}: "
                             "x = \\frac{1}{s}y,\\ y = \\frac{1}{T_d}(u - x)"),
          model_answer=t(
              "$\\frac{1}{T_ds+1}$ は積分器 $\\frac{1}{T_ds}$ の負帰還ループ: "
              "$x = \\frac1s y$, $y = \\frac{1}{T_d}(u - x)$。すると $x = \\frac{1}{T_ds+1}u$ で、"
              "$y = \\frac{1}{T_d}(u - x) = \\frac{1}{T_d}(1 - \\frac{1}{T_ds+1})u = "
              "\\frac{s}{T_ds+1}u$。近似微分の出力は積分器の入力として取り出せる。",
              "$\\frac{1}{T_ds+1}$ is the integrator $\\frac{1}{T_ds}$ in a negative "
              "feedback loop: $x = \\frac1s y$, $y = \\frac{1}{T_d}(u - x)$. Then "
              "$x = \\frac{1}{T_ds+1}u$ and $y = \\frac{1}{T_d}(u - x) = \\frac{s}{T_ds+1}u$: "
              "the differentiator's output is the integrator's input."))),
    "ch. 15.4, exercise 3; A.15 (item 3)", scenarios=DIFFERENTIATOR_SCENARIOS)

EX15_4 = Exercise(
    15, 4, t("近似微分器の状態方程式", "State equations of the approximate differentiator"),
    t("図 15.28 のブロック線図に対応する状態方程式と出力方程式 $\\dot x = ax + bu$, "
      "$y = cx + du$ を求めよ（状態 $x$ は積分器の出力）。",
      "Find the state and output equations $\\dot x = ax + bu$, $y = cx + du$ of the block "
      "diagram of fig. 15.28 (the state $x$ is the integrator's output)."),
    tuple(Part(p, t(f"${p}$", f"${p}$"), _TD, cached_key(lambda p=p: differentiator()[p.upper()]),
               appendix=app)
          for p, app in (("a", "-1/T_d"), ("b", "1/T_d"), ("c", "-1/T_d"), ("d", "1/T_d"))),
    "ch. 15.4, exercise 4; A.15 (item 3: ẋ = (u - x)/T_d, y = (u - x)/T_d)",
    scenarios=DIFFERENTIATOR_SCENARIOS)

# ----------------------------------------------------------------------------- ex15.5/6

omega_m, T_r = psym("omega_m T_r")


@cache
def ss_1524() -> tuple[sp.Matrix, sp.Matrix]:
    """(15.24) from (15.22), (15.23) with ``x = [q, q̇, r]'``."""
    q, qd, r, v_r = rsym("q q_d r v_r")
    p_dot = [qd, omega_m**2 * (r - q), (v_r - r) / T_r - 2 * zeta * omega_m * (r - q)]
    return linear_state_space([q, qd, r], [q, qd, r], p_dot, v_r)


@cache
def char_poly_1524() -> sp.Expr:
    """``det(sI - A)`` of (15.24): the left side of (15.25)."""
    A, _ = ss_1524()
    return sp.expand((s * sp.eye(3) - A).det())


EX15_5 = Exercise(
    15, 5, t("特性方程式 (15.25)", "Characteristic equation (15.25)"),
    t("(15.24) 式 $\\dot x = \\begin{bmatrix} 0 & 1 & 0 \\\\ -\\omega_m^2 & 0 & \\omega_m^2 \\\\ "
      "2\\zeta\\omega_m & 0 & -\\frac{1}{T_r} - 2\\zeta\\omega_m \\end{bmatrix} x + "
      "\\begin{bmatrix} 0 \\\\ 0 \\\\ \\frac{1}{T_r} \\end{bmatrix} v_r$ の特性方程式 (15.25) を"
      "求めよ。",
      "Find the characteristic equation (15.25) of (15.24) $\\dot x = \\begin{bmatrix} 0 & 1 "
      "& 0 \\\\ -\\omega_m^2 & 0 & \\omega_m^2 \\\\ 2\\zeta\\omega_m & 0 & -\\frac{1}{T_r} - "
      "2\\zeta\\omega_m \\end{bmatrix} x + \\begin{bmatrix} 0 \\\\ 0 \\\\ \\frac{1}{T_r} "
      "\\end{bmatrix} v_r$."),
    (Part("char", t("特性方程式（$\\ldots = 0$）", "characteristic equation ($\\ldots = 0$)"),
          EquationAnswer(symbols=specs("omega_m", "zeta", "T_r", "s", domain="positive"),
                         allow_bare_expression=True),
          cached_key(lambda: sp.Eq(char_poly_1524(), 0)), appendix="省略 (text: (15.25))"),),
    "ch. 15.4, exercise 5; A.15 (省略)", scenarios=METHOD1_SCENARIOS)

# ch. 15.6 choices: candidate conditions c(T_r, ζ, ω_m) > 0 for ω_m > 0
_CONDITIONS: dict[str, tuple[str, str]] = {
    "a": ("$T_r > 0$", "T_r"),
    "b": ("$\\zeta\\omega_m > 0$", "zeta*omega_m"),
    "c": ("$\\zeta > 1$", "zeta-1"),
    "d": ("$T_r > \\frac{1}{\\omega_m}$", "T_r-1/omega_m"),
    "e": ("$\\omega_m^2 T_r > 1$", "omega_m**2*T_r-1"),
}


def _condition_values(cid: str, Tr: np.ndarray, z: np.ndarray, w: np.ndarray) -> np.ndarray:
    return {"a": Tr, "b": z * w, "c": z - 1.0, "d": Tr - 1.0 / w,
            "e": w**2 * Tr - 1.0}[cid] > 0


@cache
def hurwitz_h2() -> sp.Expr:
    """``a_2 a_1 - a_0`` of (15.25) (Routh/Hurwitz for a monic cubic)."""
    _, a2, a1, a0 = sp.Poly(char_poly_1524(), s).all_coeffs()
    return sp.factor(sp.simplify(a2 * a1 - a0))


@cache
def stability_choice_key() -> tuple[str, ...]:
    """The one set of candidate conditions whose conjunction equals stability of (15.25).

    Stability is decided by the eigenvalues of (15.24) for random ``T_r`` (either sign),
    ``ζ`` (either sign) and ``ω_m > 0``; each subset of the candidates is compared with it.
    """
    rng = np.random.default_rng(1525)
    n = 4000
    Tr = rng.uniform(-3, 3, n)
    Tr[np.abs(Tr) < 0.05] = 0.5
    z = rng.uniform(-1.5, 1.5, n)
    w = rng.uniform(0.3, 6.0, n)
    A = np.zeros((n, 3, 3))
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -(w**2)
    A[:, 1, 2] = w**2
    A[:, 2, 0] = 2 * z * w
    A[:, 2, 2] = -1.0 / Tr - 2 * z * w
    stable = np.all(np.linalg.eigvals(A).real < -1e-9, axis=1)
    ids = tuple(_CONDITIONS)
    hits = []
    for k in range(1, len(ids) + 1):
        for sub in itertools.combinations(ids, k):
            conj = np.all([_condition_values(c, Tr, z, w) for c in sub], axis=0)
            if np.array_equal(conj, stable):
                hits.append(sub)
    if len(hits) != 1:
        raise RuntimeError(f"stability conditions not unique: {hits}")
    return hits[0]


EX15_6 = Exercise(
    15, 6, t("安定性条件 (15.26)", "Stability conditions (15.26)"),
    t("(15.26) 式の安定性条件を導出せよ。(15.25) 式 $s^3 + a_2 s^2 + a_1 s + a_0 = 0$ に"
      "ラウス・フルビッツの判別法を適用する（$\\omega_m > 0$）。",
      "Derive the stability conditions (15.26): apply the Routh–Hurwitz test to (15.25) "
      "$s^3 + a_2 s^2 + a_1 s + a_0 = 0$ ($\\omega_m > 0$)."),
    (Part("H2", t("$a_2 a_1 - a_0$ を簡単にした式", "$a_2 a_1 - a_0$, simplified"),
          ExpressionAnswer(symbols=(*specs("omega_m", domain="positive"),
                                    SymbolSpec("zeta", domain="real"),
                                    SymbolSpec("T_r", domain="real"))),
          cached_key(hurwitz_h2), appendix="省略 (text: ζω_m > 0)"),
     Part("conditions",
          t("(15.25) のすべての根の実部が負であるための必要十分条件を構成するものをすべて選べ: "
            + ", ".join(f"({c}) {tex}" for c, (tex, _) in _CONDITIONS.items()),
            "Select all conditions that together are necessary and sufficient for all roots "
            "of (15.25) to have negative real parts: "
            + ", ".join(f"({c}) {tex}" for c, (tex, _) in _CONDITIONS.items())),
          ChoiceAnswer(choices=tuple(_CONDITIONS), multiple=True, partial_credit=True),
          cached_key(stability_choice_key), appendix="(15.26): T_r > 0, ζω_m > 0")),
    "ch. 15.4, exercise 6; A.15 (省略)",
    equations=cite("15.25"), scenarios=METHOD1_SCENARIOS)

# ----------------------------------------------------------------------------- ex15.7


def root_locus_data(w: float, z: float) -> dict[str, object]:
    """Root-locus numbers of ``1 + K G_0(s)``, ``G_0 = (s^2 + ω_m^2)/(s(s^2 + 2ζω_m s + ω_m^2))``.

    Returns
    -------
    dict
        ``poles``, ``zeros`` (complex arrays), ``asymptotes`` (angles [rad], K > 0 rule
        ``(2k+1)π/(n-m)``), ``departure`` (angle [deg] leaving the upper complex pole),
        ``arrival`` (direction [deg] of the branch seen from the upper zero), ``max_real``
        (largest real part of the roots over ``K`` in 1e-3…1e4).
    """
    poles = np.roots([1.0, 2 * z * w, w**2, 0.0])
    zeros = np.roots([1.0, 0.0, w**2])
    n_m = len(poles) - len(zeros)
    asym = [(2 * k + 1) * math.pi / n_m for k in range(n_m)]
    pu = poles[np.argmax(poles.imag)]
    zu = zeros[np.argmax(zeros.imag)]
    dep = 180.0 + sum(np.degrees(np.angle(pu - zz)) for zz in zeros) - sum(
        np.degrees(np.angle(pu - pp)) for pp in poles if abs(pp - pu) > 1e-12)
    arr = 180.0 - sum(np.degrees(np.angle(zu - zz)) for zz in zeros if abs(zz - zu) > 1e-12) \
        + sum(np.degrees(np.angle(zu - pp)) for pp in poles)
    Ks = np.logspace(-3, 4, 300)
    max_re = max(float(np.max(np.roots(np.polyadd([1.0, 2 * z * w, w**2, 0.0],
                                                  K * np.array([1.0, 0.0, w**2]))).real))
                 for K in Ks)
    return {"poles": poles, "zeros": zeros, "asymptotes": asym,
            "departure": (dep + 180.0) % 360.0 - 180.0,
            "arrival": (arr + 180.0) % 360.0 - 180.0, "max_real": max_re}


def _rl(variant: Variant) -> dict[str, object]:
    return root_locus_data(float(variant["omega_m"]), float(variant["zeta"]))


def _rl_model(variant: Variant) -> str:
    d = _rl(variant)
    p = ", ".join(f"{complex(x).real:.3g}{complex(x).imag:+.3g}j" for x in d["poles"])  # type: ignore[union-attr]
    zs = ", ".join(f"{complex(x).imag:+.3g}j" for x in d["zeros"])  # type: ignore[union-attr]
    lhp = ("all branches stay in the left half plane for K > 0 (stable for every T_r > 0)"
           if d["max_real"] < 0 else "some branches cross into the right half plane")
    return (f"poles (K = 0): {p}; zeros (K → ∞): {zs}; one asymptote at angle π "
            f"(relative degree 1): the real-axis branch runs from 0 to −∞; the complex "
            f"branches leave the poles at {d['departure']:.1f}° (upper pole) and approach "
            f"±j{float(variant['omega_m']):g} from the direction {d['arrival']:.1f}° (upper "
            f"zero); {lhp}.")


def _rl_variants(rng: np.random.Generator) -> dict[str, float]:
    return {"omega_m": round(float(rng.uniform(3.0, 8.0)), 1),
            "zeta": round(float(rng.uniform(0.2, 0.7)), 2)}


EX15_7 = Exercise(
    15, 7, t("根軌跡", "Root locus"),
    t("(15.25) 式は $1 + KG_0(s) = 0$ (15.46)、$K = \\frac{1}{T_r}$, "
      "$G_0(s) = \\frac{s^2 + \\omega_m^2}{s(s^2 + 2\\zeta\\omega_m s + \\omega_m^2)}$ "
      "と変形できる。"
      "(15.46) 式は図 15.29 のフィードバック系の特性方程式と解釈できる。"
      "$\\omega_m = {omega_m}$, $\\zeta = {zeta}$ とする。根軌跡法を用いて、$K > 0$ に対する "
      "(15.46) 式の根軌跡の概形を描け。",
      "(15.25) can be written $1 + KG_0(s) = 0$ (15.46), $K = \\frac{1}{T_r}$, "
      "$G_0(s) = \\frac{s^2 + \\omega_m^2}{s(s^2 + 2\\zeta\\omega_m s + \\omega_m^2)}$, the "
      "characteristic equation of the feedback system of fig. 15.29. Let "
      "$\\omega_m = {omega_m}$, $\\zeta = {zeta}$. Sketch the root locus of (15.46) for "
      "$K > 0$."),
    (Part("poles", t("$G_0$ の極（根軌跡の出発点）", "poles of $G_0$ (start of the branches)"),
          NumberSetAnswer(rel_tol=1e-3, abs_tol=1e-3),
          lambda v: [complex(x) for x in _rl(v)["poles"]],  # type: ignore[union-attr]
          appendix="0, -2 ± j√21"),
     Part("zeros", t("$G_0$ の零点（$K \\to \\infty$ での終点）",
                     "zeros of $G_0$ (end points for $K \\to \\infty$)"),
          NumberSetAnswer(rel_tol=1e-3, abs_tol=1e-3, item_en="zero", item_ja="零点"),
          lambda v: [complex(x) for x in _rl(v)["zeros"]],  # type: ignore[union-attr]
          appendix="±j5"),
     Part("asymptote", t("漸近線の角度 [rad]", "angle of the asymptote [rad]"),
          NumberAnswer(rel_tol=1e-3), lambda v: _rl(v)["asymptotes"][0],  # type: ignore[index]
          appendix="π"),
     Part("sketch", t("根軌跡の概形（自己採点）", "sketch of the root locus (self-check)"),
          SelfCheckAnswer(), _rl_model,
          model_answer=t("出発点は $G_0$ の極、終点は零点と実軸上の $-\\infty$。実軸上の根軌跡は "
                         "$(-\\infty, 0]$。複素枝は左半平面を通って $\\pm j\\omega_m$ に向かう"
                         "（図 A.4）。",
                         "Branches start at the poles of $G_0$ and end at its zeros and at "
                         "$-\\infty$ on the real axis; the real-axis locus is "
                         "$(-\\infty, 0]$; the complex branches run through the left half "
                         "plane to $\\pm j\\omega_m$ (fig. A.4)."))),
    "ch. 15.4, exercise 7; A.15 (item 6)",
    variants=_rl_variants, lecture_variant={"omega_m": 5.0, "zeta": 0.4},
    equations=cite("15.25"), scenarios=METHOD1_SCENARIOS)

EXERCISES: tuple[Exercise, ...] = (EX15_1, EX15_2, EX15_3, EX15_4, EX15_5, EX15_6, EX15_7)
