"""Accounts: register in DEMO, login/logout, wrong password, duplicates, cookie flags, CSRF,
rate limits, the instructor CLI."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import pytest
from fastapi import FastAPI, HTTPException
from fastapi.testclient import TestClient

from app import cli
from app.config import Settings
from app.main import create_app
from app.routers.auth import CSRF_COOKIE, SESSION_COOKIE, rate_limit
from app.services.accounts import RateLimiter

PASSWORD = "correct horse 1"


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory, database_url: str | None
        ) -> Iterator[FastAPI]:
    data: Path = tmp_path_factory.mktemp("auth_data")
    settings = Settings(data_dir=data, workers=1, batch_workers=1, warm_scenarios=(),
                        login_rate=1000, submit_rate=1000, database_url=database_url)
    application = create_app(settings)
    with TestClient(application):
        yield application


def new_client(app: FastAPI) -> TestClient:
    return TestClient(app)


def register(c: TestClient, student_id: str, password: str = PASSWORD,
             code: str = "DEMO") -> object:
    return c.post("/api/auth/register", json={"course_code": code, "student_id": student_id,
                                              "password": password})


def csrf(c: TestClient) -> dict[str, str]:
    return {"X-CSRF-Token": c.cookies.get("csrf_token") or ""}


def test_register_in_demo_sets_session(app: FastAPI) -> None:
    c = new_client(app)
    r = register(c, "S1001")
    assert r.status_code == 201, r.text
    body = r.json()
    assert body["user"]["student_id"] == "s1001"
    assert body["user"]["role"] == "student" and body["user"]["course"] == "DEMO"
    assert body["csrf_token"] == c.cookies.get("csrf_token")
    me = c.get("/api/auth/me")
    assert me.status_code == 200 and me.json()["user"]["username"] == "s1001"
    assert "password" not in me.text and "hash" not in me.text


def test_cookie_flags(app: FastAPI) -> None:
    c = new_client(app)
    r = register(c, "s1002")
    cookies = r.headers.get_list("set-cookie")
    session = next(h for h in cookies if h.startswith("cl_session="))
    token = next(h for h in cookies if h.startswith("csrf_token="))
    assert "httponly" in session.lower() and "samesite=lax" in session.lower()
    assert "httponly" not in token.lower() and "samesite=lax" in token.lower()
    assert "secure" not in session.lower()  # plain http test server
    r = c.post("/api/auth/login", json={"student_id": "s1002", "password": PASSWORD},
               headers={"X-Forwarded-Proto": "https"})
    assert r.status_code == 200
    assert all("secure" in h.lower() for h in r.headers.get_list("set-cookie"))


def test_unknown_course_and_duplicate(app: FastAPI) -> None:
    c = new_client(app)
    assert register(c, "s1003", code="NOPE").status_code == 400
    assert register(c, "s1003").status_code == 201
    # case-insensitive ids; a taken id answers like one not on a roster (no enumeration)
    r = register(new_client(app), "S1003")
    assert r.status_code == 403 and r.json()["code"] == "registration_refused"
    r = register(new_client(app), "s1004", password="short")
    assert r.status_code == 422 and r.json()["rule"] == "length"
    assert register(new_client(app), "bad id!").status_code == 422


def test_login_logout_wrong_password(app: FastAPI) -> None:
    register(new_client(app), "s1005")
    c = new_client(app)
    r = c.post("/api/auth/login", json={"student_id": "s1005", "password": "wrong password"})
    assert r.status_code == 401 and "cl_session" not in c.cookies
    r = c.post("/api/auth/login", json={"student_id": "nobody", "password": PASSWORD})
    assert r.status_code == 401
    assert c.get("/api/auth/me").status_code == 401
    r = c.post("/api/auth/login", json={"student_id": "S1005", "password": PASSWORD})
    assert r.status_code == 200, r.text
    assert c.get("/api/auth/me").status_code == 200
    old_session = c.cookies.get("cl_session")
    r = c.post("/api/auth/logout", headers=csrf(c))
    assert r.status_code == 200 and r.json() == {"ok": True}
    assert c.get("/api/auth/me").status_code == 401
    # the old token is dead on the server, not only deleted in the browser
    c2 = new_client(app)
    c2.cookies.set("cl_session", old_session or "")
    assert c2.get("/api/auth/me").status_code == 401


def test_csrf_required_on_cookie_writes(app: FastAPI) -> None:
    c = new_client(app)
    register(c, "s1006")
    r = c.post("/api/auth/logout")
    assert r.status_code == 403 and "CSRF" in r.json()["detail"]
    r = c.post("/api/auth/logout", headers={"X-CSRF-Token": "forged"})
    assert r.status_code == 403
    assert c.get("/api/auth/me").status_code == 200  # still logged in
    assert c.post("/api/auth/logout", headers=csrf(c)).status_code == 200


def test_csrf_token_is_bound_to_the_session(app: FastAPI) -> None:
    """Kills «CSRF compares header to cookie only»: an attacker who can plant a cookie
    (a sibling subdomain, plain http) sends a matching forged cookie + header; the token
    must equal the one stored with *this* session."""
    c = new_client(app)
    register(c, "s1010")
    forged = TestClient(app)
    forged.cookies.set(SESSION_COOKIE, c.cookies.get(SESSION_COOKIE) or "")
    forged.cookies.set(CSRF_COOKIE, "forged-but-matching")
    r = forged.post("/api/auth/logout", headers={"X-CSRF-Token": "forged-but-matching"})
    assert r.status_code == 403 and "CSRF" in r.json()["detail"]
    # another live session's genuine token does not unlock this one either
    other = new_client(app)
    register(other, "s1011")
    token = other.cookies.get(CSRF_COOKIE) or ""
    forged.cookies.set(CSRF_COOKIE, token)
    assert forged.post("/api/auth/logout", headers={"X-CSRF-Token": token}).status_code == 403
    assert c.get("/api/auth/me").status_code == 200  # the victim is still logged in
    assert c.post("/api/auth/logout", headers=csrf(c)).status_code == 200


def test_cross_origin_login_refused(app: FastAPI) -> None:
    register(new_client(app), "s1007")
    c = new_client(app)
    body = {"student_id": "s1007", "password": PASSWORD}
    r = c.post("/api/auth/login", json=body, headers={"Origin": "https://evil.example"})
    assert r.status_code == 403
    r = c.post("/api/auth/login", json=body, headers={"Origin": "http://testserver"})
    assert r.status_code == 200


def test_login_rate_limited(app: FastAPI) -> None:
    register(new_client(app), "s1008")
    app.state.login_limiter = RateLimiter(10)  # the default: 10 per minute per user and IP
    # refilled per hour here, not per minute: on a loaded machine 11 argon2 logins can take
    # longer than the 6 s one token takes to come back, and the 11th would pass
    app.state.login_limiter.rate = 10 / 3600
    try:
        c = new_client(app)
        codes = [c.post("/api/auth/login", json={"student_id": "s1008",
                                                 "password": "wrong password"}).status_code
                 for _ in range(11)]
        assert codes[:10] == [401] * 10 and codes[10] == 429
        r = c.post("/api/auth/login", json={"student_id": "s1008", "password": PASSWORD})
        assert r.status_code == 429 and int(r.headers["Retry-After"]) >= 1
    finally:
        app.state.login_limiter = RateLimiter(1000)


def test_rate_limiter_refills() -> None:
    rl = RateLimiter(60)  # one token per second
    assert all(rl.hit("k", now=0.0) == 0 for _ in range(60))
    assert rl.hit("k", now=0.0) > 0
    assert rl.hit("k", now=1.01) == 0
    assert rl.hit("other", now=0.0) == 0


def test_unauthenticated_is_401(app: FastAPI) -> None:
    c = new_client(app)
    assert c.get("/api/exercises").status_code == 401
    assert c.post("/api/exercises/ex1.1/submit", json={"answers": {"a": "1"}}).status_code == 401
    assert c.get("/api/gradebook").status_code == 401


@pytest.mark.parametrize("data_dir_after", [False, True], ids=["before", "after"])
def test_create_instructor_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                               data_dir_after: bool) -> None:
    """``--data-dir`` before the sub-command or after it (as people type it)."""
    pw = tmp_path / "pw"
    pw.write_text("instructor pass 1\n")
    data = tmp_path / "data"
    command = ["create-instructor", "--username", "prof", "--password-file", str(pw)]
    argv = ([*command[:1], "--data-dir", str(data), *command[1:]] if data_dir_after
            else ["--data-dir", str(data), *command])
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "prof" in out and "instructor pass" not in out
    application = create_app(Settings(data_dir=data, workers=1, batch_workers=1,
                                      warm_scenarios=()))
    with TestClient(application) as c:
        r = c.post("/api/auth/login", json={"username": "prof", "password": "instructor pass 1"})
        assert r.status_code == 200, r.text
        assert r.json()["user"]["role"] == "instructor"
        assert c.get("/api/gradebook").status_code == 200


@pytest.mark.parametrize("command", [["create-instructor", "--username", "u"], ["regrade"],
                                     ["migrate"]])
def test_cli_database_options_in_either_position(command: list[str]) -> None:
    parse = cli.build_parser().parse_args
    for before, after in ((["--data-dir", "D"], []), ([], ["--data-dir", "D"])):
        args = parse([*before, command[0], *after, *command[1:]])
        assert (args.data_dir, args.database_url) == (Path("D"), None), (before, after)
    # given after the sub-command it wins; absent there, the one before it is kept
    args = parse(["--data-dir", "A", "--database-url", "sqlite:///x", command[0],
                  "--data-dir", "B", *command[1:]])
    assert (args.data_dir, args.database_url) == (Path("B"), "sqlite:///x")
    assert parse(command).data_dir is None


def test_rate_limit_refuses_even_a_sub_second_wait() -> None:
    """A bucket refilled twice a second: the request after it is empty waits 0.5 s, and is
    refused with Retry-After 1 (whole seconds, at least one), not let through."""
    lim = RateLimiter(per_minute=120)
    request = SimpleNamespace(app=SimpleNamespace(state=SimpleNamespace(login_limiter=lim)))
    for _ in range(120):
        rate_limit(request, "login", "10.0.0.1")  # type: ignore[arg-type]
    with pytest.raises(HTTPException) as err:
        rate_limit(request, "login", "10.0.0.1")  # type: ignore[arg-type]
    assert err.value.status_code == 429
    assert err.value.headers == {"Retry-After": "1"}
    rate_limit(request, "login", "10.0.0.2")  # type: ignore[arg-type]  # another key: own bucket
