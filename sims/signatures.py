"""Numba signatures of the kernels the engine calls through function pointers.

Giving controller steps and plant functions one fixed signature lets the engine loop be
compiled once, ahead of time and cached on disk, for every plant/controller pair; without
it numba would specialize (and recompile, uncached) the loop for each pair.
"""

from numba import types

_vec = types.float64[::1]
_mat = types.float64[:, ::1]

#: ``step(state, params, y_meas, ref, t, u_out, log_out)`` of a controller
CONTROLLER_STEP = types.void(_vec, _vec, _vec, _vec, types.float64, _vec, _vec)
#: ``rhs(x, u, p, dx)`` and ``output(x, u, p, y)`` of a plant
PLANT_FUNCTION = types.void(_vec, _vec, _vec, _vec)
#: ``rk4_step(x, u, p, h)`` of a plant: one RK4 step over ``h`` in place
PLANT_RK4_STEP = types.void(_vec, _vec, _vec, types.float64)

CONTROLLER_STEP_TYPE = types.FunctionType(CONTROLLER_STEP)
PLANT_FUNCTION_TYPE = types.FunctionType(PLANT_FUNCTION)

CLOSED_LOOP = types.Tuple((_mat, _mat, _mat, _mat, _mat, _mat, types.int64, types.int64))(
    CONTROLLER_STEP_TYPE, _vec, _vec,  # controller step, state, params
    PLANT_FUNCTION_TYPE, PLANT_FUNCTION_TYPE, _vec, _vec,  # rhs, output, x, p
    types.boolean, _mat, _mat, types.int64,  # linear, Ad, Bd, RK4 substeps
    _mat, _mat, _mat, _mat,  # ref, d_in, d_out, noise
    _vec, _vec,  # sensor offset, quantization
    types.int64, types.int64, types.float64, _vec, types.int64,  # delays, dt, limit, n_log
)
