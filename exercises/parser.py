"""Safe parser of students' answers: text → small AST → explicitly constructed sympy objects.

Nothing a student types reaches ``eval``, ``exec``, ``sympify`` or ``parse_expr``. The text is
normalized character by character (positions are kept), cut into tokens by a tokenizer that
knows only numbers, names and the operators ``+ - * / ^ ( ) [ ] { } , ; = ± √``, parsed by a
recursive-descent parser into the node classes below, checked against the :class:`Limits`
while the tree is built, and only then turned into sympy objects with ``sympy.Add``,
``sympy.Mul``, ``sympy.Pow``, ``sympy.Symbol``, ``sympy.Integer``, ``sympy.Float`` and a
whitelist of functions.

What students may type
----------------------
* Powers ``^`` and ``**``; Unicode superscripts (``ω_n²``, ``s⁻¹``); subscripts with ``_``
  or Unicode subscript digits/letters (``μ₁`` = ``mu_1``, ``ωₙ`` = ``omega_n``).
* Implicit multiplication: ``2s``, ``2 omega_n``, ``s(s+1)``, ``(s+1)(s+2)``, ``2π``.
  **It binds tighter than** ``*`` **and** ``/``: ``1/2s`` is ``1/(2 s)`` and ``K/s(s+1)`` is
  ``K/(s (s+1))`` (the usual reading in control-engineering texts). The TeX preview shows the
  reading, so a student can check it.
* Names must be declared by the caller (:class:`SymbolSpec`). Each symbol has a canonical
  ASCII name (``omega_n``) and aliases; with ``auto_aliases`` the usual spellings are added:
  Unicode/spelled Greek (``ω_n``, ``omega_n``), without the underscore (``ωn``, ``omegan``),
  ``w`` for omega (``wn``, ``w_n``), ``eps``/``varepsilon`` for epsilon (``eps``,
  ``eps_1``). An auto alias that collides with another declared name is dropped.
* A name that is not declared is split into declared names, longest match first with
  backtracking (``wnT`` → ``omega_n T``, ``ζωn`` → ``zeta omega_n``); split parts may be
  declared names/aliases, ``pi``/``π`` and, as the last part only, a function followed by
  ``(`` (``ksin(t)``). The single letters ``e``, ``i``, ``j`` are never split parts.
* Constants ``pi``/``π``; ``e`` (Euler's number unless ``e`` is declared); ``j``/``i``
  (imaginary unit unless declared). ``2e-3`` is a number, ``2e`` is ``2·e``.
* Functions (parentheses required): ``sqrt exp sin cos tan atan asin acos sinh cosh tanh
  log ln abs`` (``log`` is the natural logarithm), and the prefix ``√``.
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
"""

from __future__ import annotations

import cmath
import difflib
import functools
import math
import re
import unicodedata
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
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
    "sqrt": "sqrt", "exp": "exp", "sin": "sin", "cos": "cos", "tan": "tan", "atan": "atan",
    "arctan": "atan", "asin": "asin", "arcsin": "asin", "acos": "acos", "arccos": "acos",
    "sinh": "sinh", "cosh": "cosh", "tanh": "tanh", "log": "log", "ln": "log", "abs": "abs",
}  # fmt: skip
"""Function names a student may type → canonical function."""

_SYMPY_FUNCS: dict[str, type[sympy.Function] | object] = {
    "sqrt": sympy.sqrt, "exp": sympy.exp, "sin": sympy.sin, "cos": sympy.cos,
    "tan": sympy.tan, "atan": sympy.atan, "asin": sympy.asin, "acos": sympy.acos,
    "sinh": sympy.sinh, "cosh": sympy.cosh, "tanh": sympy.tanh, "log": sympy.log,
    "abs": sympy.Abs,
}  # fmt: skip

_TEX_FUNCS: dict[str, str] = {
    "exp": r"\exp", "sin": r"\sin", "cos": r"\cos", "tan": r"\tan", "atan": r"\arctan",
    "asin": r"\arcsin", "acos": r"\arccos", "sinh": r"\sinh", "cosh": r"\cosh",
    "tanh": r"\tanh", "log": r"\ln",
}  # fmt: skip

_CMATH_FUNCS: dict[str, Callable[[complex], complex]] = {
    "sqrt": cmath.sqrt, "exp": cmath.exp, "sin": cmath.sin, "cos": cmath.cos,
    "tan": cmath.tan, "atan": cmath.atan, "asin": cmath.asin, "acos": cmath.acos,
    "sinh": cmath.sinh, "cosh": cmath.cosh, "tanh": cmath.tanh, "log": cmath.log,
    "abs": lambda z: complex(abs(z)),
}  # constant folding in floats, only to check the limits before sympy computes anything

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
    """Resource limits of one parse; everything above them is rejected before sympy runs.

    Parameters
    ----------
    max_length : int
        Characters of the raw answer.
    max_tokens : int
        Tokens after splitting names.
    max_depth : int
        Nesting of parentheses, brackets, unary signs and powers.
    max_int_digits : int
        Digits of an integer literal (12 → magnitude below 10^12).
    max_exponent : float
        Largest ``|exponent|`` of a power whose exponent is a constant.
    max_power_tower : int
        Powers nested in exponents are rejected from this height on (``a^b^c`` has height
        2 and is allowed, ``a^b^c^d`` has 3).
    max_power_product : float
        Product of constant exponents of powers nested in bases (``(s^10)^10`` is 100).
    max_constant : float
        Largest magnitude of a constant power (``10^400`` is rejected).
    max_matrix : int
        Rows and columns of a vector/matrix.
    max_list : int
        Items of a top-level list, after each ``±`` has doubled its item (``1 ± 2`` is two).
    """

    max_length: int = 2000
    max_tokens: int = 500
    max_depth: int = 50
    max_int_digits: int = 12
    max_exponent: float = 100.0
    max_power_tower: int = 3
    max_power_product: float = 1000.0
    max_constant: float = 1e300
    max_matrix: int = 10
    max_list: int = 50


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
    domain : {"positive", "nonnegative", "real", "complex", "integer"}
        Sympy assumptions and where numeric checks sample the symbol.
    tex : str, optional
        TeX of the symbol; default ``sympy.latex(Symbol(name))`` (``\\omega_{n}``).
    sample : (float, float), optional
        Sampling range for numeric checks; default by domain.
    auto_aliases : bool
        Add the usual Greek/underscore spellings (see the module docstring).
    """

    name: str
    aliases: tuple[str, ...] = ()
    domain: Domain = "positive"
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
        return SymbolSpec(name, aliases, domain="complex")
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

    def split(self, text: str, max_parts: int) -> list[tuple[int, str, str, str]] | None:
        """Split an undeclared name into declared names, longest first, with backtracking.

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
                if hit is None and j == n and piece in FUNCTIONS:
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
            for c in f"^({run})":
                out.append(c)
                pos.append(i)
            i = j
            continue
        if ch in _SUBSCRIPTS:
            j = i
            while j < n and text[j] in _SUBSCRIPTS:
                j += 1
            run = "".join(_SUBSCRIPTS[c] for c in text[i:j])
            if not out or out[-1] != "_":
                run = "_" + run
            for c in run:
                out.append(c)
                pos.append(i)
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
    """One token: ``kind`` in {num, sym, const, func, op, end}, its value and source span."""

    kind: str
    value: str
    pos: int
    text: str
    space_before: bool = False


_NUM_RE = re.compile(r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_NAME_RE = re.compile(r"[^\W\d]\w*")
_OPS2 = {"**": "^"}
_OPS1 = set("+-*/^()[]{},;=±√")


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
            push(Token("num", s, at(i), text[at(i):at(m.end() - 1) + 1], space))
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
            push(Token("op", _OPS2[two], at(i), two, space))
            i += 2
            space = False
            continue
        if ch in _OPS1:
            push(Token("op", ch, at(i), ch, space))
            i += 1
            space = False
            continue
        raise ParseError(f"unexpected character {text[at(i)]!r}", at(i),
                         f"使えない文字 {text[at(i)]!r} があります")
    tokens.append(Token("end", "", len(text), "", space))
    return tokens


def _push_name(name: str, i: int, norm: str, at: Callable[[int], int], table: SymbolTable,
               limits: Limits, push: Callable[[Token], None], space: bool) -> None:
    p0 = at(i)
    hit = table.resolve(name)
    if hit is not None:
        push(Token(hit[0], hit[1], p0, name, space))
        return
    # no part limit below the name's length: push() enforces max_tokens and says "too long";
    # a name of declared letters cut off at max_tokens parts would be called "unknown"
    parts = table.split(name, len(name)) if len(name) <= 200 else None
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
        rest = norm[i + len(name):].lstrip(" ")
        if rest.startswith("(") and name not in table.alias:
            funcs = ", ".join(sorted(set(FUNCTIONS)))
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
        push(Token(kind, value, at(i + off), piece, space if k == 0 else False))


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
    """A whitelisted function of one argument."""

    func: str
    arg: Node
    text: str = ""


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


# --------------------------------------------------------------------------------------------
# Parser
# --------------------------------------------------------------------------------------------

_ATOM_START_KINDS = {"num", "sym", "const", "func"}


class _Parser:
    def __init__(self, tokens: list[Token], limits: Limits) -> None:
        self.toks = tokens
        self.i = 0
        self.limits = limits
        self.depth = 0
        self.space_stop: list[bool] = [False]
        self.info: dict[int, _Info] = {}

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

    def inf(self, node: Node) -> _Info:
        return self.info.get(id(node), _Info(None, 0, 1.0))

    def keep(self, node: Node, info: _Info) -> Node:
        self.info[id(node)] = info
        self._nodes_alive = getattr(self, "_nodes_alive", [])
        self._nodes_alive.append(node)  # keep ids unique while parsing
        return node

    def at_boundary(self) -> bool:
        """In a space-separated matrix row: does the current token start a new entry?"""
        if not self.space_stop[-1]:
            return False
        t = self.tok
        if not t.space_before:
            return False
        if t.kind in _ATOM_START_KINDS or (t.kind == "op" and t.value in "([√"):
            return True
        if t.kind == "op" and t.value in "+-":
            nxt = self.peek()
            return not nxt.space_before and nxt.kind != "end"
        return False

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
            left = self.mk_bin(op.value, left, right, op.pos)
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
                                   inf.pprod))
        return otherwise()

    def starts_atom(self) -> bool:
        t = self.tok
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
        base = self.parse_atom()
        if self.is_op("^"):
            op = self.advance()
            self.enter(op.pos)
            exp = self.parse_exponent()
            self.leave()
            return self.mk_bin("^", base, exp, op.pos)
        return base

    def parse_exponent(self) -> Node:
        return self.parse_signed(self.parse_exponent, self.parse_power)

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
            if not self.is_op("("):
                raise ParseError(f"function {t.text!r} needs parentheses: {t.text}(…)", t.pos,
                                 f"関数 {t.text!r} には括弧が必要です: {t.text}(…)")
            self.enter(t.pos)
            self.advance()
            self.space_stop.append(False)
            arg = self.parse_sum()
            if self.is_op(","):
                raise ParseError(f"function {t.text!r} takes one argument", self.tok.pos,
                                 f"関数 {t.text!r} の引数は一つです")
            self.expect(")")
            self.space_stop.pop()
            self.leave()
            return self.mk_call(t.value, arg, t.pos, t.text)
        if t.kind == "op" and t.value == "√":
            self.advance()
            self.enter(t.pos)
            arg = self.parse_atom()
            self.leave()
            if isinstance(arg, Group):
                arg = arg.inner
            return self.mk_call("sqrt", arg, t.pos, "√")
        if t.kind == "op" and t.value == "(":
            self.advance()
            self.enter(t.pos)
            self.space_stop.append(False)
            if self.is_op(")"):
                raise ParseError("empty parentheses", t.pos, "括弧の中が空です")
            inner = self.parse_sum()
            if self.is_op(","):
                raise ParseError("',' inside parentheses: use [ ] for vectors", self.tok.pos,
                                 "括弧の中に ',' があります。ベクトルは [ ] で書いてください")
            self.expect(")")
            self.space_stop.pop()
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
        self.space_stop.pop()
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
    def mk_num(self, t: Token) -> Node:
        s = t.value
        if re.fullmatch(r"[0-9]+", s):
            digits = s.lstrip("0") or "0"
            if len(digits) > self.limits.max_int_digits:
                raise ParseError(
                    f"number too large (at most {self.limits.max_int_digits} digits)", t.pos,
                    f"数が大きすぎます（{self.limits.max_int_digits} 桁まで）")
            v = int(digits)
            return self.keep(Num(t.pos, v, s), _Info(complex(v), 0, 1.0))
        mant, _, ex = s.lower().partition("e")
        if ex and abs(int(ex)) > 100:
            raise ParseError("exponent of the number too large (|exponent| ≤ 100)", t.pos,
                             "数の指数が大きすぎます（絶対値 100 まで）")
        if len(mant.replace(".", "").lstrip("0")) > 20:
            raise ParseError("too many digits", t.pos, "桁数が多すぎます")
        fv = float(s)  # s matched _NUM_RE: digits, '.', 'e', sign only
        return self.keep(Num(t.pos, fv, s), _Info(complex(fv), 0, 1.0))

    def mk_call(self, func: str, arg: Node, pos: int, text: str) -> Node:
        ai = self.inf(arg)
        const = None
        if ai.const is not None and func in _CMATH_FUNCS:
            try:
                const = complex(_CMATH_FUNCS[func](ai.const))
            except (OverflowError, ZeroDivisionError, ValueError):
                raise ParseError("number too large", pos, "数が大きすぎます") from None
        return self.keep(Call(pos, func, arg, text), _Info(const, ai.tower, ai.pprod))

    def mk_bin(self, op: str, a: Node, b: Node, pos: int, implicit: bool = False) -> Node:
        ia, ib = self.inf(a), self.inf(b)
        if isinstance(a, MatrixLit) or isinstance(b, MatrixLit):
            bad = a if isinstance(a, MatrixLit) else b
            raise ParseError("a vector or matrix must be the whole answer", bad.pos,
                             "ベクトル・行列は解答全体として書いてください")
        const: complex | None = None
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
                    raise ParseError(f"exponent too large (|exponent| ≤ {lim.max_exponent:g})",
                                     pos, f"指数が大きすぎます（絶対値 {lim.max_exponent:g} まで）")
                pprod = ia.pprod * max(1.0, abs(ib.const))
                if pprod > lim.max_power_product:
                    raise ParseError("powers of powers too large (like (s^100)^100)", pos,
                                     "累乗の累乗が大きすぎます（(s^100)^100 のような形）")
                if ia.const is not None:
                    try:
                        const = complex(ia.const) ** ib.const
                    except ZeroDivisionError:
                        const = None
                    except OverflowError:
                        raise ParseError("number too large", pos, "数が大きすぎます") from None
                    if const is not None and (not math.isfinite(abs(const))
                                              or abs(const) > lim.max_constant):
                        raise ParseError("number too large", pos, "数が大きすぎます")
            elif ia.const is not None and abs(ia.const) > 1.0:
                pass  # constant base, symbolic exponent: nothing is computed at parse time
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
            except (OverflowError, ZeroDivisionError):
                const = None
        return self.keep(BinOp(pos, op, a, b, implicit), _Info(const, tower, pprod))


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
            stack.append(n.arg)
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


def _build_scalar(node: Node, table: SymbolTable) -> sympy.Expr:
    if isinstance(node, Num):
        if isinstance(node.value, int):
            return sympy.Integer(node.value)
        return sympy.Float(node.value)
    if isinstance(node, Sym):
        return table.symbols[node.name]
    if isinstance(node, Const):
        return _CONSTS[node.name]
    if isinstance(node, Group):
        return _build_scalar(node.inner, table)
    if isinstance(node, Neg):
        return sympy.Mul(sympy.Integer(-1), _build_scalar(node.operand, table))
    if isinstance(node, Call):
        arg = _build_scalar(node.arg, table)
        fn = _SYMPY_FUNCS[node.func]
        return fn(arg)  # type: ignore[operator]
    if isinstance(node, BinOp):
        a = _build_scalar(node.left, table)
        b = _build_scalar(node.right, table)
        if node.op == "+":
            return sympy.Add(a, b)
        if node.op == "-":
            return sympy.Add(a, sympy.Mul(sympy.Integer(-1), b))
        if node.op == "*":
            return sympy.Mul(a, b)
        if node.op == "/":
            return sympy.Mul(a, sympy.Pow(b, sympy.Integer(-1)))
        if node.op == "^":
            return sympy.Pow(a, b)
        raise ParseError("'±' is allowed only in a list of values", node.pos,
                         "'±' は値の並びでのみ使えます")
    raise ParseError("a vector or matrix must be the whole answer", node.pos,
                     "ベクトル・行列は解答全体として書いてください")


def _expand_pm(node: Node, table: SymbolTable) -> list[sympy.Expr]:
    if isinstance(node, BinOp) and node.op == "±":
        lefts = _expand_pm(node.left, table)
        b = _build_scalar(node.right, table)
        return [x for a in lefts for x in (sympy.Add(a, b), sympy.Add(a, -b))]
    return [_build_scalar(node, table)]


def _check_finite(expr: sympy.Basic, pos: int) -> None:
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ParseError("undefined value (division by zero?)", pos,
                         "値が定義されません（0 での割り算など）")


def build(node: Node, table: SymbolTable) -> tuple[str, Value]:
    """Turn an AST into sympy objects.

    Parameters
    ----------
    node : Node
        From :func:`parse_ast`.
    table : SymbolTable
        The declared symbols.

    Returns
    -------
    (shape, value)
        ``("scalar", Expr)``, ``("matrix", ImmutableMatrix)``, ``("equation", (lhs, rhs))``
        or ``("list", tuple of Expr)``.
    """
    core, negative = node, False
    while isinstance(core, Neg):  # -[a, b] (A.7's notation): the negated matrix
        core, negative = core.operand, not negative
    if isinstance(core, MatrixLit):
        rows = [[_build_scalar(e, table) for e in r] for r in core.rows]
        if negative:
            rows = [[sympy.Mul(sympy.Integer(-1), e) for e in r] for r in rows]
        mat = sympy.ImmutableMatrix(rows)
        _check_finite(mat, core.pos)
        return "matrix", mat
    if isinstance(node, Equation):
        lhs, rhs = _build_scalar(node.lhs, table), _build_scalar(node.rhs, table)
        _check_finite(lhs, node.lhs.pos)
        _check_finite(rhs, node.rhs.pos)
        return "equation", (lhs, rhs)
    if isinstance(node, ListLit) or (isinstance(node, BinOp) and node.op == "±"):
        items_n = node.items if isinstance(node, ListLit) else (node,)
        items: list[sympy.Expr] = []
        for it in items_n:
            vals = _expand_pm(it, table)
            for v in vals:
                _check_finite(v, it.pos)
            items.extend(vals)
        return "list", tuple(items)
    expr = _build_scalar(node, table)
    _check_finite(expr, node.pos)
    return "scalar", expr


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
    """

    text: str
    node: Node
    shape: str
    value: Value
    table: SymbolTable = field(repr=False)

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
    if not isinstance(text, str):
        raise ParseError("answer must be text", -1, "解答は文字列である必要があります")
    if len(text) > limits.max_length:
        raise ParseError(f"answer too long (at most {limits.max_length} characters)",
                         limits.max_length, f"解答が長すぎます（{limits.max_length} 文字まで）")
    table = make_table(symbols)
    tokens = _tokenize(text, table, limits)
    node = _Parser(tokens, limits).parse_top()
    return node, table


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
    """
    node, table = parse_ast(text, symbols, limits)
    shape, value = build(node, table)
    return Parsed(text, node, shape, value, table)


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
        arg = _tex(_strip(node.arg), table)
        if node.func == "sqrt":
            return rf"\sqrt{{{arg}}}"
        if node.func == "abs":
            return rf"\left|{arg}\right|"
        name = r"\log" if node.text == "log" else _TEX_FUNCS[node.func]
        return rf"{name}\left({arg}\right)"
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
