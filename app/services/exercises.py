"""Exercises for students: variants, attempts, grading, model-answer policy, gradebook.

Every submitted answer is stored (verdict ``"received"``) *before* it is graded; each part
is then graded (and each previewed) in a worker process of
:class:`~app.services.grading_worker.GradingPool`, with a hard time limit per part and a
fair share per user, and the row is updated. A part not checked within the limit gets
verdict ``"unverified"`` ("could not be checked"); if grading raises, the row keeps the raw
input with verdict ``"error"`` and ``python -m app.cli regrade`` grades it later.

What reaches a student never contains a key: statements come from ``Exercise.render``,
results carry the student's own canonical form and feedback, and model answers appear only
when :class:`Policy` allows (self-check parts: after an attempt at that part). When all of
an exercise's model answers are first sent to a student, that moment is stored
(:class:`~app.db.ModelAnswerView`); later attempts are marked ``after_answers`` and, unless
the course scores them, stored unscored. Instructors see only the courses they teach.
"""

from __future__ import annotations

import asyncio
import csv
import io
import logging
import secrets
import threading
from collections import Counter, defaultdict
from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import numpy as np
import sympy
from sqlalchemy import case, func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from exercises import bank
from exercises.bank import Exercise, variant_seed
from exercises.grading import GradeResult
from exercises.kinds import FreeTextAnswer, SelfCheckAnswer
from sims import list_scenarios

from ..db import (
    ANSWER_MODES,
    Attempt,
    Course,
    Database,
    Enrolment,
    ExercisePolicy,
    ManualGrade,
    ModelAnswerView,
    User,
    aware,
    utcnow,
)
from . import grading_worker
from .accounts import CurrentUser

log = logging.getLogger(__name__)

ANSWER_MAX_CHARS = 5000
"""Longest answer to one part (free text included); the schema refuses longer ones."""
DEFAULT_SHOW_AFTER = 3
DEFAULT_MODE = "closed"
GRADE_TIMEOUT = 10.0
"""Default hard time limit of grading or previewing one part, in seconds (the app passes
``Settings.grade_timeout``)."""
# one process checks "is the exercise still open for this student?" and stores the attempt
# under this lock, so two quick submissions cannot both take the last attempt (SQLite
# does not lock the rows it reads; PostgreSQL: see store_received)
_RECEIVE_LOCK = threading.Lock()

ERROR_EN = "grading failed; your answer is saved and will be graded again"
ERROR_JA = "採点中にエラーが発生しました。解答は保存されており、後で再採点されます"


class ExerciseError(Exception):
    """A refused request; ``status`` is the HTTP status, ``detail`` the body's ``detail``
    (``message`` unless given, e.g. ``{"message", "message_ja", "reason"}``)."""

    def __init__(self, status: int, message: str, detail: Any = None):
        super().__init__(message)
        self.status = status
        self.message = message
        self.detail = message if detail is None else detail


# --------------------------------------------------------------------------------------------
# bank access (tests monkeypatch these)
# --------------------------------------------------------------------------------------------


def all_exercises() -> list[Exercise]:
    """Every exercise of the bank, by chapter and number, then the papers'."""
    return bank.list_exercises()


def find_exercise(exercise_id: str) -> Exercise | None:
    try:
        return bank.get_exercise(exercise_id)
    except KeyError:
        return None


def grade_answer(ex: Exercise, part_id: str, text: str,
                 variant: Mapping[str, Any]) -> GradeResult:
    """Grade one part (runs in the grading thread pool)."""
    return ex.grade(part_id, text, variant)


def key_tex(key: Any) -> str:
    """TeX of a key (for the model answer)."""
    if key is None:
        return ""
    if isinstance(key, bool):
        return r"\text{true}" if key else r"\text{false}"
    if isinstance(key, sympy.Basic):
        return sympy.latex(key)
    if isinstance(key, np.ndarray):
        return sympy.latex(sympy.Matrix(key.tolist()))
    if isinstance(key, tuple | list):
        return ", ".join(key_tex(k) for k in key)
    return str(key)


def model_answer(ex: Exercise, part_id: str, variant: Mapping[str, Any]) -> dict[str, Any]:
    """``{"tex": key TeX, "text": worked answer ja/en or None}`` of one part."""
    part = ex.part(part_id)
    try:
        tex = key_tex(part.key(variant))
    except Exception:  # noqa: BLE001 - a key that cannot be computed shows no TeX
        log.exception("key of %s/%s failed", ex.id, part_id)
        tex = ""
    text = part.model_answer.to_dict() if part.model_answer is not None else None
    return {"tex": tex, "text": text}


def related_scenarios(ex: Exercise) -> list[dict[str, Any]]:
    """The scenarios an exercise links to: its own list, else every scenario of its chapter
    (a paper's exercise: every scenario of its paper, the ids ``{paper}-…``).

    Each is ``{"id", "chapter", "figures", "title"}`` (the fields of ``GET /api/scenarios``
    a link needs); an id the registry does not know is left out.
    """
    scenarios = list_scenarios()
    by_id = {sc.id: sc for sc in scenarios}
    if ex.scenarios:
        ids = ex.scenarios
    elif ex.paper is not None:
        ids = tuple(sc.id for sc in scenarios
                    if sc.chapter is None and sc.id.startswith(f"{ex.paper}-"))
    else:
        ids = tuple(sc.id for sc in scenarios if sc.chapter == ex.chapter)
    return [{"id": sc.id, "chapter": sc.chapter, "figures": list(sc.figures),
             "title": sc.title.to_dict()} for sc in (by_id.get(i) for i in ids) if sc]


def exercise_max(ex: Exercise) -> float:
    return float(sum(p.kind.max_score for p in ex.parts))


def _iso(dt: datetime | None) -> str | None:
    dt = aware(dt)
    return dt.isoformat() if dt is not None else None


# --------------------------------------------------------------------------------------------
# policy
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Policy:
    """When a student sees the model answers of an exercise, and whether they may submit.

    The model answers open once the student has made ``show_after_attempts`` submissions
    (None: never by count) or once ``due_at`` has passed (None: no due date). ``mode``
    (issue 14):

    - ``"closed"`` (default): the exercise closes for the student at that moment —
      ``show_after_attempts`` is the number of attempts allowed, and no submission is
      taken after the last one or after the due date. An exercise whose keys are the
      same for everyone (no variants) shows its answers only after the due date;
    - ``"practice"``: it stays open, but attempts made after the model answers were sent
      are stored unscored;
    - ``"open"``: it stays open and scores them (the behaviour before issue 14).

    ``source`` tells where the rule comes from: ``"exercise"`` (a rule for this exercise in
    the course), ``"course"`` (the course's rule) or ``"default"`` (no course).
    """

    show_after_attempts: int | None = DEFAULT_SHOW_AFTER
    due_at: datetime | None = None
    mode: str = DEFAULT_MODE
    source: str = "default"

    def allows(self, submissions: int, now: datetime | None = None,
               shared: bool = False) -> bool:
        """Whether the model answers are open after ``submissions`` submissions.

        ``shared``: the exercise's keys are the same for every student (no variants). In
        mode ``closed`` its answers then wait for the due date, when the exercise has
        closed for everybody: shown to one student whose attempts are used up, they would
        be another account's (a classmate's, or the same student's second one) answers.
        """
        due = aware(self.due_at)
        if due is not None and (now or utcnow()) >= due:
            return True
        if shared and self.mode == "closed":
            return False
        return self.show_after_attempts is not None and submissions >= self.show_after_attempts

    def closed_reason(self, submissions: int, now: datetime | None = None) -> str | None:
        """``"attempts_used"``/``"past_due"`` if the exercise takes no more submissions."""
        if self.mode != "closed":
            return None
        if self.show_after_attempts is not None and submissions >= self.show_after_attempts:
            return "attempts_used"
        due = aware(self.due_at)
        if due is not None and (now or utcnow()) >= due:
            return "past_due"
        return None

    @property
    def max_attempts(self) -> int | None:
        """The submissions allowed (only mode ``closed`` limits them)."""
        return self.show_after_attempts if self.mode == "closed" else None

    @property
    def scores_after_answers(self) -> bool:
        return self.mode == "open"

    def to_dict(self) -> dict[str, Any]:
        return {"show_after_attempts": self.show_after_attempts, "due_at": _iso(self.due_at),
                "mode": self.mode, "max_attempts": self.max_attempts,
                "scores_after_answers": self.scores_after_answers, "source": self.source}


def _mode(value: str | None) -> str:
    # a mode the code does not know (a hand-edited row) is the safe one
    return value if value in ANSWER_MODES else DEFAULT_MODE


def closed_error(policy: Policy, reason: str) -> ExerciseError:
    """The 409 of a submission to an exercise that has closed for the student."""
    n, due = policy.show_after_attempts, _iso(policy.due_at)
    if reason == "attempts_used":
        en = f"no attempts left: all {n} submissions of this exercise are used; it is closed"
        ja = f"提出回数の上限 ({n} 回) に達したため、この演習は締め切られました"
    else:
        en = f"the due date ({due}) has passed: this exercise is closed"
        ja = f"締切 ({due}) を過ぎたため、この演習は締め切られました"
    return ExerciseError(409, en, {"message": en, "message_ja": ja, "reason": reason,
                                   "max_attempts": policy.max_attempts, "due_at": due})


# --------------------------------------------------------------------------------------------
# the service
# --------------------------------------------------------------------------------------------


def _attempt_view(a: Attempt, *, instructor: bool = False) -> dict[str, Any]:
    correct = {"correct": True, "incorrect": False, "partial": False}.get(a.verdict)
    out: dict[str, Any] = {
        "attempt_id": a.id, "submission": a.submission, "exercise": a.exercise_id,
        "part": a.part_id, "answer": a.raw_input, "canonical": a.canonical, "tex": a.tex,
        "verdict": a.verdict, "correct": correct, "score": a.score, "max_score": a.max_score,
        "feedback": {"ja": a.feedback_ja, "en": a.feedback_en},
        "created_at": _iso(a.created_at), "graded_at": _iso(a.graded_at),
        "regraded_at": _iso(a.regraded_at),
        "after_answers": bool(a.after_answers), "counted": bool(a.counted),
    }
    if instructor:
        out.update(user_id=a.user_id, variant=a.variant, variant_seed=a.variant_seed,
                   history=a.history)
    return out


def _result_view(r: GradeResult) -> dict[str, Any]:
    out: dict[str, Any] = {
        "verdict": r.verdict, "correct": r.correct, "score": r.score,
        "max_score": r.max_score, "feedback": {"ja": r.feedback_ja, "en": r.feedback_en},
        "tex": r.tex, "canonical": r.canonical,
    }
    if r.verdict == "invalid" and "position" in r.details:
        out["position"] = r.details["position"]
    return out


class ExerciseService:
    """Attempts, grading and gradebook over a :class:`~app.db.Database`.

    Parameters
    ----------
    db : Database
    grade_workers : int
        Worker processes grading and previewing answers; the pool of that size is shared
        by every service of the process (:func:`app.services.grading_worker.acquire`) and
        starts on first use.
    grade_timeout : float
        Hard time limit of one part in seconds (its worker is killed beyond it).
    """

    def __init__(self, db: Database, grade_workers: int = grading_worker.DEFAULT_WORKERS,
                 grade_timeout: float = GRADE_TIMEOUT):
        self.db = db
        self.grade_timeout = float(grade_timeout)
        # untrusted answers: parsed and compared in killable processes, users taking turns
        self.pool = grading_worker.acquire(grade_workers)

    def shutdown(self) -> None:
        grading_worker.release(self.pool)

    # -- lookups -----------------------------------------------------------------------------

    @staticmethod
    def exercise(exercise_id: str) -> Exercise:
        ex = find_exercise(exercise_id)
        if ex is None:
            raise ExerciseError(404, f"unknown exercise {exercise_id!r}")
        return ex

    @staticmethod
    def variant_of(ex: Exercise, user: CurrentUser) -> dict[str, Any]:
        """A student's own numbers; instructors see the lecture's."""
        return dict(ex.variant_for(user.username if user.role == "student" else None))

    @staticmethod
    def _policy(s: Session, course_id: int | None, exercise_id: str) -> Policy:
        """The rule of an exercise in a course: its own row, else the course's rule."""
        course = s.get(Course, course_id) if course_id is not None else None
        if course is None:
            return Policy()
        row = s.get(ExercisePolicy, {"course_id": course.id, "exercise_id": exercise_id})
        if row is not None:
            return Policy(row.show_after_attempts, aware(row.due_at),
                          _mode(row.mode or course.answer_mode), "exercise")
        return Policy(course.answer_attempts, None, _mode(course.answer_mode), "course")

    def policy(self, exercise_id: str, course_id: int | None = None) -> Policy:
        """The rule of ``exercise_id`` in the course (no course: the default rule)."""
        with self.db.session() as s:
            return self._policy(s, course_id, exercise_id)

    def set_policy(self, exercise_id: str, show_after_attempts: int | None,
                   due_at: datetime | None, by: int, *, course_id: int,
                   mode: str | None = None) -> Policy:
        """Set the rule of an exercise in one course (``mode`` None: the course's)."""
        self.exercise(exercise_id)
        if mode is not None and mode not in ANSWER_MODES:
            raise ExerciseError(422, f"mode must be one of {', '.join(ANSWER_MODES)}")
        with self.db.session() as s:
            key = {"course_id": course_id, "exercise_id": exercise_id}
            row = s.get(ExercisePolicy, key)
            if row is None:
                row = ExercisePolicy(**key)
                s.add(row)
            row.mode = mode
            row.show_after_attempts = show_after_attempts
            row.due_at = aware(due_at)
            row.updated_by = by
            row.updated_at = utcnow()
            s.flush()
            return self._policy(s, course_id, exercise_id)

    def clear_policy(self, exercise_id: str, course_id: int) -> Policy:
        """Drop an exercise's own rule in a course: the course's rule applies again."""
        self.exercise(exercise_id)
        with self.db.session() as s:
            row = s.get(ExercisePolicy, {"course_id": course_id, "exercise_id": exercise_id})
            if row is not None:
                s.delete(row)
                s.flush()
            return self._policy(s, course_id, exercise_id)

    def course_info(self, course_id: int) -> dict[str, Any]:
        """A course's code, title and model-answer rule (its default for every exercise)."""
        with self.db.session() as s:
            c = s.get(Course, course_id)
            if c is None:
                raise ExerciseError(404, "unknown course")
            return {"course": c.code, "title": c.title, "mode": _mode(c.answer_mode),
                    "show_after_attempts": c.answer_attempts,
                    "max_attempts": c.answer_attempts if _mode(c.answer_mode) == "closed"
                    else None, "scores_after_answers": _mode(c.answer_mode) == "open"}

    def set_course_policy(self, course_id: int, mode: str,
                          show_after_attempts: int | None) -> dict[str, Any]:
        """Set a course's rule (the exercises without a rule of their own follow it)."""
        if mode not in ANSWER_MODES:
            raise ExerciseError(422, f"mode must be one of {', '.join(ANSWER_MODES)}")
        with self.db.session() as s:
            c = s.get(Course, course_id)
            if c is None:
                raise ExerciseError(404, "unknown course")
            c.answer_mode, c.answer_attempts = mode, show_after_attempts
        return self.course_info(course_id)

    # -- the courses an instructor may see ---------------------------------------------------

    def courses_of(self, user: CurrentUser, course_code: str | None = None) -> list[int]:
        """The course ids an instructor's request covers: the one named by its join code
        (403 unless they teach it — an unknown code gets the same answer, so codes cannot
        be probed), else every course they teach."""
        mine = set(user.instructor_course_ids)
        if not course_code or not course_code.strip():
            return sorted(mine)
        code = course_code.strip().upper()
        with self.db.session() as s:
            cid = s.scalar(select(Course.id).where(Course.code == code))
        if cid is None or cid not in mine:
            raise ExerciseError(403, f"you are not an instructor of course {code!r}")
        return [cid]

    def policy_course(self, user: CurrentUser, course_code: str | None = None) -> int:
        """The course a policy route is about: the one named, else the instructor's only
        course (422 if they teach several, 403 if none)."""
        if course_code and course_code.strip():
            return self.courses_of(user, course_code)[0]
        mine = sorted(set(user.instructor_course_ids))
        if len(mine) == 1:
            return mine[0]
        if not mine:
            raise ExerciseError(403, "you are not an instructor of any course")
        raise ExerciseError(422, "you teach several courses: name one with ?course=<join code>")

    def my_courses(self, user: CurrentUser) -> list[dict[str, Any]]:
        """The courses an instructor teaches, with their rules, by join code."""
        out = [self.course_info(cid) for cid in sorted(set(user.instructor_course_ids))]
        return sorted(out, key=lambda c: c["course"])

    # -- model answers seen ----------------------------------------------------------------

    def record_view(self, user: CurrentUser, exercise_id: str) -> None:
        """Store that a student is being sent all model answers of an exercise (the first
        time only). Called before the answers leave the server."""
        if user.role != "student":
            return
        try:
            with self.db.session() as s:
                if s.scalar(select(ModelAnswerView.id).where(
                        ModelAnswerView.user_id == user.id,
                        ModelAnswerView.exercise_id == exercise_id)) is None:
                    s.add(ModelAnswerView(user_id=user.id, exercise_id=exercise_id,
                                          first_seen_at=utcnow()))
        except IntegrityError:
            pass  # a parallel request stored it first: that one is the first view

    def seen_at(self, user_id: int, exercise_id: str) -> datetime | None:
        with self.db.session() as s:
            return aware(s.scalar(select(ModelAnswerView.first_seen_at).where(
                ModelAnswerView.user_id == user_id,
                ModelAnswerView.exercise_id == exercise_id)))

    def submissions(self, user_id: int, exercise_id: str) -> int:
        with self.db.session() as s:
            return int(s.scalar(select(func.count(func.distinct(Attempt.submission)))
                                .where(Attempt.user_id == user_id,
                                       Attempt.exercise_id == exercise_id)) or 0)

    def own_attempts(self, user_id: int, exercise_id: str) -> list[dict[str, Any]]:
        with self.db.session() as s:
            rows = s.scalars(select(Attempt).where(Attempt.user_id == user_id,
                                                   Attempt.exercise_id == exercise_id)
                             .order_by(Attempt.id))
            return [_attempt_view(a) for a in rows]

    def best_by_exercise(self, user_ids: Iterable[int] | None = None
                         ) -> dict[tuple[int, str], tuple[float | None, int]]:
        """``(user, exercise) -> (sum over parts of the best part score, submissions)``."""
        with self.db.session() as s:
            q = select(Attempt.user_id, Attempt.exercise_id, Attempt.part_id,
                       func.max(Attempt.score)).group_by(
                Attempt.user_id, Attempt.exercise_id, Attempt.part_id)
            c = select(Attempt.user_id, Attempt.exercise_id,
                       func.count(func.distinct(Attempt.submission))).group_by(
                Attempt.user_id, Attempt.exercise_id)
            if user_ids is not None:
                ids = list(user_ids)
                q = q.where(Attempt.user_id.in_(ids))
                c = c.where(Attempt.user_id.in_(ids))
            best: dict[tuple[int, str], float | None] = {}
            for uid, ex_id, _part, score in s.execute(q):
                k = (uid, ex_id)
                if score is not None:
                    best[k] = (best.get(k) or 0.0) + float(score)
                else:
                    best.setdefault(k, None)
            return {(uid, ex_id): (best.get((uid, ex_id)), int(n))
                    for uid, ex_id, n in s.execute(c)}

    # -- student views ------------------------------------------------------------------------

    def list_for(self, user: CurrentUser) -> list[dict[str, Any]]:
        best = self.best_by_exercise([user.id])
        out = []
        for ex in all_exercises():
            score, n = best.get((user.id, ex.id), (None, 0))
            item = {"id": ex.id, "chapter": ex.chapter, "number": ex.number,
                    "title": ex.title.to_dict(), "source": ex.source,
                    "parts": len(ex.parts), "max_score": exercise_max(ex),
                    "best_score": score, "attempts": n,
                    "scenarios": [sc["id"] for sc in related_scenarios(ex)]}
            if ex.paper is not None:  # a paper's exercise: chapter None, the paper's id
                item["paper"] = ex.paper
            out.append(item)
        return out

    def model_answers_for(self, ex: Exercise, user: CurrentUser, variant: Mapping[str, Any],
                          attempts: list[dict[str, Any]], policy: Policy
                          ) -> tuple[bool, dict[str, Any]]:
        """Whether the policy opens all model answers now, and the ones the user may see."""
        submissions = len({a["submission"] for a in attempts})
        allowed = user.is_instructor or policy.allows(submissions,
                                                      shared=ex.variants is None)
        tried = {a["part"] for a in attempts}
        shown = {}
        for p in ex.parts:
            if allowed or (isinstance(p.kind, SelfCheckAnswer) and p.id in tried):
                shown[p.id] = model_answer(ex, p.id, variant)
        return allowed, shown

    def open_state(self, user: CurrentUser, ex: Exercise, policy: Policy,
                   submissions: int) -> dict[str, Any]:
        """Whether the user may still submit, attempts left, whether the answers wait for
        the due date (keys shared by everyone), when the user first saw the model answers
        (the fields of the detail and submit answers)."""
        reason = None if user.is_instructor else policy.closed_reason(submissions)
        left = policy.max_attempts
        seen = self.seen_at(user.id, ex.id)
        return {"submission_open": reason is None, "closed_reason": reason,
                "attempts_left": None if left is None or user.is_instructor
                else max(0, left - submissions),
                "answers_after_due": policy.mode == "closed" and ex.variants is None,
                "answers_seen_at": _iso(seen)}

    def detail(self, ex: Exercise, user: CurrentUser) -> dict[str, Any]:
        variant = self.variant_of(ex, user)
        out = ex.render(variant)
        attempts = self.own_attempts(user.id, ex.id)
        policy = self.policy(ex.id, user.course_id)
        allowed, shown = self.model_answers_for(ex, user, variant, attempts, policy)
        if allowed:
            self.record_view(user, ex.id)  # before the answers leave the server
        best: dict[str, float] = {}
        for a in attempts:
            if a["score"] is not None:
                best[a["part"]] = max(best.get(a["part"], 0.0), a["score"])
        used = len({a["submission"] for a in attempts})
        out.update(
            equations=[e.to_dict() for e in ex.equations], scenarios=related_scenarios(ex),
            max_score=exercise_max(ex), best_score=sum(best.values()) if best else None,
            attempts=attempts, attempts_used=used,
            policy=policy.to_dict(), model_answer_available=allowed, model_answers=shown,
            **self.open_state(user, ex, policy, used))
        return out

    def check_parts(self, ex: Exercise, answers: Mapping[str, str]) -> None:
        known = {p.id for p in ex.parts}
        unknown = sorted(set(answers) - known)
        if unknown:
            raise ExerciseError(422, f"unknown part(s) {', '.join(unknown)} of {ex.id}; "
                                     f"parts are {', '.join(sorted(known))}")
        if not answers:
            raise ExerciseError(422, "no answers")

    async def preview(self, ex: Exercise, answers: Mapping[str, str],
                      user_id: int | None = None) -> dict[str, Any]:
        """Per part: TeX and canonical form, or the parse error; ``user_id`` is whose turn
        in the grading pool's fair queue it takes (None: one queue for all such calls)."""
        self.check_parts(ex, answers)

        async def one(pid: str, text: str) -> dict[str, Any]:
            try:
                return await self.pool.run(user_id, grading_worker.preview_part, ex, pid,
                                           text, timeout=self.grade_timeout)
            except grading_worker.GradingLimitError as exc:
                log.warning("preview of %s/%s by user %s: %s", ex.id, pid, user_id, exc)
                return {"ok": False, "message": "could not be previewed in time",
                        "message_ja": "時間内にプレビューできませんでした", "position": -1}
            except Exception:  # noqa: BLE001 - a preview failure is just "no preview"
                log.exception("preview of %s/%s failed", ex.id, pid)
                return {"ok": False, "message": "preview failed", "message_ja":
                        "プレビューできませんでした", "position": -1}

        pids = list(answers)
        res = await asyncio.gather(*(one(p, answers[p]) for p in pids))
        return {"exercise": ex.id, "results": dict(zip(pids, res, strict=True))}

    # -- submissions --------------------------------------------------------------------------

    def store_received(self, user: CurrentUser, ex: Exercise, answers: Mapping[str, str],
                       variant: Mapping[str, Any]) -> tuple[str, dict[str, int]]:
        """Store the raw answers (verdict ``received``) before anything is graded.

        Refuses (409, :func:`closed_error`) a student's submission to an exercise that has
        closed for them; marks the attempts ``after_answers`` if the student had been sent
        the model answers, and ``counted`` False if the rule does not score those.
        """
        submission = secrets.token_hex(8)
        seed = str(variant_seed(user.username, ex.id)) if ex.variants is not None else ""
        ids: dict[str, int] = {}
        with _RECEIVE_LOCK, self.db.session() as s:
            # PostgreSQL: the user's row stays locked until this transaction ends, so a
            # second process cannot count the same attempts meanwhile (SQLite: no-op)
            s.execute(select(User.id).where(User.id == user.id).with_for_update())
            policy = self._policy(s, user.course_id, ex.id)
            used = int(s.scalar(select(func.count(func.distinct(Attempt.submission)))
                                .where(Attempt.user_id == user.id,
                                       Attempt.exercise_id == ex.id)) or 0)
            reason = None if user.is_instructor else policy.closed_reason(used)
            if reason is not None:
                raise closed_error(policy, reason)
            after = s.scalar(select(ModelAnswerView.id).where(
                ModelAnswerView.user_id == user.id,
                ModelAnswerView.exercise_id == ex.id)) is not None
            counted = not after or policy.scores_after_answers
            for pid, text in answers.items():
                a = Attempt(user_id=user.id, course_id=user.course_id, submission=submission,
                            exercise_id=ex.id, part_id=pid, raw_input=text, canonical="",
                            tex="", verdict="received", score=None,
                            max_score=float(ex.part(pid).kind.max_score), feedback_en="",
                            feedback_ja="", variant_seed=seed, variant=dict(variant),
                            history=[], created_at=utcnow(), after_answers=after,
                            counted=counted)
                s.add(a)
                s.flush()
                ids[pid] = a.id
        return submission, ids

    def store_result(self, attempt_id: int, r: GradeResult) -> None:
        with self.db.session() as s:
            a = s.get(Attempt, attempt_id)
            if a is None:
                return
            a.verdict, a.score, a.max_score = r.verdict, float(r.score), float(r.max_score)
            if r.verdict == "pending":
                a.score = None  # free text: no score until an instructor grades it
            if not a.counted:
                a.score = None  # made after the model answers were sent: not scored
            a.canonical, a.tex = r.canonical[:ANSWER_MAX_CHARS * 2], r.tex[:20000]
            a.feedback_en, a.feedback_ja = r.feedback_en, r.feedback_ja
            a.graded_at = utcnow()

    def store_error(self, attempt_id: int, reason: str) -> None:
        with self.db.session() as s:
            a = s.get(Attempt, attempt_id)
            if a is None:
                return
            a.verdict, a.score = "error", None
            a.feedback_en, a.feedback_ja = ERROR_EN, ERROR_JA
            a.history = [*(a.history or []), {"event": "error", "reason": reason[:500],
                                              "at": utcnow().isoformat()}]

    async def submit(self, ex: Exercise, user: CurrentUser,
                     answers: Mapping[str, str]) -> dict[str, Any]:
        self.check_parts(ex, answers)
        variant = self.variant_of(ex, user)
        submission, ids = await asyncio.to_thread(self.store_received, user, ex, answers,
                                                  variant)

        async def one(pid: str, text: str) -> dict[str, Any]:
            part = ex.part(pid)
            try:
                r = await self.pool.run(user.id, grade_answer, ex, pid, text, variant,
                                        timeout=self.grade_timeout)
            except grading_worker.GradingLimitError as exc:
                # too slow (or its worker died twice): a grade, not a grader failure
                log.warning("grading %s/%s (attempt %d): %s", ex.id, pid, ids[pid], exc)
                r = grading_worker.limit_result(part.kind.max_score, exc)
            except Exception as exc:  # noqa: BLE001 - any failure keeps the stored answer
                log.exception("grading %s/%s (attempt %d) failed", ex.id, pid, ids[pid])
                await asyncio.to_thread(self.store_error, ids[pid], repr(exc))
                return {"attempt_id": ids[pid], "verdict": "error", "correct": None,
                        "score": None, "max_score": float(part.kind.max_score),
                        "feedback": {"ja": ERROR_JA, "en": ERROR_EN}, "tex": "",
                        "canonical": ""}
            await asyncio.to_thread(self.store_result, ids[pid], r)
            out = {"attempt_id": ids[pid], **_result_view(r)}
            if r.verdict == "pending":
                out["score"] = None
            return out

        pids = list(answers)
        results = dict(zip(pids, await asyncio.gather(*(one(p, answers[p]) for p in pids)),
                           strict=True))
        attempts = await asyncio.to_thread(self.own_attempts, user.id, ex.id)
        stored = {a["attempt_id"]: a for a in attempts}
        for res in results.values():  # an attempt after the model answers: marked, unscored
            mine = stored.get(res["attempt_id"], {})
            res["after_answers"] = bool(mine.get("after_answers", False))
            res["counted"] = bool(mine.get("counted", True))
            if not res["counted"]:
                res["score"] = None
        policy = await asyncio.to_thread(self.policy, ex.id, user.course_id)
        allowed, shown = self.model_answers_for(ex, user, variant, attempts, policy)
        if allowed:
            await asyncio.to_thread(self.record_view, user, ex.id)
        for pid, res in results.items():
            if isinstance(ex.part(pid).kind, SelfCheckAnswer) and pid in shown:
                res["model_answer"] = shown[pid]
        scored = [r["score"] for r in results.values() if r["score"] is not None]
        used = len({a["submission"] for a in attempts})
        state = await asyncio.to_thread(self.open_state, user, ex, policy, used)
        return {"exercise": ex.id, "submission": submission, "results": results,
                "score": sum(scored) if scored else None,
                "max_score": sum(r["max_score"] for r in results.values()),
                "attempts_used": used,
                "model_answer_available": allowed,
                "model_answers": shown if allowed else {
                    p: v for p, v in shown.items() if p in results}, **state}

    # -- instructor ---------------------------------------------------------------------------
    # Every function below takes the course ids the request covers (``courses_of``): an
    # instructor sees the students enrolled in those courses and the attempts made in them
    # (``Attempt.course_id``), nothing of any other course.

    def _students(self, course_ids: Collection[int]) -> list[tuple[User, int, str]]:
        """``(student, course id, course code)`` per enrolment in the courses."""
        if not course_ids:
            return []
        with self.db.session() as s:
            q = (select(User, Course.id, Course.code)
                 .join(Enrolment, Enrolment.user_id == User.id)
                 .join(Course, Course.id == Enrolment.course_id)
                 .where(User.role == "student", Course.id.in_(list(course_ids)))
                 .order_by(User.username, Course.code))
            return [(u, cid, code) for u, cid, code in s.execute(q)]

    def _columns(self, course_ids: Collection[int]) -> list[tuple[str, float]]:
        cols = [(ex.id, exercise_max(ex)) for ex in all_exercises()]
        known = {c for c, _ in cols}
        with self.db.session() as s:
            extra = sorted(set(s.scalars(
                select(Attempt.exercise_id).distinct()
                .where(Attempt.course_id.in_(list(course_ids))))) - known)
        return cols + [(e, float("nan")) for e in extra]

    def _scores(self, course_ids: Collection[int]
                ) -> dict[tuple[int, int, str], tuple[float | None, int, int]]:
        """``(user, course, exercise) -> (sum of the best part scores, submissions,
        submissions made after the model answers were sent)`` of the courses' attempts."""
        ids = list(course_ids)
        with self.db.session() as s:
            q = (select(Attempt.user_id, Attempt.course_id, Attempt.exercise_id,
                        Attempt.part_id, func.max(Attempt.score))
                 .where(Attempt.course_id.in_(ids))
                 .group_by(Attempt.user_id, Attempt.course_id, Attempt.exercise_id,
                           Attempt.part_id))
            c = (select(Attempt.user_id, Attempt.course_id, Attempt.exercise_id,
                        func.count(func.distinct(Attempt.submission)),
                        func.count(func.distinct(case((Attempt.after_answers,
                                                       Attempt.submission)))))
                 .where(Attempt.course_id.in_(ids))
                 .group_by(Attempt.user_id, Attempt.course_id, Attempt.exercise_id))
            best: dict[tuple[int, int, str], float | None] = {}
            for uid, cid, ex_id, _part, score in s.execute(q):
                k = (uid, cid, ex_id)
                if score is not None:
                    best[k] = (best.get(k) or 0.0) + float(score)
                else:
                    best.setdefault(k, None)
            return {(uid, cid, ex_id): (best.get((uid, cid, ex_id)), int(n), int(after))
                    for uid, cid, ex_id, n, after in s.execute(c)}

    def _views(self, user_ids: Collection[int]) -> dict[tuple[int, str], datetime]:
        if not user_ids:
            return {}
        with self.db.session() as s:
            q = select(ModelAnswerView.user_id, ModelAnswerView.exercise_id,
                       ModelAnswerView.first_seen_at).where(
                ModelAnswerView.user_id.in_(list(user_ids)))
            return {(uid, ex_id): at for uid, ex_id, at in s.execute(q)}

    def gradebook(self, course_ids: Collection[int]) -> dict[str, Any]:
        """Students × exercises of the courses: best score, submissions, and the marks of
        the model answers (when first sent; submissions made after that)."""
        students = self._students(course_ids)
        cols = self._columns(course_ids)
        scores_of = self._scores(course_ids)
        views = self._views({u.id for u, _, _ in students})
        rows = []
        for u, cid, code in students:
            scores, counts, after, seen = {}, {}, {}, {}
            for ex_id, _m in cols:
                sc, n, late = scores_of.get((u.id, cid, ex_id), (None, 0, 0))
                scores[ex_id], counts[ex_id] = sc, n
                if late:
                    after[ex_id] = late
                if (u.id, ex_id) in views:
                    seen[ex_id] = _iso(views[(u.id, ex_id)])
            rows.append({"user_id": u.id, "student_id": u.username,
                         "display_name": u.display_name, "course": code, "scores": scores,
                         "attempts": counts, "after_answers": after, "answers_seen": seen,
                         "total": sum(v for v in scores.values() if v is not None)})
        return {"exercises": [{"id": c, "max_score": None if m != m else m} for c, m in cols],
                "students": rows}

    def gradebook_csv(self, course_ids: Collection[int]) -> str:
        gb = self.gradebook(course_ids)
        buf = io.StringIO()
        w = csv.writer(buf)
        ids = [e["id"] for e in gb["exercises"]]
        w.writerow(["student_id", "display_name", "course", *ids, "total", "after_answers"])
        for r in gb["students"]:
            late = ";".join(f"{i}:{r['after_answers'][i]}" for i in ids
                            if i in r["after_answers"])
            w.writerow([_cell(r["student_id"]), _cell(r["display_name"]), _cell(r["course"]),
                        *("" if r["scores"][i] is None else _num(r["scores"][i]) for i in ids),
                        _num(r["total"]), late])
        return buf.getvalue()

    def attempts_csv(self, course_ids: Collection[int], exercise_id: str | None = None) -> str:
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["attempt_id", "submission", "student_id", "role", "course", "exercise",
                    "part", "raw_input", "canonical", "verdict", "score", "max_score",
                    "feedback_en", "variant_seed", "variant", "created_at", "graded_at",
                    "regraded_at", "after_answers", "counted"])
        with self.db.session() as s:
            q = (select(Attempt, User.username, User.role, Course.code)
                 .join(User, User.id == Attempt.user_id)
                 .join(Course, Course.id == Attempt.course_id)
                 .where(Attempt.course_id.in_(list(course_ids))).order_by(Attempt.id))
            if exercise_id:
                q = q.where(Attempt.exercise_id == exercise_id)
            for a, name, role, code in s.execute(q):
                variant = ";".join(f"{k}={v}" for k, v in sorted((a.variant or {}).items()))
                w.writerow([a.id, a.submission, _cell(name), role, _cell(code), a.exercise_id,
                            a.part_id, _cell(a.raw_input), _cell(a.canonical), a.verdict,
                            "" if a.score is None else _num(a.score), _num(a.max_score),
                            _cell(a.feedback_en), a.variant_seed, _cell(variant),
                            _iso(a.created_at), _iso(a.graded_at) or "",
                            _iso(a.regraded_at) or "", int(bool(a.after_answers)),
                            int(bool(a.counted))])
        return buf.getvalue()

    def attempts(self, course_ids: Collection[int], exercise_id: str | None = None,
                 student: str | None = None, verdict: str | None = None,
                 limit: int = 500) -> list[dict[str, Any]]:
        with self.db.session() as s:
            q = (select(Attempt, User.username, Course.code)
                 .join(User, User.id == Attempt.user_id)
                 .join(Course, Course.id == Attempt.course_id)
                 .where(Attempt.course_id.in_(list(course_ids)))
                 .order_by(Attempt.id.desc()).limit(limit))
            if exercise_id:
                q = q.where(Attempt.exercise_id == exercise_id)
            if student:
                q = q.where(User.username == student.strip().lower())
            if verdict:
                q = q.where(Attempt.verdict == verdict)
            return [{**_attempt_view(a, instructor=True), "student_id": name, "course": code}
                    for a, name, code in s.execute(q)]

    def stats(self, exercise_id: str, course_ids: Collection[int], top: int = 5
              ) -> dict[str, Any]:
        ex = self.exercise(exercise_id)
        with self.db.session() as s:
            rows = list(s.execute(
                select(Attempt.part_id, Attempt.verdict, Attempt.score, Attempt.canonical,
                       Attempt.raw_input, Attempt.user_id, Attempt.submission,
                       Attempt.after_answers)
                .join(User, User.id == Attempt.user_id)
                .where(Attempt.exercise_id == exercise_id, User.role == "student",
                       Attempt.course_id.in_(list(course_ids)))))
        by_part: dict[str, list[Any]] = defaultdict(list)
        for r in rows:
            by_part[r.part_id].append(r)
        parts = []
        for p in ex.parts:
            rs = by_part.get(p.id, [])
            scores = [r.score for r in rs if r.score is not None]
            wrong = Counter((r.canonical or r.raw_input.strip())[:500] for r in rs
                            if r.verdict in ("incorrect", "partial"))
            parts.append({
                "part": p.id, "kind": type(p.kind).__name__,
                "max_score": float(p.kind.max_score), "attempts": len(rs),
                "students": len({r.user_id for r in rs}),
                "mean_score": sum(scores) / len(scores) if scores else None,
                "verdicts": dict(Counter(r.verdict for r in rs)),
                "after_answers": sum(1 for r in rs if r.after_answers),
                "most_common_wrong": [{"canonical": c, "count": n}
                                      for c, n in wrong.most_common(top)],
            })
        return {"exercise": ex.id, "attempts": len(rows),
                "submissions": len({r.submission for r in rows}),
                "students": len({r.user_id for r in rows}), "parts": parts}

    def manual_grade(self, attempt_id: int, grader_id: int, score: float, feedback_en: str,
                     feedback_ja: str, course_ids: Collection[int]) -> dict[str, Any]:
        """Grade an attempt of one of the courses by hand (any other attempt: 404, as if it
        did not exist). A hand grade counts even after the model answers were seen: it is
        the instructor's decision; the attempt stays marked ``after_answers``."""
        with self.db.session() as s:
            a = s.get(Attempt, attempt_id)
            if a is None or a.course_id not in set(course_ids):
                raise ExerciseError(404, f"unknown attempt {attempt_id}")
            if not 0.0 <= score <= a.max_score:
                raise ExerciseError(422, f"score must be between 0 and {a.max_score:g}")
            now = utcnow()
            s.add(ManualGrade(attempt_id=a.id, grader_id=grader_id, score=score,
                              feedback_en=feedback_en, feedback_ja=feedback_ja,
                              created_at=now))
            a.history = [*(a.history or []), {"event": "manual", "verdict": a.verdict,
                                              "score": a.score, "by": grader_id,
                                              "at": now.isoformat()}]
            a.verdict, a.score, a.graded_at = "graded", float(score), now
            a.feedback_en, a.feedback_ja = feedback_en, feedback_ja
            a.counted = True
            s.flush()
            return _attempt_view(a, instructor=True)


def regrade(db: Database, exercise_id: str | None = None) -> dict[str, int]:
    """Grade stored attempts again (after a key fix); returns counts.

    Attempts graded by hand are left alone. An attempt whose verdict or score changes gets
    the new verdict/score/feedback, ``regraded_at = now``, and its old verdict, score and
    canonical form appended to ``history`` (nothing is lost).
    """
    counts = {"checked": 0, "changed": 0, "errors": 0, "skipped": 0}
    with db.session() as s:
        q = select(Attempt.id).order_by(Attempt.id)
        if exercise_id:
            q = q.where(Attempt.exercise_id == exercise_id)
        ids = list(s.scalars(q))
    for attempt_id in ids:
        with db.session() as s:
            a = s.get(Attempt, attempt_id)
            if a is None:
                continue
            ex = find_exercise(a.exercise_id)
            manual = s.scalar(select(func.count()).select_from(ManualGrade)
                              .where(ManualGrade.attempt_id == a.id))
            if ex is None or manual or a.part_id not in {p.id for p in ex.parts} \
                    or isinstance(ex.part(a.part_id).kind, FreeTextAnswer):
                counts["skipped"] += 1
                continue
            counts["checked"] += 1
            try:
                r = grade_answer(ex, a.part_id, a.raw_input, a.variant or {})
            except Exception as exc:  # noqa: BLE001 - report and keep going
                log.exception("regrading attempt %d failed", a.id)
                counts["errors"] += 1
                if a.verdict in ("received", "error"):
                    a.verdict, a.feedback_en, a.feedback_ja = "error", ERROR_EN, ERROR_JA
                    a.history = [*(a.history or []), {"event": "error", "reason":
                                                      repr(exc)[:500],
                                                      "at": utcnow().isoformat()}]
                continue
            # pending: free text; not counted: made after the model answers were sent
            new_score = None if r.verdict == "pending" or not a.counted else float(r.score)
            if r.verdict == a.verdict and new_score == a.score and r.canonical == a.canonical:
                continue
            now = utcnow()
            a.history = [*(a.history or []), {
                "event": "regrade", "verdict": a.verdict, "score": a.score,
                "canonical": a.canonical, "feedback_en": a.feedback_en,
                "graded_at": _iso(a.graded_at), "at": now.isoformat()}]
            a.verdict, a.score, a.max_score = r.verdict, new_score, float(r.max_score)
            a.canonical, a.tex = r.canonical, r.tex
            a.feedback_en, a.feedback_ja = r.feedback_en, r.feedback_ja
            a.regraded_at = now
            if a.graded_at is None:
                a.graded_at = now
            counts["changed"] += 1
    return counts


def _cell(value: Any) -> str:
    """A CSV cell safe to open in a spreadsheet (formula prefixes neutralised)."""
    text = "" if value is None else str(value)
    if text[:1] in ("=", "+", "-", "@", "\t", "\r"):
        return "'" + text
    return text


def _num(x: float) -> str:
    return f"{x:g}"
