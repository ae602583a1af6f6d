"""Identity (issue 14, item 6, and the hashing part of item 3), on SQLite and PostgreSQL.

Squatting refused (roster courses), no id enumeration (a taken id and one not on the roster
answer alike), role-imitating display names refused, weak passwords refused naming the
rule, password change and instructor reset (ending sessions), registrations pending
approval, X-Forwarded-For ignored unless its proxy is trusted, and password hashing
bounded: at most two hashes at once, none before the cheap checks.

argon2 runs with small parameters here (the rules and the bounds are what is tested, not
argon2's cost): the module stays within a few seconds.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from datetime import timedelta
from pathlib import Path
from typing import Any

import pytest
import uvicorn
from argon2 import PasswordHasher
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import select, text, update

from app.__main__ import proxy_options
from app.config import Settings
from app.db import Course, Database, User, alembic_config, utcnow
from app.main import create_app
from app.services import accounts, identity, passwords
from app.services.accounts import RateLimiter
from app.services.passwords import HashGate, password_problem

PASSWORD = "student pass 1"
INSTRUCTOR_PW = "instructor pass 1"


class CountingHasher:
    """argon2 with small parameters that counts its hashes and the most run at once."""

    def __init__(self, delay: float = 0.0):
        self._inner = PasswordHasher(time_cost=1, memory_cost=1024, parallelism=1)
        self.delay = delay
        self.calls = 0
        self.running = 0
        self.most = 0
        self._lock = threading.Lock()

    def _count(self, fn: Any, *args: Any) -> Any:
        with self._lock:
            self.calls += 1
            self.running += 1
            self.most = max(self.most, self.running)
        try:
            time.sleep(self.delay)  # a hash takes time: let the concurrent ones overlap
            return fn(*args)
        finally:
            with self._lock:
                self.running -= 1

    def hash(self, password: str) -> str:
        return self._count(self._inner.hash, password)

    def verify(self, pw_hash: str, password: str) -> bool:
        return self._count(self._inner.verify, pw_hash, password)

    def check_needs_rehash(self, pw_hash: str) -> bool:
        return self._inner.check_needs_rehash(pw_hash)


@pytest.fixture(scope="module")
def hasher() -> Iterator[CountingHasher]:
    h = CountingHasher()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(accounts, "_hasher", h)
        mp.setattr(accounts, "_DUMMY_HASH", h.hash("timing equaliser"))
        yield h


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory, database_url: str | None,
        hasher: CountingHasher) -> Iterator[FastAPI]:
    data: Path = tmp_path_factory.mktemp("identity_data")
    settings = Settings(data_dir=data, workers=1, batch_workers=1, warm_scenarios=(),
                        login_rate=1000, submit_rate=1000, database_url=database_url)
    application = create_app(settings)
    with TestClient(application):
        db: Database = application.state.db
        if database_url:  # the module's PostgreSQL database is shared by both app runs
            with db.session() as s:
                s.execute(text("DELETE FROM users"))
                s.execute(text("DELETE FROM courses WHERE code <> 'DEMO'"))
        accounts.create_instructor(db, "sensei", INSTRUCTOR_PW, course_code="LAB1")
        accounts.create_instructor(db, "sensei", INSTRUCTOR_PW, course_code="LAB2")
        accounts.create_instructor(db, "other", INSTRUCTOR_PW, course_code="LAB3")
        yield application


def login(app: FastAPI, name: str, password: str, **kw: Any) -> TestClient:
    c = TestClient(app, **kw)
    r = c.post("/api/auth/login", json={"username": name, "password": password})
    assert r.status_code == 200, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


@pytest.fixture(scope="module")
def sensei(app: FastAPI) -> TestClient:
    return login(app, "sensei", INSTRUCTOR_PW)


def register(app: FastAPI, student_id: str, code: str = "DEMO", password: str = PASSWORD,
             display_name: str = "") -> Any:
    c = TestClient(app)
    r = c.post("/api/auth/register", json={"course_code": code, "student_id": student_id,
                                           "password": password, "display_name": display_name})
    r.client = c  # type: ignore[attr-defined]
    return r


def db_of(app: FastAPI) -> Database:
    return app.state.db


# --------------------------------------------------------------------------------------------
# registration: roster, squatting, enumeration, cheap checks first
# --------------------------------------------------------------------------------------------


def test_new_courses_admit_their_roster_and_demo_stays_open(app: FastAPI) -> None:
    with db_of(app).session() as s:
        modes = dict(s.execute(select(Course.code, Course.registration)).all())
    assert modes["DEMO"] == "open"
    assert modes["LAB1"] == modes["LAB2"] == modes["LAB3"] == "roster"


def test_squatting_refused_and_a_taken_id_answers_like_an_unlisted_one(
        app: FastAPI, sensei: TestClient, hasher: CountingHasher) -> None:
    csv_text = ("\ufeffstudent_id,name\n24t0001,山田 太郎\n24T0002\nbad id!,x\n"
                '24t0003,"Suzuki, Ichiro"\n24t0001,again\n')
    r = sensei.post("/api/auth/courses/LAB1/roster", json={"csv": csv_text})
    assert r.status_code == 200, r.text
    body = r.json()
    assert (body["added"], body["total"]) == (3, 3)
    assert [(x["line"], x["reason"]) for x in body["refused"]] == [(4, "student_id"),
                                                                   (6, "duplicate")]
    calls = hasher.calls
    squat = register(app, "24t9999", "LAB1")  # not on the roster
    assert hasher.calls == calls  # refused before any hashing
    assert squat.status_code == 403 and squat.json()["code"] == "registration_refused"
    assert "ask your instructor" in squat.json()["detail"]
    real = register(app, "24T0001", "LAB1", display_name="someone else")
    assert real.status_code == 201, real.text
    assert real.json()["user"]["display_name"] == "山田 太郎"  # the roster's name wins
    again = register(app, "24t0001", "lab1")
    assert (again.status_code, again.json()) == (squat.status_code, squat.json())
    # an id taken in another course is just as unavailable; and in the open demo course
    assert register(app, "24t0001", "DEMO").json() == squat.json()
    overview = sensei.get("/api/auth/courses/LAB1").json()
    assert {r["student_id"]: r["registered"] for r in overview["roster"]} == {
        "24t0001": True, "24t0002": False, "24t0003": False}
    assert [r["name"] for r in overview["roster"]][2] == "Suzuki, Ichiro"
    # off the roster: the id can no longer register
    assert sensei.delete("/api/auth/courses/LAB1/roster/24t0002").status_code == 200
    assert register(app, "24t0002", "LAB1").json() == squat.json()


def test_everything_cheap_is_checked_before_the_password_is_hashed(
        app: FastAPI, hasher: CountingHasher) -> None:
    calls = hasher.calls
    assert register(app, "24t0100", "NOPE").json()["code"] == "unknown_course"
    assert register(app, "24t0100", password="short").json()["rule"] == "length"
    assert register(app, "24t0100", display_name="先生").json()["code"] == "display_name"
    assert register(app, "bad id!").status_code == 422
    assert hasher.calls == calls


def test_instructor_routes_are_for_the_instructors_of_the_course(
        app: FastAPI, sensei: TestClient) -> None:
    other = login(app, "other", INSTRUCTOR_PW)
    # another instructor's course answers like a missing one
    for c in (other,):
        assert c.get("/api/auth/courses/LAB1").status_code == 404
        assert c.post("/api/auth/courses/LAB1/roster", json={"csv": "x1"}).status_code == 404
        assert c.post("/api/auth/courses/LAB1/students/24t0001/reset-password"
                      ).status_code == 404
    assert other.get("/api/auth/courses/NOPE").status_code == 404
    assert [c["code"] for c in sensei.get("/api/auth/courses").json()] == ["LAB1", "LAB2"]
    student = register(app, "s2001").client
    student.headers["X-CSRF-Token"] = student.cookies.get("csrf_token") or ""
    assert student.get("/api/auth/courses").status_code == 403
    r = sensei.put("/api/auth/courses/LAB1/registration", json={"mode": "anything"})
    assert r.status_code == 422 and r.json()["code"] == "mode"


# --------------------------------------------------------------------------------------------
# display names
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", [
    "sensei (instructor)", "Teacher Bob", "ＴＥＡＣＨＥＲ", "山田先生", "教員 山田", "ｾﾝｾｲ",
    "TA Suzuki", "Suzuki (TA)", "s.e.n.s.e.i", "admin", "SuperAdmin", "Prof. Yamada",
    "Mr.Professor", "bob\u202egnp.exe", "zero\u200bwidth", "tab\there", "new\nline",
    "a\u0301\u0301\u0301\u0301"])
def test_role_imitating_or_hidden_character_names_are_refused(name: str) -> None:
    with pytest.raises(accounts.AccountError) as err:
        accounts.check_display_name(name)
    assert err.value.status == 422 and err.value.code == "display_name"


@pytest.mark.parametrize(("name", "stored"), [
    ("山田 花子", "山田 花子"), ("Ta Van Minh", "Ta Van Minh"), ("ｙａｍａｄａ", "yamada"),
    ("Badminton  Taro", "Badminton Taro"), ("Tanaka Ｔａｒｏ", "Tanaka Taro"), ("", "")])
def test_ordinary_names_pass_normalised(name: str, stored: str) -> None:
    assert accounts.check_display_name(name) == stored


def test_role_names_refused_over_http_and_the_id_counts_without_a_name(app: FastAPI) -> None:
    r = register(app, "s3001", display_name="sensei (instructor)")
    assert r.status_code == 422 and r.json()["code"] == "display_name"
    assert r.json()["reason"] == "role"
    r = register(app, "teacher")  # no display name: the id is shown, so it is checked
    assert r.status_code == 422 and r.json()["code"] == "display_name"


# --------------------------------------------------------------------------------------------
# password rules
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("password", "rule"), [
    (" " * 8, "length"), ("password", "length"), ("12345678", "length"), ("x" * 257, "length"),
    (" " * 12, "whitespace"), ("\u3000" * 12, "whitespace"),
    ("password1234", "common"), ("Password2024!", "common"), ("P@ssw0rd 2025", "common"),
    ("qwertyuiop12", "common"), ("iloveyou2024", "common"), ("sakura123456", "common"),
    ("correcthorsebatterystaple", "common"), ("passwordpassword", "common"),
    ("aaaaaaaaaaaa", "pattern"), ("abababababab", "pattern"), ("987654321098", "pattern"),
    ("qwerqwerqwer", "pattern"), ("zxcvbnm,./as", "pattern"), ("mnbvcxzlkjhg", "pattern"),
    ("my id 24t0042!", "user_id"), ("24T0042 secret", "user_id")])
def test_weak_passwords_are_refused_naming_the_rule(password: str, rule: str) -> None:
    assert password_problem(password, "24t0042") == rule


@pytest.mark.parametrize("password", [
    "correct horse 1", "student pass 1", "Tr0ub4dor&3x", "kangaroo jumps high",
    "制御工学はとても楽しいです", "blue sky above tokyo", "x" * 3 + "Kq7 vbw Lp9"])
def test_reasonable_passwords_pass(password: str) -> None:
    assert password_problem(password, "24t0042") is None


def test_the_bundled_list_is_a_few_thousand_entries() -> None:
    common = passwords.common_passwords()
    assert 2000 <= len(common) <= 20000
    assert {"password", "qwerty", "iloveyou", "sakura", "controllab"} <= common


def test_weak_password_over_http_says_which_rule(app: FastAPI) -> None:
    r = register(app, "s4001", password="password1234")
    assert r.status_code == 422
    assert r.json()["code"] == "password_rule" and r.json()["rule"] == "common"
    [entry] = r.json()["detail"]  # the contract's 422: a list naming the field
    assert entry["field"] == "password" and "common" in entry["msg"]
    r = register(app, "s4001", password="short")
    assert r.json()["rule"] == "length" and "12–256" in r.json()["detail"][0]["msg"]


# --------------------------------------------------------------------------------------------
# password change, instructor reset
# --------------------------------------------------------------------------------------------


def test_password_change_ends_the_other_sessions(app: FastAPI) -> None:
    a = register(app, "s5001").client
    a.headers["X-CSRF-Token"] = a.cookies.get("csrf_token") or ""
    b = login(app, "s5001", PASSWORD)
    change = {"current_password": PASSWORD, "new_password": "a brand new secret"}
    r = TestClient(app, cookies=a.cookies).post("/api/auth/password", json=change)
    assert r.status_code == 403 and "CSRF" in r.json()["detail"]
    r = a.post("/api/auth/password", json={**change, "current_password": "wrong one here"})
    assert r.status_code == 403 and r.json()["code"] == "wrong_password"
    r = a.post("/api/auth/password", json={**change, "new_password": "s5001 is me!"})
    assert r.status_code == 422 and r.json()["rule"] == "user_id"
    r = a.post("/api/auth/password", json={**change, "new_password": PASSWORD})
    assert r.status_code == 422 and r.json()["rule"] == "reuse"
    assert b.get("/api/auth/me").status_code == 200  # nothing changed yet
    r = a.post("/api/auth/password", json=change)
    assert r.status_code == 200, r.text
    assert b.get("/api/auth/me").status_code == 401  # the other session ended
    assert a.get("/api/auth/me").status_code == 200  # this browser got a new one
    assert TestClient(app).post("/api/auth/login", json={
        "student_id": "s5001", "password": PASSWORD}).status_code == 401
    login(app, "s5001", "a brand new secret")


def test_instructor_reset_gives_a_temporary_password_to_change_first(
        app: FastAPI, sensei: TestClient) -> None:
    sensei.post("/api/auth/courses/LAB2/roster", json={"csv": "24t0700\n"})
    student = register(app, "24t0700", "LAB2").client
    assert student.get("/api/auth/me").status_code == 200
    r = sensei.post("/api/auth/courses/LAB2/students/24T0700/reset-password")
    assert r.status_code == 200 and r.headers["cache-control"] == "no-store"
    temp = r.json()["temporary_password"]
    assert len(temp) == 19 and password_problem(temp) is None
    assert student.get("/api/auth/me").status_code == 401  # logged out everywhere
    c = TestClient(app)
    assert c.post("/api/auth/login", json={"student_id": "24t0700",
                                           "password": PASSWORD}).status_code == 401
    r = c.post("/api/auth/login", json={"student_id": "24t0700", "password": temp})
    assert r.status_code == 403 and r.json()["code"] == "password_change_required"
    assert "cl_session" not in c.cookies  # a temporary password opens no session
    assert sensei.get("/api/auth/courses/LAB2").json()["students"][0][
        "temporary_password"] is True
    r = c.post("/api/auth/password", json={"student_id": "24t0700", "current_password": temp,
                                           "new_password": "my own new secret"})
    assert r.status_code == 200, r.text
    assert c.get("/api/auth/me").json()["user"]["username"] == "24t0700"
    assert TestClient(app).post("/api/auth/login", json={
        "student_id": "24t0700", "password": temp}).status_code == 401
    # an expired temporary password is a wrong one
    temp = sensei.post("/api/auth/courses/LAB2/students/24t0700/reset-password").json()[
        "temporary_password"]
    with db_of(app).session() as s:
        s.execute(update(User).where(User.username == "24t0700")
                  .values(password_expires_at=utcnow() - timedelta(seconds=1)))
    assert TestClient(app).post("/api/auth/login", json={
        "student_id": "24t0700", "password": temp}).status_code == 401
    # only students of the instructor's course
    assert sensei.post("/api/auth/courses/LAB2/students/s5001/reset-password"
                       ).json()["code"] == "unknown_student"


# --------------------------------------------------------------------------------------------
# approval
# --------------------------------------------------------------------------------------------


def test_approval_mode_registrations_wait(app: FastAPI, sensei: TestClient) -> None:
    assert sensei.put("/api/auth/courses/LAB2/registration",
                      json={"mode": "approval"}).json() == {"registration": "approval"}
    r = register(app, "s6001", "LAB2", display_name="Hanako")
    assert r.status_code == 202 and r.json()["pending"] is True
    assert "cl_session" not in r.client.cookies
    c = TestClient(app)
    r = c.post("/api/auth/login", json={"student_id": "s6001", "password": PASSWORD})
    assert r.status_code == 403 and r.json()["code"] == "approval_pending"
    assert "cl_session" not in c.cookies
    # a wrong password says nothing about the pending account
    r = c.post("/api/auth/login", json={"student_id": "s6001", "password": "not the one!"})
    assert r.status_code == 401
    students = sensei.get("/api/auth/courses/LAB2").json()["students"]
    assert [s["student_id"] for s in students if s["status"] == "pending"] == ["s6001"]
    assert sensei.get("/api/auth/courses").json()[1]["pending"] == 1
    assert sensei.post("/api/auth/courses/LAB2/students/s6001/approve").status_code == 200
    login(app, "s6001", PASSWORD)
    assert sensei.post("/api/auth/courses/LAB2/students/s6001/reject").status_code == 409
    # a rejected registration is deleted: the id may register again
    assert register(app, "s6002", "LAB2").status_code == 202
    assert sensei.post("/api/auth/courses/LAB2/students/s6002/reject").status_code == 200
    assert register(app, "s6002", "LAB2").status_code == 202


# --------------------------------------------------------------------------------------------
# client address behind a proxy
# --------------------------------------------------------------------------------------------


def _served(app: FastAPI, settings: Settings) -> TestClient:
    """The app as ``python -m app`` serves it (uvicorn's proxy-header middleware, if
    configured), reached from a local proxy at 127.0.0.1."""
    config = uvicorn.Config(app, log_config=None, **proxy_options(settings))
    config.load()
    return TestClient(config.loaded_app, client=("127.0.0.1", 50123))


@pytest.mark.parametrize("trusted", [None, "127.0.0.1"], ids=["default", "trusted"])
def test_forwarded_for_is_ignored_unless_the_proxy_is_trusted(app: FastAPI,
                                                              trusted: str | None) -> None:
    settings = Settings.from_env({"CONTROL_LAB_FORWARDED_ALLOW_IPS": trusted or ""})
    assert settings.forwarded_allow_ips == trusted
    assert proxy_options(settings)["proxy_headers"] is bool(trusted)
    c = _served(app, settings)
    saved = app.state.login_limiter
    app.state.login_limiter = RateLimiter(3)
    try:
        codes = [c.post("/api/auth/login", json={"student_id": "nobody", "password": "x"},
                        headers={"X-Forwarded-For": f"203.0.113.{i}"}).status_code
                 for i in range(4)]
        if trusted:  # each address its own bucket: as the proxy says
            assert codes == [401] * 4
            same = [c.post("/api/auth/login", json={"student_id": "nobody", "password": "x"},
                           headers={"X-Forwarded-For": "198.51.100.7"}).status_code
                    for _ in range(4)]
            assert same == [401] * 3 + [429]
        else:  # rotating the header does not escape the limit of 127.0.0.1
            assert codes == [401] * 3 + [429]
    finally:
        app.state.login_limiter = saved


# --------------------------------------------------------------------------------------------
# bounded hashing
# --------------------------------------------------------------------------------------------


def test_a_login_burst_runs_at_most_two_hashes_at_once(
        app: FastAPI, hasher: CountingHasher, monkeypatch: pytest.MonkeyPatch) -> None:
    register(app, "s7001")
    gate = HashGate(concurrency=2, max_waiting=8, timeout=5.0)
    monkeypatch.setattr(passwords, "GATE", gate)
    monkeypatch.setattr(hasher, "delay", 0.05)
    hasher.most = 0
    n = 40
    start = threading.Barrier(n)
    codes: list[int] = []
    retry: list[str | None] = []

    def one() -> None:
        c = TestClient(app)
        start.wait()
        r = c.post("/api/auth/login", json={"student_id": "s7001", "password": "wrong pass"})
        codes.append(r.status_code)
        retry.append(r.headers.get("retry-after"))

    threads = [threading.Thread(target=one) for _ in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert len(codes) == n and set(codes) <= {401, 503}
    assert hasher.most <= 2 and gate.peak <= 2  # measured in the hasher, and the gate's own
    assert codes.count(401) >= 2 and 503 in codes  # the overflow refused, not queued
    assert all(ra for code, ra in zip(codes, retry, strict=True) if code == 503)
    assert gate.active == gate.waiting == 0


# --------------------------------------------------------------------------------------------
# the migration of an existing database
# --------------------------------------------------------------------------------------------


def test_existing_courses_become_roster_courses_and_demo_stays_open(tmp_path: Path) -> None:
    from alembic import command

    url = f"sqlite:///{tmp_path / 'old.sqlite'}"
    db = Database(url)
    cfg = alembic_config(url)
    try:
        with db.engine.begin() as conn:
            cfg.attributes["connection"] = conn
            command.upgrade(cfg, "0003_course_answers")
        with db.engine.begin() as conn:
            for code in ("DEMO", "OLD1"):
                conn.execute(text("INSERT INTO courses (code, title, created_at) VALUES "
                                  "(:c, :c, CURRENT_TIMESTAMP)"), {"c": code})
        db.migrate()
        with db.session() as s:
            modes = dict(s.execute(select(Course.code, Course.registration)).all())
        assert modes == {"DEMO": "open", "OLD1": "roster"}
    finally:
        db.close()


def test_parse_roster_reads_tabs_semicolons_and_headers() -> None:
    rows, refused = identity.parse_roster("学籍番号\t氏名\n24T0001\t山田\u3000太郎\n\n24t0002\n")
    assert rows == [("24t0001", "山田 太郎"), ("24t0002", "")] and refused == []
    rows, _ = identity.parse_roster("24t0001;Yamada\n24t0002;Suzuki\n")
    assert rows == [("24t0001", "Yamada"), ("24t0002", "Suzuki")]
    rows, refused = identity.parse_roster("24t0001,bad\u202ename\n")
    assert rows == [] and refused[0]["reason"] == "name"
