"""The compiled passes of ``sims/metrics.py`` against their numpy definitions.

Each pass replaces a handful of numpy expressions (what ``metrics.py`` computed before it
was compiled); here those expressions are the oracle, on random signals with NaN, ±inf,
exact ties at the thresholds and the shortest inputs. Sums may differ from numpy's
pairwise summation in the last bits only; everything else must be equal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sims import _metric_passes as passes
from sims import metrics

SEEDS = range(40)


def _signal(rng: np.random.Generator, n: int, specials: bool) -> np.ndarray:
    x = rng.normal(size=n) * rng.choice([1e-3, 1.0, 1e3])
    if specials:
        for value in (math.nan, math.inf, -math.inf):
            if rng.random() < 0.4:
                x[rng.integers(n)] = value
    return x


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


@pytest.mark.parametrize("seed", SEEDS)
def test_error_pass_is_the_numpy_definition(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 400))
    t = np.cumsum(rng.uniform(0.001, 0.02, n))
    r, y = _signal(rng, n, False), _signal(rng, n, seed % 2 == 1)
    iae, ise, peak, finite = passes.error_pass(t, r, y)
    e = r - y
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    assert _same(peak, float(np.max(np.abs(e))))
    assert finite is bool(np.all(np.isfinite(y)))
    for got, want in ((iae, float(np.sum(np.abs(e) * dt))), (ise, float(np.sum(e * e * dt)))):
        assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want, rel=1e-12)


def test_error_pass_weights_the_last_sample_by_the_interval_before_it() -> None:
    t = np.array([0.0, 0.1, 0.3])
    iae, ise, peak, finite = passes.error_pass(t, np.zeros(3), np.array([1.0, -2.0, 4.0]))
    assert iae == pytest.approx(1.0 * 0.1 + 2.0 * 0.2 + 4.0 * 0.2)
    assert ise == pytest.approx(1.0 * 0.1 + 4.0 * 0.2 + 16.0 * 0.2)
    assert (peak, finite) == (4.0, True)


@pytest.mark.parametrize("seed", SEEDS)
def test_input_pass_is_the_numpy_definition(seed: int) -> None:
    rng = np.random.default_rng(seed)
    u = _signal(rng, int(rng.integers(1, 300)), True)
    limit = float(np.quantile(np.abs(u[np.isfinite(u)]), 0.7)) if np.isfinite(u).any() else 1.0
    if seed % 3 == 0:
        u[: len(u) // 4] = limit  # exactly at the limit counts as saturated
    peak, n_finite, n_saturated = passes.input_pass(u, limit)
    ua = np.abs(u)
    finite = ua[np.isfinite(ua)]
    assert n_finite == len(finite)
    assert peak == (float(np.max(finite)) if len(finite) else 0.0)
    assert n_saturated == int(np.sum(ua >= limit))


@pytest.mark.parametrize("seed", SEEDS)
def test_jumps_and_max_abs_are_the_numpy_definition(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 2000))
    levels = rng.normal(size=int(rng.integers(1, 40)))
    r = np.repeat(levels, -(-n // len(levels)))[:n]
    if seed % 3 == 0:  # a jump right after the first sample (a step at t = Δt)
        r[0] = r[1] + 1.0
    if seed % 4 == 0:
        r[rng.integers(n)] = math.nan
    assert _same(passes.max_abs(r), float(np.max(np.abs(r))))
    tol = 1e-9 * float(np.nanmax(np.abs(r)))
    jumps = np.flatnonzero(np.abs(np.diff(r)) > tol) + 1
    max_jumps = int(rng.integers(0, 2 * len(jumps) + 2))
    got = passes.jumps(r, tol, max_jumps)
    if len(jumps) > max_jumps:
        assert got.tolist() == [-1]
    else:
        assert got.tolist() == jumps.tolist()


@pytest.mark.parametrize("seed", SEEDS)
def test_step_pass_is_the_numpy_definition(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 500))
    start, size = float(rng.normal()), float(rng.choice([-1.0, 1.0]) * rng.uniform(0.1, 3))
    zeta = rng.uniform(0.05, 1.5)
    tau = np.linspace(0, rng.uniform(1, 20), n)
    z = 1 - np.exp(-zeta * tau) * np.cos(tau)
    if seed % 5 == 0:
        z[rng.integers(n)] = math.nan
    if seed % 7 == 0:  # samples exactly on the thresholds
        z[: n // 3] = rng.choice([0.1, 0.9, 1.02, 0.98], n // 3)
    y = start + size * z
    z_max, z_min, i10, i90, last_out, tail_mean = passes.step_pass(
        y, start, size, metrics.SETTLING_BAND)
    zz = (y - start) / size
    assert _same(z_max, float(np.max(zz))) and _same(z_min, float(np.min(zz)))
    for got, mask in ((i10, zz >= 0.1), (i90, zz >= 0.9)):
        assert got == (int(np.argmax(mask)) if mask.any() else -1)
    outside = np.flatnonzero(np.abs(zz - 1.0) > metrics.SETTLING_BAND)
    assert last_out == (int(outside[-1]) if len(outside) else -1)
    tail = max(1, n // 50)
    want = float(np.mean(y[-tail:]))
    assert _same(tail_mean, want) or tail_mean == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("seed", range(12))
def test_settled_error_pass_is_the_numpy_definition(seed: int) -> None:
    """The windows [k·h + settle, (k + 1)·h) found by searchsorted, the error and its
    square summed there, max |θ| after `first` (with a NaN in some draws); in some draws
    the switches fall on sample times (h, settle multiples of Δt: the rounding edges)."""
    rng = np.random.default_rng(700 + seed)
    n, dt = int(rng.integers(50, 3000)), 0.001
    t = np.arange(n) * dt
    ref, y = rng.normal(size=(n, 1)), rng.normal(size=(n, 3))
    if seed % 3 == 2:
        y[int(rng.integers(0, n)), 1] = np.nan
    L, half, settle = 0.25, float(rng.uniform(0.05, 1.0)), float(rng.uniform(0.01, 0.04))
    if seed >= 8:
        half, settle = int(rng.integers(7, 400)) * dt, int(rng.integers(1, 7)) * dt
    first = int(rng.integers(0, n))
    count, total, square, peak = passes.settled_error_pass(t, ref, y, L, half, settle, first)
    parts = []
    for k in range(int(t[-1] / half) + 1):
        lo, hi = np.searchsorted(t, [k * half + settle, (k + 1) * half])
        parts.append(ref[lo:hi, 0] - y[lo:hi, 0] - L * y[lo:hi, 1])
    e = np.concatenate(parts)
    assert count == len(e)
    assert total == pytest.approx(e.sum(), rel=1e-12, abs=1e-12, nan_ok=True)
    assert square == pytest.approx(e @ e, rel=1e-12, nan_ok=True)
    want = np.max(np.abs(y[first:, 1])) if first < n else 0.0
    assert (math.isnan(peak) and math.isnan(want)) or peak == want


@pytest.mark.parametrize("seed", SEEDS)
def test_disturbance_pass_is_the_numpy_definition(seed: int) -> None:
    """argmax |e| (the first NaN if any) and the last |e| beyond 10 % of the peak."""
    rng = np.random.default_rng(900 + seed)
    n = int(rng.integers(1, 400))
    r, y = _signal(rng, n, False), _signal(rng, n, seed % 3 == 1)
    if seed % 5 == 0:
        y = r.copy()  # no error at all
    i, last = passes.disturbance_pass(r, y, 0.1)
    e = r - y
    assert i == int(np.argmax(np.abs(e)))
    peak = abs(e[i])
    outside = np.flatnonzero(np.abs(e) > 0.1 * peak)
    want = int(outside[-1]) if math.isfinite(peak) and len(outside) else -1
    assert last == want
