"""The typed result every design function returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Design:
    """Gains and facts of a design, keyed by lecture symbols in ASCII.

    Parameters
    ----------
    gains : dict
        Scalars, vectors or matrices (``F_1``, ``F_0``, ``K_a`` ...).
    closed_loop_poles : tuple of complex
        Poles of the linear closed loop the design places.
    extra : dict
        Anything else the API serializes under ``design`` (``margins`` ...).
    """

    gains: dict[str, Any] = field(default_factory=dict)
    closed_loop_poles: tuple[complex, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {k: _plain(v) for k, v in self.gains.items()}
        if self.closed_loop_poles:
            out["closed_loop_poles"] = [[float(np.real(p)), float(np.imag(p))]
                                        for p in self.closed_loop_poles]
        out.update({k: _plain(v) for k, v in self.extra.items()})
        return out


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, complex):
        return [v.real, v.imag]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def tf_dict(num, den) -> dict[str, list[float]]:
    """A transfer function as ``{"num": [...], "den": [...]}`` (descending powers of s)."""
    return {"num": [float(c) for c in num], "den": [float(c) for c in den]}
