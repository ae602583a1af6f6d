"""Answer kinds: one frozen dataclass per kind, holding its grading options.

The key (model answer) is not part of the kind: the exercise bank computes keys as sympy
expressions / numpy arrays and passes them to :func:`exercises.grading.grade` beside
the kind. Kinds that take symbols hold a tuple of :class:`~exercises.parser.SymbolSpec`
and build their :class:`~exercises.parser.SymbolTable` once (cached).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from .parser import (
    DEFAULT_LIMITS,
    Domain,
    Limits,
    SymbolSpec,
    SymbolTable,
    make_table,
    variable,
)

__all__ = [
    "AnswerKind",
    "BooleanAnswer",
    "ChoiceAnswer",
    "EquationAnswer",
    "ExpressionAnswer",
    "FreeTextAnswer",
    "FunctionOfTAnswer",
    "MatrixAnswer",
    "MatrixPropertyAnswer",
    "NumberAnswer",
    "NumberSetAnswer",
    "PolynomialAnswer",
    "PropertyResult",
    "RationalFunctionAnswer",
    "SelfCheckAnswer",
    "TrueFalseAnswer",
    "absolute_floor",
    "compares_exactly",
    "match_sets",
    "pole_placement",
    "specs",
]


def specs(*items: str | SymbolSpec, domain: Domain = "complex",
          **domains: Domain) -> tuple[SymbolSpec, ...]:
    """Shorthand for a tuple of symbol specs.

    Parameters
    ----------
    *items : str or SymbolSpec
        ``"s"``, ``"t"``, ``"z"`` become :func:`~exercises.parser.variable`; other
        strings become symbols of ``domain`` (or of their entry in ``domains``); specs
        pass through.
    domain : {"complex", "real", "positive", "nonnegative", "integer"}
        Domain of the names not in ``domains``. The default assumes nothing (issue 18,
        item 6): with positive symbols ``sqrt(x^2) = x`` and ``(a^b)^c = a^(bc)`` hold, so
        an exercise says which of its symbols are physical magnitudes
        (``domain="positive"``) and which are gains or angles of either sign (``"real"``).
    **domains : str
        Domain per name, e.g. ``K="real"``.

    Returns
    -------
    tuple of SymbolSpec

    Examples
    --------
    >>> [(sp.name, sp.domain) for sp in specs("omega_n", "K", "s", domain="positive",
    ...                                       K="real")]
    [('omega_n', 'positive'), ('K', 'real'), ('s', 'complex')]
    """
    out: list[SymbolSpec] = []
    for it in items:
        if isinstance(it, SymbolSpec):
            out.append(it)
        elif it in domains:
            out.append(SymbolSpec(it, domain=domains[it]))
        elif it in ("s", "t", "z"):
            out.append(variable(it))
        else:
            out.append(SymbolSpec(it, domain=domain))
    return tuple(out)


def _as_specs(symbols: Iterable[SymbolSpec] | Mapping[str, SymbolSpec]) -> tuple[SymbolSpec, ...]:
    return tuple(symbols.values()) if isinstance(symbols, Mapping) else tuple(symbols)


@dataclass(frozen=True, kw_only=True)
class AnswerKind:
    """Options every kind has.

    Parameters
    ----------
    max_score : float
        Points for a fully correct answer.
    limits : Limits
        Parser limits.
    """

    max_score: float = 1.0
    limits: Limits = DEFAULT_LIMITS

    @property
    def table(self) -> SymbolTable:
        """Symbol table of the kind's symbols (empty for kinds without symbols)."""
        return make_table(_as_specs(getattr(self, "symbols", ())))


@dataclass(frozen=True, kw_only=True)
class NumberAnswer(AnswerKind):
    """A number (constant expressions like ``sqrt(2)/2`` or ``1/(2π)`` allowed).

    Parameters
    ----------
    rel_tol : float
        Accepted if ``|a - key| <= rel_tol |key| + floor``.
    abs_tol : float, optional
        An absolute floor for every key (an answer read to fixed decimals). Default: only
        the rounding floor ``zero_tol · |key|`` (``zero_tol`` itself for a key of 0), see
        :func:`absolute_floor`.
    zero_tol : float
        Tolerance of a zero key.
    unit : str, optional
        Shown beside the input; a trailing copy of it in the answer is ignored.
    """

    rel_tol: float = 1e-3
    abs_tol: float | None = None
    zero_tol: float = 1e-9
    unit: str | None = None


@dataclass(frozen=True, kw_only=True)
class ExpressionAnswer(AnswerKind):
    """An expression in declared symbols, graded by value at random points.

    Parameters
    ----------
    symbols : tuple of SymbolSpec
        What the student may use (the key may only use these names).
    rel_tol : float
        Pointwise relative tolerance of the numeric check.
    abs_tol : float, optional
        Absolute floor at every point; default ``zero_tol`` times the key's typical size
        over the sample points (``zero_tol`` for a key that is 0), see
        :func:`absolute_floor`.
    zero_tol : float
        Tolerance of a zero key.
    exact : bool, optional
        Compare exactly when answer and key are both exact rational functions (no decimal
        point, no float in the key): ``99999999/10^8`` is not ``99999998/99999999``. Default:
        when ``rel_tol`` is a rounding tolerance (``<= 1e-6``); an exercise that widens
        ``rel_tol`` accepts exact forms within it too (see :func:`compares_exactly`).
    points : int
        Sample points per round (up to three rounds while points are invalid).
    symbolic_timeout : float
        Seconds for the ``simplify`` fallback in the worker process.
    seed : int
        Seed of the sample points (grading is reproducible).
    """

    symbols: tuple[SymbolSpec, ...] = ()
    rel_tol: float = 1e-8
    abs_tol: float | None = None
    zero_tol: float = 1e-12
    exact: bool | None = None
    points: int = 6
    symbolic_timeout: float = 2.0
    seed: int = 20240601


@dataclass(frozen=True, kw_only=True)
class RationalFunctionAnswer(ExpressionAnswer):
    """A rational function of ``var`` (transfer function); any equivalent form."""

    var: str = "s"


@dataclass(frozen=True, kw_only=True)
class PolynomialAnswer(ExpressionAnswer):
    """A polynomial in ``var``.

    Parameters
    ----------
    var : str
        The polynomial's variable.
    up_to_factor : bool
        Accept a non-zero constant multiple (characteristic polynomials).
    """

    var: str = "s"
    up_to_factor: bool = False


@dataclass(frozen=True, kw_only=True)
class FunctionOfTAnswer(ExpressionAnswer):
    """A function of time ``var`` (``t`` is sampled in its spec's range, default 0.1…5)."""

    var: str = "t"


@dataclass(frozen=True, kw_only=True)
class EquationAnswer(ExpressionAnswer):
    """An equation; ``lhs - rhs`` must be the key's times a factor that is never zero.

    The rule: with ``E = lhs - rhs`` of the answer and ``E_k`` of the key, the answer is
    correct when ``E = f · E_k`` and ``f`` is

    * a non-zero finite constant (``2``, ``-1``, ``j``), decided numerically at random
      points (``E/E_k`` the same at all of them), or
    * a symbolic factor that is provably positive or provably negative for every value
      in the declared domains — a positive symbol (``L``, ``T_r``, ``m``), products,
      quotients and powers of them, sums of positive terms, ``exp`` of a real …: then
      ``f E_k = 0`` and ``E_k = 0`` have the same solutions. The factor is
      ``cancel(E/E_k)`` (``simplify`` if functions such as ``sin`` remain), its sign comes
      from sympy's assumptions over the symbols' domains, and the numeric ratio must agree
      (real, one sign at every sample point). This accepts the lecture's (15.4) form of
      (15.1) (divided by ``m L²``), (1.6) divided by ``T_11`` and (15.25) times ``T_r``.

    Both sides are compared through their numerators over a common denominator, so
    clearing a denominator is an equivalent form (``x y = 1`` for ``y = 1/x``,
    ``1/x + 1/y = 2`` for ``y = x/(2x - 1)``: the factor ``x`` vanishes only where the key
    is undefined). A key that is an identity (``0 = 0``) accepts identities only.

    Still incorrect: a factor that can vanish, be infinite or change sign on the domains
    (``s``, ``theta``, ``L - m``, ``cos(theta)``, a ``real`` symbol): it adds or removes
    solutions. A factor made only of such symbols' powers gets its own feedback (slip
    ``vanishing_factor``); anything else is an ordinary "incorrect". ``0 = 0`` is incorrect
    (slip ``trivial``).

    Parameters
    ----------
    allow_bare_expression : bool
        Read an answer without ``=`` as ``answer = 0``.
    """

    allow_bare_expression: bool = False


@dataclass(frozen=True, kw_only=True)
class NumberSetAnswer(AnswerKind):
    """A set (multiset) of numbers, e.g. poles: any order, complex allowed.

    Parameters
    ----------
    rel_tol : float
        A value matches if ``|a - k| <= rel_tol |k| + floor``.
    abs_tol : float, optional
        Absolute floor for every value; default ``zero_tol`` times the largest key value
        (``zero_tol`` if every key value is 0), see :func:`absolute_floor`.
    zero_tol : float
        Tolerance of a zero key value next to values of order one.
    partial_credit : bool
        Score the fraction of matched values.
    item_en, item_ja : str
        What a value is called in feedback ("pole"/"極").
    """

    rel_tol: float = 1e-3
    abs_tol: float | None = None
    zero_tol: float = 1e-6
    partial_credit: bool = True
    item_en: str = "pole"
    item_ja: str = "極"


@dataclass(frozen=True, kw_only=True)
class MatrixAnswer(AnswerKind):
    """A vector or matrix with numeric or symbolic entries, per-entry credit.

    Parameters
    ----------
    symbols : tuple of SymbolSpec
        Names allowed in entries.
    rel_tol : float
        Per-entry relative tolerance (numeric check at random points for symbolic entries).
    abs_tol : float, optional
        Absolute floor of every entry; default ``zero_tol`` times the key's largest entry
        (rounding noise in a zero entry is absorbed, a key of ``1e-19`` is not 0), see
        :func:`absolute_floor`.
    zero_tol : float
        Tolerance of a zero entry relative to the key's largest one.
    exact : bool, optional
        As for :class:`ExpressionAnswer`, per entry.
    orientation_matters : bool
        If False, a row vector is accepted for a column vector and vice versa.
    partial_credit : bool
        Score the fraction of correct entries.
    """

    symbols: tuple[SymbolSpec, ...] = ()
    rel_tol: float = 1e-6
    abs_tol: float | None = None
    zero_tol: float = 1e-9
    exact: bool | None = None
    orientation_matters: bool = False
    partial_credit: bool = True
    points: int = 6
    symbolic_timeout: float = 2.0
    seed: int = 20240601


@dataclass(frozen=True)
class PropertyResult:
    """What a property check says about a student's matrix.

    Parameters
    ----------
    ok : bool
        The property holds.
    feedback_en, feedback_ja : str
        Shown to the student (must not reveal the key).
    score : float, optional
        Fraction 0…1 for partial credit (default 1 if ok else 0).
    """

    ok: bool
    feedback_en: str = ""
    feedback_ja: str = ""
    score: float | None = None


@dataclass(frozen=True, kw_only=True)
class MatrixPropertyAnswer(AnswerKind):
    """A numeric matrix graded by a property (e.g. ``eig(A - B K)`` = required poles).

    Parameters
    ----------
    check : callable
        ``check(M: np.ndarray) -> bool | PropertyResult``.
    shape : (int, int), optional
        Required shape; the transposed shape is accepted for vectors unless
        ``orientation_matters``.
    orientation_matters : bool
        See ``shape``.
    """

    check: Callable[[np.ndarray], bool | PropertyResult] = field(
        default=lambda m: False, compare=False)
    shape: tuple[int, int] | None = None
    orientation_matters: bool = False


@dataclass(frozen=True, kw_only=True)
class TrueFalseAnswer(AnswerKind):
    """True/false: accepts true/false, yes/no, t/f, 1/0, 正/誤, はい/いいえ, ○/×."""


BooleanAnswer = TrueFalseAnswer


@dataclass(frozen=True, kw_only=True)
class ChoiceAnswer(AnswerKind):
    """One or several of the given choice ids (``"a"``, ``"b"`` …).

    Parameters
    ----------
    choices : tuple of str
        Valid ids.
    multiple : bool
        Several ids may be chosen (comma-separated).
    partial_credit : bool
        For ``multiple``: (right − wrong) / number of right ids, at least 0.
    """

    choices: tuple[str, ...] = ()
    multiple: bool = False
    partial_credit: bool = False


@dataclass(frozen=True, kw_only=True)
class FreeTextAnswer(AnswerKind):
    """Free text: stored, never auto-graded (verdict ``"pending"``)."""

    max_length: int = 5000


@dataclass(frozen=True, kw_only=True)
class SelfCheckAnswer(AnswerKind):
    """Self-check: verdict ``"self_check"``; the model answer is shown after an attempt.

    Worth no points (``max_score = 0``): the student judges it, so it never lowers a score.
    """

    max_score: float = 0.0
    max_length: int = 5000


# --------------------------------------------------------------------------------------------
# helpers for property checks
# --------------------------------------------------------------------------------------------


#: relative slack on a tolerance bound: |a − k| equal to the bound after binary rounding
#: (|1.05 − 1| = 0.05000000000000004 for 5 %) is inside it, as the written numbers say
TOLERANCE_SLACK = 1.0 + 1e-12


def absolute_floor(abs_tol: float | None, zero_tol: float, scale: float) -> float:
    """The absolute part of a tolerance: ``abs_tol`` if the exercise set one, else relative.

    A fixed floor beside a small key accepts ``0`` for ``1.6e-19`` or for ``1e-13 x``
    (issue 18, item 5). By default the floor is ``zero_tol`` times the key's size
    (``scale``: its magnitude, its largest entry, its typical value over the sample points),
    which absorbs rounding noise in a zero entry next to entries of order one, and is
    ``zero_tol`` itself when the whole key is 0.

    Parameters
    ----------
    abs_tol : float or None
        The exercise's absolute tolerance (None: not set).
    zero_tol : float
        Tolerance of a zero key, relative to the key's size otherwise.
    scale : float
        Size of the key (``>= 0``).

    Returns
    -------
    float

    Examples
    --------
    >>> absolute_floor(None, 1e-9, 1.6e-19) < 1e-27
    True
    >>> absolute_floor(None, 1e-9, 0.0), absolute_floor(1e-3, 1e-9, 5.0)
    (1e-09, 0.001)
    """
    if abs_tol is not None:
        return abs_tol
    return zero_tol * scale if scale > 0 else zero_tol


#: a relative tolerance up to this only absorbs the grader's own rounding
ROUNDING_TOLERANCE = 1e-6


def compares_exactly(kind: ExpressionAnswer | MatrixAnswer) -> bool:
    """Whether exact answers are compared exactly under ``kind`` (its ``exact`` option, by
    default: its ``rel_tol`` is only a rounding tolerance)."""
    return kind.exact if kind.exact is not None else kind.rel_tol <= ROUNDING_TOLERANCE


def match_sets(got: Sequence[complex], want: Sequence[complex], rel_tol: float,
               abs_tol: float) -> tuple[list[int], list[int]]:
    """Optimal one-to-one matching of two number sets within a tolerance.

    Parameters
    ----------
    got, want : sequence of complex
        Student's values and key values.
    rel_tol, abs_tol : float
        ``got[i]`` matches ``want[j]`` if ``|got[i] - want[j]| <= rel_tol |want[j]| + abs_tol``
        (an absolute tolerance: see :func:`absolute_floor`).

    Returns
    -------
    (unmatched_got, unmatched_want)
        Indices left without a partner.
    """
    g = np.asarray(got, dtype=complex)
    w = np.asarray(want, dtype=complex)
    if g.size == 0 or w.size == 0:
        return list(range(g.size)), list(range(w.size))
    dist = np.abs(g[:, None] - w[None, :])
    # the bound itself is inside: a few ulps of slack for binary rounding (1.05 vs 1 at 5 %)
    tol = (rel_tol * np.abs(w)[None, :] + abs_tol) * TOLERANCE_SLACK
    cost = np.where(dist <= tol, dist / np.maximum(tol, 1e-300), 1e6 + dist)
    rows, cols = linear_sum_assignment(cost)
    ok_g, ok_w = set(), set()
    for r, c in zip(rows, cols, strict=True):
        if dist[r, c] <= tol[0, c]:
            ok_g.add(int(r))
            ok_w.add(int(c))
    return ([i for i in range(g.size) if i not in ok_g],
            [j for j in range(w.size) if j not in ok_w])


def _fmt_c(z: complex) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-9 * max(1.0, abs(z.real)):
        return f"{z.real:.4g}"
    sign = "+" if z.imag >= 0 else "-"
    return f"{z.real:.4g} {sign} {abs(z.imag):.4g}j"


def pole_placement(A: np.ndarray, B: np.ndarray, poles: Sequence[complex],
                   tol: float = 1e-6) -> Callable[[np.ndarray], PropertyResult]:
    """Property check: the eigenvalues of ``A - B K`` are ``poles``.

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    poles : sequence of complex
        Required closed-loop poles (any order).
    tol : float
        Relative/absolute tolerance per pole.

    Returns
    -------
    callable
        ``check(K) -> PropertyResult`` for ``K`` of shape ``(m, n)``. Feedback names the
        closed-loop poles the student's own ``K`` gives, never the required ones.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    want = np.asarray(poles, dtype=complex)
    m, n = B.shape[1], A.shape[0]

    def check(K: np.ndarray) -> PropertyResult:
        K = np.asarray(K)
        if K.shape != (m, n):
            return PropertyResult(False, f"K must be {m}×{n}", f"K は {m}×{n} です")
        if np.iscomplexobj(K):
            if np.max(np.abs(K.imag)) > 1e-12:
                return PropertyResult(False, "K must be real", "K は実数です")
            K = K.real
        got = np.linalg.eigvals(A - B @ K.astype(float))
        bad_g, _ = match_sets(got, want, tol, tol)
        if not bad_g:
            return PropertyResult(True)
        shown = ", ".join(_fmt_c(z) for z in sorted(got, key=lambda z: (z.real, z.imag)))
        return PropertyResult(
            False, f"with your K the closed-loop poles are {shown}",
            f"この K では閉ループ極は {shown} です",
            score=1.0 - len(bad_g) / len(want))

    return check
