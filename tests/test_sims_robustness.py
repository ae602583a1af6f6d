"""Any value inside a scenario's declared ranges runs or is refused with a ParamError.

Parameter sets for every scenario — all at their minimum, all at their maximum, then
random ones (log-uniform where the slider is logarithmic), seeded from the scenario id so a
failure reproduces on every machine: a simulation may diverge (``stable: false``), but it
never raises anything else, never warns, and every value it does not give (NaN) says why.
A refusal of in-range values must name a combination rule (``allowed.when``), since each
value alone is allowed.
"""

import math
import warnings
import zlib

import numpy as np
import pytest

from sims import ParamError, list_scenarios, run
from sims.runner import preset_param

SCENARIOS = [sc.id for sc in list_scenarios()]
DRAWS = 6


def _draw_poles(spec, rng, where: str) -> list[list[float]]:
    """``count`` poles closed under conjugation: all at one end of the range, or random
    (a random share in conjugate pairs, some repeated)."""
    if where in ("min", "max"):
        return [[getattr(spec, where), 0.0]] * spec.count
    poles: list[list[float]] = []
    while len(poles) < spec.count:
        re = rng.uniform(spec.min, spec.max)
        if spec.count - len(poles) >= 2 and rng.random() < 0.4:
            im = rng.uniform(0.0, spec.imag_max)
            poles += [[re, im], [re, -im]]
        elif poles and rng.random() < 0.2:
            poles.append(list(poles[-1]) if poles[-1][1] == 0.0 else [re, 0.0])
        else:
            poles.append([re, 0.0])
    return poles


def _draw_diag(spec, rng, where: str) -> list[float]:
    """``count`` weights: all at one end of the range, or each 0 or log-uniform."""
    if where in ("min", "max"):
        return [spec.min if where == "min" else spec.max] * spec.count
    lo = spec.log_min if spec.min == 0 else spec.min
    return [0.0 if spec.min == 0 and rng.random() < 0.3
            else math.exp(rng.uniform(math.log(lo), math.log(spec.max)))
            for _ in range(spec.count)]


def _draw(spec, rng, where: str = "random"):
    if spec.kind == "poles":
        return _draw_poles(spec, rng, where)
    if spec.kind == "diag":
        return _draw_diag(spec, rng, where)
    if spec.kind == "bool":
        return bool(rng.integers(2))
    if spec.kind == "choice":
        return str(rng.choice(spec.choices))
    lo, hi = spec.min, spec.max
    if where == "min":
        v = lo
    elif where == "max":
        v = hi
    elif spec.log and lo > 0:
        v = math.exp(rng.uniform(math.log(lo), math.log(hi)))
    else:
        v = rng.uniform(lo, hi)
    v = min(max(v, lo), hi)
    return int(round(v)) if spec.kind == "int" else v


def _nonfinite(x, path=""):
    """Paths of every NaN/inf inside a (nested) result."""
    if isinstance(x, float):
        return [] if math.isfinite(x) else [path]
    if isinstance(x, dict):
        return [p for k, v in x.items() for p in _nonfinite(v, f"{path}.{k}")]
    if isinstance(x, (list, tuple)):
        return [p for i, v in enumerate(x) for p in _nonfinite(v, f"{path}[{i}]")]
    return []


def test_seed_is_stable_across_processes():
    # hash() of a str is salted per process; the seed must not be
    assert zlib.crc32(b"fig5.14") == 1663877904


@pytest.mark.parametrize("sid", SCENARIOS)
def test_random_valid_inputs_never_crash(sid):
    sc = next(s for s in list_scenarios() if s.id == sid)
    rng = np.random.default_rng(zlib.crc32(sid.encode()))
    for i in range(DRAWS):
        where = {0: "min", 1: "max"}.get(i, "random")
        params = {p.name: _draw(p, rng, where) for p in sc.params}
        plant = {p.name: _draw(p, rng, where) for p in sc.plant_params}
        plant["preset"] = str(rng.choice(preset_param(sc).choices))
        duration = None if sc.kind != "time" else min(sc.duration, 20 * sc.dt + sc.duration / 4)
        case = f"{sid} draw {i}: params={params} plant={plant}"
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a numpy RuntimeWarning hides a NaN: fail on it
            try:
                r = run(sid, params=params, plant=plant, duration=duration, max_points=50)
            except ParamError as exc:  # a combination the design cannot take: named
                for e in exc.errors:
                    assert e["field"] and e["msg"], case
                    assert "when" in e.get("allowed", {}), (case, e)
                continue
        d = r.to_dict()
        assert isinstance(d["metrics"]["stable"], bool), case
        unexplained = [k for k, v in d["metrics"].items()
                       if v is None and k not in d["metric_notes"]]
        assert not unexplained, (case, unexplained)
        assert not _nonfinite(r.design, "design"), case


def test_a_run_the_build_simulated_is_the_run_of_its_setup() -> None:
    """``Setup.sim`` (a build that simulated to design) replaces the runner's simulation,
    so it must be exactly what the runner would simulate from the setup's fields."""
    from sims.engine import simulate
    from sims.runner import get_scenario, validate_request

    given = []
    cases = [(sc, preset) for sc in list_scenarios() if sc.kind == "time"
             for preset in preset_param(sc).choices]
    for sc, preset in cases:
        values, plant, duration, _ = validate_request(sc, {}, {"preset": preset}, None, None)
        setup = sc.build(values, plant, sc.dt, duration)
        if setup.sim is None:
            continue
        given.append(sc.id)
        fresh = simulate(setup.plant, setup.controller, setup.ref, sc.dt, sensor=setup.sensor,
                         d_in=setup.d_in, d_out=setup.d_out, in_delay=setup.in_delay,
                         out_delay=setup.out_delay)
        for name in ("t", "x", "y", "y_meas", "u", "u_applied", "log"):
            assert np.array_equal(getattr(setup.sim, name), getattr(fresh, name),
                                  equal_nan=True), (sc.id, name)
        assert get_scenario(sc.id) is sc
    assert {"fig12.5", "fig12.6", "fig14.5"} <= set(given)
