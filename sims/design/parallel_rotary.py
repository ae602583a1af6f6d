"""Designs of seed 000 for the parallel rotary pendulum: controllability, LQR, observer.

- the controllability matrix (30) ``M_c = [B, AB, …, A⁵B]`` of the linearization (14) and
  its smallest singular value (sec. 5.1);
- the LQR (32)–(34): ``u = −Kx``, ``K = R⁻¹BᵀP``;
- where ``σ_min`` vanishes: the lengths at which the two pendulums share a characteristic
  root (:func:`shared_root_points`);
- the observer (40) by the dual system (38): the LQR of ``(Aᵀ, Cᵀ)`` for ``Q_o``, ``R_o``
  (41), (42) gives ``K_o``; the observer gain is ``L = K_oᵀ`` (43) (the paper writes
  ``v = K_o z`` and ``L = −K_oᵀ``: the same gain, its sign moved into ``K_o``).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..plants.parallel_rotary import TABLE5, ParallelParams, linearization, with_lengths
from .result import Design
from .state_feedback import controllability_matrix, lqr

#: the encoders measure the three angles (36)
C_ANGLES = np.hstack([np.eye(3), np.zeros((3, 3))])


def smallest_singular_value(params: ParallelParams = TABLE5) -> float:
    """``σ_min(M_c)`` of (30) for the linearization (14) of ``params``."""
    A, B = linearization(params)
    return float(np.linalg.svd(controllability_matrix(A, B), compute_uv=False)[-1])


def controllability_map(lengths: np.ndarray, assumption: str,
                        params: ParallelParams = TABLE5) -> np.ndarray:
    """``σ_min(M_c)`` (30) over the grid ``l_p1, l_p2 ∈ lengths`` (Fig. 10).

    Returns ``Z`` with ``Z[i, j]`` at ``l_p2 = lengths[i]``, ``l_p1 = lengths[j]``; the
    pendulums change with their lengths as :func:`~sims.plants.parallel_rotary.with_lengths`
    ``assumption`` says.

    Examples
    --------
    >>> Z = controllability_map(np.array([0.1, 0.15]), "identical")
    >>> bool(Z[0, 0] < 1e-9 < Z[0, 1])
    True
    """
    return np.array([[smallest_singular_value(with_lengths(params, l1, l2, assumption))
                      for l1 in lengths] for l2 in lengths])


def pendulum_polynomials(params: ParallelParams) -> tuple[np.ndarray, np.ndarray]:
    """``r_9 λ² + b_p1 λ − r_7`` and ``r_10 λ² + b_p2 λ − r_8``: each pendulum of (8), (9)
    linearized on an arm held still (coefficients, highest power first)."""
    r = params.r()
    return (np.array([r["r9"], params.b_p1, -r["r7"]]),
            np.array([r["r10"], params.b_p2, -r["r8"]]))


def shared_root_points(lengths: np.ndarray, assumption: str, params: ParallelParams = TABLE5,
                       density: int = 4) -> np.ndarray:
    """Points ``(l_p1, l_p2)`` in the square ``lengths`` spans where ``M_c`` (30) is singular.

    Why these: a mode of (14) is uncontrollable when a left eigenvector ``w`` of the
    mechanical system ``(λ²M + λD + K)`` has ``wᵀB = 0`` (PBH test). ``B`` drives the arm
    only, so ``w_φ = 0``; the first column then gives ``w_1 r_5 = −w_2 r_6`` (both nonzero)
    and the other two ``w_k (r λ² + b λ − r_7) = 0`` for each pendulum: the two pendulums
    of :func:`pendulum_polynomials` must share a root ``λ``. For each ``l_p1`` of a grid
    ``density`` times finer than ``lengths``, each root of pendulum 1 is sought in pendulum
    2's polynomial over ``l_p2`` (``brentq`` between sign changes).

    Returns
    -------
    ndarray, shape (k, 2)
        The points, ``[l_p1, l_p2]`` per row (identical pendulums: the diagonal).
    """
    lo, hi = float(lengths[0]), float(lengths[-1])
    fine = np.linspace(lo, hi, density * (len(lengths) - 1) + 1)
    # pendulum k's coefficients depend on l_pk alone: tabulate both once over the grid
    table = [pendulum_polynomials(with_lengths(params, l, l, assumption)) for l in fine]
    first = np.array([c[0] for c in table])
    second_table = np.array([c[1] for c in table])
    points: list[tuple[float, float]] = []
    for l1, c1 in zip(fine.tolist(), first, strict=True):
        for lam in np.roots(c1):

            def second(l2: float, lam: float = float(lam)) -> float:
                a, b, c = pendulum_polynomials(with_lengths(params, l2, l2, assumption))[1]
                return float((a * lam + b) * lam + c)  # as g below, to the last bit

            lam = float(lam)
            g = (second_table[:, 0] * lam + second_table[:, 1]) * lam + second_table[:, 2]
            for k in np.flatnonzero(g == 0.0):
                points.append((l1, fine[k]))
            for k in np.flatnonzero(g[:-1] * g[1:] < 0.0):
                points.append((l1, brentq(second, fine[k], fine[k + 1], xtol=1e-15)))
    return np.array(points).reshape(-1, 2)


def lqr_design(Q: np.ndarray, R: float, params: ParallelParams = TABLE5) -> Design:
    """The LQR of sec. 5.3 on (14): gains ``K`` (1 × 6), the closed loop's poles."""
    A, B = linearization(params)
    K, P, poles = lqr(A, B, Q, np.array([[float(R)]]))
    return Design(gains={"K": K[0]},
                  closed_loop_poles=tuple(complex(p) for p in np.sort_complex(poles)),
                  extra={"A": A, "B": B[:, 0], "P": P,
                         "controllability_sv_min": smallest_singular_value(params)})


def observer_gain(Q_o: np.ndarray, R_o: np.ndarray, params: ParallelParams = TABLE5
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``L`` (6 × 3) of (43) from the dual LQR (41), (42), and the observer's poles
    ``eig(A − LC)``."""
    A, _ = linearization(params)
    K_o, _, poles = lqr(A.T, C_ANGLES.T, Q_o, R_o)  # (38), (41), (42)
    return K_o.T, np.sort_complex(poles)
