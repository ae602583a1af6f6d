"""The exercise bank: every 演習問題 of lecture chapters 1–16, and short exercises on the
papers (seed 000 ``parallel``, seed 001 ``smc``).

Each chapter module ``chNN`` and each paper module (``parallel``, ``smc``: the names of
:data:`~exercises.bank.base.PAPERS`) defines ``EXERCISES``; this registry reads them all.
"""

from __future__ import annotations

import importlib

from .base import PAPERS, Exercise, KnownSlip, Part, variant_seed

_REGISTRY: dict[str, Exercise] = {}


def _modules() -> list[str]:
    """The bank's modules: the chapters ``ch01`` … ``ch16``, then the papers."""
    return [f"ch{chapter:02d}" for chapter in range(1, 17)] + list(PAPERS)


def _load() -> None:
    if _REGISTRY:
        return
    for name in _modules():
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            continue
        for ex in module.EXERCISES:
            if ex.id in _REGISTRY:
                raise RuntimeError(f"duplicate exercise id {ex.id}")
            _REGISTRY[ex.id] = ex


def list_exercises() -> list[Exercise]:
    """All exercises by chapter and number, then the papers' (in the order of ``PAPERS``)."""
    _load()
    return sorted(_REGISTRY.values(), key=lambda e: e.sort_key)


def get_exercise(exercise_id: str) -> Exercise:
    """The exercise ``ex{chapter}.{n}`` or ``ex-{paper}.{n}``; KeyError if unknown."""
    _load()
    return _REGISTRY[exercise_id]


__all__ = ["PAPERS", "Exercise", "KnownSlip", "Part", "get_exercise", "list_exercises",
           "variant_seed"]
