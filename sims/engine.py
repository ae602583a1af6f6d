"""Fixed-step closed-loop simulation.

Per sample ``n`` (``t = nΔt``): the plant output is read (plus output disturbance,
through the output delay line), the sensor adds offset, noise and quantization, the
controller steps once, its output goes through the input delay line and gets the input
disturbance, and the plant is integrated over ``[t, t+Δt]`` with that input held —
exactly (ZOH) when the plant is linear, by RK4 with substeps otherwise. A state that
leaves the plant's divergence limit or stops being finite ends the run; the result says
when (``diverged_at``) instead of raising.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from .blocks import quantize, ss_step, zoh
from .plants.base import PlantModel, Sensor
from .signatures import CLOSED_LOOP


@dataclass(frozen=True)
class ControllerModel:
    """A compiled controller step with its packed parameters and initial state.

    ``step(state, params, y_meas, ref, t, u_out, log_out)`` writes the plant input into
    ``u_out`` and the internal signals named by ``log_names`` into ``log_out``.
    """

    step: Callable
    params: np.ndarray
    state0: np.ndarray
    log_names: tuple[str, ...]


@dataclass
class SimResult:
    """Arrays of one run, truncated at divergence."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    y_meas: np.ndarray
    u: np.ndarray
    u_applied: np.ndarray
    ref: np.ndarray
    log: np.ndarray
    log_names: tuple[str, ...]
    diverged_at: float | None
    final_plant_state: np.ndarray
    final_controller_state: np.ndarray


@njit(cache=True)
def _rk4(rhs, x, u, p, h, n_sub):
    nx = x.shape[0]
    k1 = np.empty(nx)
    k2 = np.empty(nx)
    k3 = np.empty(nx)
    k4 = np.empty(nx)
    tmp = np.empty(nx)
    hs = h / n_sub
    for _ in range(n_sub):
        rhs(x, u, p, k1)
        for i in range(nx):
            tmp[i] = x[i] + 0.5 * hs * k1[i]
        rhs(tmp, u, p, k2)
        for i in range(nx):
            tmp[i] = x[i] + 0.5 * hs * k2[i]
        rhs(tmp, u, p, k3)
        for i in range(nx):
            tmp[i] = x[i] + hs * k3[i]
        rhs(tmp, u, p, k4)
        for i in range(nx):
            x[i] += hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(CLOSED_LOOP, cache=True)
def _closed_loop(ctrl_step, cs, cp, rhs, out, x, pp, linear, Ad, Bd, n_sub, ref, d_in,
                 d_out, noise, offset, quant, in_delay, out_delay, dt, limit, n_log):
    n = ref.shape[0]
    nx = x.shape[0]
    nu = d_in.shape[1]
    ny = d_out.shape[1]
    X = np.empty((n, nx))
    Y = np.empty((n, ny))
    YM = np.empty((n, ny))
    U = np.empty((n, nu))
    UA = np.empty((n, nu))
    LOG = np.empty((n, max(n_log, 1)))
    u = np.zeros(nu)
    ua = np.zeros(nu)
    y = np.zeros(ny)
    ym = np.zeros(ny)
    log = np.zeros(max(n_log, 1))
    ubuf = np.zeros((max(in_delay, 1), nu))
    ybuf = np.zeros((max(out_delay, 1), ny))
    ui = 0
    yi = 0
    done = n
    diverged = -1
    for k in range(n):
        t = k * dt
        # output at t uses the input about to be applied (feedthrough outputs like u)
        out(x, ua, pp, y)
        for j in range(ny):
            yv = y[j] + d_out[k, j]
            if out_delay > 0:
                old = ybuf[yi, j]
                ybuf[yi, j] = yv
                yv = old
            Y[k, j] = yv
            ym[j] = quantize(yv + offset[j] + noise[k, j], quant[j])
        if out_delay > 0:
            yi = (yi + 1) % out_delay
        ctrl_step(cs, cp, ym, ref[k], t, u, log)
        for j in range(nu):
            uv = u[j]
            if in_delay > 0:
                old = ubuf[ui, j]
                ubuf[ui, j] = uv
                uv = old
            ua[j] = uv + d_in[k, j]
        if in_delay > 0:
            ui = (ui + 1) % in_delay
        # outputs with feedthrough are reported with the input actually applied
        out(x, ua, pp, y)
        for j in range(ny):
            if out_delay == 0:
                Y[k, j] = y[j] + d_out[k, j]
        for j in range(nx):
            X[k, j] = x[j]
        for j in range(nu):
            U[k, j] = u[j]
            UA[k, j] = ua[j]
        for j in range(ny):
            YM[k, j] = ym[j]
        for j in range(n_log):
            LOG[k, j] = log[j]
        if linear:
            ss_step(x, Ad, Bd, ua)
        else:
            _rk4(rhs, x, ua, pp, dt, n_sub)
        bad = False
        for j in range(nx):
            if not np.isfinite(x[j]) or abs(x[j]) > limit[j]:
                bad = True
        if bad:
            done = k + 1
            diverged = k + 1
            break
    return X, Y, YM, U, UA, LOG, done, diverged


def _vec(a) -> np.ndarray:
    return np.ascontiguousarray(np.atleast_1d(np.asarray(a, dtype=np.float64)))


def _mat(a) -> np.ndarray:
    return np.ascontiguousarray(np.atleast_2d(np.asarray(a, dtype=np.float64)))


def simulate(
    plant: PlantModel,
    controller: ControllerModel,
    ref: np.ndarray,
    dt: float,
    *,
    sensor: Sensor | None = None,
    d_in: np.ndarray | None = None,
    d_out: np.ndarray | None = None,
    in_delay: int = 0,
    out_delay: int = 0,
) -> SimResult:
    """Run ``plant`` under ``controller`` for ``len(ref)`` samples of ``dt``.

    Parameters
    ----------
    plant : PlantModel
    controller : ControllerModel
    ref : ndarray, shape (n,) or (n, nr)
        Reference samples the controller sees at each step.
    dt : float
        Controller sample period Δt [s].
    sensor : Sensor, optional
        Offset, quantization and noise per output (ideal by default).
    d_in, d_out : ndarray, shape (n, nu) / (n, ny), optional
        Disturbances added to the plant input and output.
    in_delay, out_delay : int
        Dead time in samples on the input and the output (``L = NΔt``).

    Returns
    -------
    SimResult
        ``diverged_at`` is the time the run stopped early, else None.
    """
    ref2 = np.ascontiguousarray(np.atleast_1d(ref).reshape(len(ref), -1), dtype=float)
    n = ref2.shape[0]
    nu, ny = plant.nu, plant.ny
    d_in2 = np.zeros((n, nu)) if d_in is None else np.asarray(d_in, float).reshape(n, nu)
    d_out2 = np.zeros((n, ny)) if d_out is None else np.asarray(d_out, float).reshape(n, ny)
    sensor = sensor or Sensor.ideal(ny)
    std = np.asarray(sensor.noise_std, float)
    if np.any(std > 0):
        rng = np.random.default_rng(int(sensor.noise_seed))
        noise = rng.standard_normal((n, ny)) * std[None, :]
    else:
        noise = np.zeros((n, ny))
    if plant.linear:
        Ad, Bd = zoh(plant.A, plant.B, dt)
    else:
        Ad, Bd = np.eye(plant.nx), np.zeros((plant.nx, nu))
    x = _vec(plant.x0).copy()
    cs = _vec(controller.state0).copy()
    X, Y, YM, U, UA, LOG, m, diverged = _closed_loop(
        controller.step, cs, _vec(controller.params), plant.rhs, plant.output,
        x, _vec(plant.p), bool(plant.linear), _mat(Ad), _mat(Bd), int(plant.substeps),
        ref2, _mat(d_in2), _mat(d_out2), _mat(noise), _vec(sensor.offset),
        _vec(sensor.quantization), int(in_delay), int(out_delay), float(dt),
        _vec(plant.divergence_limit), len(controller.log_names),
    )
    X, Y, YM, U, UA, LOG = (a[:m] for a in (X, Y, YM, U, UA, LOG))
    return SimResult(
        t=np.arange(m) * dt, x=X, y=Y, y_meas=YM, u=U, u_applied=UA, ref=ref2[:m],
        log=LOG[:, : len(controller.log_names)], log_names=controller.log_names,
        diverged_at=None if diverged < 0 else diverged * dt,
        final_plant_state=x, final_controller_state=cs,
    )
