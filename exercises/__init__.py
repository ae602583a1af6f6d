"""Exercise autograder core: safe answer parser, answer kinds and grading.

Typical use::

    from exercises import RationalFunctionAnswer, grade, specs
    import sympy as sp

    wn, z, s = sp.symbols("omega_n zeta s")
    # declare what the symbols are: the default (complex) assumes nothing
    kind = RationalFunctionAnswer(symbols=specs("omega_n", "zeta", "s", domain="positive"))
    r = grade("wn^2/(s^2+2 zeta wn s+wn^2)", kind, wn**2 / (s**2 + 2*z*wn*s + wn**2))
    r.verdict  # "correct"

Student text is parsed by :mod:`exercises.parser` (tokenizer + recursive descent into
its own AST, sympy objects built explicitly); it is never passed to ``eval``/``sympify``.
"""

from .grading import GradeResult, grade, preview
from .kinds import (
    AnswerKind,
    BooleanAnswer,
    ChoiceAnswer,
    EquationAnswer,
    ExpressionAnswer,
    FreeTextAnswer,
    FunctionOfTAnswer,
    MatrixAnswer,
    MatrixPropertyAnswer,
    NumberAnswer,
    NumberSetAnswer,
    PolynomialAnswer,
    PropertyResult,
    RationalFunctionAnswer,
    SelfCheckAnswer,
    TrueFalseAnswer,
    match_sets,
    pole_placement,
    specs,
)
from .parser import (
    DEFAULT_LIMITS,
    Limits,
    Parsed,
    ParseError,
    SymbolSpec,
    SymbolTable,
    make_table,
    parse,
    parse_ast,
    to_tex,
    variable,
)

__all__ = [
    "DEFAULT_LIMITS",
    "AnswerKind",
    "BooleanAnswer",
    "ChoiceAnswer",
    "EquationAnswer",
    "ExpressionAnswer",
    "FreeTextAnswer",
    "FunctionOfTAnswer",
    "GradeResult",
    "Limits",
    "MatrixAnswer",
    "MatrixPropertyAnswer",
    "NumberAnswer",
    "NumberSetAnswer",
    "ParseError",
    "Parsed",
    "PolynomialAnswer",
    "PropertyResult",
    "RationalFunctionAnswer",
    "SelfCheckAnswer",
    "SymbolSpec",
    "SymbolTable",
    "TrueFalseAnswer",
    "grade",
    "make_table",
    "match_sets",
    "parse",
    "parse_ast",
    "pole_placement",
    "preview",
    "specs",
    "to_tex",
    "variable",
]
