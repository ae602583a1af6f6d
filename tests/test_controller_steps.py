"""Every firmware controller step equals its sims card's njit step, bit for bit.

The card's step (``sims/controllers/cards.py``) is the specification; the firmware core's
``cl_controller_step`` (C ABI of ``hardware/build/libcontrol_core.so``) runs exactly the
step a RUNNING device runs. Both get the same random inputs — thousands of samples per
controller, parameters drawn across their domains with the saturation edges
(``|v|`` at, one ulp below and one ulp above ``v_max``; ``v_max = e_max = +inf``; the
modified IMC's ``|y − y_M|`` at ``e_max``), zero, negative and tiny errors, random initial
states carried over several steps — and must give the same output, state and log as
IEEE-754 bit patterns (so ``-0.0`` and ``0.0`` differ too). The drawn parameters are also
accepted by the firmware's SET_CONTROLLER validation, and each parameter pushed out of its
card's domain is refused with its index.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import zlib
from collections.abc import Callable

import numpy as np
import pytest

from hardware.vectors import make_vectors as mv
from sims.controllers import cart_velocity, mode_imc
from sims.controllers.card import ControllerCard, in_domain
from sims.controllers.cards import CARDS, by_name

pytestmark = pytest.mark.skipif(shutil.which("g++") is None or shutil.which("make") is None,
                                reason="g++ or make missing (the core is built on demand)")

TRAJECTORIES = 400  # per controller
STEPS = 12  # samples per trajectory, the state carried over
_DP = ctypes.POINTER(ctypes.c_double)


@pytest.fixture(scope="module")
def core() -> ctypes.CDLL:
    from hardware.virtual import load_core

    return load_core()


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_DP)


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, np.float64).view(np.uint64)


# ------------------------------------------------------------------------- draws


def _real(rng: np.random.Generator, scale: float = 1.0) -> float:
    """A finite value of any sign, often 0 or tiny, over many magnitudes."""
    k = rng.integers(8)
    if k == 0:
        return 0.0
    if k == 1:
        return float(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-9, -3))
    if k == 2:
        return float(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-3, 2)) * scale
    return float(rng.normal() * scale)


def _positive(rng: np.random.Generator) -> float:
    return float(10.0 ** rng.uniform(-4, 3))


def _draw(domain: str, rng: np.random.Generator, dt: float) -> float:
    if domain == "real":
        return _real(rng, 5.0)
    if domain == "positive":
        return _positive(rng)
    if domain == "positive_inf":
        return math.inf if rng.random() < 0.25 else _positive(rng)
    if domain == "nonneg":
        return 0.0 if rng.random() < 0.3 else _positive(rng)
    if domain == "fraction":
        return float(rng.choice([0.0, rng.random(), 1.0 - 10.0 ** rng.uniform(-12, -1),
                                 math.nextafter(1.0, 0.0)]))
    if domain == "nonzero":
        v = _real(rng, 5.0)
        return v if v != 0.0 else -1.0
    if domain == "flag":
        return float(rng.integers(2))
    if domain == "dt":
        return dt
    if domain == "layout":
        return 0.0  # the sizes are set with the layout (mode_imc)
    raise AssertionError(f"no draw for {domain}")


def _mode_imc_params(card: ControllerCard, rng: np.random.Generator, dt: float
                     ) -> np.ndarray:
    n2 = int(rng.integers(mode_imc.MAX_ORDER))
    n = n2 + 1
    head = [_draw(d, rng, dt) for d in card.domains]
    head[0], head[8] = float(n2), float(n)

    def mat(rows: int, cols: int, gain: float) -> list[float]:
        # entries of a contraction-ish matrix: the carried states stay finite
        return list(rng.normal(size=rows * cols) * gain / max(1, cols) ** 0.5)

    body = (mat(1, n2, 1.0) + mat(n2, n2, 0.6) + mat(n2, 1, 0.5) + mat(n, n, 0.6)
            + mat(n, 1, 0.5) + mat(1, n, 1.0))
    p = np.array(head + body)
    assert len(p) == mode_imc.n_params(n2)
    return p


def draw_params(card: ControllerCard, rng: np.random.Generator) -> tuple[np.ndarray, int]:
    """Packed parameters inside the card's domains, and the Δt [µs] they are valid at."""
    dt_us = int(rng.choice([250, 1000, 10000, 100000, int(rng.integers(250, 100001))]))
    dt = dt_us / 1e6
    if card.name == "mode_imc":
        return _mode_imc_params(card, rng, dt), dt_us
    return np.array([_draw(d, rng, dt) for d in card.domains]), dt_us


def draw_state(card: ControllerCard, params: np.ndarray, rng: np.random.Generator
               ) -> np.ndarray:
    size = card.state_size(params)
    if rng.random() < 0.3:
        s = np.zeros(size)
    else:
        s = np.array([_real(rng, 0.5) for _ in range(size)])
    if card.name == "cart_velocity":  # [y_prev, primed]
        s[1] = float(rng.integers(2))
    return s


def draw_inputs(rng: np.random.Generator, y_prev: float) -> tuple[float, float]:
    """``y, r``: zero errors, sign changes, tiny and large errors, a slowly moving y."""
    k = rng.integers(6)
    y = y_prev + _real(rng, 0.05) if k < 3 else _real(rng, 1.0)
    r = {0: y, 1: 0.0, 2: -y}.get(int(rng.integers(5)), _real(rng, 1.0))
    return float(y), float(r)


#: the pre-saturation output of this sample from a probe step's log (the same arithmetic
#: as the step, so |v| can be put exactly at v_max)
PRE_SATURATION: dict[str, Callable[[np.ndarray, np.ndarray, float], float]] = {
    "p": lambda log, p, y: float(log[2]),
    "pi": lambda log, p, y: float(log[2]),
    "ip": lambda log, p, y: float(log[2]),
    "imc_p": lambda log, p, y: float(p[0] * (log[0] - y)),
    "mode_imc": lambda log, p, y: float(log[0]),
    "pi_aw": lambda log, p, y: float(log[2]),
}


def _edge(x: float, rng: np.random.Generator) -> float:
    """A positive limit at |x|, one ulp below or above it, or +inf."""
    a = abs(x)
    k = rng.integers(4)
    if k == 0:
        return a if a > 0.0 else math.nextafter(0.0, 1.0)
    if k == 1:
        below = math.nextafter(a, 0.0)
        return below if below > 0.0 else math.nextafter(0.0, 1.0)
    if k == 2:
        return math.nextafter(a, math.inf)
    return math.inf


class Pair:
    """The sims step and the C++ step of one card on shared inputs."""

    def __init__(self, card: ControllerCard, core: ctypes.CDLL):
        self.card, self.core = card, core
        self.n_log = len(card.log_names)
        assert core.cl_controller_log_size(card.wire_id) == self.n_log

    def sims(self, params: np.ndarray, state: np.ndarray, y: float, r: float, t: float
             ) -> tuple[float, np.ndarray]:
        # sentinels that differ from the firmware's: a slot either side leaves unwritten
        # (the engine's log buffer is uninitialized memory) fails the bit-equality
        u, log = np.full(1, np.nan), np.full(max(self.n_log, 1), np.nan)
        self.card.step(state, params, np.array([y]), np.array([r]), t, u, log)
        return float(u[0]), log[: self.n_log]

    def firmware(self, params: np.ndarray, state: np.ndarray, y: float, r: float
                 ) -> tuple[float, np.ndarray]:
        u, log = np.full(1, -1.25e300), np.full(max(self.n_log, 1), -1.25e300)
        yy, rr = np.array([y]), np.array([r])
        rc = self.core.cl_controller_step(self.card.wire_id, _ptr(params), len(params),
                                          _ptr(state), _ptr(yy), _ptr(rr), _ptr(u),
                                          _ptr(log))
        assert rc == 0, f"cl_controller_step refused the layout: NAK {rc}"
        return float(u[0]), log[: self.n_log]

    def validate(self, params: np.ndarray, dt_us: int) -> tuple[int, int]:
        detail = ctypes.c_int(-1)
        rc = self.core.cl_controller_validate(self.card.wire_id, dt_us, _ptr(params),
                                              len(params), ctypes.byref(detail))
        return rc, detail.value


def _set_edges(pair: Pair, params: np.ndarray, state: np.ndarray, y: float, r: float,
               rng: np.random.Generator) -> np.ndarray:
    """Put this sample's |y − y_M| at e_max and its |v| at v_max (each sometimes)."""
    card = pair.card
    p = params.copy()
    if card.name == "mode_imc" and p[5] == 1.0 and rng.random() < 0.5:
        _, log = pair.sims(p, state.copy(), y, r, 0.0)
        p[6] = _edge(y - log[3], rng)  # modified IMC: sat(y − y_M, e_max), fig. 13.4
    if card.name in PRE_SATURATION and rng.random() < 0.6:
        i = card.params.index("v_max")
        _, log = pair.sims(p, state.copy(), y, r, 0.0)
        p[i] = _edge(PRE_SATURATION[card.name](log, p, y), rng)
    return p


@pytest.mark.parametrize("card", CARDS, ids=[c.name for c in CARDS])
def test_firmware_step_is_the_sims_step(card: ControllerCard, core: ctypes.CDLL) -> None:
    """Random trajectories: output, state and log bit-equal at every sample."""
    rng = np.random.default_rng(zlib.crc32(card.name.encode()))
    pair = Pair(card, core)
    samples = edges = saturated = 0
    for _ in range(TRAJECTORIES):
        params, dt_us = draw_params(card, rng)
        s_py = draw_state(card, params, rng)
        assert core.cl_controller_state_size(card.wire_id, _ptr(params), len(params)) \
            == len(s_py)
        s_c = s_py.copy()
        y_prev = _real(rng, 0.1)
        for k in range(STEPS):
            y, r = draw_inputs(rng, y_prev)
            y_prev = y
            p = _set_edges(pair, params, s_py, y, r, rng)
            edges += int(not np.array_equal(_bits(p), _bits(params)))
            rc, detail = pair.validate(p, dt_us)
            assert rc == 0, f"{card.name}: firmware refused drawn params {p} (NAK {rc} " \
                            f"at {detail})"
            before = s_py.copy()
            u_py, log_py = pair.sims(p, s_py, y, r, k * dt_us * 1e-6)
            u_c, log_c = pair.firmware(p, s_c, y, r)
            where = (f"{card.name}: params {p.tolist()}, state {before.tolist()}, "
                     f"y {y!r}, r {r!r}")
            assert _bits(np.array([u_c]))[0] == _bits(np.array([u_py]))[0], \
                f"u: firmware {u_c!r} != sims {u_py!r}; {where}"
            assert np.array_equal(_bits(s_c), _bits(s_py)), \
                f"state: firmware {s_c.tolist()} != sims {s_py.tolist()}; {where}"
            assert np.array_equal(_bits(log_c), _bits(log_py)), \
                f"log: firmware {log_c.tolist()} != sims {log_py.tolist()}; {where}"
            if card.name in PRE_SATURATION:
                vmax = p[card.params.index("v_max")]
                saturated += int(abs(u_py) == vmax)
            samples += 1
    assert samples == TRAJECTORIES * STEPS
    if card.name in PRE_SATURATION:  # the edges were really exercised
        assert edges > samples // 4 and saturated > samples // 20


@pytest.mark.parametrize("card", CARDS, ids=[c.name for c in CARDS])
def test_firmware_refuses_what_the_card_excludes(card: ControllerCard,
                                                 core: ctypes.CDLL) -> None:
    """Each parameter pushed out of its domain: NAK BAD_PARAM_VALUE (or BAD_DT) at its
    index; ``cl_controller_step`` refuses a layout it cannot run."""
    rng = np.random.default_rng(7)
    pair = Pair(card, core)
    params, dt_us = draw_params(card, rng)
    assert pair.validate(params, dt_us) == (0, 0xFF)
    outside = {"real": [math.nan, math.inf, -math.inf], "positive": [0.0, -1.0, math.inf],
               "positive_inf": [0.0, -1.0, -math.inf, math.nan], "nonneg": [-1e-9, math.inf],
               "fraction": [1.0, -1e-9, math.nan], "nonzero": [0.0, math.inf],
               "flag": [0.5, 2.0], "dt": [params[card.dt_index or 0] * 1.001, math.nan],
               "layout": [0.5, -1.0, 17.0]}
    for i, domain in enumerate(card.domains):
        for value in outside[domain]:
            assert domain == "layout" or not in_domain(value, domain, dt_us / 1e6)
            bad = params.copy()
            bad[i] = value
            rc, detail = pair.validate(bad, dt_us)
            assert rc != 0, f"{card.name}: {card.params[i]} = {value} accepted"
            if domain == "layout":
                assert rc in (3, 4)  # BAD_PARAM_COUNT or BAD_PARAM_VALUE
            elif not math.isnan(value):
                assert (rc, detail) in ((4, i), (8, i)), (card.params[i], value, rc, detail)
    for i in range(len(card.domains), len(params)):  # a variable layout's matrices
        bad = params.copy()
        bad[i] = math.inf
        assert pair.validate(bad, dt_us) == (4, i)
    short = params[:-1]
    u = np.zeros(1)
    rc = core.cl_controller_step(card.wire_id, _ptr(short), len(short), _ptr(np.zeros(16)),
                                 _ptr(np.zeros(1)), _ptr(np.zeros(1)), _ptr(u),
                                 _ptr(np.zeros(4)))
    assert rc == 3 and u[0] == 0.0
    assert core.cl_controller_step(200, _ptr(params), len(params), _ptr(np.zeros(16)),
                                   _ptr(np.zeros(1)), _ptr(np.zeros(1)), _ptr(u),
                                   _ptr(np.zeros(4))) == 2


def test_cart_velocity_card_is_the_vector_program() -> None:
    """The card's step reproduces the fig. 4.11 vector (its numpy reference program)."""
    case = next(c for c in mv.CASES if c.controller == "cart_velocity")
    meta, data = mv.load_csv(mv.VECTOR_DIR / f"{case.name}.csv")
    params = np.array([float(v) for v in meta["params"].split()])
    ctrl = cart_velocity.controller(*params)
    assert by_name("cart_velocity").step is ctrl.step
    u, log = mv.replay(ctrl, np.ascontiguousarray(data[:, 0]), np.ascontiguousarray(data[:, 1]),
                       int(meta["dt_us"]) / 1e6)
    assert np.array_equal(u, data[:, 2])
    assert log[0, 0] == 0.0  # ẏ = 0 at the first sample
    assert np.array_equal(log[:, 1], data[:, 1] / params[1])  # v_1 = v_0/K_a (4.16)
