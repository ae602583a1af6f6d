"""Safe parser of students' answers: text → small AST → explicitly constructed sympy objects.

Nothing a student types reaches ``eval``, ``exec``, ``sympify`` or ``parse_expr``. The text is
normalized character by character (positions are kept), cut into tokens by a tokenizer that
knows only numbers, names and the operators ``+ - * / ^ ( ) [ ] { } , ; = ± √ | !``, parsed
by a recursive-descent parser into the node classes below, checked against the
:class:`Limits` while the tree is built, and only then turned into sympy objects with
``sympy.Add``, ``sympy.Mul``, ``sympy.Pow``, ``sympy.Symbol``, ``sympy.Integer``,
``sympy.Float`` and a whitelist of functions; before each constructor that can compute large
numbers (powers, roots, ``exp``, factorials, binomials) the exact sympy operands are checked
against the limits again, so a constant sympy finds where the text shows none (``s - s + 9``)
cannot slip past them.

What students may type
----------------------
* Powers ``^`` and ``**``; Unicode superscripts (``ω_n²``, ``s⁻¹``); subscripts with ``_``
  or Unicode subscript digits/letters (``μ₁`` = ``mu_1``, ``ωₙ`` = ``omega_n``).
* Implicit multiplication: ``2s``, ``2 omega_n``, ``s(s+1)``, ``(s+1)(s+2)``, ``2π``.
  **It binds tighter than** ``*`` **and** ``/``: ``1/2s`` is ``1/(2 s)`` and ``K/s(s+1)`` is
  ``K/(s (s+1))`` (the usual reading in control-engineering texts). The TeX preview shows the
  reading, and :attr:`Parsed.notes` says it in words (``1/2s is read as 1/(2s)``).
* Names must be declared by the caller (:class:`SymbolSpec`). Each symbol has a canonical
  ASCII name (``omega_n``) and aliases; with ``auto_aliases`` the usual spellings are added:
  Unicode/spelled Greek (``ω_n``, ``omega_n``), without the underscore (``ωn``, ``omegan``),
  ``w`` for omega (``wn``, ``w_n``), ``eps``/``varepsilon`` for epsilon (``eps``,
  ``eps_1``). An auto alias that collides with another declared name is dropped.
* A name that is not declared is split into declared names, longest match first with
  backtracking (``wnT`` → ``omega_n T``, ``ζωn`` → ``zeta omega_n``); split parts may be
  declared names/aliases, ``pi``/``π`` and, as the last part only, a function followed by
  ``(`` (``ksin(t)``). The single letters ``e``, ``i``, ``j`` are never split parts. A
  function name *not* followed by ``(`` is read as declared names if it splits into them
  (with ``m``, ``a``, ``x`` declared, ``max`` is ``m a x``), else it is an error; followed
  by ``(`` it is the function, and a note says how to write the product (with ``l``, ``g``
  declared, ``lg(x)`` is the logarithm: "write l*g*(…) for the product").
* Constants ``pi``/``π``; ``e`` (Euler's number unless ``e`` is declared); ``j``/``i``
  (imaginary unit unless declared). ``2e-3`` is a number, ``2e`` is ``2·e``.
* Functions (parentheses required):

  - ``sqrt exp sin cos tan sec csc cot`` (``cosec`` = ``csc``); ``asin acos atan`` (also
    ``arcsin …``); ``atan2(y, x)`` (also ``arctan2``: the angle of the point (x, y));
    ``sinh cosh tanh sech csch coth`` (``cosech`` = ``csch``); ``asinh acosh atanh``
    (also ``arcsinh …``, ``arsinh …``) and ``asech acsch acoth``; ``abs`` (``Abs``) and
    bars ``|x|``; ``sign`` (``sgn``, ``signum``); the prefix ``√``.
  - ``log(x)`` and ``ln(x)`` are the **natural** logarithm (a note says so for ``log``);
    ``log10(x)`` and ``lg(x)`` are base 10 (ISO 80000-2; decibels: ``20 log10(abs(G))``),
    ``log(x, b)`` and ``lg(x, b)`` base ``b`` (as in STACK).
  - ``min(a, b, …)``, ``max(a, b, …)`` (also ``Min``, ``Max``; one argument is itself:
    ``max(x)`` is ``x``), ``binomial(n, k)``, ``root(x, n)`` (the principal n-th root
    ``x^(1/n)``: ``root(-8, 3)`` is not −2) and ``root(x)`` = ``sqrt(x)`` (STACK/Maxima),
    ``factorial(n)`` and postfix ``n!`` (``(n+1)!``, ``3!`` = 6; ``2n!`` is ``2·(n!)``,
    ``n!^2`` is ``(n!)^2``, ``2^3!`` is ``2^(3!)``; ``n!!`` is refused).
  - ``sin^2(x)`` (also ``sin²(x)``) is ``sin(x)^2``, for a whole power ≥ 1 of the
    trigonometric, hyperbolic and logarithm functions; ``sin^-1(x)`` (``sin⁻¹(x)``) is the
    inverse function ``asin(x)``, as on calculators and in most texts (a note says so),
    for ``sin cos tan sinh cosh tanh``; any other ``f^n(x)`` is refused with the spelling
    to use (``f(x)^n``).
* Absolute-value bars: a ``|`` closes the innermost open bar when it follows an operand
  (``|x - |y||``), otherwise it opens one (``|x|*|y|``, ``|x||y|`` = ``|x|·|y|``); an
  unbalanced bar is an error at the bar.
* Numbers ``12``, ``1.5``, ``.5``, ``1e-3``; ``,`` never groups digits (it separates items).
* Vectors/matrices: ``[1, 2]`` (row), ``[1; 2]`` (column), ``[[1,0],[0,1]]``, ``[1 0; 0 1]``.
  In a bracket that contains no comma, a space separates entries as in MATLAB:
  ``[1 -2]`` has two entries, ``[1 - 2]`` one, ``[2 s]`` two (write ``2s`` or ``2*s``).
  A vector or matrix must be the whole answer, optionally after a unary minus:
  ``-[1 + sqrt(1+rho), 2/omega_n]`` (the notation of appendix A.7) negates every entry.
* Lists ``-1, -2`` or ``{-1, -2}``; inside a list item ``a ± b`` gives two items.
* Equations ``lhs = rhs`` (one ``=``).
* Unicode minus ``−`` and dashes, ``×``, ``·``, ``÷``; full-width digits, parentheses and
  punctuation (NFKC per character; Greek letters are kept, the micro sign becomes μ).

Limits (:class:`Limits`) bound the *work*, not how an answer looks: integers of up to 300
digits, integer powers of symbols up to 10 000, and the size of every exact number sympy
computes; see the class for each bound. Exact constants (integers, factorials and binomials
of integers, and ``+ - * /`` and integer powers of them) are folded exactly, so
``175!*56!/(55!*176!)`` is 7/22 although ``175!`` is beyond any float; their size is bounded
in digits (``1000!`` has 2568), the magnitude of floats and of powers of constants by
``max_constant``.
"""

from __future__ import annotations

import cmath
import difflib
import functools
import math
import re
import time
import unicodedata
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

import sympy

__all__ = [
    "DEFAULT_LIMITS",
    "FUNCTIONS",
    "GREEK",
    "Limits",
    "ParseError",
    "Parsed",
    "SymbolSpec",
    "SymbolTable",
    "build",
    "make_table",
    "parse",
    "parse_ast",
    "to_tex",
    "variable",
]

Domain = Literal["positive", "nonnegative", "real", "complex", "integer"]

# --------------------------------------------------------------------------------------------
# Greek letters and functions
# --------------------------------------------------------------------------------------------

GREEK: dict[str, str] = {
    "alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "epsilon": "ε", "zeta": "ζ",
    "eta": "η", "theta": "θ", "iota": "ι", "kappa": "κ", "lambda": "λ", "mu": "μ", "nu": "ν",
    "xi": "ξ", "omicron": "ο", "pi": "π", "rho": "ρ", "sigma": "σ", "tau": "τ",
    "upsilon": "υ", "phi": "φ", "chi": "χ", "psi": "ψ", "omega": "ω",
    "Gamma": "Γ", "Delta": "Δ", "Theta": "Θ", "Lambda": "Λ", "Xi": "Ξ", "Pi": "Π",
    "Sigma": "Σ", "Phi": "Φ", "Psi": "Ψ", "Omega": "Ω",
}  # fmt: skip
"""Spelled Greek name → Unicode letter."""

_GREEK_SPELLED: dict[str, str] = {v: k for k, v in GREEK.items()}

FUNCTIONS: dict[str, str] = {
    "sqrt": "sqrt", "exp": "exp", "sin": "sin", "cos": "cos", "tan": "tan", "sec": "sec",
    "csc": "csc", "cosec": "csc", "cot": "cot", "atan": "atan", "arctan": "atan",
    "asin": "asin", "arcsin": "asin", "acos": "acos", "arccos": "acos", "atan2": "atan2",
    "arctan2": "atan2", "sinh": "sinh", "cosh": "cosh", "tanh": "tanh", "sech": "sech",
    "csch": "csch", "cosech": "csch", "coth": "coth", "asinh": "asinh", "arcsinh": "asinh",
    "arsinh": "asinh", "acosh": "acosh", "arccosh": "acosh", "arcosh": "acosh",
    "atanh": "atanh", "arctanh": "atanh", "artanh": "atanh", "asech": "asech",
    "acsch": "acsch", "acoth": "acoth", "log": "log", "ln": "log", "log10": "log10",
    "lg": "log10", "abs": "abs", "Abs": "abs", "sign": "sign", "sgn": "sign",
    "signum": "sign", "min": "min", "Min": "min", "max": "max", "Max": "max",
    "factorial": "factorial", "binomial": "binomial", "root": "root",
}  # fmt: skip
"""Function names a student may type → canonical function (``lg(x, b)`` and ``root(x)`` are
read by their number of arguments: see :data:`_BY_ARITY`)."""

_SYMPY_FUNCS: dict[str, Callable[..., sympy.Expr]] = {
    "sqrt": sympy.sqrt, "exp": sympy.exp, "sin": sympy.sin, "cos": sympy.cos,
    "tan": sympy.tan, "sec": sympy.sec, "csc": sympy.csc, "cot": sympy.cot,
    "atan": sympy.atan, "asin": sympy.asin, "acos": sympy.acos, "sinh": sympy.sinh,
    "cosh": sympy.cosh, "tanh": sympy.tanh, "asinh": sympy.asinh, "acosh": sympy.acosh,
    "atanh": sympy.atanh, "atan2": sympy.atan2, "sech": sympy.sech, "csch": sympy.csch,
    "coth": sympy.coth, "asech": sympy.asech, "acsch": sympy.acsch, "acoth": sympy.acoth,
    "log": sympy.log, "log10": lambda x: sympy.log(x, 10),
    "abs": sympy.Abs, "sign": sympy.sign, "min": sympy.Min, "max": sympy.Max,
    "factorial": sympy.factorial, "binomial": sympy.binomial, "root": sympy.root,
}  # fmt: skip
# the whitelist: canonical function → sympy constructor (log(x, b) is sympy's log(x)/log(b))

_ARITY: dict[str, tuple[int, int | None]] = {
    "log": (1, 2), "min": (1, None), "max": (1, None), "binomial": (2, 2), "root": (1, 2),
    "atan2": (2, 2),
}  # fmt: skip
# (fewest, most) arguments; every other function takes exactly one

_TYPED_ARITY: dict[str, tuple[int, int | None]] = {"ln": (1, 1), "lg": (1, 2)}
# spellings whose arity differs from their canonical function's (ln is log, lg is log10)

_BY_ARITY: dict[tuple[str, int], str] = {("log10", 2): "log", ("root", 1): "sqrt"}
# (canonical function, number of arguments) → the function it is: lg(x, b) is log(x, b),
# root(x) the square root (STACK/Maxima)

_USAGE: dict[str, tuple[str, str]] = {
    "log": ("one or two arguments: log(x) or log(x, b)", "引数は一つか二つです: log(x) または "
            "log(x, b)"),
    "lg": ("one or two arguments: lg(x) or lg(x, b)", "引数は一つか二つです: lg(x) または "
           "lg(x, b)"),
    "binomial": ("two arguments: binomial(n, k)", "引数は二つです: binomial(n, k)"),
    "root": ("one or two arguments: root(x) or root(x, n)", "引数は一つか二つです: root(x) "
             "または root(x, n)"),
    "atan2": ("two arguments: atan2(y, x)", "引数は二つです: atan2(y, x)"),
}
# by typed spelling first, then by canonical function

_FUNCTION_LIST = ", ".join(sorted(f for f in FUNCTIONS if f.islower()))
# the names an "unknown function" message lists (Abs, Max, Min only repeat abs, max, min)

_INVERSE: dict[str, str] = {
    "sin": "asin", "cos": "acos", "tan": "atan", "sinh": "asinh", "cosh": "acosh",
    "tanh": "atanh",
}  # fmt: skip
# f^-1(x) read as the inverse function (calculator and textbook notation)

_POWER_PREFIX = frozenset((
    "sin", "cos", "tan", "sec", "csc", "cot", "sinh", "cosh", "tanh", "sech", "csch", "coth",
    "asin", "acos", "atan", "asinh", "acosh", "atanh", "asech", "acsch", "acoth", "log",
    "log10",
))  # fmt: skip
# functions with the prefix power f^n(x) = f(x)^n (sin^2(x), log^2(x))

_TEX_FUNCS: dict[str, str] = {
    "exp": r"\exp", "sin": r"\sin", "cos": r"\cos", "tan": r"\tan", "sec": r"\sec",
    "csc": r"\csc", "cot": r"\cot", "atan": r"\arctan", "asin": r"\arcsin",
    "acos": r"\arccos", "sinh": r"\sinh", "cosh": r"\cosh", "tanh": r"\tanh",
    "asinh": r"\operatorname{arsinh}", "acosh": r"\operatorname{arcosh}",
    "atanh": r"\operatorname{artanh}", "atan2": r"\operatorname{atan2}",
    "sech": r"\operatorname{sech}", "csch": r"\operatorname{csch}", "coth": r"\coth",
    "asech": r"\operatorname{arsech}", "acsch": r"\operatorname{arcsch}",
    "acoth": r"\operatorname{arcoth}", "log": r"\ln", "log10": r"\log_{10}",
    "sign": r"\operatorname{sgn}", "min": r"\min", "max": r"\max",
}  # fmt: skip
# sqrt, abs, root, binomial, factorial and log(x, b) have their own TeX (see _tex)


def _fold_real(values: tuple[complex, ...]) -> list[float] | None:
    """The real values, or None if one of them is not real."""
    return None if any(v.imag != 0 for v in values) else [v.real for v in values]


def _fold_log(z: complex, base: complex | None = None) -> complex:
    return cmath.log(z) if base is None else cmath.log(z) / cmath.log(base)


def _fold_sign(z: complex) -> complex:
    return 0j if z == 0 else z / abs(z)


def _fold_minmax(pick: Callable[[list[float]], float]) -> Callable[..., complex | None]:
    def fold(*values: complex) -> complex | None:
        real = _fold_real(values)
        return None if real is None else complex(pick(real))  # sympy refuses complex ones
    return fold


def _fold_factorial(z: complex) -> complex | None:
    """``z!`` as Γ(z + 1); None at the poles (sympy gives zoo) and for complex z (the
    factorial of an exact integer is folded exactly: see ``_Parser.exact_call``)."""
    if z.imag != 0:
        return None
    x = z.real
    if x < 0 and x.is_integer():
        return None
    return complex(math.gamma(x + 1))  # OverflowError beyond 171: a located "too large"


def _fold_binomial(n: complex, k: complex) -> complex | None:
    """``binomial(n, k)`` in floats without ever computing an exact big number."""
    real = _fold_real((n, k))
    if real is None:
        return None
    x, y = real
    if not y.is_integer():
        return complex(math.gamma(x + 1) / (math.gamma(y + 1) * math.gamma(x - y + 1)))
    if y < 0 or (x >= 0 and x.is_integer() and y > x):
        return 0j
    if not x.is_integer():  # x (x-1) … (x-k+1) / k!: the guard in _Builder bounds k
        if y > 1000:
            return None
        out = 1.0
        for i in range(int(y)):
            out *= (x - i) / (i + 1)
        return complex(out)
    sign = 1.0
    if x < 0:  # binomial(-m, k) = (-1)^k binomial(k + m - 1, k)
        x, sign = y - x - 1, (-1.0) ** (y % 2)
    y = min(y, x - y)
    if y < 200:  # a product of at most 200 factors; it overflows to inf, never hangs
        out = 1.0
        for i in range(int(y)):
            out *= (x - i) / (i + 1)
        return complex(sign * out)
    if x >= 1e15:  # C(x, y) ≥ (x/y)^y ≥ (5e12)^200: far beyond any float
        raise OverflowError("binomial")
    lg = math.lgamma(x + 1) - math.lgamma(y + 1) - math.lgamma(x - y + 1)
    return complex(sign * math.exp(lg))


# exact constants: integers, factorials and binomials of integers, + - * / and integer powers
# of them are folded exactly (Fractions), so that 175!·56!/(55!·176!) is 7/22 although 175!
# is beyond any float; their size is bounded in digits (max_number_digits), and the digits
# of a factorial or binomial are bounded *before* it is computed


def _exact_digits(q: Fraction) -> float:
    """``log10`` of the larger of the numerator and the denominator (as :func:`_digits`)."""
    return math.log10(max(abs(q.numerator), q.denominator, 1))


def _approx(q: Fraction) -> complex:
    """The float value of an exact constant; ±inf beyond the float range."""
    try:
        return complex(float(q))
    except OverflowError:
        return complex(math.inf if q > 0 else -math.inf)


def _log_abs(q: Fraction) -> float:
    """``ln |q|`` of a non-zero exact constant, of any size."""
    return math.log(abs(q.numerator)) - math.log(q.denominator)


def _fold_huge(func: str, infos: list[_Info]) -> complex | None:
    """Roots and logarithms of an exact constant beyond the float range (``sqrt(175!)``,
    ``log(175!)``) in logs; None for every other call (folded by ``_CMATH_FUNCS``)."""
    q = infos[0].exact
    if q is None or q == 0 or infos[0].const is None or cmath.isfinite(infos[0].const):
        return None
    log_q = complex(_log_abs(q), math.pi if q < 0 else 0.0)
    if func == "sqrt":
        return cmath.exp(log_q / 2)
    if func == "root" and infos[1].const is not None and infos[1].const != 0:
        return cmath.exp(log_q / infos[1].const)
    if func == "log":
        base = infos[1].const if len(infos) == 2 else None
        return log_q if base is None else log_q / cmath.log(base)
    if func == "log10":
        return log_q / math.log(10)
    return None


def _factorial_digits(v: int) -> float:
    """Decimal digits of ``v!`` (v ≥ 0), without computing it."""
    return math.inf if v > 10**6 else math.lgamma(v + 1) / math.log(10)


def _binomial_terms(n: int, k: int) -> tuple[int, int, int] | None:
    """``binomial(n, k) = sign·C(m, j)`` with ``0 ≤ j ≤ m/2`` as ``(sign, m, j)`` for integers
    (sympy's convention: ``binomial(-m, k) = (-1)^k binomial(k + m - 1, k)``); None if 0."""
    if k < 0:
        return None
    sign = 1
    if n < 0:
        n, sign = k - n - 1, -1 if k % 2 else 1
    elif k > n:
        return None
    return sign, n, min(k, n - k)


def _binomial_min_digits(m: int, j: int) -> float:
    """A lower bound of the digits of ``C(m, j)`` (``C(m, j) ≥ (m/j)^j``), computed in logs;
    the value has at most ``j·log10(e)`` more digits."""
    return 0.0 if j == 0 else j * (math.log10(m) - math.log10(j))


def _fold_atan2(y: complex, x: complex) -> complex | None:
    real = _fold_real((y, x))
    return None if real is None else complex(math.atan2(*real))  # sympy: nan for complex


_CMATH_FUNCS: dict[str, Callable[..., complex | None]] = {
    "sqrt": cmath.sqrt, "exp": cmath.exp, "sin": cmath.sin, "cos": cmath.cos,
    "tan": cmath.tan, "sec": lambda z: 1 / cmath.cos(z), "csc": lambda z: 1 / cmath.sin(z),
    "cot": lambda z: cmath.cos(z) / cmath.sin(z), "atan": cmath.atan, "asin": cmath.asin,
    "acos": cmath.acos, "atan2": _fold_atan2, "sinh": cmath.sinh, "cosh": cmath.cosh,
    "tanh": cmath.tanh, "sech": lambda z: 1 / cmath.cosh(z),
    "csch": lambda z: 1 / cmath.sinh(z), "coth": lambda z: cmath.cosh(z) / cmath.sinh(z),
    "asech": lambda z: cmath.acosh(1 / z), "acsch": lambda z: cmath.asinh(1 / z),
    "acoth": lambda z: cmath.atanh(1 / z),
    "asinh": cmath.asinh, "acosh": cmath.acosh, "atanh": cmath.atanh, "log": _fold_log,
    "log10": cmath.log10, "abs": lambda z: complex(abs(z)), "sign": _fold_sign,
    "min": _fold_minmax(min), "max": _fold_minmax(max), "factorial": _fold_factorial,
    "binomial": _fold_binomial, "root": lambda z, n: z ** (1 / n),
}  # fmt: skip
# constant folding in floats, only to check the limits before sympy computes anything;
# OverflowError → "number too large", ZeroDivisionError/ValueError → no value (sympy's zoo
# is then reported as undefined)

# --------------------------------------------------------------------------------------------
# Errors and limits
# --------------------------------------------------------------------------------------------


class ParseError(ValueError):
    """An answer that cannot be parsed, with an English and a Japanese message.

    Parameters
    ----------
    message : str
        English message (shown to students).
    position : int
        0-based index into the original text where the problem is (``-1``: whole answer).
    message_ja : str
        Japanese message.
    """

    def __init__(self, message: str, position: int, message_ja: str = "") -> None:
        super().__init__(message)
        self.message = message
        self.position = position
        self.message_ja = message_ja or message

    def __str__(self) -> str:
        if self.position < 0:
            return self.message
        return f"{self.message} (at position {self.position})"

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form: ``{"message", "message_ja", "position"}``."""
        return {"message": self.message, "message_ja": self.message_ja,
                "position": self.position}


@dataclass(frozen=True)
class Limits:
    """Resource limits of one parse; everything above them is rejected before sympy computes.

    They bound the *work* of reading an answer — how many nodes, how long, how large the
    numbers sympy computes — rather than how an answer looks: a degree-13 polynomial with
    14-digit coefficients is fine, ``10^10^10`` and ``(s^10)^10^10`` are not. Each rejection
    is a located :class:`ParseError` that names the limit.

    Parameters
    ----------
    max_length : int
        Characters of the raw answer.
    max_tokens : int
        Tokens after splitting names.
    max_depth : int
        Nesting of parentheses, brackets, bars, unary signs and powers.
    max_int_digits : int
        Digits of an integer literal (leading zeros not counted). Big integers are cheap in
        sympy; their size in computations is bounded by ``max_number_digits``.
    max_exponent : float
        Largest ``|exponent|`` of a power whose exponent is a constant. ``s^10000`` is a few
        multiplications to evaluate (repeated squaring, in sympy and numerically); what a
        constant power of a *number* computes is bounded by ``max_constant`` and
        ``max_number_digits``.
    max_power_tower : int
        Powers nested in exponents are rejected from this height on (``a^b^c`` has height
        2 and is allowed, ``a^b^c^d`` has 3).
    max_power_product : float
        Product of constant exponents of powers nested in bases (``(s^10)^10`` is 100): the
        degree a power of powers reaches.
    max_constant : float
        Largest magnitude of a constant folded in floats while parsing (``1e100^4``,
        ``exp(1000)``, ``(170.5)!``, a float overflow), of an integer literal and of a
        constant power (``10^400``, ``2001^100``, ``(175!)^2``). Exact constants made by
        ``+ - * /``, factorials and binomials are bounded by ``max_number_digits`` instead:
        ``175!`` (318 digits) and ``175!*56!/(55!*176!)`` are fine, ``1000!`` is not.
    max_matrix : int
        Rows and columns of a vector/matrix.
    max_list : int
        Items of a top-level list, after each ``±`` has doubled its item (``1 ± 2`` is two).
    max_nodes : int
        Nodes of the AST (numbers, names, operators, calls, parentheses).
    max_number_digits : int
        Decimal digits of the numerator or denominator of any exact number folded while
        parsing or computed by sympy while building (``(3 s)^2000`` has 955 digits in its
        coefficient, ``449!`` 997; the default keeps every number far below Python's
        4300-digit limit for printing integers). The digits of a factorial or binomial are
        bounded before it is computed (``(10^300)!``, ``binomial(10^9, 10^5)``).
    max_root_digits : int
        Total decimal digits of the exact numbers under non-integer powers (roots) in one
        answer: sympy searches them for perfect powers, which grows fast with their size
        (a 300-digit square root takes ~20 ms, a 2700-digit one 13 s).
    max_seconds : float
        Wall-clock budget of one parse (tokens, tree and sympy objects), checked between
        nodes: a safety net behind the structural limits above, which keep every answer,
        hostile or not, far below it.
    """

    max_length: int = 2000
    max_tokens: int = 500
    max_depth: int = 50
    max_int_digits: int = 300
    max_exponent: float = 10_000.0
    max_power_tower: int = 3
    max_power_product: float = 10_000.0
    max_constant: float = 1e300
    max_matrix: int = 10
    max_list: int = 50
    max_nodes: int = 1000
    max_number_digits: int = 1000
    max_root_digits: int = 600
    max_seconds: float = 2.0


DEFAULT_LIMITS = Limits()

# --------------------------------------------------------------------------------------------
# Symbols
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SymbolSpec:
    """A name a student may use.

    Parameters
    ----------
    name : str
        Canonical ASCII name (``omega_n``, ``T_f``, ``s``); the sympy Symbol's name.
    aliases : tuple of str
        Further spellings (``("wn",)``); Unicode is normalized like the answer.
    domain : {"complex", "real", "positive", "nonnegative", "integer"}
        Sympy assumptions and where numeric checks sample the symbol. The default assumes
        nothing (complex, sampled in every quadrant): with positive symbols
        ``sqrt(x^2) = x`` and ``(a^b)^c = a^(bc)`` hold, so an exercise declares which of
        its symbols are positive magnitudes and which real quantities of either sign
        (issue 18, item 6).
    tex : str, optional
        TeX of the symbol; default ``sympy.latex(Symbol(name))`` (``\\omega_{n}``).
    sample : (float, float), optional
        Sampling range for numeric checks; default by domain.
    auto_aliases : bool
        Add the usual Greek/underscore spellings (see the module docstring).
    """

    name: str
    aliases: tuple[str, ...] = ()
    domain: Domain = "complex"
    tex: str | None = None
    sample: tuple[float, float] | None = None
    auto_aliases: bool = True

    def symbol(self) -> sympy.Symbol:
        """The sympy Symbol with this spec's assumptions."""
        return _make_symbol(self.name, self.domain)


def variable(name: str, *aliases: str) -> SymbolSpec:
    """Spec of a special variable: ``s``/``z`` complex, ``t``/``k`` others real non-negative.

    Parameters
    ----------
    name : str
        ``"s"``, ``"z"`` (complex), ``"t"`` (non-negative real), ``"omega"`` (positive) …
    *aliases : str
        Extra spellings.

    Returns
    -------
    SymbolSpec
    """
    if name in ("s", "z", "p"):
        # the right half-plane, where a Laplace/z transform converges
        return SymbolSpec(name, aliases, domain="complex", sample=(0.3, 1.2))
    if name == "t":
        return SymbolSpec(name, aliases, domain="nonnegative", sample=(0.1, 5.0))
    return SymbolSpec(name, aliases, domain="positive")


_SYMBOL_CACHE: dict[tuple[str, str], sympy.Symbol] = {}


def _make_symbol(name: str, domain: str) -> sympy.Symbol:
    key = (name, domain)
    sym = _SYMBOL_CACHE.get(key)
    if sym is None:
        kw: dict[str, bool] = {
            "positive": {"positive": True},
            "nonnegative": {"nonnegative": True, "real": True},
            "real": {"real": True},
            "complex": {"complex": True},
            "integer": {"integer": True},
        }[domain]
        sym = sympy.Symbol(name, **kw)
        _SYMBOL_CACHE[key] = sym
    return sym


def _norm_name(text: str) -> str:
    out, _ = _normalize(text)
    return out


def _auto_aliases(name: str) -> list[str]:
    base, sep, sub = name.partition("_")
    bases = {base}
    if base in GREEK:
        bases.add(GREEK[base])
    if base in _GREEK_SPELLED:
        bases.add(_GREEK_SPELLED[base])
    if base in ("omega",) or base == "ω":
        bases.add("w")
    if base in ("epsilon", "ε"):
        bases.update(("eps", "varepsilon"))
    out: list[str] = []
    for b in sorted(bases):
        if sep:
            out.append(f"{b}_{sub}")
            out.append(f"{b}{sub}")
        else:
            out.append(b)
    return out


class SymbolTable:
    """Lookup of declared names: alias → spec, plus the vocabulary for splitting names.

    Parameters
    ----------
    specs : mapping of str to SymbolSpec, or iterable of SymbolSpec
        The declared symbols (``parse`` accepts the same).
    """

    def __init__(self, specs: Mapping[str, SymbolSpec] | Iterable[SymbolSpec]) -> None:
        items = list(specs.values()) if isinstance(specs, Mapping) else list(specs)
        self.specs: dict[str, SymbolSpec] = {}
        for sp in items:
            if not re.fullmatch(r"[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)?", sp.name):
                raise ValueError(f"canonical symbol name must be ASCII like T_f: {sp.name!r}")
            self.specs[sp.name] = sp
        self.alias: dict[str, str] = {}
        explicit: set[str] = set()
        for sp in self.specs.values():
            for a in (sp.name, *sp.aliases):
                a = _norm_name(a)
                if a in self.alias and self.alias[a] != sp.name:
                    raise ValueError(f"alias {a!r} declared for both {self.alias[a]} and "
                                     f"{sp.name}")
                self.alias[a] = sp.name
                explicit.add(a)
        auto: dict[str, set[str]] = {}
        for sp in self.specs.values():
            if sp.auto_aliases:
                for a in _auto_aliases(sp.name):
                    auto.setdefault(_norm_name(a), set()).add(sp.name)
        for a, owners in auto.items():
            if a in explicit or len(owners) != 1:
                continue  # explicit names win; ambiguous auto aliases are dropped
            owner = next(iter(owners))
            # "Tf" for T_f only if T and f are not both declared names themselves
            base, _, sub = owner.partition("_")
            if sub and "_" not in a and a.endswith(sub) and a[: -len(sub)] in explicit \
                    and sub in explicit:
                continue
            self.alias[a] = owner
        self.symbols: dict[str, sympy.Symbol] = {
            n: sp.symbol() for n, sp in self.specs.items()
        }
        self.tex: dict[str, str] = {
            n: (sp.tex if sp.tex is not None else sympy.latex(self.symbols[n]))
            for n, sp in self.specs.items()
        }
        # vocabulary for splitting: text → ("sym", name) | ("const", "pi") | ("func", f)
        self.vocab: dict[str, tuple[str, str]] = {a: ("sym", n) for a, n in self.alias.items()}
        for c in ("pi", "π"):
            self.vocab.setdefault(c, ("const", "pi"))
        self._maxlen = max((len(k) for k in self.vocab), default=1)
        self._maxlen = max(self._maxlen, max(len(f) for f in FUNCTIONS))

    def allowed(self) -> list[str]:
        """Canonical names, sorted (for error messages)."""
        return sorted(self.specs)

    def resolve(self, text: str) -> tuple[str, str] | None:
        """Resolve one whole name: ``("sym", name)``, ``("const", c)``, ``("func", f)``."""
        if text in self.alias:
            return ("sym", self.alias[text])
        if text in ("pi", "π"):
            return ("const", "pi")
        if text == "e":
            return ("const", "E")
        if text in ("i", "j"):
            return ("const", "I")
        if text in FUNCTIONS:
            return ("func", FUNCTIONS[text])
        return None

    def split(self, text: str, max_parts: int, allow_function: bool = True
              ) -> list[tuple[int, str, str, str]] | None:
        """Split an undeclared name into declared names, longest first, with backtracking.

        Parameters
        ----------
        text : str
            The name.
        max_parts : int
            Most parts of the split.
        allow_function : bool
            A function name may be the last part (``ksin`` → ``k sin``).

        Returns
        -------
        list of (offset, piece, kind, value), or None if no split exists
        """
        n = len(text)
        memo: dict[int, list[tuple[int, str, str, str]] | None] = {}

        def go(i: int, parts: int) -> list[tuple[int, str, str, str]] | None:
            if i == n:
                return []
            if parts >= max_parts:
                return None
            if i in memo:
                return memo[i]
            res: list[tuple[int, str, str, str]] | None = None
            for j in range(min(n, i + self._maxlen), i, -1):
                piece = text[i:j]
                hit = self.vocab.get(piece)
                if hit is None and j == n and allow_function and piece in FUNCTIONS:
                    hit = ("func", FUNCTIONS[piece])
                if hit is None:
                    continue
                rest = go(j, parts + 1)
                if rest is not None:
                    res = [(i, piece, hit[0], hit[1]), *rest]
                    break
            memo[i] = res
            return res

        if n > 200:
            return None
        return go(0, 0)

    def suggestions(self, text: str) -> list[str]:
        """Declared names (canonical) or functions close to ``text``."""
        pool = {**{a: n for a, n in self.alias.items()}, **{f: f for f in FUNCTIONS}}
        close = [a for a in pool if a.lower() == text.lower()]
        close += difflib.get_close_matches(text, list(pool), n=5, cutoff=0.6)
        out: list[str] = []
        for c in close:
            if pool[c] not in out:
                out.append(pool[c])
        return out[:3]


# --------------------------------------------------------------------------------------------
# Normalization
# --------------------------------------------------------------------------------------------

_SUPERSCRIPTS = {
    "⁰": "0", "¹": "1", "²": "2", "³": "3", "⁴": "4", "⁵": "5", "⁶": "6", "⁷": "7",
    "⁸": "8", "⁹": "9", "⁻": "-", "⁺": "+", "⁽": "(", "⁾": ")", "ⁿ": "n", "ᵀ": "T",
}  # fmt: skip
_SUBSCRIPTS = {
    "₀": "0", "₁": "1", "₂": "2", "₃": "3", "₄": "4", "₅": "5", "₆": "6", "₇": "7",
    "₈": "8", "₉": "9", "ₐ": "a", "ₑ": "e", "ₒ": "o", "ₓ": "x", "ₕ": "h", "ₖ": "k",
    "ₗ": "l", "ₘ": "m", "ₙ": "n", "ₚ": "p", "ₛ": "s", "ₜ": "t", "ᵢ": "i", "ⱼ": "j",
}  # fmt: skip
_REPLACE = {
    "−": "-", "–": "-", "—": "-", "‐": "-", "‑": "-", "‒": "-", "﹣": "-",
    "×": "*", "·": "*", "⋅": "*", "∙": "*", "∗": "*", "•": "*",
    "÷": "/", "∕": "/", "⁄": "/", "〔": "(", "〕": ")", "【": "[", "】": "]",
    "\u00a0": " ", "\t": " ", "\n": " ", "\r": " ",
}  # fmt: skip


def _normalize(text: str) -> tuple[str, list[int]]:
    """Normalize per character, keeping the original index of every output character."""
    out: list[str] = []
    pos: list[int] = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch in _SUPERSCRIPTS:
            j = i
            while j < n and text[j] in _SUPERSCRIPTS:
                j += 1
            run = "".join(_SUPERSCRIPTS[c] for c in text[i:j])
            # "^(" at the first superscript, each character at its own, ")" at the last
            out.extend(f"^({run})")
            pos.extend([i, i, *range(i, j), j - 1])
            i = j
            continue
        if ch in _SUBSCRIPTS:
            j = i
            while j < n and text[j] in _SUBSCRIPTS:
                j += 1
            run = "".join(_SUBSCRIPTS[c] for c in text[i:j])
            if not out or out[-1] != "_":
                out.append("_")
                pos.append(i)
            out.extend(run)  # each character at its own index
            pos.extend(range(i, j))
            i = j
            continue
        rep = _REPLACE.get(ch)
        if rep is None:
            rep = unicodedata.normalize("NFKC", ch) if ord(ch) > 127 else ch
            rep = "".join(_REPLACE.get(c, c) for c in rep)
        for c in rep:
            out.append(c)
            pos.append(i)
        i += 1
    return "".join(out), pos


# --------------------------------------------------------------------------------------------
# Tokens
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Token:
    """One token: ``kind`` in {num, sym, const, func, op, end}, its value and source span.

    ``pos`` and ``end`` index the original text (``text[pos:end]`` is what was typed);
    ``product`` is, for a function name that is also a product of declared names (``lg``
    with ``l`` and ``g`` declared), that product (``l*g``), for a reading note.
    """

    kind: str
    value: str
    pos: int
    text: str
    space_before: bool = False
    end: int = -1
    product: str = ""


def _product_reading(table: SymbolTable, name: str) -> str:
    """``l*g`` if the function name ``name`` is also a product of declared names, else ''."""
    parts = table.split(name, len(name), allow_function=False)
    return "" if parts is None else "*".join(piece for _, piece, _, _ in parts)


_NUM_RE = re.compile(r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_NAME_RE = re.compile(r"[^\W\d]\w*")
_OPS2 = {"**": "^"}
_OPS1 = set("+-*/^()[]{},;=±√|!")
# what makes a function name a call: "(" or a prefix power "^2(", "^(-1)(" (normalized text)
_CALLED_RE = re.compile(r" *(?:\(|\^ *(?:\( *[-+]? *[0-9]+ *\)|[-+]? *[0-9]+) *\()")


def _tokenize(text: str, table: SymbolTable, limits: Limits) -> list[Token]:
    norm, pmap = _normalize(text)
    tokens: list[Token] = []
    i, n = 0, len(norm)
    space = False

    def at(k: int) -> int:
        return pmap[k] if k < len(pmap) else len(text)

    def push(tok: Token) -> None:
        tokens.append(tok)
        if len(tokens) > limits.max_tokens:
            raise ParseError(
                f"answer too long: more than {limits.max_tokens} tokens", tok.pos,
                f"解答が長すぎます（トークン数が {limits.max_tokens} を超えています）")

    while i < n:
        ch = norm[i]
        if ch == " ":
            space = True
            i += 1
            continue
        if ch.isdigit() and not ("0" <= ch <= "9"):
            raise ParseError(f"unexpected character {ch!r}", at(i), f"使えない文字 {ch!r} です")
        m = _NUM_RE.match(norm, i)
        if m:
            s = m.group(0)
            last = at(m.end() - 1) + 1
            push(Token("num", s, at(i), text[at(i):last], space, last))
            i = m.end()
            space = False
            continue
        m = _NAME_RE.match(norm, i)
        if m:
            name = m.group(0)
            p0 = at(i)
            if name.startswith("_") or "__" in name:
                raise ParseError(f"names starting with '_' or containing '__' are not "
                                 f"allowed: {name[:30]!r}", p0,
                                 f"'_' で始まる名前や '__' を含む名前は使えません: {name[:30]!r}")
            _push_name(name, i, norm, at, table, limits, push, space)
            i = m.end()
            space = False
            continue
        two = norm[i:i + 2]
        if two in _OPS2:
            push(Token("op", _OPS2[two], at(i), two, space, at(i + 1) + 1))
            i += 2
            space = False
            continue
        if ch in _OPS1:
            push(Token("op", ch, at(i), ch, space, at(i) + 1))
            i += 1
            space = False
            continue
        raise ParseError(f"unexpected character {text[at(i)]!r}", at(i),
                         f"使えない文字 {text[at(i)]!r} があります")
    tokens.append(Token("end", "", len(text), "", space, len(text)))
    return tokens


def _push_name(name: str, i: int, norm: str, at: Callable[[int], int], table: SymbolTable,
               limits: Limits, push: Callable[[Token], None], space: bool) -> None:
    p0 = at(i)
    rest = norm[i + len(name):]
    called = _CALLED_RE.match(rest) is not None
    parts: list[tuple[int, str, str, str]] | None = None
    hit = table.resolve(name)
    if hit is not None and hit[0] == "func" and not called and len(name) <= 200:
        # "max" without "(" stays m·a·x when m, a, x are declared (as before max existed)
        parts = table.split(name, len(name), allow_function=False)
        if parts is not None:
            hit = None
    if hit is not None:
        product = _product_reading(table, name) if hit[0] == "func" else ""
        push(Token(hit[0], hit[1], p0, name, space, at(i + len(name) - 1) + 1, product))
        return
    # no part limit below the name's length: push() enforces max_tokens and says "too long";
    # a name of declared letters cut off at max_tokens parts would be called "unknown"
    if parts is None and len(name) <= 200:
        parts = table.split(name, len(name), allow_function=called)
        if parts is None and not called:
            # "ksin t": k·sin, so that the error says sin needs parentheses
            parts = table.split(name, len(name))
    if parts is None:
        sug = table.suggestions(name)
        shown = name if len(name) <= 30 else name[:30] + "…"
        allowed = ", ".join(table.allowed()) or "(none)"
        if sug:
            msg = f"unknown name {shown!r} — did you mean {' or '.join(sug)}?"
            ja = f"不明な名前 {shown!r}（{' または '.join(sug)} のことですか？）"
        else:
            msg = f"unknown name {shown!r}; allowed names: {allowed}"
            ja = f"不明な名前 {shown!r} です。使える名前: {allowed}"
        if rest.lstrip(" ").startswith("(") and name not in table.alias:
            funcs = _FUNCTION_LIST
            msg = f"unknown function {shown!r}; functions: {funcs}"
            ja = f"不明な関数 {shown!r} です。使える関数: {funcs}"
            if sug:
                msg += f" — did you mean {' or '.join(sug)}?"
                ja += f"（{' または '.join(sug)} のことですか？）"
        if name in ("lambda", "import", "class", "os", "system", "eval", "exec"):
            msg = f"{shown!r} is not allowed; allowed names: {allowed}"
            ja = f"{shown!r} は使えません。使える名前: {allowed}"
        raise ParseError(msg, p0, ja)
    for k, (off, piece, kind, value) in enumerate(parts):
        product = _product_reading(table, piece) if kind == "func" else ""
        push(Token(kind, value, at(i + off), piece, space if k == 0 else False,
                   at(i + off + len(piece) - 1) + 1, product))


# --------------------------------------------------------------------------------------------
# AST
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Node:
    """Base of AST nodes; ``pos`` is the index in the original text."""

    pos: int


@dataclass(frozen=True, slots=True)
class Num(Node):
    """A number literal (``int`` or ``float``)."""

    value: int | float
    text: str


@dataclass(frozen=True, slots=True)
class Sym(Node):
    """A declared symbol by canonical name."""

    name: str
    text: str


@dataclass(frozen=True, slots=True)
class Const(Node):
    """``pi``, ``E`` or ``I`` (``text`` is what was typed: ``j`` or ``i`` …)."""

    name: str
    text: str


@dataclass(frozen=True, slots=True)
class Neg(Node):
    """Unary minus."""

    operand: Node


@dataclass(frozen=True, slots=True)
class BinOp(Node):
    """Binary operator ``+ - * / ^ ±``; ``implicit`` for juxtaposition."""

    op: str
    left: Node
    right: Node
    implicit: bool = False


@dataclass(frozen=True, slots=True)
class Group(Node):
    """Parentheses as typed (kept for the preview)."""

    inner: Node


@dataclass(frozen=True, slots=True)
class Call(Node):
    """A whitelisted function call (canonical ``func``).

    ``text`` is what was typed: the name (``ln``), ``|`` for bars, ``!`` for the postfix
    factorial (then ``pos`` is the ``!``), ``√``, or ``sin^-1`` for an inverse.
    """

    func: str
    args: tuple[Node, ...]
    text: str = ""

    @property
    def arg(self) -> Node:
        """The first (for most functions the only) argument."""
        return self.args[0]


@dataclass(frozen=True, slots=True)
class MatrixLit(Node):
    """A vector/matrix literal: rows of entries."""

    rows: tuple[tuple[Node, ...], ...]


@dataclass(frozen=True, slots=True)
class Equation(Node):
    """``lhs = rhs``."""

    lhs: Node
    rhs: Node


@dataclass(frozen=True, slots=True)
class ListLit(Node):
    """A top-level list ``a, b, c`` or ``{a, b}``."""

    items: tuple[Node, ...]


@dataclass(frozen=True)
class _Info:
    const: complex | None  # value if constant (float arithmetic, for the limits only)
    tower: int  # power-tower height
    pprod: float  # product of constant exponents nested in bases
    exact: Fraction | None = None  # the exact value of an exact rational constant


# --------------------------------------------------------------------------------------------
# Parser
# --------------------------------------------------------------------------------------------

_ATOM_START_KINDS = {"num", "sym", "const", "func"}
_EXACT_FUNCS = frozenset(("abs", "sign", "min", "max", "factorial", "binomial"))
# functions folded exactly when their arguments are exact constants (see exact_call)
_MAX_NOTES = 3
_LOG_NOTE = ("log is the natural logarithm (ln); write log10(x) for base 10",
             "log は自然対数 (ln) です。常用対数は log10(x) と書いてください")


def _too_large(limits: Limits, pos: int) -> ParseError:
    return ParseError(f"number too large (|value| ≤ {limits.max_constant:g})", pos,
                      f"数が大きすぎます（絶対値 {limits.max_constant:g} まで）")


def _numbers_too_large(limits: Limits, pos: int) -> ParseError:
    n = limits.max_number_digits
    return ParseError(f"numbers too large (at most {n} digits in an exact number)", pos,
                      f"数が大きすぎます（正確な数は {n} 桁まで）")


def _too_slow(limits: Limits, pos: int) -> ParseError:
    return ParseError(f"answer too complex to read within {limits.max_seconds:g} s", pos,
                      f"式が複雑すぎて {limits.max_seconds:g} 秒以内に読み取れません")


class _Parser:
    def __init__(self, tokens: list[Token], limits: Limits, text: str = "",
                 deadline: float | None = None) -> None:
        self.toks = tokens
        self.i = 0
        self.limits = limits
        self.text = text
        self.deadline = deadline
        self.depth = 0
        self.space_stop: list[bool] = [False]
        # per nesting level (parentheses, brackets, calls, bars): is a bar open at it?
        self.in_bar: list[bool] = [False]
        self.closing_bars: set[int] = set()  # token indices of bars that closed a |…|
        self.info: dict[int, _Info] = {}
        self.spans: dict[int, tuple[int, int]] = {}  # id(node) → (start, end) in the text
        self.nodes: list[Node] = []  # keeps ids unique while parsing, and counts the nodes
        self.notes: list[tuple[str, str]] = []

    # -- helpers ------------------------------------------------------------------------
    @property
    def tok(self) -> Token:
        return self.toks[self.i]

    def peek(self, k: int = 1) -> Token:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def advance(self) -> Token:
        t = self.toks[self.i]
        if self.i < len(self.toks) - 1:
            self.i += 1
        return t

    def is_op(self, *ops: str) -> bool:
        return self.tok.kind == "op" and self.tok.value in ops

    def expect(self, op: str) -> Token:
        if not self.is_op(op):
            t = self.tok
            got = "end of answer" if t.kind == "end" else repr(t.text)
            got_ja = "解答の終わり" if t.kind == "end" else repr(t.text)
            raise ParseError(f"expected {op!r} but found {got}", t.pos,
                             f"{op!r} が必要ですが {got_ja} があります")
        return self.advance()

    def enter(self, pos: int) -> None:
        self.depth += 1
        if self.depth > self.limits.max_depth:
            raise ParseError(f"nested too deeply (more than {self.limits.max_depth} levels)",
                             pos, f"入れ子が深すぎます（{self.limits.max_depth} 段を超えています）")

    def leave(self) -> None:
        self.depth -= 1

    def push_level(self) -> None:
        """Inside ( ), [ ], a call or bars: spaces do not separate, no bar is open yet."""
        self.space_stop.append(False)
        self.in_bar.append(False)

    def pop_level(self) -> None:
        self.space_stop.pop()
        self.in_bar.pop()

    def inf(self, node: Node) -> _Info:
        return self.info.get(id(node), _Info(None, 0, 1.0))

    def keep(self, node: Node, info: _Info) -> Node:
        self.nodes.append(node)
        if len(self.nodes) > self.limits.max_nodes:
            raise ParseError(f"answer too complex (more than {self.limits.max_nodes} parts)",
                             node.pos,
                             f"式が複雑すぎます（要素が {self.limits.max_nodes} 個を超えています）")
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise _too_slow(self.limits, node.pos)
        self.info[id(node)] = info
        # the node's last token is the one just consumed
        end = self.toks[self.i - 1].end if self.i > 0 else node.pos
        self.spans[id(node)] = (self.start_of(node), end)
        return node

    def span(self, node: Node) -> tuple[int, int]:
        return self.spans.get(id(node), (node.pos, node.pos))

    def start_of(self, node: Node) -> int:
        # a BinOp's pos is its operator, a postfix factorial's its '!'
        if isinstance(node, BinOp):
            return self.span(node.left)[0]
        if isinstance(node, Call) and node.text == "!":
            return self.span(node.args[0])[0]
        return node.pos

    def source(self, node: Node) -> str:
        """What the student typed for ``node``."""
        start, end = self.span(node)
        return self.text[start:end]

    def note(self, en: str, ja: str) -> None:
        if (en, ja) not in self.notes and len(self.notes) < _MAX_NOTES:
            self.notes.append((en, ja))

    def at_boundary(self) -> bool:
        """In a space-separated matrix row: does the current token start a new entry?"""
        if not self.space_stop[-1]:
            return False
        t = self.tok
        if not t.space_before:
            return False
        if t.kind in _ATOM_START_KINDS or (t.kind == "op" and t.value in "([√"):
            return True
        if t.kind == "op" and t.value == "|":
            return not self.bar_closes()
        if t.kind == "op" and t.value in "+-":
            nxt = self.peek()
            return not nxt.space_before and nxt.kind != "end"
        return False

    def bar_closes(self) -> bool:
        """Is the current ``|`` a closing bar? Yes if a bar is open at this level and the
        previous token ends an operand (``|x - |y||``); otherwise it opens (``|x||y|``)."""
        if not self.in_bar[-1] or self.i == 0:
            return False
        prev = self.toks[self.i - 1]
        if prev.kind in ("num", "sym", "const"):
            return True
        return prev.kind == "op" and (prev.value in ")]!" or (
            prev.value == "|" and self.i - 1 in self.closing_bars))

    # -- grammar ------------------------------------------------------------------------
    def parse_top(self) -> Node:
        t = self.tok
        if t.kind == "end":
            raise ParseError("empty answer", 0, "解答が空です")
        if self.is_op("{"):
            self.advance()
            items = self.parse_items(closing="}")
            self.expect("}")
            node: Node = ListLit(t.pos, tuple(items))
        else:
            first = self.parse_sum()
            if self.is_op("="):
                self.advance()
                rhs = self.parse_sum()
                node = Equation(t.pos, first, rhs)
                if self.is_op("="):
                    raise ParseError("only one '=' is allowed", self.tok.pos,
                                     "'=' は一つだけ使えます")
            elif self.is_op(","):
                self.advance()
                node = ListLit(t.pos, tuple(self.parse_items(closing=None, first=first)))
            else:
                node = first
        if self.tok.kind != "end":
            t = self.tok
            if t.kind == "op" and t.value in ")]}":
                raise ParseError(f"unmatched {t.value!r}", t.pos, f"対応しない {t.value!r} です")
            raise ParseError(f"unexpected {t.text!r}", t.pos, f"予期しない {t.text!r} です")
        _check_placement(node, self.limits)
        return node

    def parse_items(self, closing: str | None, first: Node | None = None) -> list[Node]:
        # ``first``: the first item of a bare list ``1, 2``, parsed before its ',' was seen;
        # it counts towards max_list like every other item
        items = [] if first is None else [first]
        while True:
            items.append(self.parse_sum())
            if len(items) > self.limits.max_list:
                raise ParseError(f"too many items (more than {self.limits.max_list})",
                                 self.tok.pos, f"項目が多すぎます（{self.limits.max_list} 個まで）")
            if not self.is_op(","):
                return items
            self.advance()

    def parse_sum(self) -> Node:
        left = self.parse_term()
        while self.is_op("+", "-", "±") and not self.at_boundary():
            op = self.advance()
            right = self.parse_term()
            left = self.mk_bin(op.value, left, right, op.pos)
        return left

    def parse_term(self) -> Node:
        left = self.parse_unary()
        while self.is_op("*", "/") and not self.at_boundary():
            op = self.advance()
            if self.is_op("*", "/"):
                raise ParseError(f"unexpected {self.tok.text!r}", self.tok.pos,
                                 f"予期しない {self.tok.text!r} です")
            right = self.parse_unary()
            numerator, left = left, self.mk_bin(op.value, left, right, op.pos)
            if op.value == "/" and isinstance(right, BinOp) and right.implicit:
                # 1/2x is 1/(2x): say so in the student's own characters
                frag = self.source(left)
                reading = f"{self.source(numerator)}/({self.source(right)})"
                self.note(f"{frag} is read as {reading}", f"{frag} は {reading} と読みます")
        return left

    def parse_unary(self) -> Node:
        return self.parse_signed(self.parse_unary, self.parse_implicit)

    def parse_signed(self, again: Callable[[], Node], otherwise: Callable[[], Node]) -> Node:
        """A leading ``+``/``-`` (then ``again``), or ``otherwise``: unary minus/exponents."""
        if self.is_op("-", "+"):
            op = self.advance()
            self.enter(op.pos)
            operand = again()
            self.leave()
            if op.value == "+":
                return operand
            inf = self.inf(operand)
            return self.keep(Neg(op.pos, operand),
                             _Info(-inf.const if inf.const is not None else None, inf.tower,
                                   inf.pprod, -inf.exact if inf.exact is not None else None))
        return otherwise()

    def starts_atom(self) -> bool:
        t = self.tok
        if t.kind == "op" and t.value == "|":
            return not self.bar_closes()
        return t.kind in ("sym", "const", "func") or (t.kind == "op" and t.value in "(√")

    def parse_implicit(self) -> Node:
        left = self.parse_power()
        while True:
            if self.at_boundary():
                break
            if self.tok.kind == "num":
                raise ParseError(f"missing operator before {self.tok.text!r}", self.tok.pos,
                                 f"{self.tok.text!r} の前に演算子がありません")
            if not self.starts_atom():
                break
            pos = self.tok.pos
            right = self.parse_power()
            left = self.mk_bin("*", left, right, pos, implicit=True)
        return left

    def parse_power(self) -> Node:
        base = self.parse_postfix()
        if self.is_op("^"):
            op = self.advance()
            self.enter(op.pos)
            exp = self.parse_exponent()
            self.leave()
            return self.mk_bin("^", base, exp, op.pos)
        return base

    def parse_postfix(self) -> Node:
        """An atom and its factorials: ``n!``, ``(n+1)!``; binds tighter than ``^``."""
        node = self.parse_atom()
        while self.is_op("!"):
            bang = self.advance()
            if self.is_op("!"):
                # n!! is the double factorial in most texts: refuse rather than misread
                raise ParseError("n!! (double factorial) is not supported; write (n!)! for "
                                 "the factorial of a factorial", self.tok.pos,
                                 "n!!（二重階乗）は使えません。階乗の階乗は (n!)! と書いてください")
            node = self.mk_call("factorial", (node,), bang.pos, "!")
        return node

    def parse_exponent(self) -> Node:
        return self.parse_signed(self.parse_exponent, self.parse_power)

    def parse_prefix_power(self, t: Token) -> tuple[str, str, tuple[Node, int] | None]:
        """``sin^2(`` / ``sin^-1(`` after a function name: (function, typed text, power)."""
        caret = self.advance()
        paren = self.is_op("(")
        if paren:  # sin^(2)(x), also what the superscript in sin²(x) becomes
            self.advance()
        neg = False
        if self.is_op("-", "+"):
            neg = self.advance().value == "-"
        num = self.tok
        if num.kind != "num" or not num.value.isdigit():
            raise ParseError(f"after {t.text}^ a whole number is expected, as in "
                             f"{t.text}^2(x)", caret.pos,
                             f"{t.text}^ の後には {t.text}^2(x) のように整数が必要です")
        self.advance()
        if paren:
            self.expect(")")
        src = self.text[t.pos:self.toks[self.i - 1].end]
        digits = num.value.lstrip("0") or "0"
        name = t.text
        if neg and digits == "1":
            inv = _INVERSE.get(t.value)
            if inv is None:
                raise ParseError(f"{src}(…) is not supported: write 1/{name}(x) for the "
                                 "reciprocal", caret.pos,
                                 f"{src}(…) は使えません。逆数は 1/{name}(x) と書いてください")
            self.note(f"{src}(x) is read as the inverse function {inv}(x), not 1/{name}(x)",
                      f"{src}(x) は逆関数 {inv}(x) と読みます（1/{name}(x) ではありません）")
            return inv, src, None
        if not neg and digits != "0" and t.value in _POWER_PREFIX:
            return t.value, name, (self.mk_num(num), caret.pos)
        shown = ("-" if neg else "") + digits
        raise ParseError(f"write {name}(x)^{shown} for a power of {name}(x)", caret.pos,
                         f"{name}(x) のべき乗は {name}(x)^{shown} と書いてください")

    def arity_error(self, typed: str, func: str, pos: int) -> ParseError:
        if typed == "ln":
            return ParseError("function 'ln' takes one argument; write log(x, b) for the "
                              "logarithm to base b", pos,
                              "関数 'ln' の引数は一つです。"
                              "底 b の対数は log(x, b) と書いてください")
        usage = _USAGE.get(typed) or _USAGE.get(func)
        if usage is not None:
            en, ja = usage
            return ParseError(f"function {typed!r} takes {en}", pos, f"関数 {typed!r} の{ja}")
        return ParseError(f"function {typed!r} takes one argument", pos,
                          f"関数 {typed!r} の引数は一つです")

    def parse_call(self, t: Token) -> Node:
        func, text = t.value, t.text
        power: tuple[Node, int] | None = None
        if self.is_op("^"):
            func, text, power = self.parse_prefix_power(t)
        if not self.is_op("("):
            raise ParseError(f"function {t.text!r} needs parentheses: {t.text}(…)", t.pos,
                             f"関数 {t.text!r} には括弧が必要です: {t.text}(…)")
        self.enter(t.pos)
        self.advance()
        self.push_level()
        args = [self.parse_sum()]
        lo, hi = _TYPED_ARITY.get(t.text) or _ARITY.get(func, (1, 1))
        while self.is_op(","):
            if hi is not None and len(args) >= hi:
                raise self.arity_error(t.text, func, self.tok.pos)
            self.advance()
            args.append(self.parse_sum())
        if len(args) < lo:
            raise self.arity_error(t.text, func, self.tok.pos)
        self.expect(")")
        self.pop_level()
        self.leave()
        if func == "log" and t.text == "log" and len(args) == 1:
            self.note(*_LOG_NOTE)
        if t.product:  # lg(…) with l and g declared: say which reading was taken
            self.note(f"{t.text}(…) is read as the function {t.text}; write {t.product}*(…) "
                      "for the product",
                      f"{t.text}(…) は関数 {t.text} と読みます。積は {t.product}*(…) と書いて"
                      "ください")
        func = _BY_ARITY.get((func, len(args)), func)
        node = self.mk_call(func, tuple(args), t.pos, text)
        if power is not None:
            num, caret = power
            node = self.mk_bin("^", node, num, caret)
        return node

    def parse_bars(self, t: Token) -> Node:
        """``|x|``: the bar ``t`` has opened; the closing bar follows the content."""
        self.advance()
        self.enter(t.pos)
        self.push_level()
        self.in_bar[-1] = True
        if self.tok.kind == "end":
            raise self.unbalanced_bar(t.pos)
        inner = self.parse_sum()
        if not (self.is_op("|") and self.bar_closes()):
            if self.tok.kind == "end" or self.is_op(")", "]", "}", ",", ";", "="):
                raise self.unbalanced_bar(t.pos)
            raise ParseError(f"expected '|' but found {self.tok.text!r}", self.tok.pos,
                             f"'|' が必要ですが {self.tok.text!r} があります")
        self.advance()
        self.closing_bars.add(self.i - 1)
        self.pop_level()
        self.leave()
        return self.mk_call("abs", (inner,), t.pos, "|")

    @staticmethod
    def unbalanced_bar(pos: int) -> ParseError:
        return ParseError("unbalanced '|': absolute-value bars come in pairs like |x| (or "
                          "write abs(x))", pos,
                          "'|' が対応していません。絶対値の縦棒は |x| のように対で書いてください"
                          "（abs(x) とも書けます）")

    def parse_atom(self) -> Node:
        t = self.tok
        if t.kind == "num":
            self.advance()
            return self.mk_num(t)
        if t.kind == "sym":
            self.advance()
            return self.keep(Sym(t.pos, t.value, t.text), _Info(None, 0, 1.0))
        if t.kind == "const":
            self.advance()
            val = {"pi": complex(math.pi), "E": complex(math.e), "I": 1j}[t.value]
            return self.keep(Const(t.pos, t.value, t.text), _Info(val, 0, 1.0))
        if t.kind == "func":
            self.advance()
            return self.parse_call(t)
        if t.kind == "op" and t.value == "|":
            return self.parse_bars(t)
        if t.kind == "op" and t.value == "√":
            self.advance()
            self.enter(t.pos)
            arg = self.parse_atom()
            self.leave()
            if isinstance(arg, Group):
                arg = arg.inner
            return self.mk_call("sqrt", (arg,), t.pos, "√")
        if t.kind == "op" and t.value == "(":
            self.advance()
            self.enter(t.pos)
            self.push_level()
            if self.is_op(")"):
                raise ParseError("empty parentheses", t.pos, "括弧の中が空です")
            inner = self.parse_sum()
            if self.is_op(","):
                raise ParseError("',' inside parentheses: use [ ] for vectors", self.tok.pos,
                                 "括弧の中に ',' があります。ベクトルは [ ] で書いてください")
            self.expect(")")
            self.pop_level()
            self.leave()
            return self.keep(Group(t.pos, inner), self.inf(inner))
        if t.kind == "op" and t.value == "[":
            return self.parse_matrix()
        if t.kind == "end":
            raise ParseError("answer ends too early", t.pos, "解答が途中で終わっています")
        raise ParseError(f"unexpected {t.text!r}", t.pos, f"予期しない {t.text!r} です")

    def parse_matrix(self) -> Node:
        open_tok = self.advance()
        self.enter(open_tok.pos)
        comma_mode = self._bracket_has_comma()
        self.space_stop.append(not comma_mode)
        self.in_bar.append(False)
        rows: list[list[Node]] = [[]]
        row_pos = [open_tok.pos]
        while True:
            if self.is_op("]"):
                break
            if self.is_op(";"):
                if not rows[-1]:
                    raise ParseError("empty row", self.tok.pos, "空の行があります")
                rows.append([])
                row_pos.append(self.advance().pos)
                continue
            if self.tok.kind == "end":
                raise ParseError("missing ']'", self.tok.pos, "']' がありません")
            rows[-1].append(self.parse_sum())
            if self.is_op(","):
                self.advance()
                if self.is_op("]", ";"):
                    raise ParseError("missing entry after ','", self.tok.pos,
                                     "',' の後に要素がありません")
                continue
            if self.is_op(";", "]") or self.tok.kind == "end":
                continue  # at the end the loop's top says "missing ']'" (not "found ''")
            if not comma_mode and self.tok.space_before and self.at_boundary():
                continue
            t = self.tok
            raise ParseError(f"expected ',', ';' or ']' but found {t.text!r}", t.pos,
                             f"',' ';' ']' のいずれかが必要ですが {t.text!r} があります")
        close = self.expect("]")
        self.pop_level()
        self.leave()
        if not rows[-1]:
            if len(rows) == 1:
                raise ParseError("empty brackets", open_tok.pos, "括弧 [ ] の中が空です")
            raise ParseError("empty row", close.pos, "空の行があります")
        # nested rows: [[1,0],[0,1]] or [[1,0];[0,1]]
        flat = [e for r in rows for e in r]
        if any(isinstance(e, MatrixLit) for e in flat):
            if not all(isinstance(e, MatrixLit) and len(e.rows) == 1 for e in flat):
                bad = next(e for e in flat if not (isinstance(e, MatrixLit) and len(e.rows) == 1))
                raise ParseError("mixed or nested brackets: write [[1,2],[3,4]] or [1 2; 3 4]",
                                 bad.pos, "括弧の入れ子が正しくありません。[[1,2],[3,4]] または "
                                 "[1 2; 3 4] と書いてください")
            rows = [list(e.rows[0]) for e in flat if isinstance(e, MatrixLit)]
            row_pos = [e.pos for e in flat]
        ncol = len(rows[0])
        for r, p in zip(rows, row_pos, strict=True):
            if len(r) != ncol:
                raise ParseError(
                    f"rows have different lengths ({len(r)} and {ncol} entries); inside [ ] "
                    "a space separates entries — write 2*s, not 2 s", p,
                    f"行の要素数が違います（{len(r)} と {ncol}）。"
                    "[ ] の中では空白が要素の区切りです（2 s ではなく 2*s と書いてください）")
        m = self.limits.max_matrix
        if len(rows) > m or ncol > m:
            raise ParseError(f"matrix too large (at most {m}×{m})", open_tok.pos,
                             f"行列が大きすぎます（{m}×{m} まで）")
        return self.keep(MatrixLit(open_tok.pos, tuple(tuple(r) for r in rows)),
                         _Info(None, 0, 1.0))

    def _bracket_has_comma(self) -> bool:
        depth = 0
        for t in self.toks[self.i:]:
            if t.kind == "op":
                if t.value in "([{":
                    depth += 1
                elif t.value in ")]}":
                    if depth == 0:
                        return False
                    depth -= 1
                elif t.value == "," and depth == 0:
                    return True
        return False

    # -- node factories with limit checks -------------------------------------------------
    def check_const(self, const: complex | None, pos: int) -> None:
        """A folded constant beyond max_constant (or a float overflow) is rejected here."""
        if const is not None and (not cmath.isfinite(const)
                                  or abs(const) > self.limits.max_constant):
            raise _too_large(self.limits, pos)

    def mk_num(self, t: Token) -> Node:
        s = t.value
        if re.fullmatch(r"[0-9]+", s):
            digits = s.lstrip("0") or "0"
            # the length is checked before int(): a 10^5-digit literal costs nothing here
            if len(digits) > self.limits.max_int_digits:
                raise ParseError(
                    f"number too large (at most {self.limits.max_int_digits} digits)", t.pos,
                    f"数が大きすぎます（{self.limits.max_int_digits} 桁まで）")
            v = int(digits)
            try:
                c = complex(v)
            except OverflowError:  # only with max_int_digits above 308
                raise _too_large(self.limits, t.pos) from None
            self.check_const(c, t.pos)
            return self.keep(Num(t.pos, v, s), _Info(c, 0, 1.0, Fraction(v)))
        mant, _, ex = s.lower().partition("e")
        if ex and abs(int(ex)) > 100:
            raise ParseError("exponent of the number too large (|exponent| ≤ 100)", t.pos,
                             "数の指数が大きすぎます（絶対値 100 まで）")
        if len(mant.replace(".", "").lstrip("0")) > 20:
            raise ParseError("too many digits", t.pos, "桁数が多すぎます")
        fv = float(s)  # s matched _NUM_RE: digits, '.', 'e', sign only
        return self.keep(Num(t.pos, fv, s), _Info(complex(fv), 0, 1.0))

    def check_exact(self, q: Fraction, pos: int) -> None:
        """An exact constant is bounded by its digits, not by its magnitude."""
        if _exact_digits(q) > self.limits.max_number_digits:
            raise _numbers_too_large(self.limits, pos)

    def exact_call(self, func: str, qs: list[Fraction], pos: int
                   ) -> tuple[bool, Fraction | None]:
        """(folded exactly?, the value or None at a pole) for the functions with exact
        values of exact arguments; the digits of n! and binomial(n, k) are bounded before
        they are computed."""
        lim = self.limits.max_number_digits
        if func == "abs":
            return True, abs(qs[0])
        if func == "sign":
            return True, Fraction((qs[0] > 0) - (qs[0] < 0))
        if func in ("min", "max"):
            return True, (min if func == "min" else max)(qs)
        if any(q.denominator != 1 for q in qs):
            return False, None
        if func == "factorial":
            v = qs[0].numerator
            if v < 0:
                return True, None  # a pole: sympy's zoo is reported as undefined
            if _factorial_digits(v) > lim + 1:
                raise _numbers_too_large(self.limits, pos)
            return True, Fraction(math.factorial(v))
        if func == "binomial":
            terms = _binomial_terms(qs[0].numerator, qs[1].numerator)
            if terms is None:
                return True, Fraction(0)
            sign, m, j = terms
            if _binomial_min_digits(m, j) > lim:
                raise _numbers_too_large(self.limits, pos)
            return True, Fraction(sign * math.comb(m, j))
        return False, None

    def mk_call(self, func: str, args: tuple[Node, ...], pos: int, text: str) -> Node:
        infos = [self.inf(a) for a in args]
        const: complex | None = None
        exact: Fraction | None = None
        qs = [i.exact for i in infos if i.exact is not None]
        done = False
        if func in _EXACT_FUNCS and len(qs) == len(infos):
            done, exact = self.exact_call(func, qs, pos)
            if exact is not None:
                self.check_exact(exact, pos)
                const = _approx(exact)
        if not done and all(i.const is not None for i in infos):
            try:
                folded = _fold_huge(func, infos)
                if folded is None:
                    folded = _CMATH_FUNCS[func](*(i.const for i in infos))
            except OverflowError:
                raise _too_large(self.limits, pos) from None
            except (ZeroDivisionError, ValueError):
                folded = None  # a pole: sympy's zoo is reported as undefined after building
            const = None if folded is None else complex(folded)
            self.check_const(const, pos)
        return self.keep(Call(pos, func, args, text),
                         _Info(const, max(i.tower for i in infos),
                               max(i.pprod for i in infos), exact))

    def mk_bin(self, op: str, a: Node, b: Node, pos: int, implicit: bool = False) -> Node:
        ia, ib = self.inf(a), self.inf(b)
        if isinstance(a, MatrixLit) or isinstance(b, MatrixLit):
            bad = a if isinstance(a, MatrixLit) else b
            raise ParseError("a vector or matrix must be the whole answer", bad.pos,
                             "ベクトル・行列は解答全体として書いてください")
        const: complex | None = None
        exact: Fraction | None = None
        tower = max(ia.tower, ib.tower)
        pprod = max(ia.pprod, ib.pprod)
        lim = self.limits
        if op == "^":
            tower = max(ia.tower, ib.tower + 1)
            if tower >= lim.max_power_tower:
                raise ParseError("power tower too tall (like a^b^c^d)", pos,
                                 "累乗の入れ子が深すぎます（a^b^c^d のような形）")
            if ib.const is not None:
                if not math.isfinite(abs(ib.const)) or abs(ib.const) > lim.max_exponent:
                    raise _exponent_too_large(lim, pos)
                pprod = ia.pprod * max(1.0, abs(ib.const))
                if pprod > lim.max_power_product:
                    raise ParseError(
                        f"powers of powers too large (product of the exponents ≤ "
                        f"{lim.max_power_product:g})", pos,
                        f"累乗の累乗が大きすぎます（指数の積は {lim.max_power_product:g} まで）")
                if ia.exact is not None:
                    const, exact = self.exact_power(ia, ib, pos)
                elif ia.const is not None:
                    try:
                        const = complex(ia.const) ** ib.const
                    except ZeroDivisionError:
                        const = None
                    except OverflowError:  # 9^9999 in floats: located, never a hang
                        raise _too_large(lim, pos) from None
                    self.check_const(const, pos)
            # constant base, symbolic exponent: nothing is computed at parse time (and what
            # sympy computes once the exponent turns out constant is checked in _Builder)
        elif ia.exact is not None and ib.exact is not None and op in "+-*/":
            qa, qb = ia.exact, ib.exact
            if op == "+":
                exact = qa + qb
            elif op == "-":
                exact = qa - qb
            elif op == "*":
                exact = qa * qb
            elif qb != 0:
                exact = qa / qb
            if exact is not None:  # x/0: no value (sympy's zoo is reported as undefined)
                self.check_exact(exact, pos)
                const = _approx(exact)
        elif ia.const is not None and ib.const is not None:
            try:
                if op == "+":
                    const = ia.const + ib.const
                elif op == "-":
                    const = ia.const - ib.const
                elif op == "*":
                    const = ia.const * ib.const
                elif op == "/":
                    const = ia.const / ib.const if ib.const != 0 else None
            except ZeroDivisionError:
                const = None
            except OverflowError:
                raise _too_large(lim, pos) from None
            self.check_const(const, pos)
        return self.keep(BinOp(pos, op, a, b, implicit), _Info(const, tower, pprod, exact))

    def exact_power(self, ia: _Info, ib: _Info, pos: int
                    ) -> tuple[complex | None, Fraction | None]:
        """A constant power of an exact base: its magnitude is bounded by max_constant (as a
        power of a float), computed in logs, so that a base beyond the float range (175!)
        still has one; an integer power is then computed exactly."""
        lim = self.limits
        q, e = ia.exact, ib.const
        assert q is not None and e is not None
        n = ib.exact.numerator if ib.exact is not None and ib.exact.denominator == 1 else None
        if q == 0:
            if n is not None:
                return (None, None) if n < 0 else (_approx(Fraction(n == 0)), Fraction(n == 0))
            try:
                const: complex = 0j ** e
            except ZeroDivisionError:
                return None, None
            self.check_const(const, pos)
            return const, None
        log_q = complex(_log_abs(q), math.pi if q < 0 else 0.0)
        if (e * log_q).real > math.log(lim.max_constant) + 1e-9:
            raise _too_large(lim, pos)
        if n is not None:
            if abs(n) * _exact_digits(q) > lim.max_number_digits:
                raise _numbers_too_large(lim, pos)
            value = q**n
            if abs(value) > lim.max_constant:
                raise _too_large(lim, pos)
            return _approx(value), value
        try:
            if ia.const is not None and cmath.isfinite(ia.const):
                const = complex(ia.const) ** e
            else:  # a base beyond the float range: exp(e·log q)
                const = cmath.exp(e * log_q)
        except ZeroDivisionError:
            return None, None
        except OverflowError:
            raise _too_large(lim, pos) from None
        self.check_const(const, pos)
        return const, None


def _exponent_too_large(limits: Limits, pos: int) -> ParseError:
    return ParseError(f"exponent too large (|exponent| ≤ {limits.max_exponent:g})", pos,
                      f"指数が大きすぎます（絶対値 {limits.max_exponent:g} まで）")


def _check_placement(node: Node, limits: Limits) -> None:
    """``±`` only directly in list items (or the whole answer); at most max_list values."""
    top_items: list[Node]
    if isinstance(node, ListLit):
        top_items = list(node.items)
    else:
        top_items = [node]
    allowed = set()
    values = 0
    for it in top_items:
        cur = it
        chain = 0
        while isinstance(cur, BinOp) and cur.op == "±":
            allowed.add(id(cur))
            chain += 1
            cur = cur.left
        # build() doubles an item at each '±': "1±1±1±…" (30 of them) would be 2^30 values
        values += 2 ** chain
        if values > limits.max_list:
            raise ParseError(f"too many items (more than {limits.max_list})", it.pos,
                             f"項目が多すぎます（{limits.max_list} 個まで）")
    stack: list[Node] = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, BinOp):
            if n.op == "±" and id(n) not in allowed:
                raise ParseError("'±' is allowed only in a list of values like -1 ± 2j", n.pos,
                                 "'±' は -1 ± 2j のような値の並びでのみ使えます")
            stack.extend((n.left, n.right))
        elif isinstance(n, Neg):
            stack.append(n.operand)
        elif isinstance(n, Group):
            stack.append(n.inner)
        elif isinstance(n, Call):
            stack.extend(n.args)
        elif isinstance(n, Equation):
            stack.extend((n.lhs, n.rhs))
        elif isinstance(n, ListLit):
            for it in n.items:
                if isinstance(it, MatrixLit):
                    raise ParseError("a vector or matrix must be the whole answer", it.pos,
                                     "ベクトル・行列は解答全体として書いてください")
            stack.extend(n.items)
        elif isinstance(n, MatrixLit):
            for r in n.rows:
                stack.extend(r)
    if isinstance(node, Equation):
        for side in (node.lhs, node.rhs):
            if isinstance(side, MatrixLit):
                raise ParseError("a vector or matrix must be the whole answer", side.pos,
                                 "ベクトル・行列は解答全体として書いてください")


# --------------------------------------------------------------------------------------------
# Building sympy objects
# --------------------------------------------------------------------------------------------

_CONSTS = {"pi": sympy.pi, "E": sympy.E, "I": sympy.I}

Value = sympy.Expr | sympy.ImmutableMatrix | tuple[sympy.Expr, sympy.Expr] | tuple[sympy.Expr, ...]

_MAX_BINOMIAL_K = 20  # binomial(n, k) of a non-integer n multiplies k factors exactly
_MAX_GAMMA_ARG = 170.0  # binomial of non-integer constants goes through exact Γ values


def _digits(r: sympy.Rational) -> float:
    """``log10`` of the larger of the numerator and the denominator of ``r`` (0 for 0, ±1):
    the decimal digits a power multiplies (``2^33`` has 33·0.30 = 9.9)."""
    p, q = abs(int(r.p)), int(r.q)
    return math.log10(max(p, q, 1))


def _coef_digits(e: sympy.Expr) -> float:
    """Digits of the exact numbers a power of ``e`` raises.

    Sympy distributes a power over a product, so ``(2 s)^n`` computes ``2^n`` and
    ``(sqrt(7) s)^n`` computes ``7^(n/2)``: the rational factors and rational powers of
    rationals count.
    """
    total = 0.0
    for f in sympy.Mul.make_args(e):
        if f.is_Rational:
            total += _digits(f)
        elif f.is_Pow and f.base.is_Rational and f.exp.is_Rational:
            total += _digits(f.base) * abs(float(f.exp))
    return total


def _atom_digits(e: sympy.Expr) -> float:
    """Digits of every exact number in ``e``: what a root of ``e`` may search."""
    return sum(_digits(r) for r in e.atoms(sympy.Rational))


class _Builder:
    """Sympy objects from an AST, each constructor that can compute large numbers guarded.

    The parse-time folding in floats sees the constants the *text* shows. Sympy also finds
    constants the text hides (``2^(s - s + 10^11)``: ``s - s`` is 0 once built), so before
    ``Pow``, ``exp``, ``factorial``, ``binomial`` and roots the exact operands are checked
    against the same limits, and every built node's numbers against ``max_number_digits``.
    """

    def __init__(self, table: SymbolTable, limits: Limits, deadline: float | None) -> None:
        self.table = table
        self.limits = limits
        self.deadline = deadline
        self.root_digits = 0.0

    # -- guards -----------------------------------------------------------------------------
    def numbers_too_large(self, pos: int) -> ParseError:
        return _numbers_too_large(self.limits, pos)

    def check_numbers(self, value: sympy.Basic, pos: int) -> None:
        """The exact numbers a constructor has just made (its operands were checked)."""
        lim = self.limits.max_number_digits
        if value.is_Rational:
            if _digits(value) > lim:
                raise self.numbers_too_large(pos)
            return
        if value.is_Add or value.is_Mul:
            for a in value.args:
                c = a.args[0] if a.is_Mul else a  # a term's coefficient comes first
                if c.is_Rational and _digits(c) > lim:
                    raise self.numbers_too_large(pos)

    def add_root(self, radicand: sympy.Expr, pos: int) -> None:
        self.root_digits += _atom_digits(radicand)
        n = self.limits.max_root_digits
        if self.root_digits > n:
            raise ParseError(f"numbers under roots too large (at most {n} digits in all)",
                             pos, f"根号の中の数が大きすぎます（合わせて {n} 桁まで）")

    def check_power(self, base: sympy.Expr, exp: sympy.Expr, pos: int) -> None:
        lim = self.limits
        if exp.is_Number and exp.is_finite:
            try:
                size = abs(float(exp))
            except OverflowError:
                size = math.inf
            if size > lim.max_exponent:
                raise _exponent_too_large(lim, pos)
            if exp.is_Rational:  # a Float exponent gives a Float: nothing exact grows
                if _coef_digits(base) * max(size, 1.0) > lim.max_number_digits:
                    raise self.numbers_too_large(pos)
                if not exp.is_Integer:
                    self.add_root(base, pos)
        if base is sympy.E:
            self.check_exp(exp, pos)

    def check_exp(self, arg: sympy.Expr, pos: int) -> None:
        """``exp(c log(x))`` is ``x^c`` in sympy: check each such term as that power."""
        for term in sympy.Add.make_args(arg):
            coeff, rest = term.as_coeff_Mul()
            factors = sympy.Mul.make_args(rest)
            logs = [f for f in factors if isinstance(f, sympy.log)]
            if len(logs) != 1:
                continue
            others = [f for f in factors if f is not logs[0]]
            if all(f.is_number for f in others):
                c = sympy.Mul(coeff, *others)
                if c.is_Number:
                    self.check_power(logs[0].args[0], c, pos)

    def check_factorial(self, n: sympy.Expr, pos: int) -> None:
        """``n!`` of an integer: its digits, before sympy computes it."""
        if n.is_Integer and n > 0:
            if _factorial_digits(int(n)) > self.limits.max_number_digits + 1:
                raise self.numbers_too_large(pos)

    def check_binomial(self, n: sympy.Expr, k: sympy.Expr, pos: int) -> None:
        if n.is_Integer and k.is_Integer:
            # a lower bound of its digits before sympy computes it; the value is then checked
            # exactly like every built number
            terms = _binomial_terms(int(n), int(k))
            if terms is not None and _binomial_min_digits(terms[1], terms[2]) > \
                    self.limits.max_number_digits:
                raise self.numbers_too_large(pos)
        elif k.is_Integer:
            if abs(int(k)) > _MAX_BINOMIAL_K:
                raise ParseError(
                    f"binomial(n, k) of a symbolic or non-integer n: |k| ≤ {_MAX_BINOMIAL_K}",
                    pos, f"binomial(n, k) の n が記号か整数でない数のとき、k の絶対値は "
                    f"{_MAX_BINOMIAL_K} までです")
        elif k.is_number and n.is_number:
            try:
                big = max(abs(complex(n)), abs(complex(k))) > _MAX_GAMMA_ARG
            except (OverflowError, TypeError):
                big = True
            if big:
                raise _too_large(self.limits, pos)

    # -- construction -----------------------------------------------------------------------
    def power(self, base: sympy.Expr, exp: sympy.Expr, pos: int) -> sympy.Expr:
        self.check_power(base, exp, pos)
        try:
            return sympy.Pow(base, exp)
        except OverflowError:  # never expected after the checks; located all the same
            raise _too_large(self.limits, pos) from None

    def call(self, node: Call, args: list[sympy.Expr]) -> sympy.Expr:
        f, pos = node.func, node.pos
        if f == "sqrt":
            self.check_power(args[0], sympy.Rational(1, 2), pos)
        elif f == "root":
            self.check_power(args[0], self.power(args[1], sympy.Integer(-1), pos), pos)
        elif f == "exp":
            self.check_exp(args[0], pos)
        elif f == "factorial":
            self.check_factorial(args[0], pos)
        elif f == "binomial":
            self.check_binomial(args[0], args[1], pos)
        elif f in ("abs", "sign", "log", "log10") and args[0].is_number \
                and not args[0].is_Rational:
            self.add_root(args[0], pos)  # |a + b i| is sqrt(a² + b²)
        elif f == "atan2" and args[0].is_number and args[1].is_number:
            for a in args:  # sympy may take sqrt(x² + y²)
                if not a.is_Rational:
                    self.add_root(a, pos)
        try:
            return _SYMPY_FUNCS[f](*args)
        except OverflowError:
            raise _too_large(self.limits, pos) from None
        except (ValueError, TypeError):
            # sympy refuses, e.g. max(2, 3j): "not comparable"
            if f in ("min", "max"):
                raise ParseError(f"{node.text}(…) compares real values only", pos,
                                 f"{node.text}(…) は実数の値だけを比べられます") from None
            raise ParseError(f"{node.text}(…) cannot be evaluated for these arguments", pos,
                             f"{node.text}(…) はこの引数では計算できません") from None

    def scalar(self, node: Node) -> sympy.Expr:
        # one frame per AST level: a long sum is a left-deep tree
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise _too_slow(self.limits, node.pos)
        value: sympy.Expr
        if isinstance(node, Num):
            value = sympy.Integer(node.value) if isinstance(node.value, int) \
                else sympy.Float(node.value)
        elif isinstance(node, Sym):
            value = self.table.symbols[node.name]
        elif isinstance(node, Const):
            value = _CONSTS[node.name]
        elif isinstance(node, Group):
            value = self.scalar(node.inner)
        elif isinstance(node, Neg):
            value = sympy.Mul(sympy.Integer(-1), self.scalar(node.operand))
        elif isinstance(node, Call):
            value = self.call(node, [self.scalar(a) for a in node.args])
        elif isinstance(node, BinOp):
            value = self.binop(node, self.scalar(node.left), self.scalar(node.right))
        else:
            raise ParseError("a vector or matrix must be the whole answer", node.pos,
                             "ベクトル・行列は解答全体として書いてください")
        self.check_numbers(value, node.pos)
        return value

    def binop(self, node: BinOp, a: sympy.Expr, b: sympy.Expr) -> sympy.Expr:
        try:
            if node.op == "+":
                value = sympy.Add(a, b)
            elif node.op == "-":
                value = sympy.Add(a, sympy.Mul(sympy.Integer(-1), b))
            elif node.op == "*":
                value = sympy.Mul(a, b)
            elif node.op == "/":
                value = sympy.Mul(a, self.power(b, sympy.Integer(-1), node.pos))
            elif node.op == "^":
                value = self.power(a, b, node.pos)
            else:
                raise ParseError("'±' is allowed only in a list of values", node.pos,
                                 "'±' は値の並びでのみ使えます")
        except OverflowError:  # never expected after the checks; located all the same
            raise _too_large(self.limits, node.pos) from None
        return value

    def expand_pm(self, node: Node) -> list[sympy.Expr]:
        if isinstance(node, BinOp) and node.op == "±":
            lefts = self.expand_pm(node.left)
            b = self.scalar(node.right)
            return [x for a in lefts for x in (sympy.Add(a, b), sympy.Add(a, -b))]
        return [self.scalar(node)]

    def build(self, node: Node) -> tuple[str, Value]:
        core, negative = node, False
        while isinstance(core, Neg):  # -[a, b] (A.7's notation): the negated matrix
            core, negative = core.operand, not negative
        if isinstance(core, MatrixLit):
            rows = [[self.scalar(e) for e in r] for r in core.rows]
            if negative:
                rows = [[sympy.Mul(sympy.Integer(-1), e) for e in r] for r in rows]
            mat = sympy.ImmutableMatrix(rows)
            _check_finite(mat, core.pos)
            return "matrix", mat
        if isinstance(node, Equation):
            lhs, rhs = self.scalar(node.lhs), self.scalar(node.rhs)
            _check_finite(lhs, node.lhs.pos)
            _check_finite(rhs, node.rhs.pos)
            return "equation", (lhs, rhs)
        if isinstance(node, ListLit) or (isinstance(node, BinOp) and node.op == "±"):
            items_n = node.items if isinstance(node, ListLit) else (node,)
            items: list[sympy.Expr] = []
            for it in items_n:
                vals = self.expand_pm(it)
                for v in vals:
                    _check_finite(v, it.pos)
                items.extend(vals)
            return "list", tuple(items)
        expr = self.scalar(node)
        _check_finite(expr, node.pos)
        return "scalar", expr


def _check_finite(expr: sympy.Basic, pos: int) -> None:
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ParseError("undefined value (division by zero?)", pos,
                         "値が定義されません（0 での割り算など）")


def build(node: Node, table: SymbolTable,
          limits: Limits = DEFAULT_LIMITS) -> tuple[str, Value]:
    """Turn an AST into sympy objects.

    Parameters
    ----------
    node : Node
        From :func:`parse_ast`.
    table : SymbolTable
        The declared symbols.
    limits : Limits
        Checked again on the exact sympy operands of powers, roots, ``exp``, factorials and
        binomials (``max_seconds`` is not: :func:`parse` gives the deadline).

    Returns
    -------
    (shape, value)
        ``("scalar", Expr)``, ``("matrix", ImmutableMatrix)``, ``("equation", (lhs, rhs))``
        or ``("list", tuple of Expr)``.

    Raises
    ------
    ParseError
        A value that is undefined or beyond the limits.
    """
    return _Builder(table, limits, None).build(node)


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Parsed:
    """A parsed answer.

    Attributes
    ----------
    text : str
        The raw answer.
    node : Node
        The AST (order and grouping as typed).
    shape : {"scalar", "matrix", "equation", "list"}
        What the answer is.
    value : sympy object
        ``Expr``, ``ImmutableMatrix``, ``(lhs, rhs)`` or a tuple of ``Expr``.
    table : SymbolTable
        The declared symbols used.
    notes : tuple of (str, str)
        Reading notes, English and Japanese, for what a student may not expect: ``log`` is
        the natural logarithm, ``1/2x`` is read as ``1/(2x)`` (quoting the student's own
        characters), ``sin^-1(x)`` is ``asin(x)``, ``lg(x)`` is the function although ``l``
        and ``g`` are declared. Deduplicated, at most three; empty for most answers.
    """

    text: str
    node: Node
    shape: str
    value: Value
    table: SymbolTable = field(repr=False)
    notes: tuple[tuple[str, str], ...] = ()

    @property
    def tex(self) -> str:
        """TeX preview as typed (see :func:`to_tex`)."""
        return to_tex(self.node, self.table)

    @property
    def canonical(self) -> str:
        """Canonical string form (sympy ``str`` of the value; lists as ``a, b``)."""
        if self.shape == "equation":
            lhs, rhs = self.value  # type: ignore[misc]
            return f"{lhs} = {rhs}"
        if self.shape == "list":
            return ", ".join(str(v) for v in self.value)  # type: ignore[union-attr]
        if self.shape == "matrix":
            return str(self.value.tolist())  # type: ignore[union-attr]
        return str(self.value)


@functools.lru_cache(maxsize=256)
def _cached_table(specs: tuple[SymbolSpec, ...]) -> SymbolTable:
    return SymbolTable(specs)


def make_table(symbols: SymbolTable | Mapping[str, SymbolSpec] | Iterable[SymbolSpec]
               ) -> SymbolTable:
    """A (cached) :class:`SymbolTable` of the declared symbols.

    Parameters
    ----------
    symbols : SymbolTable or mapping/iterable of SymbolSpec
        Declared names.

    Returns
    -------
    SymbolTable
    """
    if isinstance(symbols, SymbolTable):
        return symbols
    specs = tuple(symbols.values()) if isinstance(symbols, Mapping) else tuple(symbols)
    return _cached_table(specs)


def parse_ast(text: str,
              symbols: SymbolTable | Mapping[str, SymbolSpec] | Iterable[SymbolSpec] = (),
              limits: Limits = DEFAULT_LIMITS) -> tuple[Node, SymbolTable]:
    """Tokenize and parse an answer into the AST, applying all limits.

    Parameters
    ----------
    text : str
        The student's answer.
    symbols : SymbolTable or mapping/iterable of SymbolSpec
        Declared names.
    limits : Limits
        Resource limits.

    Returns
    -------
    (Node, SymbolTable)

    Raises
    ------
    ParseError
        With position and English/Japanese message.
    """
    node, table, _notes = _parse_tree(text, symbols, limits, None)
    return node, table


def _parse_tree(text: str,
                symbols: SymbolTable | Mapping[str, SymbolSpec] | Iterable[SymbolSpec],
                limits: Limits, deadline: float | None
                ) -> tuple[Node, SymbolTable, tuple[tuple[str, str], ...]]:
    if not isinstance(text, str):
        raise ParseError("answer must be text", -1, "解答は文字列である必要があります")
    if len(text) > limits.max_length:
        raise ParseError(f"answer too long (at most {limits.max_length} characters)",
                         limits.max_length, f"解答が長すぎます（{limits.max_length} 文字まで）")
    table = make_table(symbols)
    tokens = _tokenize(text, table, limits)
    parser = _Parser(tokens, limits, text, deadline)
    node = parser.parse_top()
    return node, table, tuple(parser.notes)


def parse(text: str,
          symbols: SymbolTable | Mapping[str, SymbolSpec] | Iterable[SymbolSpec] = (),
          limits: Limits = DEFAULT_LIMITS) -> Parsed:
    """Parse an answer into sympy objects without ever evaluating its text.

    Parameters
    ----------
    text : str
        The student's answer.
    symbols : SymbolTable or mapping/iterable of SymbolSpec
        Declared names (``{"omega_n": SymbolSpec("omega_n"), "s": variable("s")}``).
    limits : Limits
        Resource limits.

    Returns
    -------
    Parsed

    Raises
    ------
    ParseError
        With position and English/Japanese message.

    Examples
    --------
    >>> p = parse("ω_n²/(s²+2ζω_n s+ω_n²)",
    ...           [SymbolSpec("omega_n"), SymbolSpec("zeta"), variable("s")])
    >>> p.canonical
    'omega_n**2/(omega_n**2 + 2*omega_n*s*zeta + s**2)'
    >>> parse("log(s)", [variable("s")]).notes[0][0]
    'log is the natural logarithm (ln); write log10(x) for base 10'
    """
    deadline = time.monotonic() + limits.max_seconds
    node, table, notes = _parse_tree(text, symbols, limits, deadline)
    shape, value = _Builder(table, limits, deadline).build(node)
    return Parsed(text, node, shape, value, table, notes)


# --------------------------------------------------------------------------------------------
# TeX of the AST (order as typed)
# --------------------------------------------------------------------------------------------


def _strip(node: Node) -> Node:
    while isinstance(node, Group):
        node = node.inner
    return node


def _num_tex(node: Num) -> str:
    if isinstance(node.value, int):
        return str(node.value)
    s = node.text.lower()
    if "e" in s:
        mant, _, ex = s.partition("e")
        mant = mant if not mant.startswith(".") else "0" + mant
        return f"{mant} \\times 10^{{{int(ex)}}}"
    return s if not s.startswith(".") else "0" + s


def _call_tex(node: Call, table: SymbolTable) -> str:
    args = [_tex(_strip(a), table) for a in node.args]
    f = node.func
    if f == "factorial":  # postfix, as typed; a compound operand keeps its parentheses
        inner = node.arg
        tex = _tex(inner, table)
        if isinstance(inner, BinOp | Neg) or (isinstance(inner, Num) and "times" in tex):
            tex = rf"\left({tex}\right)"
        return f"{tex}!"
    if f == "sqrt":
        return rf"\sqrt{{{args[0]}}}"
    if f == "root":
        return rf"\sqrt[{args[1]}]{{{args[0]}}}"
    if f == "abs":
        return rf"\left|{args[0]}\right|"
    if f == "binomial":
        return rf"\binom{{{args[0]}}}{{{args[1]}}}"
    if f == "log" and len(args) == 2:
        return rf"\log_{{{args[1]}}}\left({args[0]}\right)"
    name = r"\log" if node.text == "log" else _TEX_FUNCS[f]
    return rf"{name}\left({', '.join(args)}\right)"


def _tex(node: Node, table: SymbolTable) -> str:
    if isinstance(node, Num):
        return _num_tex(node)
    if isinstance(node, Sym):
        return table.tex[node.name]
    if isinstance(node, Const):
        if node.name == "pi":
            return r"\pi"
        if node.name == "E":
            return "e"
        return "j" if node.text == "j" else "i"
    if isinstance(node, Group):
        return rf"\left({_tex(node.inner, table)}\right)"
    if isinstance(node, Neg):
        inner = _tex(node.operand, table)
        return "-" + inner
    if isinstance(node, Call):
        return _call_tex(node, table)
    if isinstance(node, BinOp):
        if node.op == "/":
            num, den = _tex(_strip(node.left), table), _tex(_strip(node.right), table)
            return rf"\frac{{{num}}}{{{den}}}"
        if node.op == "^":
            base = node.left
            bt = _tex(base, table)
            if isinstance(base, BinOp | Neg) or (isinstance(base, Num) and bt.startswith("-")):
                bt = rf"\left({bt}\right)"
            elif isinstance(base, Num) and "times" in bt:
                bt = rf"\left({bt}\right)"
            return f"{bt}^{{{_tex(_strip(node.right), table)}}}"
        if node.op in "+-±":
            op = {"+": "+", "-": "-", "±": r"\pm"}[node.op]
            return f"{_tex(node.left, table)} {op} {_tex(node.right, table)}"
        lt, rt = _tex(node.left, table), _tex(node.right, table)
        right_num = isinstance(node.right, Num) or (
            isinstance(node.right, BinOp) and node.right.op == "^"
            and isinstance(node.right.left, Num))
        if right_num or isinstance(node.right, Neg):
            return rf"{lt} \cdot {rt}"
        return f"{lt} {rt}"
    if isinstance(node, MatrixLit):
        body = r" \\ ".join(" & ".join(_tex(_strip(e), table) for e in r) for r in node.rows)
        return rf"\begin{{bmatrix}} {body} \end{{bmatrix}}"
    if isinstance(node, Equation):
        return f"{_tex(node.lhs, table)} = {_tex(node.rhs, table)}"
    if isinstance(node, ListLit):
        return r",\ ".join(_tex(i, table) for i in node.items)
    raise TypeError(f"not a node: {node!r}")


def to_tex(node: Node | Parsed, table: SymbolTable | None = None) -> str:
    """TeX of a parsed answer in the order and grouping the student typed.

    Parameters
    ----------
    node : Node or Parsed
        An AST (then ``table`` is required) or a :class:`Parsed`.
    table : SymbolTable, optional
        Gives each symbol's TeX (``omega_n`` → ``\\omega_{n}``, ``T_f`` → ``T_{f}``).

    Returns
    -------
    str
        E.g. ``\\frac{\\omega_{n}^{2}}{s^{2} + 2 \\zeta \\omega_{n} s + \\omega_{n}^{2}}``.
    """
    if isinstance(node, Parsed):
        return to_tex(node.node, node.table)
    if table is None:
        raise TypeError("to_tex(node) needs the SymbolTable")
    return _tex(node, table)
