"""Who may use the hardware bridge (issue 14, item 1): each attack of the review fails.

Anonymous control is 401; a cross-site form POST to the e-stop is 401/403; a free path in
``connect`` gets one answer whatever is at that path (no file-existence oracle, nothing
opened); a student uses virtual devices but a real port only while an instructor of their
course has the bench open; another user gets 403 without learning who holds the device;
the port list names the device to its holder and to instructors only; an idle lease
expires (a run going keeps it); an instructor revokes a lease (the run stops, output 0).

"Real" ports here are a virtual device's pty offered by a replaced
:func:`~app.services.hardware.service.list_serial_ports` (no serial port in CI).
"""

from __future__ import annotations

import dataclasses
import shutil
import time
import uuid
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.services.accounts import create_instructor
from app.services.hardware import service as hw_service
from app.services.hardware.service import UNKNOWN_PORT
from app.services.hardware.session import Holder
from hardware import protocol as pr

pytestmark = pytest.mark.skipif(shutil.which("g++") is None or shutil.which("make") is None,
                                reason="g++ or make missing (the core is built on demand)")

PASSWORD = "hardware pass 1"
SPEED = 10.0


def _client(session_client: TestClient) -> TestClient:
    """Another browser on the session's app: its own cookies, the same event loop (the
    devices live in that loop)."""
    c = TestClient(session_client.app)
    c.portal = session_client.portal
    return c


def _name(prefix: str) -> str:
    return f"{prefix}-{uuid.uuid4().hex[:8]}"


def student(session_client: TestClient, course: str = "DEMO") -> TestClient:
    c = _client(session_client)
    r = c.post("/api/auth/register", json={"course_code": course, "student_id": _name("hs"),
                                           "password": PASSWORD})
    assert r.status_code == 201, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


def instructor(session_client: TestClient, course: str = "DEMO") -> TestClient:
    name = _name("hi")
    create_instructor(session_client.app.state.db, name, PASSWORD, course)
    c = _client(session_client)
    r = c.post("/api/auth/login", json={"username": name, "password": PASSWORD})
    assert r.status_code == 200, r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


# one login each for the module: a password hash costs a good part of a second
@pytest.fixture(scope="module")
def prof(client: TestClient) -> TestClient:
    """An instructor of DEMO."""
    return instructor(client)


@pytest.fixture(scope="module")
def other_prof(client: TestClient) -> TestClient:
    """An instructor of another course."""
    return instructor(client, _name("HWB").upper())


@pytest.fixture(scope="module")
def stu_a(client: TestClient) -> TestClient:
    return student(client)


@pytest.fixture(scope="module")
def stu_b(client: TestClient) -> TestClient:
    return student(client)


def _connect(c: TestClient, port: str = "virtual:cart", **extra: Any) -> tuple[str, str]:
    r = c.post("/api/hardware/connect", json={"port": port, **extra})
    assert r.status_code == 200, r.text
    return r.json()["device"], r.json()["lease"]


def _wait(pred: Callable[[], Any], timeout: float = 20.0) -> Any:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(0.02)
    raise AssertionError("condition not met in time")


def _port(c: TestClient, port: str) -> dict[str, Any]:
    return next(p for p in c.get("/api/hardware/ports").json() if p["port"] == port)


def _run_meta(c: TestClient, run: str) -> dict[str, Any]:
    return next(r for r in c.get("/api/hardware/runs").json() if r["run"] == run)


@pytest.fixture
def bench_port(client: TestClient, monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    """A "real" serial port: a virtual cart at real time on a pty, the only enumerated
    port."""
    from hardware.virtual import VirtualDevice

    vd = VirtualDevice("cart", 1.0).start()
    monkeypatch.setattr(hw_service, "list_serial_ports", lambda: [{
        "port": vd.port, "kind": "arduino_due_native", "description": "test bench",
        "vid": hw_service.ARDUINO_VID, "pid": hw_service.DUE_NATIVE_PID,
        "serial_number": None, "recommended": True, "note": None}])
    try:
        yield vd.port
    finally:
        svc = client.app.state.hardware
        for dev in list(svc.devices.values()):
            if dev.port == vd.port:
                client.portal.call(svc.disconnect, dev.id)
        vd.stop()


def test_anonymous_cannot_control_or_watch(client: TestClient) -> None:
    anon = _client(client)
    assert anon.post("/api/hardware/connect", json={"port": "virtual:cart"}).status_code == 401
    assert anon.post("/api/hardware/connect", json={"port": "/etc/shadow"}).status_code == 401
    for action in ("run", "stop", "arm", "disconnect", "estop", "revoke"):
        assert anon.post(f"/api/hardware/0123456789ab/{action}", json={}).status_code == 401
    for url in ("/api/hardware/0123456789ab", "/api/hardware/runs", "/api/hardware/bench"):
        assert anon.get(url).status_code == 401
    assert anon.post("/api/hardware/bench", json={"open": True}).status_code == 401
    with anon.websocket_connect("/ws/hardware/0123456789ab") as ws:
        assert ws.receive_json()["detail"] == "not logged in"
        with pytest.raises(WebSocketDisconnect) as exc:
            ws.receive_json()
        assert exc.value.code == 4401
    # the port list stays public, without any device id
    assert anon.get("/api/hardware/ports").status_code == 200


def test_cross_site_estop_refused(client: TestClient, stu_a: TestClient,
                                  stu_b: TestClient) -> None:
    s = stu_a
    dev, lease = _connect(s, speed=SPEED)
    try:
        form = {"content": "<form method=post action=/api/hardware/…/estop>"}
        evil = {"Origin": "https://evil.example", "Sec-Fetch-Site": "cross-site"}
        # SameSite=Lax keeps the cookie off a cross-site POST: no session
        r = _client(client).post(f"/api/hardware/{dev}/estop", data=form, headers=evil)
        assert r.status_code == 401
        # a browser that did send the cookie still has no CSRF header to send
        naked = _client(client)
        naked.cookies.update(s.cookies)
        r = naked.post(f"/api/hardware/{dev}/estop", data=form, headers=evil)
        assert r.status_code == 403 and "CSRF" in r.json()["detail"]
        r = naked.post("/api/hardware/estop", json={"port": "virtual:cart"}, headers=evil)
        assert r.status_code == 403
        assert s.get(f"/api/hardware/{dev}").json()["state"] == "disarmed"  # nothing sent
        with naked.websocket_connect(f"/ws/hardware/{dev}", headers=evil) as ws:
            assert ws.receive_json()["type"] == "error"
            with pytest.raises(WebSocketDisconnect) as exc:
                ws.receive_json()
            assert exc.value.code == 4403
        # any logged-in user (no lease) may press it, by device id or by port
        other = stu_b
        r = other.post(f"/api/hardware/{dev}/estop")
        assert r.status_code == 200 and r.json()["state"] == "estopped"
        assert other.post(f"/api/hardware/{dev}/arm", json={}).status_code == 403
        r = other.post("/api/hardware/estop", json={"port": "virtual:cart"})
        assert r.status_code == 200 and r.json() == {"port": "virtual:cart",
                                                     "state": "estopped"}
    finally:
        s.post(f"/api/hardware/{dev}/disconnect", json={"lease": lease})


@pytest.mark.parametrize("who", ["student", "instructor"])
def test_free_paths_refused_identically(monkeypatch: pytest.MonkeyPatch, stu_a: TestClient,
                                        prof: TestClient, who: str) -> None:
    """Whatever is at the path (a file, nothing, a pty master, a serial port not
    enumerated), the answer is the same 404 and the path is never opened."""
    monkeypatch.setattr(hw_service, "list_serial_ports", lambda: [])
    opened: list[str] = []

    async def no_open(self: Any) -> None:
        opened.append(self.port)

    monkeypatch.setattr(hw_service.DeviceSession, "open", no_open)
    c = stu_a if who == "student" else prof
    answers = set()
    for port in ("/etc/shadow", "/nonexistent", "/dev/ptmx", "/dev/ttyS0", "/dev/null",
                 "../../etc/passwd", "", "virtual", "VIRTUAL:cart"):
        r = c.post("/api/hardware/connect", json={"port": port})
        answers.add((r.status_code, r.text))
    assert len(answers) == 1, answers
    status, text = answers.pop()
    assert status == 404 and UNKNOWN_PORT in text
    assert opened == []


def test_bench_rule_and_hidden_ids(client: TestClient, bench_port: str, prof: TestClient,
                                   other_prof: TestClient, stu_a: TestClient,
                                   stu_b: TestClient) -> None:
    # students register in the open demo course; its bench is closed again below
    try:
        _bench_rule_and_hidden_ids(client, bench_port, prof, other_prof, stu_a, stu_b)
    finally:
        prof.post("/api/hardware/bench", json={"open": False, "course": "DEMO"})


def _bench_rule_and_hidden_ids(client: TestClient, bench_port: str, prof: TestClient,
                               other_prof: TestClient, a: TestClient, b: TestClient) -> None:
    course = "DEMO"
    svc = client.app.state.hardware
    # bench closed: a real port is refused, a virtual device is fine
    r = a.post("/api/hardware/connect", json={"port": bench_port})
    assert r.status_code == 403 and "bench is closed" in r.json()["detail"]
    dev, lease = _connect(a, "virtual:rc", speed=SPEED)
    assert a.post(f"/api/hardware/{dev}/disconnect", json={"lease": lease}).status_code == 200
    # students cannot open it, nor an instructor of another course
    assert a.post("/api/hardware/bench", json={"open": True}).status_code == 403
    r = other_prof.post("/api/hardware/bench", json={"open": True, "course": course})
    assert r.status_code == 403
    r = prof.post("/api/hardware/bench", json={"open": True, "course": course})
    assert r.status_code == 200, r.text
    (bench,) = r.json()["benches"]
    assert (bench["course"], bench["open"], bench["opened_by"]) == (
        course, True, prof.get("/api/auth/me").json()["user"]["username"])
    assert a.get("/api/hardware/bench").json() == {
        "benches": [{"course": course, "open": True}], "instructor": False,
        "real_devices": True}
    # a student of another course still finds their own bench closed
    assert not svc._bench_allows(Holder(-1, "x", False, frozenset({-1})))

    dev, lease = _connect(a, bench_port)
    a_name = a.get("/api/auth/me").json()["user"]["username"]
    # the holder and instructors see the device id; the others "in use" only
    assert _port(a, bench_port)["in_use"] == dev and _port(a, bench_port)["yours"] is True
    assert _port(prof, bench_port)["in_use"] == dev
    assert _port(b, bench_port)["in_use"] is True and _port(b, bench_port)["yours"] is False
    assert _port(_client(client), bench_port)["in_use"] is True
    # another user: 403 "in use", not by whom
    r = b.post("/api/hardware/connect", json={"port": bench_port})
    assert r.status_code == 403 and "in use by another user" in r.json()["detail"]
    assert dev not in r.text and a_name not in r.text
    r = b.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14", "lease": lease})
    assert r.status_code == 403 and "in use by another user" in r.json()["detail"]
    assert a_name not in r.text
    r = prof.post(f"/api/hardware/{dev}/stop", json={})
    assert r.status_code == 403 and a_name in r.json()["detail"]  # an instructor is told
    assert prof.get(f"/api/hardware/{dev}").json()["holder"]["username"] == a_name
    assert "holder" not in b.get(f"/api/hardware/{dev}").json()
    # the holder runs it; a student's runs list hides the other users' device ids
    run = a.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14", "duration": 0.3,
                                                   "lease": lease})
    assert run.status_code == 200, run.text
    run_id = run.json()["run"]
    _wait(lambda: _run_meta(a, run_id)["status"] != "running")
    mine, theirs, profs = _run_meta(a, run_id), _run_meta(b, run_id), _run_meta(prof, run_id)
    assert (mine["mine"], mine["device"]) == (True, dev) and "owner" not in mine
    assert (theirs["mine"], theirs["device"]) == (False, None) and "owner" not in theirs
    assert profs["device"] == dev and profs["owner"]["username"] == a_name
    # closing the bench ends the students' real-port leases
    r = prof.post("/api/hardware/bench", json={"open": False, "course": course})
    assert r.status_code == 200 and r.json()["benches"][0]["open"] is False
    r = a.get(f"/api/hardware/{dev}")
    assert r.status_code == 410 and "closed the bench" in r.json()["detail"]
    assert _port(a, bench_port)["in_use"] is None


@pytest.fixture
def short_leases(client: TestClient) -> Iterator[None]:
    """Leases granted meanwhile expire after 0.4 s idle (``app.state`` is no plain object:
    pytest's monkeypatch would delete the attribute on undo)."""
    state = client.app.state
    old = state.settings
    state.settings = dataclasses.replace(old, hardware_lease_idle=0.4)
    try:
        yield
    finally:
        state.settings = old


def _connect_and_run(c: TestClient) -> tuple[str, str, str]:
    """Connect a virtual cart and start fig5.14 for 6 s at once (the lease is 0.4 s idle):
    ``(device, lease, run)``. A run going is activity: its 0.6 s of wall time (speed 10)
    outlives the idle time."""
    dev, lease = _connect(c, "virtual:cart", speed=SPEED)
    r = c.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14", "duration": 6.0,
                                                 "lease": lease})
    assert r.status_code == 200, r.text
    return dev, lease, r.json()["run"]


def test_idle_lease_expires(short_leases: None, stu_a: TestClient, stu_b: TestClient) -> None:
    s = stu_a
    dev, lease, run = _connect_and_run(s)
    with s.websocket_connect(f"/ws/hardware/{dev}") as ws:
        first = ws.receive_json()  # the state as the socket opens
        types = [first["type"]]
        while "lease_end" not in types:
            m = ws.receive_json()
            types.append(m["type"])
        assert m["reason"] == "expired" and m["message"]["ja"]
        if "run_end" in types:
            assert types.index("run_end") < types.index("lease_end")
        else:  # a loaded machine opened the socket after the 0.6 s run had ended
            assert first["type"] == "state" and first["last_run"] == run
            assert first["run"] is None or first["run"]["ended"], first
    meta = _run_meta(s, run)
    assert (meta["status"], meta["n_samples"]) == ("completed", 6001)
    r = s.post(f"/api/hardware/{dev}/stop", json={"lease": lease})
    assert r.status_code == 410 and "expired" in r.json()["detail"]
    assert _port(s, "virtual:cart")["in_use"] is None
    # the device is free for the next user
    dev2, lease2 = _connect(stu_b, "virtual:cart", speed=SPEED)
    assert dev2 != dev
    stu_b.post(f"/api/hardware/{dev2}/disconnect", json={"lease": lease2})


def test_a_slow_run_end_keeps_the_lease(short_leases: None, stu_a: TestClient,
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """Storing a run's end may take longer than the idle time (a loaded database): the run
    still counts as activity until its ``run_end`` is sent, so watchers hear the run end
    before the lease does, and the idle time starts from that end."""
    s = stu_a
    store = s.app.state.hardware.store
    finish = store.finish
    slow = 1.0  # 2.5 idle times

    def slow_finish(*args: Any, **kwargs: Any) -> Any:
        time.sleep(slow)
        return finish(*args, **kwargs)

    monkeypatch.setattr(store, "finish", slow_finish)
    # 0.6 s of run and 1 s of storing its end leave the socket time to open before run_end
    dev, lease, run = _connect_and_run(s)
    with s.websocket_connect(f"/ws/hardware/{dev}") as ws:
        types = [ws.receive_json()["type"]]
        ended_at = None
        while "lease_end" not in types:
            m = ws.receive_json()
            types.append(m["type"])
            if m["type"] == "run_end":
                ended_at = time.monotonic()
                assert m["run"] == run and m["status"] == "completed"
        assert m["reason"] == "expired"
        assert ended_at is not None and types.index("run_end") < types.index("lease_end")
        # the idle time ran from the run's end, not from the moment it stopped sampling
        assert time.monotonic() - ended_at >= 0.4 - 0.05
    assert _run_meta(s, run)["status"] == "completed"


def test_instructor_revokes(client: TestClient, prof: TestClient, stu_a: TestClient) -> None:
    s = stu_a
    dev, lease = _connect(s, "virtual:cart", speed=SPEED)
    virtual = client.app.state.hardware.devices[dev].virtual
    r = s.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14", "duration": 60.0,
                                                 "lease": lease})
    assert r.status_code == 200, r.text
    run = r.json()["run"]
    _wait(lambda: s.get(f"/api/hardware/{dev}").json()["run"]["samples"] > 200)
    assert s.post(f"/api/hardware/{dev}/revoke").status_code == 403  # instructors only
    r = prof.post(f"/api/hardware/{dev}/revoke")
    assert r.status_code == 200 and r.json()["reason"] == "revoked"
    meta = _wait(lambda: (m := _run_meta(s, run))["status"] != "running" and m)
    assert (meta["status"], meta["end_reason"]) == ("aborted", "revoked")
    # the firmware got STOP: the last feed left it disarmed with the output at 0
    _, state, u, _ = virtual.feed_log[-1]
    assert (state, u) == (int(pr.State.DISARMED), 0.0)
    r = s.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14", "lease": lease})
    assert r.status_code == 410 and "instructor" in r.json()["detail"]
    assert prof.post("/api/hardware/0123456789ab/revoke").status_code == 404
