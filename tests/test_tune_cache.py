"""``app.services.tune_cache``: a byte-bounded LRU with in-flight requests joined."""

from __future__ import annotations

import asyncio

import pytest
from async_support import run_async

from app.services.tune_cache import Encoded, ResultCache, request_key


def test_request_key_is_canonical() -> None:
    a = request_key("fig5.14", {"T_f": 0.5, "T": 0.5}, None, None, 400, False, True)
    b = request_key("fig5.14", {"T": 0.5, "T_f": 0.5}, {}, None, 400, False, True)
    assert a == b
    assert a != request_key("fig5.14", {"T": 0.5, "T_f": 0.5}, {}, None, 1500, False, True)
    assert a != request_key("fig5.14", {"T": 0.5, "T_f": 0.5}, {}, None, 400, False, False)


def test_concurrent_requests_share_one_computation() -> None:
    calls = 0

    async def compute() -> Encoded:
        nonlocal calls
        calls += 1
        await asyncio.sleep(0.01)
        return b"x" * 10, False

    async def main() -> list[Encoded]:
        cache = ResultCache(1 << 20)
        out = await asyncio.gather(*(cache.get(b"k", compute) for _ in range(5)))
        assert (cache.misses, cache.joined, cache.hits) == (1, 4, 0)
        out.append(await cache.get(b"k", compute))
        assert cache.hits == 1
        return out

    assert run_async(main()) == [(b"x" * 10, False)] * 6
    assert calls == 1


def test_the_least_recently_used_leave_first_within_the_bound() -> None:
    async def main() -> ResultCache:
        cache = ResultCache(3 * (100 + 1))  # three entries of 100 bytes, 1-byte keys
        for key in (b"a", b"b", b"c"):
            await cache.get(key, _value(100))
        await cache.get(b"a", _value(100))  # a used again: b is now the oldest
        await cache.get(b"d", _value(100))
        assert cache.bytes <= cache.max_bytes
        hits = cache.hits
        await cache.get(b"a", _value(100))
        await cache.get(b"c", _value(100))
        assert cache.hits == hits + 2
        misses = cache.misses
        await cache.get(b"b", _value(100))  # evicted
        assert cache.misses == misses + 1
        return cache

    assert run_async(main()).stats()["entries"] == 3


def test_a_failure_is_not_kept_and_a_cancelled_waiter_leaves_the_run_going() -> None:
    async def main() -> None:
        cache = ResultCache(1 << 20)

        async def fail() -> Encoded:
            raise RuntimeError("worker died")

        with pytest.raises(RuntimeError):
            await cache.get(b"k", fail)
        assert await cache.get(b"k", _value(5)) == (b"x" * 5, False)  # computed anew

        started = asyncio.Event()

        async def slow() -> Encoded:
            started.set()
            await asyncio.sleep(0.05)
            return b"y", False

        first = asyncio.create_task(cache.get(b"s", slow))
        await started.wait()
        second = asyncio.create_task(cache.get(b"s", slow))
        await asyncio.sleep(0)
        first.cancel()  # the first student closed the page
        assert await second == (b"y", False)
        assert cache.misses == 3  # k (failed), k, s: the cancel did not restart s

    run_async(main())


def _value(n: int):  # noqa: ANN202 - a compute() returning n bytes
    async def compute() -> Encoded:
        return b"x" * n, False
    return compute
