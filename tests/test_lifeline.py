"""Worker processes end with the server: a ``kill -9`` of it leaves none behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# a server stand-in: a simulation pool and the grader's child, their pids printed, then
# the process waits to be killed
SERVER = """
import asyncio, sys
from app.services.runner import SimulationPool
from app.services.grading_worker import SymbolicWorker
pool = SimulationPool(2, 30.0, warm=())
pool.start()
asyncio.run(pool.wait_warm(120))
grader = SymbolicWorker()
grader._start()
pids = [p.pid for p in pool._pool._processes.values()] + [grader._proc.pid]
print(" ".join(map(str, pids)), flush=True)
sys.stdin.read()
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is gone but for its parent's wait: it holds no memory
    stat = Path(f"/proc/{pid}/stat")
    return stat.exists() and stat.read_text().rpartition(")")[2].split()[0] != "Z"


def test_a_killed_server_leaves_no_workers() -> None:
    proc = subprocess.Popen([sys.executable, "-c", SERVER], cwd=ROOT, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert len(pids) == 3 and all(_alive(p) for p in pids)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        deadline = time.monotonic() + 15
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert [p for p in pids if _alive(p)] == []
    finally:
        if proc.poll() is None:
            proc.kill()
