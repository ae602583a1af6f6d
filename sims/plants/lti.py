"""A linear time-invariant plant ``ẋ = Ax + Bu, y = Cx + Du`` for the engine."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..signatures import PLANT_FUNCTION
from .base import PlantModel


@njit(PLANT_FUNCTION, cache=True)
def lti_rhs(x, u, p, dx):
    # p = [nx, nu, ny, A (nx·nx), B (nx·nu), C (ny·nx), D (ny·nu)], row-major
    nx, nu = int(p[0]), int(p[1])
    a0 = 3
    b0 = a0 + nx * nx
    for r in range(nx):
        acc = 0.0
        for c in range(nx):
            acc += p[a0 + r * nx + c] * x[c]
        for c in range(nu):
            acc += p[b0 + r * nu + c] * u[c]
        dx[r] = acc


@njit(PLANT_FUNCTION, cache=True)
def lti_output(x, u, p, y):
    nx, nu, ny = int(p[0]), int(p[1]), int(p[2])
    c0 = 3 + nx * nx + nx * nu
    d0 = c0 + ny * nx
    for r in range(ny):
        acc = 0.0
        for c in range(nx):
            acc += p[c0 + r * nx + c] * x[c]
        for c in range(nu):
            acc += p[d0 + r * nu + c] * u[c]
        y[r] = acc


def lti(A, B, C, D=None, *, name: str = "lti", x0=None, state_names=None,
        input_names=None, output_names=None, divergence_limit: float = 1e6) -> PlantModel:
    """Build a linear :class:`PlantModel` (integrated exactly by the engine).

    Examples
    --------
    >>> plant = lti([[-0.5]], [[0.5]], [[1.0]])  # 1/(2s + 1), (1.1)
    >>> plant.linear, plant.nx
    (True, 1)
    """
    A = np.atleast_2d(np.asarray(A, float))
    nx = A.shape[0]
    B = np.asarray(B, float).reshape(nx, -1)
    C = np.atleast_2d(np.asarray(C, float)).reshape(-1, nx)
    nu, ny = B.shape[1], C.shape[0]
    D = np.zeros((ny, nu)) if D is None else np.asarray(D, float).reshape(ny, nu)
    p = np.concatenate([[nx, nu, ny], A.ravel(), B.ravel(), C.ravel(), D.ravel()])
    return PlantModel(
        name, lti_rhs, lti_output, p, np.zeros(nx) if x0 is None else np.asarray(x0, float),
        True, A, B, 1, np.full(nx, divergence_limit),
        tuple(state_names or (f"x{i + 1}" for i in range(nx))),
        tuple(input_names or (f"u{i + 1}" for i in range(nu))),
        tuple(output_names or (f"y{i + 1}" for i in range(ny))),
    )
