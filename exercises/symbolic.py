"""The symbolic fallback of the grader: is ``a − b`` zero, is ``a/b`` a constant?

The numeric comparison decides almost every answer; what it cannot decide goes to
:func:`symbolic_verdict` (``cancel`` everywhere, then ``simplify``); for equations it also
says whether the answer is the key times a factor that never vanishes (``"factor"``).
``simplify`` can take unbounded time on a hostile answer, so a service that grades
untrusted input installs a runner with a time limit (:func:`use`; the app grades in worker
processes whose runner stops a ``simplify`` with ``SIGALRM``, each process killed when a
whole grade runs too long: ``app/services/grading_worker.py``). The default runner
calls :func:`symbolic_verdict` in the calling thread without a limit — right for trusted
input (tests of the bank, notebooks, benchmarks).
"""

from __future__ import annotations

from collections.abc import Callable

import sympy

#: ``runner(op, a, b, timeout) -> "zero" | "nonzero" | "const" | "unknown" | "timeout"``
SymbolicRunner = Callable[[str, sympy.Expr, sympy.Expr, float], str]


def symbolic_verdict(op: str, a: sympy.Expr, b: sympy.Expr) -> str:
    """``cancel`` at every node first (cheap, reaches inside functions), then ``simplify``.

    ``op`` is ``"diff"`` (is ``a − b`` zero: ``"zero"``/``"nonzero"``/``"unknown"``),
    ``"ratio"`` (is ``a/b`` a non-zero finite constant: ``"const"``/``"unknown"``) or
    ``"factor"`` (what is ``f = a/b``: see :func:`factor_verdict`).

    Examples
    --------
    >>> s = sympy.Symbol("s")
    >>> symbolic_verdict("diff", 1 / (s + 1) + 1 / (s - 1), 2 * s / (s**2 - 1))
    'zero'
    >>> symbolic_verdict("ratio", 2 / (s + 1), 1 / (s + 1))
    'const'
    """
    if op == "factor":
        return factor_verdict(a, b)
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


def _signed(f: sympy.Expr) -> bool:
    """``f`` is provably positive or provably negative on the symbols' domains.

    Sympy's assumptions (``is_positive``/``is_negative``) imply a finite, real, non-zero
    value for every admissible value of the symbols: a positive symbol, products, powers
    and sums of positive terms, ``exp`` of a real … ; ``theta``, ``s``, ``L - m``,
    ``cos(theta)`` are not (they can vanish, change sign or be complex).
    """
    return bool(f.is_positive) or bool(f.is_negative)


def _monomial(f: sympy.Expr) -> bool:
    """A constant times powers of symbols (``s``, ``theta**2/T``): a factor that can vanish
    (or be infinite) only where one of its symbols is zero."""
    return all(x.is_number or x.is_Symbol or (x.is_Pow and x.base.is_Symbol
                                              and x.exp.is_Integer)
               for x in sympy.Mul.make_args(f))


def factor_verdict(a: sympy.Expr, b: sympy.Expr) -> str:
    """What multiplies the key's ``lhs - rhs`` (``b``) into the answer's (``a``).

    ``f = cancel(a / b)`` (exact rational arithmetic over the symbols and function values
    as generators; ``simplify`` only when functions such as ``sin`` remain, since identities
    like ``sin² + cos² = 1`` escape ``cancel``).

    Returns
    -------
    str
        ``"const"`` (a non-zero finite number), ``"signed"`` (never zero on the domains:
        :func:`_signed`), ``"monomial"`` (constant times powers of symbols that can be zero:
        the equation gained or lost solutions) or ``"other"`` (not a multiple).

    Examples
    --------
    >>> L, m = sympy.symbols("L m", positive=True)
    >>> th = sympy.Symbol("theta", real=True)
    >>> factor_verdict(th + L, m * L * (th + L))
    'signed'
    >>> factor_verdict(th * (th + L), th + L)
    'monomial'
    """
    f = sympy.cancel(sympy.bottom_up(a, sympy.cancel) / sympy.bottom_up(b, sympy.cancel))
    for attempt in range(2):
        if f.is_number:
            return "const" if (f.is_zero is False and f.is_finite) else "other"
        if _signed(f):
            return "signed"
        if attempt == 0 and f.atoms(sympy.Function):
            f = sympy.simplify(f)
    return "monomial" if _monomial(f) else "other"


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
