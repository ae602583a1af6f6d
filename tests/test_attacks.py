"""The denial-of-service attacks of issue 14 (item 3) against a real server: each is refused
the intended way, and ``/api/health`` keeps answering meanwhile.

The latency target (p99 < 200 ms) is measured by ``bench/bench_attacks.py`` (recorded in
``bench/results/attacks-*.json``), not asserted here: this machine is shared. What is
asserted is that the server never froze — no health probe failed or took 2 s or more,
where the original attacks stalled it for 3 to 22 s.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from async_support import run_async

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))

import attacks  # noqa: E402

FROZEN = 2.0  # s: a health answer this slow means the event loop was blocked


@pytest.fixture(scope="module")
def base() -> Iterator[str]:
    with attacks.serve() as url:
        yield url


def attack(base: str, which: attacks.Attack) -> dict:
    report = run_async(attacks.measure(base, which))
    assert report.health_failures == 0 and report.health, report.summary()
    assert max(report.health) < FROZEN, report.summary()
    return report.outcome


def test_a_million_value_grid(base: str) -> None:
    assert attack(base, attacks.big_grid)["status"] == {413: 5}


def test_many_unknown_parameters(base: str) -> None:
    out = attack(base, attacks.many_unknown_params)
    assert out["rest_status"] == 413 and out["rest_bytes"] < 200
    assert out["ws_close"] == 1009  # message too big: closed before it is buffered


def test_huge_replies(base: str) -> None:
    out = attack(base, attacks.huge_replies)
    assert out["status"] == {422: 20} and out["largest_reply_bytes"] < 2000
    assert out["normal_run_after"] == 200


def test_idle_websockets(base: str) -> None:
    out = attack(base, attacks.idle_websockets)
    assert out["accepted"] == 16 and out["refused"] == 400 - 16
    assert out["during"]["open"] == 16 and out["after"]["open"] == 0


def test_login_burst(base: str) -> None:
    out = attack(base, attacks.login_burst)
    assert set(out["status"]) <= {401, 429, 503}, out


def test_registration_with_an_unknown_course(base: str) -> None:
    out = attack(base, attacks.register_unknown_course)
    assert not any(int(code) >= 500 for code in out["status"]), out
