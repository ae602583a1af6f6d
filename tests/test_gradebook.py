"""Instructor side: gradebook JSON/CSV, attempts CSV, stats, manual grading, 403 for
students, and the regrade command after a key fix."""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import sympy
from fastapi import FastAPI
from fastapi.testclient import TestClient

from app import cli
from app.config import Settings
from app.db import Attempt
from app.main import create_app
from app.services.accounts import create_instructor
from exercises import FreeTextAnswer, RationalFunctionAnswer, specs
from exercises import bank as bank_mod
from exercises.bank import Exercise, Part
from sims.params import Text

PASSWORD = "student pass 1"
S = sympy.Symbol("s")
FAKE_ID = "ex98.1"


def fake_exercise(key: Any = None) -> Exercise:
    key = key or (lambda v: sympy.Integer(2) / (S + 1))
    return Exercise(
        chapter=98, number=1, title=Text("採点テスト", "Gradebook test"),
        statement=Text("伝達関数を求めよ。", "Find the transfer function."),
        parts=(Part("a", Text("G(s)", "G(s)"), RationalFunctionAnswer(symbols=specs("s")),
                    key=key),
               Part("b", Text("説明", "Explain"), FreeTextAnswer(max_score=2.0),
                    key=lambda v: None)),
        source="test")


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory, database_url: str | None
          ) -> Iterator[tuple[FastAPI, Path]]:
    try:
        bank_mod.list_exercises()
    except Exception:  # noqa: BLE001 - a half-written bank must not break these tests
        pass
    mp = pytest.MonkeyPatch()
    mp.setitem(bank_mod._REGISTRY, FAKE_ID, fake_exercise())
    data: Path = tmp_path_factory.mktemp("gradebook_data")
    # the instructor comes from the CLI, on the same data dir the app then serves
    pw = data / "pw.txt"
    pw.write_text("instructor pass 1\n")
    db_args = ["--database-url", database_url] if database_url else []
    assert cli.main(["--data-dir", str(data), *db_args, "create-instructor", "--username",
                     "sensei", "--password-file", str(pw)]) == 0
    settings = Settings(data_dir=data, workers=1, batch_workers=1, warm_scenarios=(),
                        login_rate=1000, submit_rate=1000, database_url=database_url)
    application = create_app(settings)
    with TestClient(application):
        yield application, data
    mp.undo()


@pytest.fixture(scope="module")
def app(setup: tuple[FastAPI, Path]) -> FastAPI:
    return setup[0]


def login(app: FastAPI, name: str, password: str) -> TestClient:
    c = TestClient(app)
    r = c.post("/api/auth/login", json={"username": name, "password": password})
    assert r.status_code == 200, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


def student(app: FastAPI, sid: str) -> TestClient:
    c = TestClient(app)
    r = c.post("/api/auth/register", json={"course_code": "DEMO", "student_id": sid,
                                           "password": PASSWORD})
    assert r.status_code == 201, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


@pytest.fixture(scope="module")
def data(app: FastAPI) -> dict[str, Any]:
    """g001 answers wrong then right; g002 and g003 answer the same wrong thing."""
    prof = login(app, "sensei", "instructor pass 1")
    a = student(app, "g001")
    r1 = a.post(f"/api/exercises/{FAKE_ID}/submit", json={"answers": {"a": "1/(s+1)"}})
    r2 = a.post(f"/api/exercises/{FAKE_ID}/submit",
                json={"answers": {"a": "2/(s+1)", "b": "a first-order lag"}})
    assert r1.json()["results"]["a"]["verdict"] == "incorrect"
    assert r2.json()["results"]["a"]["verdict"] == "correct"
    for sid in ("g002", "g003"):
        student(app, sid).post(f"/api/exercises/{FAKE_ID}/submit",
                               json={"answers": {"a": "-2/(s+1)"}})
    return {"prof": prof, "a": a, "free_attempt": r2.json()["results"]["b"]["attempt_id"]}


def test_students_get_403(app: FastAPI, data: dict[str, Any]) -> None:
    a = data["a"]
    for path in ("/api/gradebook", "/api/gradebook.csv", "/api/attempts.csv", "/api/attempts",
                 f"/api/exercises/{FAKE_ID}/stats"):
        assert a.get(path).status_code == 403, path
    r = a.post(f"/api/attempts/{data['free_attempt']}/grade", json={"score": 2})
    assert r.status_code == 403
    assert TestClient(app).get("/api/gradebook").status_code == 401


def test_gradebook_json(data: dict[str, Any]) -> None:
    r = data["prof"].get("/api/gradebook")
    assert r.status_code == 200, r.text
    gb = r.json()
    assert {"id": FAKE_ID, "max_score": 3.0} in gb["exercises"]
    rows = {s["student_id"]: s for s in gb["students"]}
    assert "sensei" not in rows
    assert rows["g001"]["scores"][FAKE_ID] == 1.0  # best of wrong-then-right; b not graded
    assert rows["g001"]["attempts"][FAKE_ID] == 2
    assert rows["g002"]["scores"][FAKE_ID] == 0.0


def test_gradebook_and_attempts_csv(data: dict[str, Any]) -> None:
    prof = data["prof"]
    r = prof.get("/api/gradebook.csv")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    g1 = next(x for x in rows if x["student_id"] == "g001")
    assert float(g1[FAKE_ID]) == 1.0
    r = prof.get("/api/attempts.csv", params={"exercise": FAKE_ID})
    assert r.status_code == 200
    att = [x for x in csv.DictReader(io.StringIO(r.text))
           if x["student_id"] == "g001" and x["part"] == "a"]
    assert [x["verdict"] for x in att] == ["incorrect", "correct"]
    assert [x["raw_input"] for x in att] == ["1/(s+1)", "2/(s+1)"]
    assert [float(x["score"]) for x in att] == [0.0, 1.0]
    neg = next(x for x in csv.DictReader(io.StringIO(r.text)) if x["student_id"] == "g002")
    assert neg["raw_input"] == "'-2/(s+1)"  # formula prefix neutralised for spreadsheets


def test_stats(data: dict[str, Any]) -> None:
    r = data["prof"].get(f"/api/exercises/{FAKE_ID}/stats")
    assert r.status_code == 200, r.text
    st = r.json()
    assert st["students"] == 3 and st["submissions"] == 4
    a = next(p for p in st["parts"] if p["part"] == "a")
    assert a["attempts"] == 4 and a["mean_score"] == pytest.approx(0.25)
    assert a["most_common_wrong"][0] == {"canonical": "-2/(s + 1)", "count": 2}
    assert a["verdicts"] == {"incorrect": 3, "correct": 1}


def test_manual_grading(data: dict[str, Any]) -> None:
    prof, a, aid = data["prof"], data["a"], data["free_attempt"]
    pending = prof.get("/api/attempts", params={"verdict": "pending",
                                               "exercise": FAKE_ID}).json()
    assert [p["attempt_id"] for p in pending] == [aid]
    assert prof.post(f"/api/attempts/{aid}/grade", json={"score": 5}).status_code == 422
    assert prof.post("/api/attempts/999999/grade", json={"score": 1}).status_code == 404
    for huge in (2**63, 10**30):  # beyond a database id: the field's range, not a 500
        r = prof.post(f"/api/attempts/{huge}/grade", json={"score": 1})
        assert r.status_code == 422, r.text
        assert "attempt_id" in r.text and str(2**63 - 1) in r.text
    r = prof.post(f"/api/attempts/{aid}/grade",
                  json={"score": 1.5, "feedback_en": "good", "feedback_ja": "良い"})
    assert r.status_code == 200, r.text
    assert r.json()["verdict"] == "graded" and r.json()["score"] == 1.5
    mine = a.get(f"/api/exercises/{FAKE_ID}").json()["attempts"]
    b = next(x for x in mine if x["part"] == "b")
    assert b["score"] == 1.5 and b["feedback"]["ja"] == "良い"
    gb = prof.get("/api/gradebook").json()
    g1 = next(s for s in gb["students"] if s["student_id"] == "g001")
    assert g1["scores"][FAKE_ID] == 2.5


def test_regrade_after_key_fix(setup: tuple[FastAPI, Path], data: dict[str, Any],
                               monkeypatch: pytest.MonkeyPatch) -> None:
    app, data_dir = setup
    # the key was wrong: it should have been -2/(s+1)
    monkeypatch.setitem(bank_mod._REGISTRY, FAKE_ID,
                        fake_exercise(lambda v: sympy.Integer(-2) / (S + 1)))
    assert cli.main(["--data-dir", str(data_dir), "regrade", "--exercise", FAKE_ID]) == 0
    with app.state.db.session() as s:
        rows = s.query(Attempt).filter(Attempt.exercise_id == FAKE_ID).order_by(Attempt.id)
        by_input = {}
        for row in rows:
            by_input.setdefault(row.raw_input, []).append(row)
    fixed = by_input["-2/(s+1)"]
    assert all(r.verdict == "correct" and r.score == 1.0 for r in fixed)
    assert all(r.regraded_at is not None for r in fixed)
    assert fixed[0].history[-1]["verdict"] == "incorrect"
    assert fixed[0].history[-1]["score"] == 0.0
    old_right = by_input["2/(s+1)"][0]
    assert old_right.verdict == "incorrect" and old_right.history[-1]["verdict"] == "correct"
    free = by_input["a first-order lag"][0]
    assert free.verdict == "graded" and free.score == 1.5  # hand grades are kept
    gb = data["prof"].get("/api/gradebook").json()
    g2 = next(s for s in gb["students"] if s["student_id"] == "g002")
    assert g2["scores"][FAKE_ID] == 1.0


def test_instructor_function(app: FastAPI) -> None:
    uid = create_instructor(app.state.db, "sensei2", "another pass 1")
    assert uid > 0
    c = login(app, "sensei2", "another pass 1")
    assert c.get("/api/gradebook").status_code == 200
