"""Mode decomposition: move only the poles of the part of the plant that can be improved.

The plant is written with the lecture's state ordering ``x = [x_1; x_2]``: ``x_1`` is the
state of ``G_1`` (first-order lag or integrator), known from the measured output, and
``x_2`` the states of the dead-time model ``G_2`` (Padé), which the design leaves alone:

    ẋ_1 = A_11 x_1 + A_12 x_2 + B_1 v,   ẋ_2 = A_22 x_2 + B_2 v,   y = C_1 x_1.

The transform ``z_1 = x_1 + X x_2`` with ``-A_11 X + X A_22 + A_12 = 0`` (13.33) decouples
the two parts, ``ż_1 = A_11 z_1 + (B_1 + X B_2) v``; ``v = F_1 ẑ_1 + v_0`` puts the
``z_1`` pole at ``p_1`` (2.10), (6.12), (13.16), (14.16), and ``v_0 = r_f / T_{y,v0}(0)``
(2.15), (6.18), (13.22), (14.22) makes ``y`` settle at ``r_f``.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_sylvester

from .result import Design


def sylvester_transform(A11: np.ndarray, A12: np.ndarray, A22: np.ndarray) -> np.ndarray:
    """Solve ``-A_11 X + X A_22 + A_12 = 0`` (13.33) for ``X``.

    scipy solves ``a X + X b = q``; here ``a = -A_11``, ``b = A_22``, ``q = -A_12``.

    Examples
    --------
    First-order lag + 1st-order Padé (2.5): ``X = 4T/(2T - L)`` (2.7).

    >>> T, L = 3.275, 2.065
    >>> X = sylvester_transform(np.array([[-1 / T]]), np.array([[4 / L]]),
    ...                         np.array([[-2 / L]]))
    >>> bool(np.isclose(X[0, 0], 4 * T / (2 * T - L)))
    True
    """
    A11 = np.atleast_2d(np.asarray(A11, float))
    A12 = np.atleast_2d(np.asarray(A12, float))
    A22 = np.atleast_2d(np.asarray(A22, float))
    return solve_sylvester(-A11, A22, -A12)


def mode_decomposition(A: np.ndarray, B: np.ndarray, C: np.ndarray, p1: float,
                       n1: int = 1) -> Design:
    """Design the mode-decomposition state feedback for ``(A, B, C)``.

    Parameters
    ----------
    A, B, C : ndarray
        Plant in the block-triangular form of the module docstring, ``n1`` states of
        ``G_1`` first (``A_21 = 0``, ``C = [C_1, 0]``).
    p1 : float
        Desired pole of the ``z_1`` subsystem (``p_1 < 0``).
    n1 : int
        Size of ``x_1`` (1 in the lecture).

    Returns
    -------
    Design
        ``X``, ``S``, ``F_1``, ``A_tilde``, ``B_tilde``, ``C_tilde``, ``T_y_v0_0``
        (``T_{y,v0}(0)``) and the closed-loop poles ``{p_1} ∪ eig(A_22)``.

    Raises
    ------
    ValueError
        ``A_21 ≠ 0``; ``A_11`` and ``A_22`` share an eigenvalue (no ``X`` solves (13.33):
        ``2T = L`` for (2.5)); ``z_1`` not controllable (``B_1 + X B_2 = 0``).
    """
    A = np.atleast_2d(np.asarray(A, float))
    B = np.asarray(B, float).reshape(A.shape[0], 1)
    C = np.asarray(C, float).reshape(1, A.shape[0])
    n = A.shape[0]
    if np.any(np.abs(A[n1:, :n1]) > 0):
        raise ValueError("A must be block upper-triangular (A_21 = 0)")
    A11, A12, A22 = A[:n1, :n1], A[:n1, n1:], A[n1:, n1:]
    X = sylvester_transform(A11, A12, A22)
    S = np.eye(n)
    S[:n1, n1:] = X
    S_inv = np.linalg.inv(S)
    A_t = S @ A @ S_inv  # block diagonal: (2.8), (6.10), (13.12)
    # the off-diagonal block is zero by construction; drop its rounding residue
    A_t[:n1, n1:][np.abs(A_t[:n1, n1:]) < 1e-12 * max(1.0, float(np.max(np.abs(A))))] = 0.0
    if np.any(A_t[:n1, n1:] != 0.0):
        # (13.33) is singular: A_11 and A_22 share an eigenvalue (for (2.5): -1/T = -2/L)
        raise ValueError("no transform decouples z_1: A_11 and A_22 share an eigenvalue, "
                         "(13.33) has no solution (2T = L?)")
    B_t = S @ B
    C_t = C @ S_inv  # (2.9), (6.11), (13.15)
    b1 = float(B_t[0, 0])
    if abs(b1) < 1e-12:
        raise ValueError("z_1 is not controllable: B_1 + X B_2 = 0 (2T + L = 0?)")
    F_1 = (p1 - float(A_t[0, 0])) / b1  # a11 + b1 F_1 = p1
    F_t = np.zeros((1, n))
    F_t[0, 0] = F_1
    A_cl = A_t + B_t @ F_t
    T0 = float(-(C_t @ np.linalg.solve(A_cl, B_t))[0, 0])  # T_{y,v0}(0), (2.16)
    poles = tuple(complex(p) for p in np.linalg.eigvals(A_cl))
    return Design(
        gains={"F_1": F_1, "X": X.ravel().tolist(), "S": S.tolist(), "p1": p1},
        closed_loop_poles=poles,
        extra={"A_tilde": A_t.tolist(), "B_tilde": B_t.ravel().tolist(),
               "C_tilde": C_t.ravel().tolist(), "T_y_v0_0": T0},
    )


def first_order_closed_forms(k: float, T: float, L: float, p1: float) -> dict[str, float]:
    """The lecture's closed forms for a first-order lag + 1st-order Padé (2.7), (2.10).

    Used to check :func:`mode_decomposition` (which solves (13.33) numerically).
    """
    return {"X": 4 * T / (2 * T - L), "B1": (2 * T + L) / (2 * T - L),
            "F_1": (2 * T - L) / (2 * T + L) * (p1 + 1 / T)}
