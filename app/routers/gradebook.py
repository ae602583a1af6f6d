"""Instructor routes: gradebook (JSON/CSV), attempts, exercise stats, manual grades, policy.

Every route needs an instructor session: 401 without a session, 403 for students. An
instructor sees, grades and configures only the courses they teach (issue 14, item 7):
``course=<join code>`` narrows a route to one of them (403 for any other code, unknown
codes included); without it a route covers all of their courses. The policy routes are
about one course: the one named, else the instructor's only course (422 if several).
"""

from __future__ import annotations

import asyncio
from datetime import datetime
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, HTTPException, Path, Query
from fastapi.responses import PlainTextResponse
from pydantic import BaseModel, Field, model_validator

from ..deps import get_exercises
from ..services.accounts import CurrentUser
from ..services.exercises import ExerciseError, ExerciseService
from .auth import InstructorDep

router = APIRouter(prefix="/api", tags=["gradebook"])

ServiceDep = Annotated[ExerciseService, Depends(get_exercises)]
CourseQ = Annotated[str | None, Query(max_length=32, description="course join code")]
ExerciseQ = Annotated[str | None, Query(max_length=32)]
# database ids are signed 64-bit: a larger one is no id at all (422, never an overflow)
AttemptId = Annotated[int, Path(ge=1, le=2**63 - 1, description="attempt id")]
Mode = Literal["closed", "practice", "open"]
Attempts = Annotated[int | None, Field(ge=0, le=1000)]
REFUSED = {403: {"description": "not a course of yours"},
           404: {"description": "unknown exercise or attempt"}}


def _http(exc: ExerciseError) -> HTTPException:
    return HTTPException(exc.status, exc.detail)


def _csv(text: str, filename: str) -> PlainTextResponse:
    return PlainTextResponse(text, media_type="text/csv; charset=utf-8", headers={
        "Content-Disposition": f'attachment; filename="{filename}"',
        "Cache-Control": "no-store"})


async def _call(fn: Any, *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)`` off the event loop; an :class:`ExerciseError` as its status."""
    try:
        return await asyncio.to_thread(fn, *args, **kwargs)
    except ExerciseError as exc:
        raise _http(exc) from None


async def _courses(service: ExerciseService, user: CurrentUser,
                   course: str | None) -> list[int]:
    return await _call(service.courses_of, user, course)


@router.get("/gradebook", responses=REFUSED)
async def gradebook(user: InstructorDep, service: ServiceDep,
                    course: CourseQ = None) -> dict[str, Any]:
    """Students × exercises of your courses: best score (sum of best part scores),
    submissions, and the submissions made after the model answers were sent."""
    ids = await _courses(service, user, course)
    book = await _call(service.gradebook, ids)
    return {**book, "courses": await _call(service.my_courses, user)}


@router.get("/gradebook.csv", response_class=PlainTextResponse, responses=REFUSED)
async def gradebook_csv(user: InstructorDep, service: ServiceDep,
                        course: CourseQ = None) -> PlainTextResponse:
    """One row per student, a column per exercise (best score), the total, and the
    exercises submitted after the model answers (``ex7.4:2;…``)."""
    ids = await _courses(service, user, course)
    return _csv(await _call(service.gradebook_csv, ids), "gradebook.csv")


@router.get("/attempts.csv", response_class=PlainTextResponse, responses=REFUSED)
async def attempts_csv(user: InstructorDep, service: ServiceDep, course: CourseQ = None,
                       exercise: ExerciseQ = None) -> PlainTextResponse:
    """Every attempt of your courses, oldest first (raw input, canonical form, verdict,
    score, variant, whether made after the model answers and whether counted)."""
    ids = await _courses(service, user, course)
    return _csv(await _call(service.attempts_csv, ids, exercise), "attempts.csv")


@router.get("/attempts", responses=REFUSED)
async def attempts(user: InstructorDep, service: ServiceDep, course: CourseQ = None,
                   exercise: ExerciseQ = None,
                   student: Annotated[str | None, Query(max_length=64)] = None,
                   verdict: Annotated[str | None, Query(max_length=16)] = None,
                   limit: Annotated[int, Query(ge=1, le=5000)] = 500) -> list[dict[str, Any]]:
    """Attempts, newest first, filtered (e.g. ``verdict=pending`` for manual grading)."""
    ids = await _courses(service, user, course)
    return await _call(service.attempts, ids, exercise, student, verdict, limit)


@router.get("/exercises/{exercise_id}/stats", responses=REFUSED)
async def stats(exercise_id: str, user: InstructorDep, service: ServiceDep,
                course: CourseQ = None) -> dict[str, Any]:
    """Attempt counts, mean score and the most common wrong canonical answers per part."""
    ids = await _courses(service, user, course)
    return await _call(service.stats, exercise_id, ids)


class ManualGradeRequest(BaseModel):
    score: float = Field(ge=0)
    feedback_en: str = Field("", max_length=5000)
    feedback_ja: str = Field("", max_length=5000)


@router.post("/attempts/{attempt_id}/grade", responses=REFUSED)
async def grade_attempt(attempt_id: AttemptId, body: ManualGradeRequest, user: InstructorDep,
                        service: ServiceDep) -> dict[str, Any]:
    """Grade one attempt of your courses by hand (free-text parts; overrides an automatic
    verdict too). An attempt of another course is a 404, as if it did not exist."""
    ids = await _courses(service, user, None)
    return await _call(service.manual_grade, attempt_id, user.id, body.score,
                       body.feedback_en, body.feedback_ja, ids)


class PolicyRequest(BaseModel):
    """Model answers are shown after ``show_after_attempts`` submissions or after ``due_at``.

    Null for either disables that condition (both null: never shown to students).
    ``max_attempts`` is another name of ``show_after_attempts`` (in mode ``closed`` it is
    the number of attempts allowed). ``mode`` null: the course's mode.
    """

    show_after_attempts: Attempts = 3
    max_attempts: Attempts = None
    due_at: datetime | None = None
    mode: Mode | None = None

    @model_validator(mode="after")
    def _one_count(self) -> PolicyRequest:
        if "max_attempts" in self.model_fields_set:
            if "show_after_attempts" in self.model_fields_set \
                    and self.show_after_attempts != self.max_attempts:
                raise ValueError("show_after_attempts and max_attempts differ; send one")
            self.show_after_attempts = self.max_attempts
        return self


def _check_due(due: datetime | None) -> None:
    if due is not None and due.tzinfo is None:
        raise HTTPException(422, "due_at needs a timezone, e.g. 2024-07-01T23:59:00+09:00")


async def _policy_out(service: ExerciseService, course_id: int, exercise_id: str,
                      policy: Any) -> dict[str, Any]:
    info = await _call(service.course_info, course_id)
    return {"exercise": exercise_id, "course": info["course"], **policy.to_dict()}


@router.put("/exercises/{exercise_id}/policy", responses={
    **REFUSED, 422: {"description": "bad rule, or several courses and no course="}})
async def set_policy(exercise_id: str, body: PolicyRequest, user: InstructorDep,
                     service: ServiceDep, course: CourseQ = None) -> dict[str, Any]:
    """Set the model-answer rule and due date of an exercise in one of your courses."""
    _check_due(body.due_at)
    cid = await _call(service.policy_course, user, course)
    policy = await _call(service.set_policy, exercise_id, body.show_after_attempts,
                         body.due_at, user.id, course_id=cid, mode=body.mode)
    return await _policy_out(service, cid, exercise_id, policy)


@router.get("/exercises/{exercise_id}/policy", responses=REFUSED)
async def get_policy(exercise_id: str, user: InstructorDep, service: ServiceDep,
                     course: CourseQ = None) -> dict[str, Any]:
    """The exercise's model-answer rule in one of your courses (``source``: its own rule
    or the course's)."""
    cid = await _call(service.policy_course, user, course)
    await _call(service.exercise, exercise_id)
    policy = await _call(service.policy, exercise_id, cid)
    return await _policy_out(service, cid, exercise_id, policy)


@router.delete("/exercises/{exercise_id}/policy", responses=REFUSED)
async def clear_policy(exercise_id: str, user: InstructorDep, service: ServiceDep,
                       course: CourseQ = None) -> dict[str, Any]:
    """Drop the exercise's own rule: the course's rule applies again."""
    cid = await _call(service.policy_course, user, course)
    policy = await _call(service.clear_policy, exercise_id, cid)
    return await _policy_out(service, cid, exercise_id, policy)


class CoursePolicyRequest(BaseModel):
    """A course's rule, for every exercise without a rule of its own."""

    mode: Mode = "closed"
    show_after_attempts: Attempts = 3


@router.get("/course-policy", responses=REFUSED)
async def get_course_policy(user: InstructorDep, service: ServiceDep,
                            course: CourseQ = None) -> dict[str, Any]:
    """The model-answer rule of one of your courses."""
    cid = await _call(service.policy_course, user, course)
    return await _call(service.course_info, cid)


@router.put("/course-policy", responses=REFUSED)
async def set_course_policy(body: CoursePolicyRequest, user: InstructorDep,
                            service: ServiceDep, course: CourseQ = None) -> dict[str, Any]:
    """Set the model-answer rule of one of your courses."""
    cid = await _call(service.policy_course, user, course)
    return await _call(service.set_course_policy, cid, body.mode, body.show_after_attempts)
