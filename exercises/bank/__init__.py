"""The exercise bank: every 演習問題 of lecture chapters 1–16.

Each chapter module ``chNN`` defines ``EXERCISES``; this registry reads them all.
"""

from __future__ import annotations

import importlib

from .base import Exercise, KnownSlip, Part, variant_seed

_REGISTRY: dict[str, Exercise] = {}


def _load() -> None:
    if _REGISTRY:
        return
    for chapter in range(1, 17):
        try:
            module = importlib.import_module(f"{__name__}.ch{chapter:02d}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.ch{chapter:02d}":
                raise
            continue
        for ex in module.EXERCISES:
            if ex.id in _REGISTRY:
                raise RuntimeError(f"duplicate exercise id {ex.id}")
            _REGISTRY[ex.id] = ex


def list_exercises() -> list[Exercise]:
    """All exercises by chapter and number."""
    _load()
    return sorted(_REGISTRY.values(), key=lambda e: (e.chapter, e.number))


def get_exercise(exercise_id: str) -> Exercise:
    """The exercise ``ex{chapter}.{n}``; KeyError if unknown."""
    _load()
    return _REGISTRY[exercise_id]


__all__ = ["Exercise", "KnownSlip", "Part", "get_exercise", "list_exercises", "variant_seed"]
