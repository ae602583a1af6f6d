"""The scenario registry: the single source the API, UI, batch, tests and benchmarks read.

Adding a lecture figure means adding one :class:`~sims.scenarios.base.Scenario` to a
chapter module listed in ``_MODULES``.
"""

from __future__ import annotations

import importlib

from .base import Scenario

_MODULES = ("ch1", "ch2", "ch3", "ch4", "ch5", "ch6", "ch7", "ch8", "ch9", "ch10", "ch11",
            "ch12", "ch13", "ch14", "ch15", "ch16", "smc", "parallel", "parallel_ident")
_REGISTRY: dict[str, Scenario] = {}
_ALIASES: dict[str, str] = {}


def _load() -> None:
    if _REGISTRY:
        return
    for name in _MODULES:
        module = importlib.import_module(f"{__name__}.{name}")
        for sc in module.SCENARIOS:
            if sc.id in _REGISTRY:
                raise RuntimeError(f"duplicate scenario id {sc.id}")
            _REGISTRY[sc.id] = sc
    for sc in _REGISTRY.values():
        for fig in sc.figures:
            alias = fig if fig.startswith(("fig", "parallel-", "smc-")) else f"fig{fig}"
            _ALIASES.setdefault(alias, sc.id)


def list_scenarios() -> list[Scenario]:
    """All scenarios ordered by chapter, then figure number."""
    _load()

    def key(sc: Scenario) -> tuple:
        if sc.chapter is None:  # the papers, after the lecture: by paper, then figure
            paper, _, fig = sc.id.partition("-fig")
            return (1, 0, paper, int(fig) if fig.isdigit() else 0)
        nums = sc.id.replace("fig", "").split(".")
        return (0, sc.chapter, "", *[int(x) if x.isdigit() else 0 for x in nums])

    return sorted(_REGISTRY.values(), key=key)


def get_scenario(scenario_id: str) -> Scenario:
    """The scenario with this id, or the one that draws this figure (``fig4.13``).

    Raises
    ------
    KeyError
        If no scenario answers to ``scenario_id``.
    """
    _load()
    if scenario_id in _REGISTRY:
        return _REGISTRY[scenario_id]
    if scenario_id in _ALIASES:
        return _REGISTRY[_ALIASES[scenario_id]]
    raise KeyError(scenario_id)


__all__ = ["Scenario", "get_scenario", "list_scenarios"]
