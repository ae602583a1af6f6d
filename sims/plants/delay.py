"""Dead time: Padé state models (1.11), (1.12) and linear plants with input dead time.

The lecture designs with Padé models and runs the Arduino program with a true
``N``-sample delay (``L = NΔt``); scenarios choose either for the simulated plant
(the engine's input delay line is the true one).
"""

from __future__ import annotations

import numpy as np

DEAD_TIME_MODELS = ("true", "pade1", "pade2")


def pade_tf(L: float, order: int) -> tuple[list[float], list[float]]:
    """Numerator and denominator (descending powers of s) of (1.11) or (1.12).

    Examples
    --------
    >>> pade_tf(2.0, 1)
    ([-1.0, 1.0], [1.0, 1.0])
    """
    if order == 1:  # (1 - Ls/2)/(1 + Ls/2)  (1.11)
        return [-L / 2, 1.0], [L / 2, 1.0]
    if order == 2:  # (1 - Ls/2 + (Ls)²/12)/(1 + Ls/2 + (Ls)²/12)  (1.12)
        return [L**2 / 12, -L / 2, 1.0], [L**2 / 12, L / 2, 1.0]
    raise ValueError(f"Padé order must be 1 or 2, got {order}")


def pade_state_space(L: float, order: int
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Padé model ``v → u`` as ``ẋ_2 = A_22 x_2 + B_2 v``, ``u = C_2 x_2 + D_2 v``.

    The lecture's realizations: 1st order ``(1.11) = -1 + (4/L)/(s + 2/L)``, i.e.
    (2.2)–(2.4) / (6.4)–(6.6); 2nd order ``(1.12) = 1 - (12/L) s/(s² + 6s/L + 12/L²)`` in
    controllable form, the lower rows of (13.9).
    """
    if order == 1:
        return (np.array([[-2 / L]]), np.array([[1.0]]), np.array([[4 / L]]),
                np.array([[-1.0]]))
    if order == 2:
        return (np.array([[0.0, 1.0], [-12 / L**2, -6 / L]]), np.array([[0.0], [1.0]]),
                np.array([[0.0, -12 / L]]), np.array([[1.0]]))
    raise ValueError(f"Padé order must be 1 or 2, got {order}")


def with_input_pade(A1: np.ndarray, B1: np.ndarray, C1: np.ndarray, L: float, order: int
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Series connection ``v → Padé → u → G_1``, state ``x = [x_1; x_2]``.

    ``A = [[A_1, B_1 C_2], [0, A_22]]``, ``B = [B_1 D_2; B_2]``, ``C = [C_1, 0]``: for
    ``G_1 = k/(Ts+1)`` this is (2.5)/(2.6), for ``k/s`` (6.7)/(6.8) and (13.9)/(13.10).
    """
    A1 = np.atleast_2d(np.asarray(A1, float))
    B1 = np.asarray(B1, float).reshape(A1.shape[0], 1)
    C1 = np.asarray(C1, float).reshape(1, A1.shape[0])
    A22, B2, C2, D2 = pade_state_space(L, order)
    n1, n2 = A1.shape[0], A22.shape[0]
    A = np.zeros((n1 + n2, n1 + n2))
    A[:n1, :n1] = A1
    A[:n1, n1:] = B1 @ C2
    A[n1:, n1:] = A22
    B = np.vstack([B1 @ D2, B2])
    C = np.hstack([C1, np.zeros((1, n2))])
    return A, B, C


def delay_samples(L: float, dt: float) -> int:
    """``N`` with ``L = NΔt`` (rounded); the Arduino program delays ``N`` samples."""
    return int(round(L / dt))
