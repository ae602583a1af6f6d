"""Issue 14, item 7: an instructor sees, grades and configures only their own courses.

The review's attack: an instructor of course OTHER saw every DEMO student, graded a DEMO
attempt and changed the model-answer rule of every course. Now the gradebook (JSON and
CSV), the attempts (JSON and CSV), the statistics, the manual grade and the policy routes
cover only the courses where the instructor has an instructor enrolment; naming another
course is a 403 (an unknown code too), another course's attempt is a 404, and policies are
per course.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from itertools import count
from typing import Any

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from app.config import Settings
from app.db import Attempt, Database, Enrolment, User
from app.main import create_app
from app.routers.auth import CSRF_COOKIE, SESSION_COOKIE
from app.services import accounts
from exercises import FreeTextAnswer, NumberAnswer
from exercises import bank as bank_mod
from exercises.bank import Exercise, Part
from sims.params import Text

FAKE_ID = "ex96.1"
GB_PATHS = ("/api/gradebook", "/api/gradebook.csv", "/api/attempts", "/api/attempts.csv",
            f"/api/exercises/{FAKE_ID}/stats", f"/api/exercises/{FAKE_ID}/policy",
            "/api/course-policy")


def fake_exercise() -> Exercise:
    return Exercise(
        chapter=96, number=1, title=Text("コーステスト", "Course test"),
        statement=Text("2 を答えよ。", "Answer 2."),
        parts=(Part("a", Text("値", "value"), NumberAnswer(), key=lambda v: 2),
               Part("b", Text("説明", "Explain"), FreeTextAnswer(max_score=2.0),
                    key=lambda v: None)),
        source="test")


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory, database_url: str | None
        ) -> Iterator[FastAPI]:
    try:
        bank_mod.list_exercises()
    except Exception:  # noqa: BLE001 - a half-written bank must not break these tests
        pass
    mp = pytest.MonkeyPatch()
    mp.setitem(bank_mod._REGISTRY, FAKE_ID, fake_exercise())
    settings = Settings(data_dir=tmp_path_factory.mktemp("courses_data"), workers=1,
                        batch_workers=1, warm_scenarios=(), login_rate=1000,
                        submit_rate=1000, database_url=database_url)
    application = create_app(settings)
    with TestClient(application):
        yield application
    mp.undo()


_ids = count(1)


def logged_in(app: FastAPI, name: str, role: str, *courses: str) -> TestClient:
    """A client with a session of a new user enrolled in ``courses`` (made in the database:
    registration and login rules are item 6's, not what is tested here)."""
    db: Database = app.state.db
    ids = [accounts.ensure_course(db, c) for c in courses]
    with db.session() as s:
        user = User(username=name, display_name=name, role=role, password_hash="-")
        s.add(user)
        s.flush()
        for cid in ids:
            s.add(Enrolment(user_id=user.id, course_id=cid, role=role))
        uid = user.id
    token, csrf = accounts.create_session(db, uid)
    c = TestClient(app)
    c.cookies.set(SESSION_COOKIE, token)
    c.cookies.set(CSRF_COOKIE, csrf)
    c.headers["X-CSRF-Token"] = csrf
    return c


@pytest.fixture(scope="module")
def world(app: FastAPI) -> dict[str, Any]:
    """DEMO: students cd1, cd2 (cd1 with a free-text answer to grade); OTHER: student co1.
    An instructor of each, and one of both."""
    out: dict[str, Any] = {
        "demo": logged_in(app, "cdprof", "instructor", "DEMO"),
        "other": logged_in(app, "coprof", "instructor", "OTHER"),
        "both": logged_in(app, "cbprof", "instructor", "DEMO", "OTHER"),
    }
    for sid, course, answer in (("cd1", "DEMO", "2"), ("cd2", "DEMO", "3"),
                                ("co1", "OTHER", "2")):
        c = logged_in(app, sid, "student", course)
        r = c.post(f"/api/exercises/{FAKE_ID}/submit",
                   json={"answers": {"a": answer, "b": f"words of {sid}"}})
        assert r.status_code == 200, r.text
        out[sid] = r.json()["results"]["b"]["attempt_id"]
        out[f"{sid}_client"] = c
    return out


def students_in(r: Any) -> set[str]:
    assert r.status_code == 200, r.text
    return {s["student_id"] for s in r.json()["students"]}


def test_other_instructor_sees_no_demo_student(world: dict[str, Any]) -> None:
    other = world["other"]
    assert students_in(other.get("/api/gradebook")) == {"co1"}
    assert students_in(other.get("/api/gradebook", params={"course": "OTHER"})) == {"co1"}
    assert [c["course"] for c in other.get("/api/gradebook").json()["courses"]] == ["OTHER"]
    rows = list(csv.DictReader(io.StringIO(other.get("/api/gradebook.csv").text)))
    assert [r["student_id"] for r in rows] == ["co1"]
    rows = list(csv.DictReader(io.StringIO(other.get("/api/attempts.csv").text)))
    assert {r["student_id"] for r in rows} == {"co1"} and {r["course"] for r in rows} == {
        "OTHER"}
    listed = other.get("/api/attempts", params={"exercise": FAKE_ID}).json()
    assert {a["student_id"] for a in listed} == {"co1"}
    assert other.get("/api/attempts", params={"student": "cd1"}).json() == []
    stats = other.get(f"/api/exercises/{FAKE_ID}/stats").json()
    assert stats["students"] == 1 and stats["submissions"] == 1
    # the demo instructor sees the demo students only; one of both courses sees all
    assert students_in(world["demo"].get("/api/gradebook")) == {"cd1", "cd2"}
    assert students_in(world["both"].get("/api/gradebook")) == {"cd1", "cd2", "co1"}
    assert students_in(world["both"].get("/api/gradebook",
                                         params={"course": "demo"})) == {"cd1", "cd2"}
    assert world["demo"].get(f"/api/exercises/{FAKE_ID}/stats").json()["students"] == 2


@pytest.mark.parametrize("path", GB_PATHS)
def test_naming_another_course_is_refused(world: dict[str, Any], path: str) -> None:
    other = world["other"]
    for code in ("DEMO", "NOSUCH"):  # an unknown code answers alike: no probing
        r = other.get(path, params={"course": code})
        assert r.status_code == 403, (path, code, r.text)
        assert "not an instructor of course" in r.json()["detail"]


def test_other_instructor_cannot_grade_a_demo_attempt(app: FastAPI,
                                                      world: dict[str, Any]) -> None:
    aid = world["cd1"]
    r = world["other"].post(f"/api/attempts/{aid}/grade", json={"score": 2})
    assert r.status_code == 404, r.text  # as if it did not exist
    with app.state.db.session() as s:
        a = s.get(Attempt, aid)
        assert a is not None and a.verdict == "pending" and a.score is None
    r = world["other"].post(f"/api/attempts/{world['co1']}/grade", json={"score": 2})
    assert r.status_code == 200 and r.json()["score"] == 2.0
    r = world["demo"].post(f"/api/attempts/{aid}/grade", json={"score": 1.5})
    assert r.status_code == 200 and r.json()["score"] == 1.5


def test_policies_are_per_course(world: dict[str, Any]) -> None:
    other, demo, both = world["other"], world["demo"], world["both"]
    path = f"/api/exercises/{FAKE_ID}/policy"
    # OTHER's instructor sets a rule: without course= it is their only course's
    r = other.put(path, json={"show_after_attempts": 1, "mode": "open"})
    assert r.status_code == 200, r.text
    assert r.json()["course"] == "OTHER" and r.json()["mode"] == "open"
    assert other.put(path, params={"course": "DEMO"},
                     json={"show_after_attempts": 0}).status_code == 403
    assert other.put("/api/course-policy", params={"course": "DEMO"},
                     json={"mode": "open"}).status_code == 403
    assert other.delete(path, params={"course": "DEMO"}).status_code == 403
    # DEMO keeps its own rule (the course's: closed after 3)
    got = demo.get(path).json()
    assert got["course"] == "DEMO" and got["source"] == "course"
    assert got["mode"] == "closed" and got["max_attempts"] == 3
    assert demo.get("/api/course-policy").json()["mode"] == "closed"
    # an instructor of both courses must say which
    assert both.get(path).status_code == 422
    assert both.get(path, params={"course": "OTHER"}).json()["show_after_attempts"] == 1
    # students see their own course's rule
    detail = world["co1_client"].get(f"/api/exercises/{FAKE_ID}").json()
    assert detail["policy"]["mode"] == "open" and detail["model_answer_available"]
    detail = world["cd1_client"].get(f"/api/exercises/{FAKE_ID}").json()
    assert detail["policy"]["mode"] == "closed" and not detail["model_answer_available"]
    assert other.delete(path).json()["source"] == "course"


def test_students_still_get_403(app: FastAPI, world: dict[str, Any]) -> None:
    c = logged_in(app, f"cs{next(_ids)}", "student", "DEMO")
    for path in GB_PATHS:
        assert c.get(path).status_code == 403, path
    assert c.put("/api/course-policy", json={"mode": "open"}).status_code == 403
