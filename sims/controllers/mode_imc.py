"""Mode-decomposition state feedback with a reduced observer, inside an optional
(modified) IMC structure: figs. 2.2/2.3, 6.2/6.3, 13.3/13.4, 14.x.

Real loop ``P`` (one sample):

* ``x_1 = y / C_1`` from the measured output (2.11), (6.14), (13.18);
* ``ẑ_1 = x_1 + X x̂_2`` (2.13), (6.16), (13.20) with the observer
  ``dx̂_2/dt = A_22 x̂_2 + B_2 v`` (gain 0: (2.12), (6.15), (13.19)), exact (ZOH) at Δt;
* ``v = sat(F_1 ẑ_1 + v_0, v_max)`` with ``v_0 = r / T_{y,v0}(0)`` (6.13), (6.17), (6.18).

IMC: ``x_f = C_0(s)[r_f − sat(y − y_M, e_max)]``, ``C_0 = 1/(T_f s + 1)``; ``x_f`` is the
reference of ``P`` and of its model ``P_M`` (the same loop around the design model,
simulated here). ``e_max = inf`` is plain IMC; a finite ``e_max`` is the modified IMC of
fig. 13.4 (a saturation in the feedback path).

Packed parameters (see :func:`pack`), state ``[x̂_2 (n_2), x_f, x_M (n)]`` (only
``x̂_2`` without IMC).
Logged signals: ``v_l``, ``z1_hat``, ``x_f``, ``y_m``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..blocks import lag_step, saturation, zoh
from ..engine import ControllerModel
from ..signatures import CONTROLLER_STEP
from .card import ControllerCard

LOG_NAMES = ("v_l", "z1_hat", "x_f", "y_m")
_HEAD = 9  # n2, F_1, 1/T(0), v_max, a_f, use_imc, e_max, 1/C_1, n


@njit(cache=True, inline="always")
def _loop_input(x1, x2, p, n2, ref):
    # v_l = F_1 (x_1 + X x_2) + ref / T(0); X is stored right after the header
    z1 = x1
    for i in range(n2):
        z1 += p[_HEAD + i] * x2[i]
    return p[1] * z1 + ref * p[2], z1


@njit(cache=True, inline="always")
def _ss_update(x, off, n, A0, B0, p, v):
    # x[off:off+n] <- Ad x + Bd v with Ad, Bd stored at p[A0:], p[B0:]
    tmp = np.empty(n)
    for r in range(n):
        acc = p[B0 + r] * v
        for c in range(n):
            acc += p[A0 + r * n + c] * x[off + c]
        tmp[r] = acc
    for r in range(n):
        x[off + r] = tmp[r]


@njit(CONTROLLER_STEP, cache=True)
def mode_imc_step(s, p, y, r, t, u, log):
    n2 = int(p[0])
    v_max, a_f, use_imc, e_max, c1_inv = p[3], p[4], p[5], p[6], p[7]
    n = int(p[8])
    x0_ = _HEAD + n2  # Ad22
    b0_ = x0_ + n2 * n2  # Bd2
    am = b0_ + n2  # Adm (n·n)
    bm = am + n * n  # Bdm (n)
    cm = bm + n  # Cm (n)
    ref = r[0]
    y_m = 0.0
    xf = 0.0
    if use_imc > 0.5:
        for i in range(n):
            y_m += p[cm + i] * s[n2 + 1 + i]
        e = r[0] - saturation(y[0] - y_m, e_max)
        xf = lag_step(s, n2, e, a_f)
        ref = xf
    v_l, z1 = _loop_input(y[0] * c1_inv, s[0:n2], p, n2, ref)
    v = saturation(v_l, v_max)
    u[0] = v
    _ss_update(s, 0, n2, x0_, b0_, p, v)  # reduced observer, exact at Δt
    if use_imc > 0.5:
        off = n2 + 1
        v_lm, _ = _loop_input(s[off], s[off + 1:off + n], p, n2, xf)
        _ss_update(s, off, n, am, bm, p, saturation(v_lm, v_max))
    log[0] = v_l
    log[1] = z1
    log[2] = xf
    log[3] = y_m


def pack(A: np.ndarray, B: np.ndarray, C: np.ndarray, X, F_1: float, T_y_v0_0: float,
         v_max: float | None, dt: float, T_f: float | None = None,
         e_max: float | None = None) -> np.ndarray:
    """Pack the design model and gains for :func:`mode_imc_step`.

    Parameters
    ----------
    A, B, C : ndarray
        Design model (``x = [x_1; x_2]``, ``C = [C_1, 0]``), e.g. from
        :func:`sims.plants.delay.with_input_pade`.
    X, F_1, T_y_v0_0 : from :func:`sims.design.mode_decomposition.mode_decomposition`.
    v_max : float or None
        Input limit (6.3); None for none.
    dt : float
        Sample period Δt.
    T_f : float or None
        IMC filter time constant (2.18), (6.22); None for the loop ``P`` alone.
    e_max : float or None
        Saturation in the IMC feedback path (modified IMC, fig. 13.4); None for plain IMC.
    """
    A = np.atleast_2d(np.asarray(A, float))
    n = A.shape[0]
    B = np.asarray(B, float).reshape(n, 1)
    C = np.asarray(C, float).reshape(n)
    X = np.asarray(X, float).ravel()
    n2 = n - 1
    Ad22, Bd2 = zoh(A[1:, 1:], B[1:, :], dt)
    Adm, Bdm = zoh(A, B, dt)
    head = [n2, F_1, 1.0 / T_y_v0_0, math.inf if v_max is None else v_max,
            0.0 if T_f is None else math.exp(-dt / T_f), 0.0 if T_f is None else 1.0,
            math.inf if e_max is None else e_max, 1.0 / C[0], n]
    return np.concatenate([head, X, Ad22.ravel(), Bd2.ravel(), Adm.ravel(), Bdm.ravel(), C])


def controller(A, B, C, X, F_1: float, T_y_v0_0: float, v_max: float | None, dt: float,
               T_f: float | None = None, e_max: float | None = None) -> ControllerModel:
    """Build the controller; ``T_f=None`` gives the loop ``P`` without IMC."""
    params = pack(A, B, C, X, F_1, T_y_v0_0, v_max, dt, T_f, e_max)
    n = np.atleast_2d(A).shape[0]
    # without IMC only the observer states exist (the sampled-loop probe sees no dummies)
    n_state = (n - 1) + (1 + n if T_f is not None else 0)
    return ControllerModel(mode_imc_step, params, np.zeros(n_state), LOG_NAMES)


MAX_ORDER = 4  # n = n_2 + 1 <= 4 on the firmware: 9 + 3 + 9 + 3 + 16 + 4 + 4 = 48 params


def n_params(n2: int) -> int:
    """Length of the packed parameters of :func:`pack` for the order ``n = n2 + 1``."""
    n = n2 + 1
    return _HEAD + n2 + n2 * n2 + n2 + n * n + n + n


def state_size(params) -> int:
    """``n_2`` observer states, plus ``x_f`` and the model's ``n`` with IMC."""
    n2, use_imc, n = int(params[0]), params[5], int(params[8])
    return n2 + (1 + n if use_imc > 0.5 else 0)


CARDS = (
    ControllerCard(
        "mode_imc", 5, mode_imc_step,
        ("n_2", "F_1", "1/T(0)", "v_max", "a_f", "use_imc", "e_max", "1/C_1", "n"),
        ("layout", "real", "real", "positive_inf", "fraction", "flag", "positive_inf",
         "nonzero", "layout"),
        (n_params(0), n_params(MAX_ORDER - 1)), LOG_NAMES, state_size,
        "[x̂_2 (n₂), x_f, x_M (n)] (x̂_2 only without IMC)",
        "figs. 2.2/2.3, 6.2/6.3, 13.3/13.4",
        "`mode_imc.pack(...)`: the head, then `X` (n₂), `A_d22` (n₂²), `B_d2` (n₂), "
        "`A_dm` (n²), `B_dm` (n), `C_m` (n): `9 + n₂ + n₂² + n₂ + n² + n + n` values, "
        "n = n₂ + 1 ≤ 4; Δt implicit in the ZOH matrices; `e_max` finite: modified IMC "
        "(fig. 13.4)"),
)
