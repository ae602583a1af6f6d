"""The simulation pools: sized from the cores, the batch pool below live tuning."""

from __future__ import annotations

import os

from app.config import Settings, default_workers, usable_cores
from app.services.runner import SimulationPool


def test_pools_are_sized_from_the_cores() -> None:
    s = Settings.from_env({})
    assert s.interactive_workers == default_workers() == max(2, usable_cores())
    assert s.batch_pool_workers == max(1, usable_cores() // 2)
    s = Settings.from_env({"CONTROL_LAB_WORKERS": "3", "CONTROL_LAB_BATCH_WORKERS": "5",
                           "CONTROL_LAB_BATCH_NICE": "0"})
    assert (s.interactive_workers, s.batch_pool_workers, s.batch_nice) == (3, 5, 0)
    assert Settings.from_env({}).batch_nice == 10


def test_batch_workers_run_at_a_lower_priority() -> None:
    base = os.nice(0)
    for nice in (0, 5):
        pool = SimulationPool(1, 30.0, warm=(), name="t", nice=nice)
        pool.start()
        try:
            assert pool._pool is not None
            assert pool._pool.submit(os.nice, 0).result(timeout=60) == min(19, base + nice)
        finally:
            pool.shutdown()
