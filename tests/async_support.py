"""Run a coroutine to completion from a synchronous test, whatever loop this thread has.

Playwright's sync API (the browser tests' session fixtures) keeps an event loop running
in the main thread for the rest of the session, so ``asyncio.run`` there fails in any test
that shares the process with a browser test; a thread of its own has no running loop.
"""

from __future__ import annotations

import asyncio
from collections.abc import Coroutine
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

T = TypeVar("T")


def run_async(coro: Coroutine[Any, Any, T]) -> T:
    """``asyncio.run(coro)`` in a fresh thread; its result (or its exception)."""
    with ThreadPoolExecutor(1, thread_name_prefix="run_async") as pool:
        return pool.submit(asyncio.run, coro).result()
