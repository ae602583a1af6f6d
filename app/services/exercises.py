"""Exercises for students: variants, attempts, grading, model-answer policy, gradebook.

Every submitted answer is stored (verdict ``"received"``) *before* it is graded; grading
runs in a thread pool (the symbolic step of :mod:`exercises.grading` has its own
worker process with a time limit), then the row is updated. If grading raises or times
out the row keeps the raw input with verdict ``"error"`` and ``python -m app.cli regrade``
grades it later.

What reaches a student never contains a key: statements come from ``Exercise.render``,
results carry the student's own canonical form and feedback, and model answers appear only
when :class:`Policy` allows (self-check parts: after an attempt at that part).
"""

from __future__ import annotations

import asyncio
import csv
import io
import logging
import secrets
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import numpy as np
import sympy
from sqlalchemy import func, select

from exercises import bank
from exercises.bank import Exercise, variant_seed
from exercises.grading import GradeResult, preview
from exercises.kinds import FreeTextAnswer, SelfCheckAnswer
from sims import list_scenarios

from ..db import (
    Attempt,
    Course,
    Database,
    Enrolment,
    ExercisePolicy,
    ManualGrade,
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
GRADE_TIMEOUT = 30.0

ERROR_EN = "grading failed; your answer is saved and will be graded again"
ERROR_JA = "採点中にエラーが発生しました。解答は保存されており、後で再採点されます"


class ExerciseError(Exception):
    """A refused request; ``status`` is the HTTP status."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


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
    """When a student sees the model answers of an exercise.

    Shown when the student has made ``show_after_attempts`` submissions (None: never by
    count) or when ``due_at`` has passed (None: no due date). Default: after 3 submissions.
    """

    show_after_attempts: int | None = DEFAULT_SHOW_AFTER
    due_at: datetime | None = None

    def allows(self, submissions: int, now: datetime | None = None) -> bool:
        now = now or utcnow()
        if self.show_after_attempts is not None and submissions >= self.show_after_attempts:
            return True
        due = aware(self.due_at)
        return due is not None and now >= due

    def to_dict(self) -> dict[str, Any]:
        return {"show_after_attempts": self.show_after_attempts, "due_at": _iso(self.due_at)}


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
        Threads grading answers (off the event loop).
    """

    def __init__(self, db: Database, grade_workers: int = 4):
        self.db = db
        self.executor = ThreadPoolExecutor(grade_workers, thread_name_prefix="grading")
        # untrusted answers: the symbolic fallback runs in a process killed on timeout
        self.symbolic = grading_worker.install()

    def shutdown(self) -> None:
        self.executor.shutdown(wait=False, cancel_futures=True)
        self.symbolic.shutdown()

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

    def policy(self, exercise_id: str) -> Policy:
        with self.db.session() as s:
            row = s.get(ExercisePolicy, exercise_id)
            if row is None:
                return Policy()
            return Policy(row.show_after_attempts, aware(row.due_at))

    def set_policy(self, exercise_id: str, show_after_attempts: int | None,
                   due_at: datetime | None, by: int) -> Policy:
        self.exercise(exercise_id)
        with self.db.session() as s:
            row = s.get(ExercisePolicy, exercise_id)
            if row is None:
                row = ExercisePolicy(exercise_id=exercise_id)
                s.add(row)
            row.show_after_attempts = show_after_attempts
            row.due_at = aware(due_at)
            row.updated_by = by
            row.updated_at = utcnow()
        return Policy(show_after_attempts, aware(due_at))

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
        allowed = user.is_instructor or policy.allows(submissions)
        tried = {a["part"] for a in attempts}
        shown = {}
        for p in ex.parts:
            if allowed or (isinstance(p.kind, SelfCheckAnswer) and p.id in tried):
                shown[p.id] = model_answer(ex, p.id, variant)
        return allowed, shown

    def detail(self, ex: Exercise, user: CurrentUser) -> dict[str, Any]:
        variant = self.variant_of(ex, user)
        out = ex.render(variant)
        attempts = self.own_attempts(user.id, ex.id)
        policy = self.policy(ex.id)
        allowed, shown = self.model_answers_for(ex, user, variant, attempts, policy)
        best: dict[str, float] = {}
        for a in attempts:
            if a["score"] is not None:
                best[a["part"]] = max(best.get(a["part"], 0.0), a["score"])
        out.update(
            equations=[e.to_dict() for e in ex.equations], scenarios=related_scenarios(ex),
            max_score=exercise_max(ex), best_score=sum(best.values()) if best else None,
            attempts=attempts, attempts_used=len({a["submission"] for a in attempts}),
            policy=policy.to_dict(), model_answer_available=allowed, model_answers=shown)
        return out

    def check_parts(self, ex: Exercise, answers: Mapping[str, str]) -> None:
        known = {p.id for p in ex.parts}
        unknown = sorted(set(answers) - known)
        if unknown:
            raise ExerciseError(422, f"unknown part(s) {', '.join(unknown)} of {ex.id}; "
                                     f"parts are {', '.join(sorted(known))}")
        if not answers:
            raise ExerciseError(422, "no answers")

    async def preview(self, ex: Exercise, answers: Mapping[str, str]) -> dict[str, Any]:
        self.check_parts(ex, answers)
        loop = asyncio.get_running_loop()

        async def one(pid: str, text: str) -> dict[str, Any]:
            try:
                return await asyncio.wait_for(loop.run_in_executor(
                    self.executor, preview, text, ex.part(pid).kind), GRADE_TIMEOUT)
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
        """Store the raw answers (verdict ``received``) before anything is graded."""
        submission = secrets.token_hex(8)
        seed = str(variant_seed(user.username, ex.id)) if ex.variants is not None else ""
        ids: dict[str, int] = {}
        with self.db.session() as s:
            for pid, text in answers.items():
                a = Attempt(user_id=user.id, course_id=user.course_id, submission=submission,
                            exercise_id=ex.id, part_id=pid, raw_input=text, canonical="",
                            tex="", verdict="received", score=None,
                            max_score=float(ex.part(pid).kind.max_score), feedback_en="",
                            feedback_ja="", variant_seed=seed, variant=dict(variant),
                            history=[], created_at=utcnow())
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
        loop = asyncio.get_running_loop()

        async def one(pid: str, text: str) -> dict[str, Any]:
            part = ex.part(pid)
            try:
                r = await asyncio.wait_for(loop.run_in_executor(
                    self.executor, grade_answer, ex, pid, text, variant), GRADE_TIMEOUT)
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
        policy = await asyncio.to_thread(self.policy, ex.id)
        allowed, shown = self.model_answers_for(ex, user, variant, attempts, policy)
        for pid, res in results.items():
            if isinstance(ex.part(pid).kind, SelfCheckAnswer) and pid in shown:
                res["model_answer"] = shown[pid]
        scored = [r["score"] for r in results.values() if r["score"] is not None]
        return {"exercise": ex.id, "submission": submission, "results": results,
                "score": sum(scored) if scored else None,
                "max_score": sum(r["max_score"] for r in results.values()),
                "attempts_used": len({a["submission"] for a in attempts}),
                "model_answer_available": allowed,
                "model_answers": shown if allowed else {
                    p: v for p, v in shown.items() if p in results}}

    # -- instructor ---------------------------------------------------------------------------

    def _students(self, course_code: str | None) -> list[tuple[User, str | None]]:
        with self.db.session() as s:
            q = (select(User, Course.code).outerjoin(Enrolment, Enrolment.user_id == User.id)
                 .outerjoin(Course, Course.id == Enrolment.course_id)
                 .where(User.role == "student").order_by(User.username))
            if course_code:
                q = q.where(Course.code == course_code.strip().upper())
            seen: dict[int, tuple[User, str | None]] = {}
            for user, code in s.execute(q):
                seen.setdefault(user.id, (user, code))
            return list(seen.values())

    def _columns(self) -> list[tuple[str, float]]:
        cols = [(ex.id, exercise_max(ex)) for ex in all_exercises()]
        known = {c for c, _ in cols}
        with self.db.session() as s:
            extra = sorted(set(s.scalars(select(Attempt.exercise_id).distinct())) - known)
        return cols + [(e, float("nan")) for e in extra]

    def gradebook(self, course_code: str | None = None) -> dict[str, Any]:
        students = self._students(course_code)
        cols = self._columns()
        best = self.best_by_exercise([u.id for u, _ in students])
        rows = []
        for u, code in students:
            scores, counts = {}, {}
            for ex_id, _m in cols:
                sc, n = best.get((u.id, ex_id), (None, 0))
                scores[ex_id], counts[ex_id] = sc, n
            rows.append({"user_id": u.id, "student_id": u.username,
                         "display_name": u.display_name, "course": code, "scores": scores,
                         "attempts": counts,
                         "total": sum(v for v in scores.values() if v is not None)})
        return {"exercises": [{"id": c, "max_score": None if m != m else m} for c, m in cols],
                "students": rows}

    def gradebook_csv(self, course_code: str | None = None) -> str:
        gb = self.gradebook(course_code)
        buf = io.StringIO()
        w = csv.writer(buf)
        ids = [e["id"] for e in gb["exercises"]]
        w.writerow(["student_id", "display_name", "course", *ids, "total"])
        for r in gb["students"]:
            w.writerow([_cell(r["student_id"]), _cell(r["display_name"]), _cell(r["course"]),
                        *("" if r["scores"][i] is None else _num(r["scores"][i]) for i in ids),
                        _num(r["total"])])
        return buf.getvalue()

    def attempts_csv(self, exercise_id: str | None = None, course_code: str | None = None
                     ) -> str:
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["attempt_id", "submission", "student_id", "role", "course", "exercise",
                    "part", "raw_input", "canonical", "verdict", "score", "max_score",
                    "feedback_en", "variant_seed", "variant", "created_at", "graded_at",
                    "regraded_at"])
        with self.db.session() as s:
            q = (select(Attempt, User.username, User.role, Course.code)
                 .join(User, User.id == Attempt.user_id)
                 .outerjoin(Course, Course.id == Attempt.course_id).order_by(Attempt.id))
            if exercise_id:
                q = q.where(Attempt.exercise_id == exercise_id)
            if course_code:
                q = q.where(Course.code == course_code.strip().upper())
            for a, name, role, code in s.execute(q):
                variant = ";".join(f"{k}={v}" for k, v in sorted((a.variant or {}).items()))
                w.writerow([a.id, a.submission, _cell(name), role, _cell(code), a.exercise_id,
                            a.part_id, _cell(a.raw_input), _cell(a.canonical), a.verdict,
                            "" if a.score is None else _num(a.score), _num(a.max_score),
                            _cell(a.feedback_en), a.variant_seed, _cell(variant),
                            _iso(a.created_at), _iso(a.graded_at) or "",
                            _iso(a.regraded_at) or ""])
        return buf.getvalue()

    def attempts(self, exercise_id: str | None = None, student: str | None = None,
                 verdict: str | None = None, limit: int = 500) -> list[dict[str, Any]]:
        with self.db.session() as s:
            q = (select(Attempt, User.username).join(User, User.id == Attempt.user_id)
                 .order_by(Attempt.id.desc()).limit(limit))
            if exercise_id:
                q = q.where(Attempt.exercise_id == exercise_id)
            if student:
                q = q.where(User.username == student.strip().lower())
            if verdict:
                q = q.where(Attempt.verdict == verdict)
            return [{**_attempt_view(a, instructor=True), "student_id": name}
                    for a, name in s.execute(q)]

    def stats(self, exercise_id: str, top: int = 5) -> dict[str, Any]:
        ex = self.exercise(exercise_id)
        with self.db.session() as s:
            rows = list(s.execute(
                select(Attempt.part_id, Attempt.verdict, Attempt.score, Attempt.canonical,
                       Attempt.raw_input, Attempt.user_id, Attempt.submission)
                .join(User, User.id == Attempt.user_id)
                .where(Attempt.exercise_id == exercise_id, User.role == "student")))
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
                "most_common_wrong": [{"canonical": c, "count": n}
                                      for c, n in wrong.most_common(top)],
            })
        return {"exercise": ex.id, "attempts": len(rows),
                "submissions": len({r.submission for r in rows}),
                "students": len({r.user_id for r in rows}), "parts": parts}

    def manual_grade(self, attempt_id: int, grader_id: int, score: float, feedback_en: str,
                     feedback_ja: str) -> dict[str, Any]:
        with self.db.session() as s:
            a = s.get(Attempt, attempt_id)
            if a is None:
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
            new_score = None if r.verdict == "pending" else float(r.score)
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
