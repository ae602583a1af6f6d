"""Any value inside a scenario's declared ranges runs or is refused with a ParamError.

Random parameter sets (log-uniform where the slider is logarithmic) for every scenario:
a simulation may diverge (``stable: false``), but it never raises anything else.
"""

import math

import numpy as np
import pytest

from sims import ParamError, list_scenarios, run
from sims.runner import preset_param

SCENARIOS = [sc.id for sc in list_scenarios()]


def _draw(spec, rng):
    if spec.kind == "bool":
        return bool(rng.integers(2))
    if spec.kind == "choice":
        return str(rng.choice(spec.choices))
    lo, hi = spec.min, spec.max
    if spec.log and lo > 0:
        v = math.exp(rng.uniform(math.log(lo), math.log(hi)))
    else:
        v = rng.uniform(lo, hi)
    v = min(max(v, lo), hi)
    return int(round(v)) if spec.kind == "int" else v


@pytest.mark.parametrize("sid", SCENARIOS)
def test_random_valid_inputs_never_crash(sid):
    sc = next(s for s in list_scenarios() if s.id == sid)
    rng = np.random.default_rng(abs(hash(sid)) % 2**32)
    for _ in range(6):
        params = {p.name: _draw(p, rng) for p in sc.params}
        plant = {p.name: _draw(p, rng) for p in sc.plant_params}
        plant["preset"] = str(rng.choice(preset_param(sc).choices))
        duration = None if sc.kind != "time" else min(sc.duration, 20 * sc.dt + sc.duration / 4)
        try:
            r = run(sid, params=params, plant=plant, duration=duration, max_points=50)
        except ParamError as exc:  # a combination the design cannot take: named, not a crash
            assert all(e["field"] and e["msg"] for e in exc.errors)
            continue
        d = r.to_dict()
        assert isinstance(d["metrics"]["stable"], bool)
