"""``WS /ws/tune``: results by seq, latest wins, errors keep the connection open."""

from __future__ import annotations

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


def test_latest_wins(client: TestClient) -> None:
    with client.websocket_connect("/ws/tune") as ws:
        for seq in range(1, 6):
            ws.send_json(request(seq, params={"T_f": 0.1 * seq}))
        msgs = receive_until(ws, 5)
        answers: dict[int, str] = {}
        for m in msgs:
            assert m["seq"] not in answers, "each request is answered once"
            answers[m["seq"]] = m["type"]
        assert answers[5] == "result"
        assert msgs[-1]["params"]["T_f"] == 0.5
        superseded = [s for s, t in answers.items() if t == "superseded"]
        results = [s for s, t in answers.items() if t == "result"]
        assert superseded, answers
        assert set(superseded) | set(results) == {1, 2, 3, 4, 5}
        assert len(results) < 5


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
