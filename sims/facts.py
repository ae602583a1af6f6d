"""Check a scenario's lecture facts against what the product computes.

A fact's ``key`` names where the computed counterpart lives::

    key   := "abs(" inner ")" | inner
    inner := path [ "/" path ] [ "@" preset ]
    path  := ("design" | "metrics" | "params") "." name ["." index]
           | "presets." preset "." field

``design.K_a``, ``design.S.2`` (entry 2 of the vector ``S``), ``metrics.overshoot_pct``,
``params.k``; ``@apparatus`` runs the scenario with that plant preset first; ``a/b``
divides two values of the same run (an error relative to the reference,
``metrics.steady_state_error/params.r_f``); ``abs(...)`` is for a lecture that states a
magnitude ("an offset of 1.3 mm") of a signed quantity (``steady_state_error`` is ``r −
y``). Everything else is compared signed.

How the computed value is compared with the fact's number is the fact's relation
(:class:`~sims.scenarios.base.Fact`): ``≈`` within the tolerance, a bound, or ``∋`` (a
computed list of poles contains the number).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .runner import RunResult, run
from .scenarios import get_scenario
from .scenarios.base import Fact, ParsedKey, parse_key

#: a float compared at the very edge of its tolerance ("3.275" vs "3.28") is not a miss
_EDGE = 1e-12


@dataclass(frozen=True)
class FactCheck:
    """The lecture's value, the computed one, and whether the relation holds."""

    fact: Fact
    computed: Any
    ok: bool | None  # None when the fact has no number to compare
    truth: Any = None  # the simulated apparatus's true value (Fact.truth), on the same run

    @property
    def known_gap(self) -> bool:
        """The fact says the simulated twin does not reproduce this number."""
        return self.fact.known_gap is not None


def _lookup(result: RunResult, path: str) -> Any:
    section, _, name = path.partition(".")
    name, _, index = name.partition(".")
    if section == "design":
        value = result.design.get(name)
    elif section == "metrics":
        value = result.metrics.get(name)
    elif section == "params":
        value = result.params.get(name)
    else:
        raise KeyError(path)
    if index:
        if not isinstance(value, (list, tuple)) or not -len(value) <= int(index) < len(value):
            return None
        return value[int(index)]
    return value


def _evaluate(scenario_id: str, key: str, runs: Callable[[str], RunResult]) -> Any:
    parsed = parse_key(key)
    sc = get_scenario(scenario_id)
    values = []
    for path in parsed.paths:
        if path.startswith("presets."):
            preset_name, _, field = path.removeprefix("presets.").partition(".")
            values.append(sc.presets[preset_name]()[field])
        else:
            values.append(_lookup(runs(parsed.preset), path))
    value = values[0]
    if len(values) == 2:
        num, den = values
        if not all(isinstance(x, (int, float)) for x in values):
            return None
        value = float(num) / float(den) if den != 0 else math.nan
    if parsed.absolute:
        return abs(value) if isinstance(value, (int, float)) else None
    return value


def computed_value(scenario_id: str, key: str) -> Any:
    """The product's value for a fact key (see module docstring)."""
    return _evaluate(scenario_id, key, _runner(scenario_id))


def _runner(scenario_id: str) -> Callable[[str], RunResult]:
    cache: dict[str, RunResult] = {}

    def runs(preset: str) -> RunResult:
        if preset not in cache:
            cache[preset] = run(scenario_id, plant={"preset": preset} if preset else None,
                                max_points=10)
        return cache[preset]

    return runs


def _number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def holds(fact: Fact, computed: Any) -> bool | None:
    """Whether ``computed`` satisfies the fact's relation (None: nothing to compare)."""
    value = fact.value
    if value is None:
        return None
    relation = fact.comparison
    if relation == "∋":
        if not isinstance(computed, (list, tuple)):
            return False
        tol = fact.effective_tolerance or 0.0
        for item in computed:
            z = complex(*item) if isinstance(item, (list, tuple)) else complex(item)
            if math.isfinite(abs(z)) and abs(z - value) <= tol + _EDGE * max(1.0, abs(value)):
                return True
        return False
    if not _number(computed) or not math.isfinite(computed):
        return False
    if relation == "≈":
        tol = fact.effective_tolerance or 0.0
        return abs(computed - value) <= tol + _EDGE * max(1.0, abs(value))
    return {"<=": computed <= value, ">=": computed >= value, "<": computed < value,
            ">": computed > value}[relation]


def check(scenario_id: str) -> list[FactCheck]:
    """Check every fact of a scenario that names a key (one run per preset)."""
    runs = _runner(scenario_id)
    out = []
    for fact in get_scenario(scenario_id).facts:
        if not fact.key:
            out.append(FactCheck(fact, None, None))
            continue
        value = _evaluate(scenario_id, fact.key, runs)
        truth = None
        if fact.truth:
            preset = parse_key(fact.key).preset
            truth = _evaluate(scenario_id, f"{fact.truth}@{preset}" if preset else fact.truth,
                              runs)
        out.append(FactCheck(fact, value, holds(fact, value), truth))
    return out


__all__ = ["FactCheck", "ParsedKey", "check", "computed_value", "holds", "parse_key"]
