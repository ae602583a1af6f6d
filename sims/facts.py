"""Check a scenario's lecture facts against what the product computes.

A fact's ``key`` names where the computed counterpart lives: ``design.K_a``,
``metrics.overshoot_pct``, ``params.k``, ``presets.apparatus.dead_zone``; a suffix
``@apparatus`` runs the scenario with that plant preset first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .runner import run
from .scenarios import get_scenario
from .scenarios.base import Fact


@dataclass(frozen=True)
class FactCheck:
    """The lecture's value, the computed one, and whether they agree."""

    fact: Fact
    computed: Any
    ok: bool | None  # None when the fact has no number to compare


def computed_value(scenario_id: str, key: str) -> Any:
    """The product's value for a fact key (see module docstring)."""
    path, _, preset = key.partition("@")
    section, _, name = path.partition(".")
    sc = get_scenario(scenario_id)
    if section == "presets":
        preset_name, _, field = name.partition(".")
        return sc.presets[preset_name]()[field]
    plant = {"preset": preset} if preset else None
    result = run(sc.id, plant=plant, max_points=10)
    if section == "design":
        return result.design.get(name)
    if section == "metrics":
        return result.metrics.get(name)
    if section == "params":
        return result.params.get(name)
    raise KeyError(key)


def check(scenario_id: str) -> list[FactCheck]:
    """Check every fact of a scenario that names a key."""
    out = []
    for fact in get_scenario(scenario_id).facts:
        if not fact.key:
            out.append(FactCheck(fact, None, None))
            continue
        value = computed_value(scenario_id, fact.key)
        ok = None
        if fact.value is not None and isinstance(value, (int, float)):
            tol = fact.tolerance if fact.tolerance is not None else 0.01 * abs(fact.value)
            ok = math.isfinite(value) and abs(abs(value) - abs(fact.value)) <= tol
        out.append(FactCheck(fact, value, ok))
    return out
