"""Exercise API: list, detail without keys, preview, submit, failed grading keeps the
attempt, model-answer gating, hostile input, rate limit; ex7.4 when the bank has it."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from datetime import UTC, datetime, timedelta
from itertools import count
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import sympy
from fastapi import FastAPI
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.services import accounts
from app.services import exercises as exsvc
from app.services.accounts import RateLimiter
from exercises import FreeTextAnswer, RationalFunctionAnswer, SelfCheckAnswer, specs
from exercises import bank as bank_mod
from exercises.bank import Exercise, Part
from sims.params import Text

PASSWORD = "student pass 1"
S = sympy.Symbol("s")
FAKE_ID = "ex99.1"
WORKED = "WORKED-ANSWER-TEXT"


def fake_exercise() -> Exercise:
    return Exercise(
        chapter=99, number=1, title=Text("テスト問題", "Test exercise"),
        statement=Text("ゲイン {K}、時定数 1 の一次遅れ系の伝達関数を求めよ。",
                       "Give the transfer function of a first-order lag, gain {K}, time "
                       "constant 1."),
        parts=(
            Part("a", Text("$G(s)$ は？", "What is $G(s)$?"),
                 RationalFunctionAnswer(symbols=specs("s")),
                 key=lambda v: sympy.Integer(int(v["K"])) / (S + 1)),
            Part("b", Text("理由を述べよ。", "Explain."), FreeTextAnswer(max_score=2.0),
                 key=lambda v: None, model_answer=Text(WORKED, WORKED)),
            Part("c", Text("自己採点", "Self check"), SelfCheckAnswer(),
                 key=lambda v: S**3 + 7),
        ),
        source="test", variants=lambda rng: {"K": float(rng.integers(2, 10))},
        lecture_variant={"K": 2.0})


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory, database_url: str | None
        ) -> Iterator[FastAPI]:
    try:
        bank_mod.list_exercises()  # load the real bank first (so the fake does not hide it)
    except Exception:  # noqa: BLE001 - a half-written bank must not break these tests
        pass
    mp = pytest.MonkeyPatch()
    mp.setitem(bank_mod._REGISTRY, FAKE_ID, fake_exercise())
    data: Path = tmp_path_factory.mktemp("exercise_data")
    settings = Settings(data_dir=data, workers=1, batch_workers=1, warm_scenarios=(),
                        login_rate=1000, submit_rate=1000, database_url=database_url)
    application = create_app(settings)
    with TestClient(application):
        yield application
    mp.undo()


_ids = count(1)


def student(app: FastAPI) -> TestClient:
    c = TestClient(app)
    r = c.post("/api/auth/register", json={"course_code": "DEMO", "password": PASSWORD,
                                           "student_id": f"t{next(_ids):04d}"})
    assert r.status_code == 201, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


def instructor(app: FastAPI) -> TestClient:
    name = f"prof{next(_ids)}"
    accounts.create_instructor(app.state.db, name, "instructor pass 1")
    c = TestClient(app)
    assert c.post("/api/auth/login", json={"username": name,
                                           "password": "instructor pass 1"}).status_code == 200
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


def key_for(c: TestClient) -> str:
    k = int(c.get(f"/api/exercises/{FAKE_ID}").json()["variant"]["K"])
    return f"{k}/(s+1)"


def submit(c: TestClient, answers: dict[str, str], ex: str = FAKE_ID) -> Any:
    return c.post(f"/api/exercises/{ex}/submit", json={"answers": answers})


def test_list(app: FastAPI) -> None:
    c = student(app)
    r = c.get("/api/exercises")
    assert r.status_code == 200
    items = r.json()
    fake = next(e for e in items if e["id"] == FAKE_ID)
    # the self-check part is worth no points: 1 (rational function) + 2 (free text)
    assert fake["parts"] == 3 and fake["max_score"] == 3.0 and fake["best_score"] is None
    # the chapters by number, then the papers' exercises (chapter None, a paper id)
    order = [(e["chapter"] is None, e["chapter"] or 0, e["number"]) for e in items
             if e.get("paper") is None]
    assert order == sorted(order)
    papers = [i for i, e in enumerate(items) if e.get("paper") is not None]
    assert papers == list(range(len(items) - len(papers), len(items)))
    submit(c, {"a": key_for(c)})
    fake = next(e for e in c.get("/api/exercises").json() if e["id"] == FAKE_ID)
    assert fake["best_score"] == 1.0 and fake["attempts"] == 1


def test_detail_has_no_key(app: FastAPI) -> None:
    c = student(app)
    r = c.get(f"/api/exercises/{FAKE_ID}")
    assert r.status_code == 200
    body = r.json()
    k = int(body["variant"]["K"])
    assert f"ゲイン {k}" in body["statement"]["ja"]
    assert [p["id"] for p in body["parts"]] == ["a", "b", "c"]
    text = r.text
    for secret in (f"{k}/(s + 1)", sympy.latex(sympy.Integer(k) / (S + 1)), "s^{3} + 7",
                   WORKED):
        assert secret not in text
    assert body["model_answers"] == {} and body["model_answer_available"] is False
    assert c.get("/api/exercises/ex0.0").status_code == 404


def test_preview(app: FastAPI) -> None:
    c = student(app)
    r = c.post(f"/api/exercises/{FAKE_ID}/preview", json={"answers": {"a": "3/(s+1)",
                                                                      "b": "some words"}})
    assert r.status_code == 200, r.text
    res = r.json()["results"]
    assert res["a"]["ok"] is True and res["a"]["tex"] == r"\frac{3}{s + 1}"
    assert res["b"]["ok"] is True
    r = c.post(f"/api/exercises/{FAKE_ID}/preview", json={"answers": {"a": "1/(s+"}})
    err = r.json()["results"]["a"]
    assert err["ok"] is False and isinstance(err["position"], int) and err["message"]
    assert "correct" not in r.text and "verdict" not in r.text
    r = c.post(f"/api/exercises/{FAKE_ID}/preview", json={"answers": {"zz": "1"}})
    assert r.status_code == 422
    # preview stores nothing
    assert c.get(f"/api/exercises/{FAKE_ID}").json()["attempts"] == []


def test_submit_correct_wrong_invalid(app: FastAPI) -> None:
    c = student(app)
    r = submit(c, {"a": key_for(c), "b": "because it is a lag", "c": "s^3+7"})
    assert r.status_code == 200, r.text
    res = r.json()["results"]
    a = res["a"]
    assert a["correct"] is True and a["verdict"] == "correct" and a["score"] == 1.0
    assert a["max_score"] == 1.0 and a["feedback"]["ja"] and a["feedback"]["en"]
    assert a["tex"].startswith(r"\frac")
    assert res["b"]["verdict"] == "pending" and res["b"]["score"] is None
    assert res["c"]["verdict"] == "self_check"
    assert res["c"]["model_answer"]["tex"] == "s^{3} + 7"  # self-check: shown after attempt
    r = submit(c, {"a": "1/(s+2)"})
    a = r.json()["results"]["a"]
    assert a["correct"] is False and a["verdict"] == "incorrect" and a["score"] == 0.0
    r = submit(c, {"a": "1/(s+"})
    a = r.json()["results"]["a"]
    assert a["verdict"] == "invalid" and a["correct"] is None and "position" in a
    detail = c.get(f"/api/exercises/{FAKE_ID}").json()
    assert [x["verdict"] for x in detail["attempts"]] == [
        "correct", "pending", "self_check", "incorrect", "invalid"]
    assert detail["best_score"] == 1.0
    assert submit(c, {"zz": "1"}).status_code == 422
    assert submit(c, {}).status_code == 422


def test_failed_grading_keeps_attempt(app: FastAPI, monkeypatch: pytest.MonkeyPatch) -> None:
    def boom(*_: Any) -> Any:
        raise RuntimeError("grader exploded")

    monkeypatch.setattr(exsvc, "grade_answer", boom)
    c = student(app)
    r = submit(c, {"a": "5/(s+1)"})
    assert r.status_code == 200, r.text
    a = r.json()["results"]["a"]
    assert a["verdict"] == "error" and "saved" in a["feedback"]["en"]
    assert "exploded" not in r.text
    stored = c.get(f"/api/exercises/{FAKE_ID}").json()["attempts"]
    assert len(stored) == 1 and stored[0]["answer"] == "5/(s+1)"
    assert stored[0]["verdict"] == "error"


def test_model_answer_after_three_attempts(app: FastAPI) -> None:
    c = student(app)
    for i in range(2):
        body = submit(c, {"a": f"{i}/(s+3)"}).json()
        assert body["model_answer_available"] is False and "a" not in body["model_answers"]
    assert WORKED not in c.get(f"/api/exercises/{FAKE_ID}").text
    body = submit(c, {"a": "1/(s+4)"}).json()
    assert body["model_answer_available"] is True
    k = int(c.get(f"/api/exercises/{FAKE_ID}").json()["variant"]["K"])
    detail = c.get(f"/api/exercises/{FAKE_ID}").json()
    assert detail["model_answers"]["a"]["tex"] == sympy.latex(sympy.Integer(k) / (S + 1))
    assert detail["model_answers"]["b"]["text"]["en"] == WORKED


def test_model_answer_policy_due_date(app: FastAPI) -> None:
    prof = instructor(app)
    c = student(app)
    past = (datetime.now(UTC) - timedelta(hours=1)).isoformat()
    future = (datetime.now(UTC) + timedelta(days=3)).isoformat()
    r = prof.put(f"/api/exercises/{FAKE_ID}/policy",
                 json={"show_after_attempts": None, "due_at": future})
    assert r.status_code == 200, r.text
    try:
        for _ in range(4):
            submit(c, {"a": "1/(s+9)"})
        assert c.get(f"/api/exercises/{FAKE_ID}").json()["model_answer_available"] is False
        assert prof.put(f"/api/exercises/{FAKE_ID}/policy",
                        json={"show_after_attempts": None, "due_at": past}).status_code == 200
        fresh = student(app)
        detail = fresh.get(f"/api/exercises/{FAKE_ID}").json()
        assert detail["model_answer_available"] is True and "a" in detail["model_answers"]
        assert c.put(f"/api/exercises/{FAKE_ID}/policy",
                     json={"show_after_attempts": 0}).status_code == 403
        assert prof.put(f"/api/exercises/{FAKE_ID}/policy",
                        json={"due_at": "2024-01-01T00:00:00"}).status_code == 422
    finally:
        prof.put(f"/api/exercises/{FAKE_ID}/policy", json={"show_after_attempts": 3})


HOSTILE = {
    "import": "__import__('os')",
    "tower": "9^9^9^9",
    "deep": "(" * 1000 + "1" + ")" * 1000,
    "dunder": "().__class__.__bases__",
}


@pytest.mark.parametrize("text", list(HOSTILE.values()), ids=list(HOSTILE))
def test_hostile_input(app: FastAPI, text: str) -> None:
    c = student(app)
    t0 = time.perf_counter()
    r = submit(c, {"a": text})
    assert time.perf_counter() - t0 < 5.0
    assert r.status_code == 200, r.text
    a = r.json()["results"]["a"]
    assert a["verdict"] == "invalid" and a["feedback"]["en"]
    r = c.post(f"/api/exercises/{FAKE_ID}/preview", json={"answers": {"a": text}})
    assert r.status_code == 200 and r.json()["results"]["a"]["ok"] is False
    assert c.get("/api/health").status_code == 200


def test_oversized_bodies(app: FastAPI) -> None:
    c = student(app)
    r = submit(c, {"a": "s+" * 50_000 + "1"})  # 100 kB
    assert r.status_code == 413 and "too large" in r.json()["detail"]
    r = submit(c, {"a": "s+" * 3000 + "1"})  # 6 kB: over the 5000-character part limit
    assert r.status_code == 422
    r = submit(c, {"a": "s+" * 999 + "1"})  # under the limit: the parser answers
    assert r.status_code == 200 and r.json()["results"]["a"]["verdict"] in (
        "invalid", "incorrect")
    assert c.get(f"/api/exercises/{FAKE_ID}").json()["attempts"][0]["answer"].startswith("s+")
    assert c.get("/api/health").status_code == 200


def test_submit_rate_limited(app: FastAPI) -> None:
    c = student(app)
    app.state.submit_limiter = RateLimiter(3)
    try:
        codes = [submit(c, {"a": "1"}).status_code for _ in range(4)]
        assert codes == [200, 200, 200, 429]
    finally:
        app.state.submit_limiter = RateLimiter(1000)


def test_students_see_only_their_attempts(app: FastAPI) -> None:
    a, b = student(app), student(app)
    submit(a, {"a": "1/(s+11)"})
    detail = b.get(f"/api/exercises/{FAKE_ID}").json()
    assert detail["attempts"] == [] and "s + 11" not in json.dumps(detail)
    assert b.get("/api/attempts").status_code == 403
    assert b.get("/api/attempts.csv").status_code == 403


def _key_strings(key: Any) -> list[str]:
    """Texts by which a key could show up in a response: whole and element by element."""
    if isinstance(key, sympy.MatrixBase):
        out = [str(key), sympy.latex(key)]
        for e in key:
            out += _key_strings(e)
        return out
    if isinstance(key, sympy.Basic) and not key.is_number:
        return [str(key), sympy.latex(key)]
    if isinstance(key, np.ndarray):
        return [sympy.latex(sympy.Matrix(key.tolist()))]
    return []


def test_key_strings_cover_matrices() -> None:
    # the leak check below must look inside a Matrix (a Matrix is not a sympy.Basic)
    w = sympy.Symbol("omega_n", positive=True)
    found = _key_strings(sympy.Matrix([[2 * w], [2 * w**2]]))
    assert "2*omega_n**2" in found and "2 \\omega_{n}^{2}" in found


def test_ex7_4(app: FastAPI) -> None:
    ex = bank_mod.get_exercise("ex7.4")
    c = student(app)
    r = c.get("/api/exercises/ex7.4")
    assert r.status_code == 200
    body = r.json()
    assert [p["id"] for p in body["parts"]] == [p.id for p in ex.parts]
    (part,) = ex.parts
    key = part.key(body["variant"])
    leaks = [s for s in _key_strings(key) if len(s) > 6]
    assert leaks, "the leak check has nothing to look for"
    for s in leaks:
        assert s not in r.text, f"key of part {part.id} leaked: {s}"
    # wrong first (an observer gain with the poles at -2 omega_n), then the appendix's K
    r = submit(c, {part.id: "[4*omega_n; 4*omega_n^2]"}, ex="ex7.4")
    assert r.status_code == 200, r.text
    assert r.json()["results"][part.id]["verdict"] == "incorrect"
    r = submit(c, {part.id: "[2*omega_n; 2*omega_n^2]"}, ex="ex7.4")
    assert r.status_code == 200, r.text
    res = r.json()["results"][part.id]
    assert res["verdict"] == "correct", res
    assert res["score"] == res["max_score"] > 0
