"""Results of live tuning shared between the connections of one app process.

A slider has 1001 positions and the page sends its value to 3 significant digits
(frontend/controls.js), so students dragging over one figure ask for the same runs again
and again — their own back-and-forth, and each other's. A run is a pure function of its
request (the scenario, parameters, plant, duration, points; noise has its seed), so its
encoded response can be kept and sent again: a repeated position costs no worker time.
Requests that are computing already are joined instead of computed twice.

The cache is bounded by the bytes it holds (least recently used out first) and belongs
to one process: several app processes behind a proxy each keep their own.
"""

from __future__ import annotations

import asyncio
from collections import OrderedDict
from collections.abc import Awaitable, Callable
from typing import Any

import orjson

Encoded = tuple[bytes, bool]  # (body, deflated) as SimulationPool.run_encoded returns


def request_key(scenario: str, params: dict[str, Any] | None, plant: dict[str, Any] | None,
                duration: float | None, max_points: int | None, with_reference: bool,
                deflate: bool) -> bytes:
    """The cache key of a run request: its fields as canonical JSON (sorted keys)."""
    return orjson.dumps([scenario, params or {}, plant or {}, duration, max_points,
                         with_reference, deflate], option=orjson.OPT_SORT_KEYS)


class ResultCache:
    """A byte-bounded LRU of encoded run responses, with in-flight requests shared.

    Parameters
    ----------
    max_bytes : int
        Most bytes of responses kept (0 disables keeping; joining still happens).

    Examples
    --------
    >>> import asyncio
    >>> cache = ResultCache(1 << 20)
    >>> async def compute() -> Encoded:
    ...     return b'{"t":[]}', False
    >>> asyncio.run(cache.get(b"k", compute))
    (b'{"t":[]}', False)
    >>> cache.hits, cache.misses
    (0, 1)
    """

    def __init__(self, max_bytes: int):
        self.max_bytes = max(0, int(max_bytes))
        self._entries: OrderedDict[bytes, Encoded] = OrderedDict()
        self._inflight: dict[bytes, asyncio.Task[Encoded]] = {}
        self.bytes = 0
        self.hits = 0
        self.joined = 0
        self.misses = 0

    async def get(self, key: bytes, compute: Callable[[], Awaitable[Encoded]]) -> Encoded:
        """The response of ``key``: kept, being computed (joined), or ``compute()``'s.

        A failed computation is not kept: every waiter gets its exception. A waiter that
        is cancelled (its connection closed) leaves the computation running for the
        others.
        """
        hit = self._entries.get(key)
        if hit is not None:
            self._entries.move_to_end(key)
            self.hits += 1
            return hit
        task = self._inflight.get(key)
        if task is None:
            self.misses += 1
            task = asyncio.ensure_future(compute())
            self._inflight[key] = task
            task.add_done_callback(lambda t: self._settle(key, t))
        else:
            self.joined += 1
        return await asyncio.shield(task)

    def _settle(self, key: bytes, task: asyncio.Task[Encoded]) -> None:
        self._inflight.pop(key, None)
        if task.cancelled() or task.exception() is not None:
            return
        value = task.result()
        size = len(value[0]) + len(key)
        if size > self.max_bytes:
            return
        self._entries[key] = value
        self.bytes += size
        while self.bytes > self.max_bytes:
            old_key, old = self._entries.popitem(last=False)
            self.bytes -= len(old[0]) + len(old_key)

    def stats(self) -> dict[str, int]:
        """Entries, bytes held and the hit/joined/miss counts (for ``/api/health``)."""
        return {"entries": len(self._entries), "bytes": self.bytes, "hits": self.hits,
                "joined": self.joined, "misses": self.misses}
