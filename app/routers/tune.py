"""``WS /ws/tune``: live tuning, latest wins.

Each connection has at most one request computing and one pending, and one client
address at most ``tune_per_client`` computing over all its connections. A request arriving
while another is pending replaces it, and the replaced one is answered
``{"type": "superseded", "seq": n}``; so dragging a slider never builds a queue. Invalid
messages are answered with ``{"type": "error"}`` at once and the connection stays open.

``/ws/tune?compress=deflate``: a result whose run response is at least 2 KB comes as a
binary frame: the message head ``{"type":"result","seq":n}`` as UTF-8 JSON, a newline
(``\n``), then the zlib stream (RFC 1950) of the run response, deflated in the worker that
computed it (in parallel, off the event loop; the server negotiates no permessage-deflate,
whose compression would run here, on the one event loop, for every message). Everything
else stays text.

Responses are shared through :class:`~app.services.tune_cache.ResultCache`: a request
that comes again (the same slider position, by this student or another) is answered
without a worker.
"""

from __future__ import annotations

import asyncio
import json
from typing import Any

from fastapi import APIRouter, WebSocket, WebSocketDisconnect
from pydantic import ValidationError

from sims import ParamError, encoding

from ..edge import MAX_WEBSOCKET_MESSAGE, ClientShare, client_address
from ..schemas import TuneRequest
from ..services.errors import ScenarioNotFoundError, SimulationTimeoutError, WorkerUnavailableError
from ..services.runner import SimulationPool
from ..services.tune_cache import ResultCache, request_key
from ..services.validation import (
    MAX_ERRORS,
    capped_errors,
    check_run,
    pydantic_errors,
    scenario_or_404,
)

router = APIRouter(tags=["tune"])


class _Connection:
    """The latest-wins state of one websocket."""

    def __init__(self, ws: WebSocket, pool: SimulationPool, cache: ResultCache,
                 deflate: bool = False, share: ClientShare | None = None):
        self.ws = ws
        self.pool = pool
        self.cache = cache
        self.deflate = deflate
        self.share = share
        self.client = client_address(ws.scope)
        self.pending: TuneRequest | None = None
        self.wake = asyncio.Event()
        self.send_lock = asyncio.Lock()

    async def send(self, msg: dict[str, Any]) -> None:
        await self.send_text(encoding.dumps(msg).decode())

    async def send_text(self, text: str) -> None:
        async with self.send_lock:
            await self.ws.send_text(text)

    async def send_bytes(self, data: bytes) -> None:
        async with self.send_lock:
            await self.ws.send_bytes(data)

    async def receive_loop(self) -> None:
        while True:
            msg = await self.ws.receive()
            if msg["type"] == "websocket.disconnect":
                raise WebSocketDisconnect(msg.get("code", 1000))
            text = msg.get("text")
            if text is None:
                text = (msg.get("bytes") or b"").decode("utf-8", errors="replace")
            if len(text) > MAX_WEBSOCKET_MESSAGE:  # `python -m app` refuses it in uvicorn
                await self.send({"type": "error", "seq": None, "detail": (
                    f"message too large (at most {MAX_WEBSOCKET_MESSAGE} bytes)")})
                continue
            req = await self._parse(text)
            if req is None:
                continue
            old, self.pending = self.pending, req
            if old is not None:
                await self.send({"type": "superseded", "seq": old.seq})
            self.wake.set()

    async def _parse(self, text: str) -> TuneRequest | None:
        try:
            raw = json.loads(text)
        except json.JSONDecodeError as exc:
            await self.send({"type": "error", "seq": None, "detail": f"invalid JSON: {exc}"})
            return None
        seq = raw.get("seq") if isinstance(raw, dict) else None
        seq = seq if isinstance(seq, int) and not isinstance(seq, bool) else None
        if not isinstance(raw, dict):
            await self.send({"type": "error", "seq": None,
                             "detail": "a message must be a JSON object"})
            return None
        try:
            req = TuneRequest.model_validate(raw)
        except ValidationError as exc:
            errors = exc.errors()
            await self.send({"type": "error", "seq": seq, "detail": capped_errors(
                pydantic_errors(errors[:MAX_ERRORS], strip_body=False), len(errors))})
            return None
        try:
            check_run(scenario_or_404(req.scenario), req.params, req.plant, req.duration,
                      req.max_points, req.with_reference)
        except ScenarioNotFoundError as exc:
            await self.send({"type": "error", "seq": req.seq, "detail": str(exc)})
            return None
        except ParamError as exc:
            await self.send({"type": "error", "seq": req.seq,
                             "detail": capped_errors(exc.errors)})
            return None
        return req

    async def compute_loop(self) -> None:
        while True:
            await self.wake.wait()
            self.wake.clear()
            req, self.pending = self.pending, None
            if req is None:
                continue
            try:
                body, deflated = await self._run(req)
            except ParamError as exc:
                await self.send({"type": "error", "seq": req.seq, "detail": exc.errors})
            except (ScenarioNotFoundError, SimulationTimeoutError, WorkerUnavailableError) as exc:
                await self.send({"type": "error", "seq": req.seq, "detail": str(exc)})
            except Exception as exc:  # noqa: BLE001 - keep serving this connection
                await self.send({"type": "error", "seq": req.seq,
                                 "detail": f"simulation failed: {type(exc).__name__}: {exc}"})
            else:  # the worker's bytes behind the message head, never re-encoded here
                head = encoding.dumps({"type": "result", "seq": req.seq})
                if deflated:
                    await self.send_bytes(head + b"\n" + body)
                else:
                    await self.send_text((head[:-1] + b"," + body[1:]).decode())

    async def _run(self, req: TuneRequest) -> tuple[bytes, bool]:
        key = request_key(req.scenario, req.params, req.plant, req.duration, req.max_points,
                          req.with_reference, self.deflate)
        if self.share is None:
            return await self._cached(key, req)
        # per client address, however many sockets it opens: at most so many runs at once
        async with self.share.hold(self.client):
            return await self._cached(key, req)

    async def _cached(self, key: Any, req: TuneRequest) -> tuple[bytes, bool]:
        return await self.cache.get(key, lambda: self.pool.run_encoded(
            req.scenario, req.params, req.plant, req.duration, req.max_points,
            req.with_reference, self.deflate))


@router.websocket("/ws/tune")
async def tune(ws: WebSocket) -> None:
    """Live tuning over a websocket (see the module docstring for the protocol)."""
    await ws.accept()
    conn = _Connection(ws, ws.app.state.pool, ws.app.state.tune_cache,
                       deflate=ws.query_params.get("compress") == "deflate",
                       share=getattr(ws.app.state, "tune_share", None))
    computing = asyncio.create_task(conn.compute_loop())
    try:
        await conn.receive_loop()
    except WebSocketDisconnect:
        pass
    finally:
        computing.cancel()
        await asyncio.gather(computing, return_exceptions=True)
