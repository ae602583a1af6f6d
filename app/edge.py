"""What every request passes before a route: the host check, body limits, websocket caps.

Three small ASGI middlewares (issue 14, items 1 and 3), each refusing early and cheaply,
before any body is parsed or any work is queued:

- :class:`HostCheck`: only the configured ``Host`` names are served (DNS rebinding: a
  page of ``attacker.example`` whose name resolves to 127.0.0.1 would otherwise reach a
  local install with the victim's browser; its requests carry ``Host: attacker.example``).
- :class:`BodySizeLimit`: a request body above its route's limit gets ``413`` before it
  is read into memory (``Content-Length`` up front, streamed bytes counted otherwise).
- :class:`WebSocketLimit`: at most so many open websockets per client address and in all;
  one more is refused at the handshake.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import json
import socket
from collections import Counter
from collections.abc import AsyncIterator

from starlette.types import ASGIApp, Message, Receive, Scope, Send

#: names every install answers to, besides those configured
LOOPBACK_HOSTS = ("localhost", "127.0.0.1", "::1")
#: names an embedding process adds for itself (the test suite adds TestClient's
#: ``testserver``); empty in a served app
EXTRA_ALLOWED_HOSTS: set[str] = set()

DEFAULT_BODY_LIMIT = 64 * 1024
#: larger limits by path prefix (a batch grid of the most runs allowed fits in 256 KiB)
BODY_LIMITS: tuple[tuple[str, int], ...] = (("/api/batch", 256 * 1024),)

MAX_WEBSOCKET_MESSAGE = 64 * 1024


def default_allowed_hosts(bind: str) -> tuple[str, ...]:
    """The bind address and the loopback names; for a wildcard bind (``0.0.0.0``, ``::``)
    also this machine's name and addresses (its own interfaces are what clients use)."""
    hosts = [bind, *LOOPBACK_HOSTS]
    if bind in ("0.0.0.0", "::", ""):
        name = socket.gethostname()
        hosts.append(name)
        try:
            fqdn, aliases, addresses = socket.gethostbyname_ex(name)
            hosts += [fqdn, *aliases, *addresses]
        except OSError:
            pass
    return tuple(dict.fromkeys(h.lower() for h in hosts if h))


def host_name(header: str) -> str:
    """The name part of a ``Host`` header: ``[::1]:8000`` → ``::1``, ``a.b:80`` → ``a.b``."""
    header = header.strip().lower()
    if header.startswith("["):
        return header[1:header.find("]")] if "]" in header else header
    if header.count(":") == 1:
        return header.rsplit(":", 1)[0]
    return header


def host_allowed(name: str, allowed: tuple[str, ...]) -> bool:
    """``name`` is one of ``allowed`` (``*`` allows any, ``.example.org`` any subdomain)."""
    for pattern in allowed:
        if pattern == "*" or name == pattern:
            return True
        if pattern.startswith(".") and (name.endswith(pattern) or name == pattern[1:]):
            return True
    return False


async def _refuse(scope: Scope, send: Send, status: int, detail: str) -> None:
    """A JSON error before any route ran; a websocket is closed before it is accepted."""
    if scope["type"] == "websocket":
        # closing before accept: the server answers the handshake with 403
        await send({"type": "websocket.close", "code": 1008, "reason": detail[:120]})
        return
    payload = json.dumps({"detail": detail}).encode()
    await send({"type": "http.response.start", "status": status, "headers": [
        (b"content-type", b"application/json"),
        (b"content-length", str(len(payload)).encode())]})
    await send({"type": "http.response.body", "body": payload})


class HostCheck:
    """ASGI middleware: requests whose ``Host`` is not allowed get ``400``.

    Parameters
    ----------
    app : ASGI app
    allowed : tuple of str
        Host names (no port); ``*`` allows any, a leading dot any subdomain.
    """

    def __init__(self, app: ASGIApp, allowed: tuple[str, ...]):
        self.app = app
        self.allowed = tuple(h.lower() for h in allowed)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        header = next((v.decode("latin-1") for k, v in scope.get("headers", [])
                       if k == b"host"), "")
        name = host_name(header)
        if host_allowed(name, self.allowed) or name in EXTRA_ALLOWED_HOSTS:
            await self.app(scope, receive, send)
            return
        await _refuse(scope, send, 400, "this server does not answer to that Host name; "
                                        "an administrator allows names with "
                                        "CONTROL_LAB_ALLOWED_HOSTS")


def body_limit_for(path: str) -> int:
    """The body limit in bytes of a request to ``path``."""
    return next((n for prefix, n in BODY_LIMITS if path.startswith(prefix)),
                DEFAULT_BODY_LIMIT)


class BodySizeLimit:
    """ASGI middleware: a request body above its limit (:func:`body_limit_for`) gets 413.

    Checks ``Content-Length`` up front and counts streamed bytes otherwise, so an
    oversized body is refused before it is parsed.
    """

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope.get("method") in ("GET", "HEAD", "OPTIONS"):
            await self.app(scope, receive, send)
            return
        limit = body_limit_for(scope["path"])
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    too_big = int(value) > limit
                except ValueError:
                    too_big = True
                if too_big:
                    await _refuse(scope, send, 413, f"request body too large (at most "
                                                    f"{limit} bytes)")
                    return
        chunks: list[bytes] = []
        size = 0
        more = True
        while more:
            msg = await receive()
            if msg["type"] != "http.request":
                break
            chunk = msg.get("body", b"")
            size += len(chunk)
            if size > limit:
                await _refuse(scope, send, 413, f"request body too large (at most {limit} "
                                                f"bytes)")
                return
            chunks.append(chunk)
            more = msg.get("more_body", False)
        body = b"".join(chunks)
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


def client_address(scope: Scope) -> str:
    """The client's address as the server sees it (after a trusted proxy's headers)."""
    client = scope.get("client")
    host = client[0] if client else "unknown"
    try:  # one key per IPv6 /64: a host has a whole prefix to rotate through
        ip = ipaddress.ip_address(host)
        if ip.version == 6 and not ip.ipv4_mapped:
            return str(ipaddress.ip_network(f"{ip}/64", strict=False))
    except ValueError:
        pass
    return host


class OpenSockets:
    """Open websockets by client address, with the caps :class:`WebSocketLimit` applies.

    Parameters
    ----------
    per_client, total : int
        Most open websockets of one client address, and in all.
    """

    def __init__(self, per_client: int, total: int):
        self.per_client = per_client
        self.total = total
        self.by_client: Counter[str] = Counter()
        self.refused = 0

    @property
    def open(self) -> int:
        return sum(self.by_client.values())

    def take(self, key: str) -> bool:
        """Count one more socket of ``key``; False (and counted refused) if over a cap."""
        if self.by_client[key] >= self.per_client or self.open >= self.total:
            self.refused += 1
            return False
        self.by_client[key] += 1
        return True

    def release(self, key: str) -> None:
        self.by_client[key] -= 1
        if self.by_client[key] <= 0:
            del self.by_client[key]

    def counters(self) -> dict[str, int]:
        return {"open": self.open, "clients": len(self.by_client), "refused": self.refused,
                "per_client": self.per_client, "total": self.total}


class WebSocketLimit:
    """ASGI middleware: a websocket handshake over the caps of ``sockets`` is refused."""

    def __init__(self, app: ASGIApp, sockets: OpenSockets):
        self.app = app
        self.sockets = sockets

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "websocket":
            await self.app(scope, receive, send)
            return
        key = client_address(scope)
        if not self.sockets.take(key):
            await _refuse(scope, send, 429, "too many open websockets from this address")
            return
        try:
            await self.app(scope, receive, send)
        finally:
            self.sockets.release(key)


class ClientShare:
    """At most ``per_client`` tasks of one client address at once (live tuning: runs
    computing across all of a client's websockets); the next waits for one to finish.

    Parameters
    ----------
    per_client : int
    """

    def __init__(self, per_client: int):
        self.per_client = max(1, int(per_client))
        self._slots: dict[str, asyncio.Semaphore] = {}
        self._users: Counter[str] = Counter()

    @contextlib.asynccontextmanager
    async def hold(self, key: str) -> AsyncIterator[None]:
        """One of ``key``'s slots for the block."""
        slot = self._slots.setdefault(key, asyncio.Semaphore(self.per_client))
        self._users[key] += 1
        try:
            async with slot:
                yield
        finally:
            self._users[key] -= 1
            if self._users[key] <= 0:  # nobody holds or waits: forget the address
                del self._users[key]
                self._slots.pop(key, None)
