"""The one state-feedback step (``sims/controllers/state_feedback.py``).

The interpreter reads the packed sparse rows (what the firmware runs); the simulation runs
the step written out for the rows' pattern. Both must compute the same numbers bit for bit,
and both must be the linear law the rows describe.
"""

from __future__ import annotations

import numpy as np
import pytest

from sims.controllers.state_feedback import (
    MAX_S,
    LinearLaw,
    specialized_step,
    state_feedback_step,
)


def _random_law(rng: np.random.Generator, n_s: int = 0
                ) -> tuple[LinearLaw, dict[str, np.ndarray]]:
    """A random sparse law; ``n_s`` nested saturated signals, each reading the ones
    before it, limits about the size of the sums."""
    n_w, n_y = int(rng.integers(1, 8)), int(rng.integers(1, 4))
    law = LinearLaw(tuple(f"w{i}" for i in range(n_w)), n_y)

    def sparse_row(width: int) -> np.ndarray:
        row = law.row()
        row[:width] = rng.normal(size=width) * (rng.random(width) < 0.5)
        return row

    base = n_w + n_y + 1
    for k in range(n_s):
        law.saturated(f"s{k}", sparse_row(base + k), float(rng.choice([0.2, 1.0, 1e9])))
    width = base + n_s
    for name in law.states:
        law.set_update(name, sparse_row(width))
    law.set_output(sparse_row(width))
    law.set_lag_input(sparse_row(n_w + n_y))
    logs = {f"log{k}": sparse_row(width) for k in range(int(rng.integers(0, 5)))}
    return law, logs


@pytest.mark.parametrize("seed", range(16))
def test_the_written_out_step_is_the_interpreter_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    law, logs = _random_law(rng, n_s=seed % 5)
    ctrl = law.controller(logs, T_0=float(rng.uniform(0.01, 1.0)),
                          rate=float(rng.choice([0.05, 1e9])), dt=0.001,
                          u_max=float(rng.choice([0.3, 1e9])))
    assert ctrl.step is specialized_step(ctrl.params)
    s_int, s_gen = ctrl.state0.copy(), ctrl.state0.copy()
    s_int[:1 + law.n_w] = s_gen[:1 + law.n_w] = rng.normal(size=1 + law.n_w)
    n_log = len(ctrl.log_names)
    for _ in range(50):
        y, r = rng.normal(size=law.n_y + 1), rng.normal(size=1)  # y may be longer
        out = [(np.zeros(1), np.zeros(max(n_log, 1))) for _ in range(2)]
        state_feedback_step(s_int, ctrl.params, y, r, 0.0, *out[0])
        ctrl.step(s_gen, ctrl.params, y, r, 0.0, *out[1])
        assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
        assert np.array_equal(s_int[:1 + law.n_w], s_gen[:1 + law.n_w])


def test_the_step_is_the_linear_law_its_rows_say() -> None:
    """w ← A w + B [y; r_f], u = sat(C w + D [y; r_f]), the lag of r_0 + c_e w + d_e y."""
    rng = np.random.default_rng(7)
    law, logs = _random_law(rng)
    dt, T_0 = 0.001, 0.3
    ctrl = law.controller(logs, T_0=T_0, rate=1e9, dt=dt)
    s = ctrl.state0.copy()
    w = rng.normal(size=law.n_w)
    s[1:1 + law.n_w] = w
    s[0] = r_f0 = 0.2
    y, r = rng.normal(size=law.n_y), np.array([0.7])
    u, log = np.zeros(1), np.zeros(max(len(logs), 1))
    ctrl.step(s, ctrl.params, y, r, 0.0, u, log)
    e = r[0] + law.c_e @ w + law.d_e @ y
    r_f = r_f0 + (1 - np.exp(-dt / T_0)) * (e - r_f0)
    z = np.concatenate([w, y, [r_f], np.zeros(MAX_S)])
    assert s[1:1 + law.n_w] == pytest.approx(np.hstack([law.A, law.B]) @ z, rel=1e-12,
                                            abs=1e-15)
    assert u[0] == pytest.approx(np.concatenate([law.C, law.D]) @ z, rel=1e-12, abs=1e-15)
    for k, name in enumerate(logs):
        assert log[k] == pytest.approx(logs[name] @ z, rel=1e-12, abs=1e-15)


def test_nested_saturations_are_teel_s_law() -> None:  # (10.18)
    """``v = −sat(z_2 + sat(z_1, a_1), a)`` of two states: the step's output against the
    formula over a grid that crosses both limits, and the inner signal logged."""
    a, a_1 = 0.05, 0.05 / 2 - 1e-6
    law = LinearLaw(("z1", "z2"), 1)
    inner = law.saturated("inner", law.w("z1"), a_1)
    outer = law.saturated("outer", law.w("z2") + inner, a)
    law.set_output(-outer)
    ctrl = law.controller({"inner": inner}, None, 1e9, 0.001)
    u, log = np.zeros(1), np.zeros(1)
    for z1 in np.linspace(-0.2, 0.2, 21):
        for z2 in np.linspace(-0.2, 0.2, 21):
            s = np.array([0.0, z1, z2])
            ctrl.step(s, ctrl.params, np.zeros(1), np.zeros(1), 0.0, u, log)
            want = -min(max(z2 + min(max(z1, -a_1), a_1), -a), a)
            assert u[0] == want and log[0] == min(max(z1, -a_1), a_1)
            assert abs(u[0]) <= a


def test_a_saturated_signal_reads_only_the_ones_before_it() -> None:
    law = LinearLaw(("a",), 1)
    first = law.saturated("first", law.w("a"), 1.0)
    with pytest.raises(ValueError, match="before it"):
        law.saturated("second", law.w("a") + 2.0 * first + _next(law, 1), 1.0)  # itself
    with pytest.raises(ValueError, match="positive"):
        law.saturated("third", law.w("a"), 0.0)
    with pytest.raises(ValueError, match="its own output"):
        law.set_lag_input(first)


def _next(law: LinearLaw, k: int) -> np.ndarray:
    """The row picking the saturated signal ``k`` (0-based), made or not."""
    row = law.row()
    row[law.n_w + law.n_y + 1 + k] = 1.0
    return row


def test_one_pattern_compiles_once_whatever_the_values() -> None:
    law = LinearLaw(("a", "b"), 1)
    law.set_update("a", law.w("b") + 2.0 * law.y(0))
    law.set_output(law.w("a") - law.r_f())
    first = law.controller({}, None, 1e9, 0.001)
    law.set_update("a", 5.0 * law.w("b") + 0.5 * law.y(0))
    second = law.controller({}, None, 1e9, 0.001)
    assert first.step is second.step and not np.array_equal(first.params, second.params)


def test_the_lag_cannot_read_its_own_output() -> None:
    law = LinearLaw(("a",), 1)
    with pytest.raises(ValueError, match="its own output"):
        law.set_lag_input(law.r_f())


def test_a_law_without_an_output_row_packs_and_outputs_zero() -> None:
    """The rows a chapter module does not set stay 0, sized like the ones it sets."""
    law = LinearLaw(("a",), 2)
    law.set_update("a", 0.5 * law.w("a") + law.y(1))
    ctrl = law.controller({"a": law.w("a")}, None, 1e9, 0.001)
    s, u, log = ctrl.state0.copy(), np.array([7.0]), np.zeros(1)
    s[1] = 2.0
    ctrl.step(s, ctrl.params, np.array([1.0, 3.0]), np.array([0.4]), 0.0, u, log)
    assert u[0] == 0.0 and log[0] == 2.0 and s[1] == 4.0 and s[0] == 0.4


def test_the_lag_row_never_reads_r_f() -> None:
    """Row 0 (the lag's input) is computed before r_f exists: its packed entries stop
    short of r_f's column, whatever the law."""
    from sims.controllers.state_feedback import pattern

    for seed in range(8):
        law, logs = _random_law(np.random.default_rng(500 + seed))
        n_w, n_y, _n_log, _n_s, start, column = pattern(
            law.controller(logs, 0.2, 1e9, 0.001).params)
        assert all(c < n_w + n_y for c in column[start[0]:start[1]])
