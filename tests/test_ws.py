"""``WS /ws/tune``: results by seq, latest wins, errors keep the connection open."""

from __future__ import annotations

import asyncio
import contextlib
import json
import threading
import zlib
from collections.abc import Iterator
from typing import Any

from fastapi.testclient import TestClient
from starlette.testclient import WebSocketTestSession

SHORT = {"duration": 2.0, "max_points": 50}


def request(seq: int, **extra: Any) -> dict[str, Any]:
    return {"type": "run", "seq": seq, "scenario": "fig5.14", "params": {"T_f": 0.5},
            **SHORT, **extra}


def receive_until(ws: WebSocketTestSession, seq: int) -> list[dict[str, Any]]:
    """Messages until the one answering ``seq`` with a result or error (inclusive)."""
    out = []
    while True:
        msg = ws.receive_json()
        out.append(msg)
        if msg["seq"] == seq and msg["type"] in ("result", "error"):
            return out


def test_result_matches_seq(client: TestClient) -> None:
    with client.websocket_connect("/ws/tune") as ws:
        ws.send_json(request(17))
        [msg] = receive_until(ws, 17)
        assert msg["type"] == "result" and msg["seq"] == 17
        assert msg["scenario"] == "fig5.14" and msg["params"]["T_f"] == 0.5
        assert msg["metrics"]["stable"] is True
        assert "reference" in msg  # ws default: overlay the lecture's design
        ws.send_json(request(18, with_reference=False))
        [msg] = receive_until(ws, 18)
        assert msg["type"] == "result" and "reference" not in msg


class GatedPool:
    """The app's pool, whose runs wait for ``release`` and say when one has started."""

    def __init__(self, pool: Any):
        self.pool = pool
        self.started = threading.Event()
        self.release = threading.Event()

    async def run_encoded(self, *args: Any, **kwargs: Any) -> tuple[bytes, bool]:
        self.started.set()
        await asyncio.to_thread(self.release.wait, 30)
        return await self.pool.run_encoded(*args, **kwargs)


@contextlib.contextmanager
def pool_wrapped(client: TestClient, wrapper: Any) -> Iterator[Any]:
    """The app's pool replaced by ``wrapper(pool)`` for the block (released, restored)."""
    state = client.app.state
    wrapped = state.pool = wrapper(state.pool)
    try:
        yield wrapped
    finally:
        if isinstance(wrapped, GatedPool):
            wrapped.release.set()
        state.pool = wrapped.pool


def test_latest_wins(client: TestClient) -> None:
    # Request 1 is held computing while 2-5 arrive, so which ones are replaced does not
    # depend on how fast this machine runs a simulation.
    with pool_wrapped(client, GatedPool) as gated:
        check_latest_wins(client, gated)


def check_latest_wins(client: TestClient, gated: GatedPool) -> None:
    with client.websocket_connect("/ws/tune") as ws:
        ws.send_json(request(1, params={"T_f": 0.1}))
        assert gated.started.wait(30), "request 1 reached the pool"
        for seq in range(2, 6):
            ws.send_json(request(seq, params={"T_f": 0.1 * seq}))
        replaced = [ws.receive_json() for _ in range(3)]
        assert replaced == [{"type": "superseded", "seq": s} for s in (2, 3, 4)]
        gated.release.set()
        first, last = ws.receive_json(), ws.receive_json()
        assert (first["type"], first["seq"], first["params"]["T_f"]) == ("result", 1, 0.1)
        assert (last["type"], last["seq"]) == ("result", 5)
        assert last["params"]["T_f"] == 0.5


def test_bad_messages_keep_connection(client: TestClient) -> None:
    with client.websocket_connect("/ws/tune") as ws:
        ws.send_text("{not json")
        msg = ws.receive_json()
        assert msg["type"] == "error" and "JSON" in msg["detail"]
        ws.send_json({"type": "run", "seq": 2})  # no scenario
        msg = ws.receive_json()
        assert msg["type"] == "error" and msg["seq"] == 2
        assert any(e["field"] == "scenario" for e in msg["detail"])
        ws.send_json(request(3, params={"T_f": -1}))
        msg = ws.receive_json()
        assert msg["type"] == "error" and msg["seq"] == 3
        assert msg["detail"][0]["field"] == "T_f" and msg["detail"][0]["allowed"]["min"] == 0.01
        ws.send_json({**request(4), "scenario": "fig99.9"})
        msg = ws.receive_json()
        assert msg["type"] == "error" and msg["seq"] == 4 and "fig99.9" in msg["detail"]
        ws.send_json(request(5))
        [msg] = receive_until(ws, 5)
        assert msg["type"] == "result"


def binary_message(frame: bytes) -> dict[str, Any]:
    """A ``?compress=deflate`` binary frame as the message it carries."""
    head, _, body = frame.partition(b"\n")
    return {**json.loads(head), **json.loads(zlib.decompress(body))}


def test_compress_deflate_sends_large_results_as_zlib_frames(client: TestClient) -> None:
    # the same request as text and as a deflated binary frame: the same message
    with client.websocket_connect("/ws/tune") as ws:
        ws.send_json(request(1, with_reference=False))
        [plain] = receive_until(ws, 1)
    with client.websocket_connect("/ws/tune?compress=deflate") as ws:
        ws.send_json(request(1, with_reference=False))
        frame = ws.receive()
        assert frame.get("text") is None
        head, _, body = frame["bytes"].partition(b"\n")
        assert json.loads(head) == {"type": "result", "seq": 1}
        assert body[:1] == b"\x78"  # a zlib stream
        assert len(body) < len(zlib.decompress(body)) / 2  # a run's JSON shrinks well
        assert binary_message(frame["bytes"]) == plain
        # small messages stay text (a result too short to pay: test_deflated_...)
        ws.send_json(request(2, params={"T_f": -1}))
        msg = ws.receive_json()
        assert msg["type"] == "error" and msg["seq"] == 2


def test_deflated_only_where_it_pays() -> None:
    from app.services.worker import DEFLATE_MIN_BYTES, deflated

    small = b'{"scenario":"x"}'
    assert deflated(small, True) == {"json": small, "deflated": False}
    big = b'{"t":[' + b",".join(b"0.125" for _ in range(DEFLATE_MIN_BYTES)) + b"]}"
    out = deflated(big, True)
    assert out["deflated"] and zlib.decompress(out["json"]) == big
    assert deflated(big, False) == {"json": big, "deflated": False}


class CountingPool:
    """The app's pool, counting the runs that reach it."""

    def __init__(self, pool: Any):
        self.pool = pool
        self.runs = 0

    async def run_encoded(self, *args: Any, **kwargs: Any) -> tuple[bytes, bool]:
        self.runs += 1
        return await self.pool.run_encoded(*args, **kwargs)


def test_a_repeated_request_is_answered_from_the_cache(client: TestClient) -> None:
    with pool_wrapped(client, CountingPool) as counting, \
            client.websocket_connect("/ws/tune") as a, \
            client.websocket_connect("/ws/tune") as b:
        a.send_json(request(1, params={"T_f": 0.37}))
        [first] = receive_until(a, 1)
        b.send_json(request(9, params={"T_f": 0.37}))  # another student, same position
        [again] = receive_until(b, 9)
        assert counting.runs == 1
        assert {**again, "seq": 1} == first
        b.send_json(request(10, params={"T_f": 0.38}))  # a new position is computed
        [other] = receive_until(b, 10)
        assert counting.runs == 2 and other["params"]["T_f"] == 0.38


def test_a_flooding_connection_cannot_queue_work_ahead_of_another(client: TestClient) -> None:
    # one student's page sends 40 changes at once, another sends one: the flood keeps at
    # most one run computing and one waiting, so the other's run is not queued behind it
    with pool_wrapped(client, GatedPool) as gated, \
            client.websocket_connect("/ws/tune") as flood, \
            client.websocket_connect("/ws/tune") as quiet:
        flood.send_json(request(1, params={"T_f": 0.11}))
        assert gated.started.wait(30)
        for seq in range(2, 41):
            flood.send_json(request(seq, params={"T_f": 0.1 + seq / 100}))
        replaced = [flood.receive_json() for _ in range(38)]
        assert [m["seq"] for m in replaced] == list(range(2, 40))
        assert {m["type"] for m in replaced} == {"superseded"}
        quiet.send_json(request(7, params={"T_f": 0.77}))
        gated.release.set()
        [answer] = receive_until(quiet, 7)
        assert answer["type"] == "result" and answer["params"]["T_f"] == 0.77
        assert [m["seq"] for m in receive_until(flood, 40)] == [1, 40]
