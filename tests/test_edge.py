"""The edge of the app (issue 14, items 1 and 3): Host names, body limits on every route,
websocket caps, the run rate per client and the bound on a run's reply."""

from __future__ import annotations

import asyncio
import json
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import pytest
from async_support import run_async
from fastapi import FastAPI
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.config import Settings
from app.edge import (
    MAX_WEBSOCKET_MESSAGE,
    ClientShare,
    body_limit_for,
    default_allowed_hosts,
    host_allowed,
    host_name,
)
from app.main import create_app
from app.services.validation import MAX_REPLY_VALUES, reply_points_limit
from sims import get_scenario


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FastAPI]:
    data: Path = tmp_path_factory.mktemp("edge")
    settings = Settings(data_dir=data, workers=1, batch_workers=1,
                        warm_scenarios=("fig5.14",), run_rate=4, ws_per_client=3,
                        allowed_hosts=("lab.example.ac.jp", ".cl.example.org"))
    application = create_app(settings)
    with TestClient(application):
        yield application


def test_host_names_parse_and_match() -> None:
    assert host_name("[::1]:8000") == "::1" and host_name("Lab.Example:80") == "lab.example"
    assert host_name("127.0.0.1") == "127.0.0.1" and host_name("::1") == "::1"
    allowed = ("lab.example.ac.jp", ".cl.example.org")
    assert host_allowed("lab.example.ac.jp", allowed)
    assert host_allowed("a.cl.example.org", allowed) and host_allowed("cl.example.org", allowed)
    assert not host_allowed("evilcl.example.org", allowed)
    assert not host_allowed("attacker.example", allowed)
    assert host_allowed("anything", ("*",))
    local = default_allowed_hosts("127.0.0.1")
    assert {"127.0.0.1", "localhost", "::1"} <= set(local) and "0.0.0.0" not in local


def test_a_foreign_host_is_refused(app: FastAPI) -> None:
    # DNS rebinding: attacker.example resolving to this server carries its own Host
    for base in ("http://attacker.example", "http://attacker.example:8000"):
        c = TestClient(app, base_url=base)
        for path in ("/api/health", "/", "/api/scenarios"):
            r = c.get(path)
            assert r.status_code == 400, (base, path)
            assert "CONTROL_LAB_ALLOWED_HOSTS" in r.json()["detail"]
            assert r.headers["x-content-type-options"] == "nosniff"
        ws_url = base.replace("http", "ws") + "/ws/tune"
        with pytest.raises(WebSocketDisconnect), c.websocket_connect(ws_url):
            pass
    for base in ("http://lab.example.ac.jp", "http://b.cl.example.org:8000",
                 "http://localhost:8000", "http://127.0.0.1"):
        assert TestClient(app, base_url=base).get("/api/health").status_code == 200, base


def test_every_route_has_a_body_limit(app: FastAPI) -> None:
    c = TestClient(app)
    big = b'{"params": {"x": "' + b"a" * (70 * 1024) + b'"}}'
    for path in ("/api/scenarios/fig5.14/run", "/api/hardware/connect",
                 "/api/auth/login", "/api/exercises/ex3.3/submit"):
        r = c.post(path, content=big, headers={"content-type": "application/json"})
        assert r.status_code == 413, path
        assert r.json()["detail"] == "request body too large (at most 65536 bytes)"

    def chunks() -> Iterator[bytes]:  # no Content-Length: the streamed bytes are counted
        for _ in range(80):
            yield b" " * 1024

    r = c.post("/api/scenarios/fig5.14/run", content=chunks(),
               headers={"content-type": "application/json"})
    assert r.status_code == 413
    assert body_limit_for("/api/batch") == 256 * 1024
    r = c.post("/api/batch", content=b" " * (257 * 1024),
               headers={"content-type": "application/json"})
    assert r.status_code == 413


def test_websockets_per_client_are_capped(app: FastAPI) -> None:
    c = TestClient(app)
    with c.websocket_connect("/ws/tune"), c.websocket_connect("/ws/tune"), \
            c.websocket_connect("/ws/tune"):
        sockets = c.get("/api/health").json()["websockets"]
        assert sockets["open"] == 3 and sockets["per_client"] == 3
        with pytest.raises(WebSocketDisconnect), c.websocket_connect("/ws/tune"):
            pass
        assert c.get("/api/health").json()["websockets"]["refused"] >= 1
    with c.websocket_connect("/ws/tune") as ws:  # closed ones are counted out again
        ws.send_text(json.dumps({"type": "run", "seq": 1, "scenario": "fig5.14",
                                 "params": {"x": "a" * MAX_WEBSOCKET_MESSAGE}}))
        msg = ws.receive_json()
        assert msg["type"] == "error" and "too large" in msg["detail"]


def test_runs_per_client_are_rate_limited(app: FastAPI) -> None:
    c = TestClient(app)
    codes = [c.post("/api/scenarios/fig5.14/run", json={"max_points": 50}).status_code
             for _ in range(6)]
    assert codes[:4] == [200] * 4 and codes[4] == 429, codes
    assert int(c.post("/api/scenarios/fig5.14/run").headers["Retry-After"]) >= 1


def test_a_run_reply_is_bounded(client: TestClient) -> None:
    sc = get_scenario("fig5.14")
    limit = reply_points_limit(sc)
    assert limit * (1 + len(sc.signals)) <= MAX_REPLY_VALUES
    r = client.post("/api/scenarios/fig5.14/run",
                    json={"duration": sc.max_duration, "max_points": 200_000})
    assert r.status_code == 422, r.status_code
    [err] = r.json()["detail"]
    assert err["field"] == "max_points" and err["allowed"] == {"min": 10, "max": limit}
    assert f"at most {limit} points" in err["msg"]
    with_ref = reply_points_limit(sc, with_reference=True)
    r = client.post("/api/scenarios/fig5.14/run",
                    json={"duration": sc.max_duration, "max_points": with_ref + 1,
                          "with_reference": True})
    assert r.status_code == 422 and r.json()["detail"][0]["allowed"]["max"] == with_ref
    # the same number of points on a short run is fine: only what is sent counts
    samples = int(round(sc.duration / sc.dt)) + 1
    r = client.post("/api/scenarios/fig5.14/run", json={"max_points": 200_000})
    assert r.status_code == 200 and len(r.json()["t"]) == samples


def test_live_tuning_runs_per_client_are_capped() -> None:
    async def scenario() -> tuple[int, int]:
        share = ClientShare(2)
        busy: Counter[str] = Counter()
        most: Counter[str] = Counter()
        gate = asyncio.Event()

        async def run(key: str) -> None:
            async with share.hold(key):
                busy[key] += 1
                most[key] = max(most[key], busy[key])
                await gate.wait()
                busy[key] -= 1

        tasks = [asyncio.create_task(run("10.0.0.1")) for _ in range(5)]
        tasks.append(asyncio.create_task(run("10.0.0.2")))  # another student: not held up
        await asyncio.sleep(0.01)
        during = (busy["10.0.0.1"], busy["10.0.0.2"])
        gate.set()
        await asyncio.gather(*tasks)
        assert most["10.0.0.1"] == 2 and not share._slots  # forgotten once idle
        return during

    assert run_async(scenario()) == (2, 1)
