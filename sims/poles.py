"""Poles on the wire and in the designs: ``[re, im]`` pairs, closed under conjugation.

The wire writes a complex number as ``[re, im]`` (api.md); a design takes complex
numbers. A real polynomial (and so a real gain) has only pole sets closed under complex
conjugation, with multiplicity: ``{−1 ± 2j, −3}`` is one, ``{−1 + 2j, −3}`` is not.
"""

from __future__ import annotations

from collections.abc import Iterable

#: conjugate pairs must match to this, relative to the pole's size
CONJUGATE_TOL = 1e-9


def conjugate_closed(poles: Iterable[complex], tol: float = CONJUGATE_TOL) -> bool:
    """Whether the multiset ``poles`` is closed under complex conjugation.

    A pole whose imaginary part is within ``tol`` (relative) of 0 counts as real.

    Examples
    --------
    >>> conjugate_closed([-1 + 2j, -1 - 2j, -3])
    True
    >>> conjugate_closed([-1 + 2j, -3])
    False
    """
    left = [complex(p) for p in poles]
    while left:
        p = left.pop()
        scale = tol * max(1.0, abs(p))
        if abs(p.imag) <= scale:
            continue
        match = [i for i, q in enumerate(left) if abs(q - p.conjugate()) <= scale]
        if not match:
            return False
        left.pop(match[0])
    return True


def as_complex(pairs: Iterable) -> tuple[complex, ...]:
    """``[[re, im], …]`` (or plain reals) as complex numbers."""
    return tuple(complex(p[0], p[1]) if isinstance(p, (list, tuple)) else complex(p)
                 for p in pairs)


def as_pairs(poles: Iterable[complex]) -> list[list[float]]:
    """Complex numbers as the wire's ``[[re, im], …]``."""
    return [[float(complex(p).real), float(complex(p).imag)] for p in poles]
