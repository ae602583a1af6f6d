"""What an exercise is: the lecture's 演習問題 as gradable parts with computed keys.

An :class:`Exercise` has parts; each :class:`Part` has an answer kind (from
:mod:`exercises.kinds`) and a ``key`` function that computes the key from the
lecture's own models (sympy for symbolic, numpy for numeric) for a student's variant.
Numeric exercises draw per-student values (``variant``), seeded by student and exercise,
and the key is recomputed for them.
"""

from __future__ import annotations

import dataclasses
import hashlib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sims.params import Text

from ..grading import GradeResult, grade
from ..kinds import AnswerKind
from .equations import CitedEquation

Variant = Mapping[str, float]


@dataclass(frozen=True)
class KnownSlip:
    """A wrong answer worth its own feedback: a printed typo a student may copy, a classic
    misconception.

    When an answer is not correct but *would* be graded correct against ``form``, the
    grade keeps its verdict and score and gets ``feedback`` instead of a plain
    "incorrect" (and ``details["slip"] = id``). The feedback must say what is wrong with
    the form without giving the key.

    Parameters
    ----------
    id : str
        Slip id in the grade's details (``"printed_typo"``).
    form : callable
        ``form(variant) -> Any``: the wrong answer, in the same form as the part's key.
    feedback : Text
        What the student is told (ja/en; ``$...$`` TeX allowed).
    """

    id: str
    form: Callable[[Variant], Any]
    feedback: Text


@dataclass(frozen=True)
class Part:
    """One answer box of an exercise.

    Parameters
    ----------
    id : str
        Part id within the exercise (``"a"``, ``"1"``); the wire uses it as the key of
        ``answers``.
    prompt : Text
        What this part asks, ja/en; TeX between ``$...$``; ``{name}`` placeholders are
        filled from the variant.
    kind : AnswerKind
        How the answer is parsed and compared (symbols and their domains included).
    key : callable
        ``key(variant) -> Any``: the key (sympy expression, number, array, bool, choice)
        computed by code from the lecture's formulas.
    appendix : str
        What appendix A gives for this part (quoted, for the test that checks the key
        against it), e.g. ``"0.00171 mm"``; empty if the appendix is silent.
    model_answer : Text, optional
        Shown after an attempt for self-check and free-text parts (a worked answer).
    known_slips : tuple of KnownSlip
        Wrong answers that get their own feedback (e.g. the lecture's printed typo).
    """

    id: str
    prompt: Text
    kind: AnswerKind
    key: Callable[[Variant], Any]
    appendix: str = ""
    model_answer: Text | None = None
    known_slips: tuple[KnownSlip, ...] = ()


PAPERS: tuple[str, ...] = ("parallel", "smc")
"""The papers an exercise may belong to instead of a chapter, in listing order: ``parallel``
is seed 000 (parallel rotary inverted pendulum), ``smc`` seed 001 (sliding-mode control of
a rotary inverted pendulum); their scenarios are ``parallel-*`` and ``smc-*``."""


@dataclass(frozen=True)
class Exercise:
    """One lecture exercise ``ex{chapter}.{number}``, or a paper's ``ex-{paper}.{number}``.

    Parameters
    ----------
    chapter : int or None
        The lecture chapter; None for a paper's exercise (then ``paper`` is set).
    number : int
    title, statement : Text
        Statement in Japanese (lecture wording) and English, TeX between ``$...$``;
        ``{name}`` placeholders are filled from the variant.
    parts : tuple of Part
    source : str
        Where it is in the lecture (``"ch. 7.6, exercise 4"``) and the appendix (``"A.7"``).
    variants : callable, optional
        ``variants(rng) -> dict`` of per-student numbers; None for a fixed exercise.
    lecture_variant : dict
        The lecture's own numbers (what appendix A answers).
    equations : tuple of CitedEquation
        The lecture equations the statement cites and gives (never the ones it asks for),
        shown under the statement (:func:`exercises.bank.equations.cite`).
    scenarios : tuple of str
        Ids of the simulation scenarios that show what the exercise is about (``fig3.4``);
        empty: every scenario of the chapter, or of the paper (ids ``{paper}-…``)
        (``app.services.exercises`` resolves them).
    paper : str, optional
        One of :data:`PAPERS` for an exercise on a paper (``chapter`` None): its
        ``lecture_variant`` holds the paper's numbers.
    """

    chapter: int | None
    number: int
    title: Text
    statement: Text
    parts: tuple[Part, ...]
    source: str
    variants: Callable[[np.random.Generator], dict[str, float]] | None = None
    lecture_variant: dict[str, float] = field(default_factory=dict)
    equations: tuple[CitedEquation, ...] = ()
    scenarios: tuple[str, ...] = ()
    paper: str | None = None

    def __post_init__(self) -> None:
        if (self.chapter is None) == (self.paper is None):
            raise ValueError("an exercise has a chapter or a paper, not both or neither")
        if self.paper is not None and self.paper not in PAPERS:
            raise ValueError(f"unknown paper {self.paper!r} (papers: {', '.join(PAPERS)})")

    @property
    def id(self) -> str:
        if self.paper is not None:
            return f"ex-{self.paper}.{self.number}"
        return f"ex{self.chapter}.{self.number}"

    @property
    def sort_key(self) -> tuple[int, int, int]:
        """Chapters by number, then the papers in the order of :data:`PAPERS`."""
        if self.paper is not None:
            return (1, PAPERS.index(self.paper), self.number)
        return (0, int(self.chapter or 0), self.number)

    def variant_for(self, student: str | None) -> dict[str, float]:
        """The student's numbers, seeded by student and exercise (the lecture's if None)."""
        if self.variants is None or student is None:
            return dict(self.lecture_variant)
        return self.variants(np.random.default_rng(variant_seed(student, self.id)))

    def part(self, part_id: str) -> Part:
        for p in self.parts:
            if p.id == part_id:
                return p
        raise KeyError(part_id)

    def render(self, variant: Variant) -> dict[str, Any]:
        """Statement and parts for a student: never contains a key."""
        out: dict[str, Any] = {
            "id": self.id, "chapter": self.chapter, "number": self.number,
            "title": self.title.to_dict(), "source": self.source,
            "statement": _fill(self.statement, variant),
            "variant": dict(variant),
            "parts": [_render_part(p, variant) for p in self.parts],
        }
        if self.paper is not None:  # a chapter's exercise keeps the fields it always had
            out["paper"] = self.paper
        return out

    def grade(self, part_id: str, answer: str, variant: Variant) -> GradeResult:
        """Grade one part's answer against the key computed for ``variant``."""
        part = self.part(part_id)
        result = grade(answer, part.kind, part.key(variant))
        if result.verdict not in ("incorrect", "partial"):
            return result
        for slip in part.known_slips:
            if grade(answer, part.kind, slip.form(variant)).verdict == "correct":
                return dataclasses.replace(
                    result, feedback_en=slip.feedback.en, feedback_ja=slip.feedback.ja,
                    details={**result.details, "slip": slip.id})
        return result


def _render_part(part: Part, variant: Variant) -> dict[str, Any]:
    out: dict[str, Any] = {"id": part.id, "prompt": _fill(part.prompt, variant),
                           "kind": type(part.kind).__name__,
                           "max_score": part.kind.max_score}
    choices = getattr(part.kind, "choices", None)
    if choices:  # the options of a choice part are part of the question, not the key
        out["choices"] = list(choices)
        out["multiple"] = bool(getattr(part.kind, "multiple", False))
    return out


def variant_seed(student: str, exercise_id: str) -> int:
    """Stable seed from student and exercise (the same variant on every login)."""
    digest = hashlib.sha256(f"{student}|{exercise_id}".encode()).digest()
    return int.from_bytes(digest[:8], "little")


def _fill(text: Text, variant: Variant) -> dict[str, str]:
    """Fill ``{name}`` placeholders; a TeX group such as ``\\frac{k}{Ts+1}`` or ``x_{k}``
    is left alone (a brace right after a letter, ``\\``, ``^``, ``_`` or ``}``)."""

    def fmt(s: str) -> str:
        out = s
        for k, v in variant.items():
            value = f"{v:g}" if isinstance(v, float) else str(v)
            pattern = r"(?<![A-Za-z\\^_}])\{" + re.escape(k) + r"\}"
            out = re.sub(pattern, value.replace("\\", "\\\\"), out)
        return out

    return {"ja": fmt(text.ja), "en": fmt(text.en)}
