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
from sympy.polys.polyerrors import GeneratorsNeeded, PolificationFailed
from sympy.polys.polytools import parallel_poly_from_expr

#: ``runner(op, a, b, timeout) -> "zero" | "nonzero" | "const" | "unknown" | "timeout"``
SymbolicRunner = Callable[[str, sympy.Expr, sympy.Expr, float], str]


#: above this bound on the degree of an expansion the fallback does not start: cancelling
#: (x - a)^5999 takes minutes, and the answer is then "unverified" (issue 18, item 4)
MAX_EXPANSION_DEGREE = 400


def expansion_degree(e: sympy.Basic) -> int:
    """An upper bound on the total degree ``cancel`` may expand ``e`` to (a function counts
    as a generator, of at least the degree of its arguments; a non-integer power as its
    base and exponent together).

    Examples
    --------
    >>> x, a = sympy.symbols("x a")
    >>> expansion_degree((x - a)**6000 + x**2), expansion_degree(sympy.sin(x)**3 / x)
    (6000, 4)
    """
    if e.is_Symbol:
        return 1
    if isinstance(e, sympy.Function):  # a generator; cancel also works inside it
        return max([1, *(expansion_degree(x) for x in e.args)])
    if e.is_Pow:
        base = expansion_degree(e.base)
        return base * abs(int(e.exp)) if e.exp.is_Integer else base + expansion_degree(e.exp)
    degrees = [expansion_degree(x) for x in e.args]
    if not degrees:
        return 0
    return sum(degrees) if e.is_Mul else max(degrees)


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
    if max(expansion_degree(a), expansion_degree(b)) > MAX_EXPANSION_DEGREE:
        return "unknown"
    if op == "factor":
        return factor_verdict(a, b)
    if op == "diff":
        r = sympy.bottom_up(a, sympy.cancel) - sympy.bottom_up(b, sympy.cancel)
        if r != 0:
            r = sympy.simplify(r)
        if r == 0:
            return "zero"
        if r.is_number:
            return "nonzero" if r.is_zero is False else "unknown"
        # a rational function is zero only if cancel makes it 0: x^12 is not
        if r.is_rational_function() and sympy.cancel(r) != 0:
            return "nonzero"
        return "unknown"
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


def numerator(e: sympy.Expr) -> sympy.Expr:
    """The numerator of ``e`` over one common denominator, common factors cancelled.

    An equation ``e = 0`` and ``numerator(e) = 0`` have the same solutions wherever ``e`` is
    defined: this is how ``x y = 1`` is ``y = 1/x`` and ``1/x + 1/y = 2`` is
    ``y = x/(2x - 1)`` (STACK's equation test compares the same numerators).

    Examples
    --------
    >>> x, y = sympy.symbols("x y")
    >>> numerator(y - 1 / x)
    x*y - 1
    """
    if e.atoms(sympy.Function):  # cancel inside the functions' arguments too
        e = sympy.together(sympy.bottom_up(e, sympy.cancel))
    fast = _poly_ratio(*e.as_numer_denom())
    if fast is not None:
        return fast[0]
    num, _ = sympy.fraction(sympy.cancel(e))
    return num


def _poly_ratio(num: sympy.Expr, den: sympy.Expr) -> tuple[sympy.Expr, sympy.Expr] | None:
    """``num/den`` in lowest terms through polynomial gcds (what ``cancel`` does after a
    ``factor_terms`` pass that costs most of its time), for polynomials in the symbols and
    function values with rational coefficients; None otherwise."""
    if any(not (x.is_Integer and x >= 0) for p in (num, den) for x in
           (q.exp for q in p.atoms(sympy.Pow))):
        return None  # roots or negative powers: leave them to cancel
    try:
        (p, q), _opt = parallel_poly_from_expr((num, den))
    except (PolificationFailed, GeneratorsNeeded):
        return None
    if not (p.domain.is_QQ or p.domain.is_ZZ):
        return None
    coeff, p2, q2 = p.cancel(q, include=False)  # num/den = coeff · p2/q2
    return coeff * p2.as_expr(), q2.as_expr()


def factor_verdict(a: sympy.Expr, b: sympy.Expr) -> str:
    """What multiplies the numerator of the key's ``lhs - rhs`` (``b``) into the answer's.

    ``f = cancel(numerator(a) / numerator(b))`` (exact rational arithmetic over the symbols
    and function values as generators; ``simplify`` only when functions such as ``sin``
    remain, since identities like ``sin² + cos² = 1`` escape ``cancel``). Comparing the
    numerators, not the sides, accepts clearing a denominator: a factor that vanishes only
    where the key is undefined adds no solution (issue 18, item 2).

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
    >>> x, y = sympy.symbols("x y")
    >>> factor_verdict(x * y - 1, y - 1 / x), factor_verdict(x**2 * y - x, y - 1 / x)
    ('const', 'monomial')
    """
    na, nb = numerator(a), numerator(b)
    fast = _poly_ratio(na, nb)
    f = fast[0] / fast[1] if fast is not None else sympy.cancel(na / nb)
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
