"""The symbolic fallback of the grader: is ``a − b`` zero, is ``a/b`` a constant?

The numeric comparison decides almost every answer; what it cannot decide goes to
:func:`symbolic_verdict` (``cancel`` everywhere, then ``simplify``). ``simplify`` can take
unbounded time on a hostile answer, so a service that grades untrusted input installs a
runner with a time limit (:func:`use`; the app runs it in a separate process that it kills
on timeout: ``app/services/grading_worker.py``). The default runner calls
:func:`symbolic_verdict` in the calling thread without a limit — right for trusted input
(tests of the bank, notebooks, benchmarks).
"""

from __future__ import annotations

from collections.abc import Callable

import sympy

#: ``runner(op, a, b, timeout) -> "zero" | "nonzero" | "const" | "unknown" | "timeout"``
SymbolicRunner = Callable[[str, sympy.Expr, sympy.Expr, float], str]


def symbolic_verdict(op: str, a: sympy.Expr, b: sympy.Expr) -> str:
    """``cancel`` at every node first (cheap, reaches inside functions), then ``simplify``.

    ``op`` is ``"diff"`` (is ``a − b`` zero: ``"zero"``/``"nonzero"``/``"unknown"``) or
    ``"ratio"`` (is ``a/b`` a non-zero finite constant: ``"const"``/``"unknown"``).

    Examples
    --------
    >>> s = sympy.Symbol("s")
    >>> symbolic_verdict("diff", 1 / (s + 1) + 1 / (s - 1), 2 * s / (s**2 - 1))
    'zero'
    >>> symbolic_verdict("ratio", 2 / (s + 1), 1 / (s + 1))
    'const'
    """
    if op == "diff":
        r = sympy.bottom_up(a, sympy.cancel) - sympy.bottom_up(b, sympy.cancel)
        if r != 0:
            r = sympy.simplify(r)
        if r == 0:
            return "zero"
        return "nonzero" if (r.is_number and r.is_zero is False) else "unknown"
    r = sympy.bottom_up(a, sympy.cancel) / sympy.bottom_up(b, sympy.cancel)
    if not r.is_number:
        r = sympy.simplify(r)
    return "const" if (r.is_number and r.is_zero is False and r.is_finite) else "unknown"


def in_process(op: str, a: sympy.Expr, b: sympy.Expr, timeout: float) -> str:
    """The default runner: :func:`symbolic_verdict` here and now (``timeout`` unused)."""
    try:
        return symbolic_verdict(op, a, b)
    except Exception:  # noqa: BLE001 - a failed simplify is just "unknown"
        return "unknown"


_runner: SymbolicRunner = in_process


def use(runner: SymbolicRunner | None) -> None:
    """Install the runner every later :func:`run` goes through (None: :func:`in_process`)."""
    global _runner
    _runner = runner or in_process


def run(op: str, a: sympy.Expr, b: sympy.Expr, timeout: float) -> str:
    """The installed runner's verdict on ``(op, a, b)`` within ``timeout`` seconds."""
    return _runner(op, a, b, timeout)
