"""Issue 14, item 5: model answers no longer leak into graded scores.

The attack of the review: three submissions of "0", then the model answers the server
shows, submitted as the answer → 4.0/4.0 in the gradebook. Now, by default (course mode
``closed``, 3 attempts), the answers open only once the exercise has closed for that
student, and a fourth submission is refused (409, ja/en). An attempt that still gets in
after the answers were sent (an instructor reopened the exercise, or the course runs in
``practice`` mode) is stored but not scored; in ``open`` mode (the old behaviour, an
instructor's choice) it is scored — and the gradebook marks it either way. A second
account burning its attempts learns its own numbers, not another student's; an exercise
whose keys are everybody's shows them only after the due date. The server records when it
first sent a student the model answers. Also: the migration keeps the old
per-exercise rules, once per course.
"""

from __future__ import annotations

import csv
import io
import threading
from collections.abc import Iterator
from itertools import count
from pathlib import Path
from typing import Any

import pytest
import sympy
from alembic import command
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import select, text

from app.config import Settings
from app.db import Attempt, Database, Enrolment, ModelAnswerView, User, alembic_config
from app.main import create_app
from app.routers.auth import CSRF_COOKIE, SESSION_COOKIE
from app.services import accounts
from exercises import NumberAnswer
from exercises import bank as bank_mod
from exercises.bank import Exercise, Part
from sims.params import Text

FAKE_ID = "ex97.1"
SHARED_ID = "ex97.2"
ZEROS = {p: "0" for p in "abcd"}


def fake_exercise() -> Exercise:
    """Four number parts worth 1 point each; the keys depend on the student's K."""
    keys = {"a": lambda v: sympy.Integer(int(v["K"])),
            "b": lambda v: sympy.Integer(2 * int(v["K"])),
            "c": lambda v: sympy.Integer(int(v["K"]) + 1),
            "d": lambda v: sympy.Integer(int(v["K"]) ** 2)}
    return Exercise(
        chapter=97, number=1, title=Text("模範解答テスト", "Model answer test"),
        statement=Text("K = {K} のとき", "With K = {K}"),
        parts=tuple(Part(p, Text(p, p), NumberAnswer(), key=k) for p, k in keys.items()),
        source="test", variants=lambda rng: {"K": float(rng.integers(2, 60))},
        lecture_variant={"K": 2.0})


def shared_exercise() -> Exercise:
    """No variants: the same keys for every student."""
    return Exercise(
        chapter=97, number=2, title=Text("共通の数値", "Shared numbers"),
        statement=Text("二つの数", "Two numbers"),
        parts=(Part("a", Text("a", "a"), NumberAnswer(), key=lambda v: sympy.Integer(7)),
               Part("b", Text("b", "b"), NumberAnswer(), key=lambda v: sympy.Integer(11))),
        source="test")


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory, database_url: str | None
        ) -> Iterator[FastAPI]:
    try:
        bank_mod.list_exercises()  # the real bank first (so the fake does not hide it)
    except Exception:  # noqa: BLE001 - a half-written bank must not break these tests
        pass
    mp = pytest.MonkeyPatch()
    mp.setitem(bank_mod._REGISTRY, FAKE_ID, fake_exercise())
    mp.setitem(bank_mod._REGISTRY, SHARED_ID, shared_exercise())
    settings = Settings(data_dir=tmp_path_factory.mktemp("answers_data"), workers=1,
                        batch_workers=1, warm_scenarios=(), login_rate=1000,
                        submit_rate=1000, database_url=database_url)
    application = create_app(settings)
    with TestClient(application):
        yield application
    mp.undo()


_ids = count(1)


def logged_in(app: FastAPI, name: str, role: str, course: str) -> TestClient:
    """A client with a session of a new user enrolled in ``course`` (made in the database:
    who may register or log in is item 6's business, not what these tests are about)."""
    db: Database = app.state.db
    cid = accounts.ensure_course(db, course)
    with db.session() as s:
        user = User(username=name, display_name=name, role=role, password_hash="-")
        s.add(user)
        s.flush()
        s.add(Enrolment(user_id=user.id, course_id=cid, role=role))
        uid = user.id
    token, csrf = accounts.create_session(db, uid)
    c = TestClient(app)
    c.cookies.set(SESSION_COOKIE, token)
    c.cookies.set(CSRF_COOKIE, csrf)
    c.headers["X-CSRF-Token"] = csrf
    return c


def student(app: FastAPI, course: str = "DEMO", sid: str | None = None) -> TestClient:
    return logged_in(app, sid or f"ma{next(_ids):04d}", "student", course)


def instructor(app: FastAPI, course: str = "DEMO") -> TestClient:
    return logged_in(app, f"maprof{next(_ids)}", "instructor", course)


def submit(c: TestClient, answers: dict[str, str]) -> Any:
    return c.post(f"/api/exercises/{FAKE_ID}/submit", json={"answers": answers})


def me(c: TestClient) -> str:
    return c.get("/api/auth/me").json()["user"]["username"]


def keys_shown(body: dict[str, Any]) -> dict[str, str]:
    """The model answers the server sent, as answers to submit."""
    return {p: m["tex"] for p, m in body["model_answers"].items()}


def burn(c: TestClient) -> dict[str, Any]:
    """Three submissions of "0": the last response opens the model answers."""
    for i in range(3):
        r = submit(c, ZEROS)
        assert r.status_code == 200, r.text
        body = r.json()
        assert body["score"] == 0.0
        assert body["model_answer_available"] is (i == 2)
    assert body["submission_open"] is False and body["closed_reason"] == "attempts_used"
    assert body["attempts_left"] == 0 and set(body["model_answers"]) == set("abcd")
    return body


def row_of(prof: TestClient, sid: str, course: str | None = None) -> dict[str, Any]:
    params = {"course": course} if course else {}
    gb = prof.get("/api/gradebook", params=params)
    assert gb.status_code == 200, gb.text
    return next(s for s in gb.json()["students"] if s["student_id"] == sid)


def csv_rows(prof: TestClient, path: str, **params: str) -> list[dict[str, str]]:
    r = prof.get(path, params=params)
    assert r.status_code == 200, r.text
    return list(csv.DictReader(io.StringIO(r.text)))


def test_the_attack_scores_nothing(app: FastAPI) -> None:
    prof, c = instructor(app), student(app)
    sid = me(c)
    # before: no answers, no record of having seen them, three attempts left
    detail = c.get(f"/api/exercises/{FAKE_ID}").json()
    assert detail["model_answers"] == {} and detail["attempts_left"] == 3
    assert detail["policy"]["mode"] == "closed" and detail["policy"]["max_attempts"] == 3
    assert detail["answers_seen_at"] is None and detail["submission_open"] is True
    keys = keys_shown(burn(c))
    # the keys the server showed: refused, said in both languages
    r = submit(c, keys)
    assert r.status_code == 409, r.text
    detail_409 = r.json()["detail"]
    assert detail_409["reason"] == "attempts_used" and detail_409["max_attempts"] == 3
    assert "3" in detail_409["message"] and "締め切られました" in detail_409["message_ja"]
    # nothing of it in the gradebook: 0 of 4, three submissions, no late ones
    row = row_of(prof, sid)
    assert row["scores"][FAKE_ID] == 0.0 and row["attempts"][FAKE_ID] == 3
    assert row["after_answers"] == {} and FAKE_ID in row["answers_seen"]
    g = next(x for x in csv_rows(prof, "/api/gradebook.csv") if x["student_id"] == sid)
    assert float(g[FAKE_ID]) == 0.0 and g["after_answers"] == ""
    # the page says why the box is closed
    again = c.get(f"/api/exercises/{FAKE_ID}").json()
    assert again["submission_open"] is False and again["closed_reason"] == "attempts_used"
    assert again["answers_seen_at"] is not None


def test_reopened_after_the_answers_stores_unscored_and_marks(app: FastAPI) -> None:
    prof, c = instructor(app), student(app)
    sid = me(c)
    keys = keys_shown(burn(c))
    # the instructor gives five attempts: the box opens again, but the answers were seen
    r = prof.put(f"/api/exercises/{FAKE_ID}/policy", json={"max_attempts": 5})
    assert r.status_code == 200, r.text
    assert r.json()["max_attempts"] == 5 and r.json()["source"] == "exercise"
    try:
        r = submit(c, keys)
        assert r.status_code == 200, r.text
        body = r.json()
        assert all(x["verdict"] == "correct" for x in body["results"].values())
        assert all(x["score"] is None and x["counted"] is False and x["after_answers"]
                   for x in body["results"].values())
        assert body["score"] is None
        row = row_of(prof, sid)
        assert row["scores"][FAKE_ID] == 0.0  # not 4.0
        assert row["after_answers"] == {FAKE_ID: 1} and row["attempts"][FAKE_ID] == 4
        g = next(x for x in csv_rows(prof, "/api/gradebook.csv") if x["student_id"] == sid)
        assert float(g[FAKE_ID]) == 0.0 and g["after_answers"] == f"{FAKE_ID}:1"
        late = [x for x in csv_rows(prof, "/api/attempts.csv", exercise=FAKE_ID)
                if x["student_id"] == sid and x["after_answers"] == "1"]
        assert len(late) == 4 and {x["counted"] for x in late} == {"0"}
        assert {x["score"] for x in late} == {""} and {x["verdict"] for x in late} == {
            "correct"}
        # the student's own list says so too; the best score stays 0
        detail = c.get(f"/api/exercises/{FAKE_ID}").json()
        assert detail["best_score"] == 0.0
        assert sum(1 for a in detail["attempts"] if not a["counted"]) == 4
        # a regrade does not score them either; a hand grade (the instructor's call) does
        db: Database = app.state.db
        with db.session() as s:
            aid = s.scalar(select(Attempt.id).where(Attempt.after_answers.is_(True),
                                                    Attempt.part_id == "a",
                                                    Attempt.exercise_id == FAKE_ID)
                           .order_by(Attempt.id.desc()))
        from app.services.exercises import regrade
        regrade(db, FAKE_ID)
        assert row_of(prof, sid)["scores"][FAKE_ID] == 0.0
        r = prof.post(f"/api/attempts/{aid}/grade", json={"score": 1})
        assert r.status_code == 200 and r.json()["counted"] is True
        assert r.json()["after_answers"] is True
    finally:
        assert prof.delete(f"/api/exercises/{FAKE_ID}/policy").json()["source"] == "course"


def test_a_second_account_gives_nothing(app: FastAPI) -> None:
    prof = instructor(app)
    ex = fake_exercise()
    a = student(app)
    k_a = ex.variant_for(me(a))["K"]
    b_id = next(n for n in (f"mab{next(_ids):04d}" for _ in range(200))
                if ex.variant_for(n)["K"] != k_a)
    b = student(app, sid=b_id)
    b_keys = keys_shown(burn(b))  # B burns its attempts and is shown its answers
    r = submit(a, b_keys)
    assert r.status_code == 200, r.text
    assert r.json()["score"] == 0.0  # B's numbers are not A's
    assert all(x["after_answers"] is False for x in r.json()["results"].values())
    detail = a.get(f"/api/exercises/{FAKE_ID}").json()
    assert detail["model_answers"] == {} and detail["attempts_left"] == 2
    assert detail["answers_seen_at"] is None
    row = row_of(prof, me(a))
    assert row["scores"][FAKE_ID] == 0.0 and row["after_answers"] == {}
    assert row["answers_seen"] == {}


def test_shared_keys_wait_for_the_due_date(app: FastAPI) -> None:
    prof, a, b = instructor(app), student(app), student(app)
    for _ in range(3):  # B burns its attempts: closed, but the keys are A's too
        body = b.post(f"/api/exercises/{SHARED_ID}/submit",
                      json={"answers": {"a": "0", "b": "0"}}).json()
    assert body["submission_open"] is False and body["answers_after_due"] is True
    assert body["model_answer_available"] is False and body["model_answers"] == {}
    detail = b.get(f"/api/exercises/{SHARED_ID}").json()
    assert detail["model_answers"] == {} and detail["answers_seen_at"] is None
    # the due date passes: closed for everybody, and the answers open for everybody
    r = prof.put(f"/api/exercises/{SHARED_ID}/policy",
                 json={"max_attempts": 3, "due_at": "2020-01-01T00:00:00+00:00"})
    assert r.status_code == 200, r.text
    try:
        detail = b.get(f"/api/exercises/{SHARED_ID}").json()
        assert detail["model_answers"]["b"]["tex"] == "11"
        r = a.post(f"/api/exercises/{SHARED_ID}/submit",
                   json={"answers": {"a": "7", "b": "11"}})
        assert r.status_code == 409 and r.json()["detail"]["reason"] == "past_due"
        assert me(a) not in {s["student_id"] for s in prof.get("/api/gradebook").json()[
            "students"] if s["scores"].get(SHARED_ID)}
    finally:
        prof.delete(f"/api/exercises/{SHARED_ID}/policy")


def test_course_modes(app: FastAPI) -> None:
    # practice: the box stays open, later attempts are stored but not scored
    practice_prof = instructor(app, "PRAC14")
    r = practice_prof.put("/api/course-policy", json={"mode": "practice",
                                                      "show_after_attempts": 3})
    assert r.status_code == 200 and r.json()["course"] == "PRAC14"
    c = student(app, "PRAC14")
    for _ in range(3):
        submit(c, ZEROS)
    body = c.get(f"/api/exercises/{FAKE_ID}").json()
    assert body["model_answer_available"] and body["submission_open"]
    assert body["policy"]["mode"] == "practice" and body["attempts_left"] is None
    r = submit(c, keys_shown(body))
    assert r.status_code == 200 and r.json()["score"] is None
    row = row_of(practice_prof, me(c))
    assert row["scores"][FAKE_ID] == 0.0 and row["after_answers"] == {FAKE_ID: 1}
    # open (the old behaviour, chosen by the instructor): scored, and still marked
    open_prof = instructor(app, "OPEN14")
    assert open_prof.put("/api/course-policy", json={"mode": "open"}).status_code == 200
    c = student(app, "OPEN14")
    for _ in range(3):
        submit(c, ZEROS)
    body = c.get(f"/api/exercises/{FAKE_ID}").json()
    r = submit(c, keys_shown(body))
    assert r.json()["score"] == 4.0
    row = row_of(open_prof, me(c))
    assert row["scores"][FAKE_ID] == 4.0 and row["after_answers"] == {FAKE_ID: 1}
    assert open_prof.put("/api/course-policy", json={"mode": "later"}).status_code == 422


def test_due_date_closes(app: FastAPI) -> None:
    prof, c = instructor(app), student(app)
    r = prof.put(f"/api/exercises/{FAKE_ID}/policy",
                 json={"show_after_attempts": None, "due_at": "2020-01-01T00:00:00+09:00"})
    assert r.status_code == 200, r.text
    try:
        detail = c.get(f"/api/exercises/{FAKE_ID}").json()
        assert detail["model_answer_available"] and detail["closed_reason"] == "past_due"
        r = submit(c, keys_shown(detail))
        assert r.status_code == 409 and r.json()["detail"]["reason"] == "past_due"
        assert "締切" in r.json()["detail"]["message_ja"]
    finally:
        prof.delete(f"/api/exercises/{FAKE_ID}/policy")


def test_first_view_is_recorded_when_sent(app: FastAPI) -> None:
    db: Database = app.state.db
    prof, c = instructor(app), student(app)

    def views(name: str) -> list[Any]:
        with db.session() as s:
            uid = s.scalar(text("SELECT id FROM users WHERE username = :n"), {"n": name})
            return list(s.scalars(select(ModelAnswerView.first_seen_at)
                                  .where(ModelAnswerView.user_id == uid)))

    name = me(c)
    for _ in range(2):
        submit(c, ZEROS)
    c.get(f"/api/exercises/{FAKE_ID}")
    assert views(name) == []  # nothing sent yet
    submit(c, ZEROS)  # this answer carries the model answers
    first = views(name)
    assert len(first) == 1
    c.get(f"/api/exercises/{FAKE_ID}")
    assert views(name) == first  # the first time stays
    # instructors always see the answers: that is no student's view
    assert prof.get(f"/api/exercises/{FAKE_ID}").json()["model_answer_available"]
    assert views(me(prof)) == []


def test_parallel_submissions_take_only_the_attempts_left(app: FastAPI) -> None:
    c = student(app)
    codes: list[int] = []
    start = threading.Barrier(6)

    def one() -> None:
        start.wait()
        codes.append(submit(c, ZEROS).status_code)

    threads = [threading.Thread(target=one) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert sorted(codes) == [200, 200, 200, 409, 409, 409]
    assert c.get(f"/api/exercises/{FAKE_ID}").json()["attempts_used"] == 3


# ------------------------------------------------------------------------- the migration


@pytest.fixture
def fresh_url(database_url: str | None, tmp_path: Path,
              request: pytest.FixtureRequest) -> Iterator[str]:
    if database_url is None:
        yield Settings(data_dir=tmp_path).db_url
        return
    pg = request.getfixturevalue("postgres_server")
    url = pg.create("answers_migration")
    try:
        yield url
    finally:
        pg.drop(url)


def test_migration_keeps_the_old_rules_per_course(fresh_url: str) -> None:
    db = Database(fresh_url)

    def to(rev: str, down: bool = False) -> None:
        cfg = alembic_config(fresh_url)
        with db.engine.begin() as conn:
            cfg.attributes["connection"] = conn
            (command.downgrade if down else command.upgrade)(cfg, rev)

    try:
        to("0002_hardware")
        with db.engine.begin() as conn:
            conn.execute(text(
                "INSERT INTO courses (code, title, created_at) VALUES "
                "('DEMO', 'd', CURRENT_TIMESTAMP), ('LAB2', 'l', CURRENT_TIMESTAMP)"))
            conn.execute(text(
                "INSERT INTO exercise_policies (exercise_id, show_after_attempts, due_at, "
                "updated_at) VALUES ('ex1.1', 5, NULL, CURRENT_TIMESTAMP), "
                "('ex2.1', NULL, NULL, CURRENT_TIMESTAMP)"))
        # this revision alone, up and down (later ones have their own data to keep)
        to("0003_course_answers")
        with db.engine.begin() as conn:
            rows = conn.execute(text(
                "SELECT c.code, p.exercise_id, p.show_after_attempts, p.mode FROM "
                "exercise_policies p JOIN courses c ON c.id = p.course_id "
                "ORDER BY c.code, p.exercise_id")).all()
            modes = conn.execute(text("SELECT answer_mode, answer_attempts FROM courses"))
            assert set(modes) == {("closed", 3)}
        assert [tuple(r) for r in rows] == [("DEMO", "ex1.1", 5, None),
                                            ("DEMO", "ex2.1", None, None),
                                            ("LAB2", "ex1.1", 5, None),
                                            ("LAB2", "ex2.1", None, None)]
        to("0002_hardware", down=True)
        with db.engine.begin() as conn:
            rows = conn.execute(text("SELECT exercise_id, show_after_attempts FROM "
                                     "exercise_policies ORDER BY exercise_id")).all()
        assert [tuple(r) for r in rows] == [("ex1.1", 5), ("ex2.1", None)]
        to("head")
    finally:
        db.close()
