"""The grader's symbolic fallback in a process of its own, killed when it runs too long.

``sympy.simplify`` on a hostile answer can run for minutes and cannot be interrupted in a
thread, so :class:`SymbolicWorker` keeps one persistent ``spawn`` process that answers
``(op, a, b)`` with :func:`exercises.symbolic.symbolic_verdict`; a job that exceeds its
time limit kills the process (the next job starts a new one) and answers ``"timeout"``
(the grade is then ``unverified``, never an error). The app installs it at startup
(:func:`install`) and stops it on shutdown.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import threading
from typing import Any

import sympy

from exercises import symbolic

log = logging.getLogger(__name__)


def _worker_main(conn: Any) -> None:  # pragma: no cover - runs in the child process
    """Child process: answer ``(op, a, b)`` jobs with a simplify verdict."""
    from .lifeline import exit_with_parent

    exit_with_parent()  # a simplify may run for minutes: the parent's EOF is not enough
    conn.send("ready")
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        op, a, b = job
        conn.send(symbolic.in_process(op, a, b, 0.0))


class SymbolicWorker:
    """One persistent spawn-context process; killed and restarted after a timeout."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._proc: Any = None
        self._conn: Any = None

    def _start(self) -> None:
        ctx = mp.get_context("spawn")
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_worker_main, args=(child,), daemon=True,
                           name="grading-simplify")
        proc.start()
        child.close()
        if not parent.poll(120.0):
            proc.kill()
            raise RuntimeError("symbolic worker did not start")
        parent.recv()
        self._proc, self._conn = proc, parent

    def _stop(self) -> None:
        if self._proc is not None:
            try:
                self._proc.kill()
                self._proc.join(5.0)
            finally:
                self._proc, self._conn = None, None

    def warm_up(self) -> None:
        """Start the process now (it imports sympy; ~1–2 s) instead of on first use."""
        with self._lock:
            if self._proc is None or not self._proc.is_alive():
                self._start()

    def run(self, op: str, a: sympy.Expr, b: sympy.Expr, timeout: float) -> str:
        """A :data:`exercises.symbolic.SymbolicRunner`: the verdict, or ``"timeout"``."""
        with self._lock:
            try:
                if self._proc is None or not self._proc.is_alive():
                    self._start()
                self._conn.send((op, a, b))
                if self._conn.poll(timeout):
                    return str(self._conn.recv())
                self._stop()
                return "timeout"
            except Exception:  # noqa: BLE001 - worker trouble must not reach the student
                log.exception("symbolic worker failed")
                self._stop()
                return "unknown"

    def shutdown(self) -> None:
        """Stop the process (a later :meth:`run` starts a new one)."""
        with self._lock:
            if self._conn is not None:
                try:
                    self._conn.send(None)
                except OSError:
                    pass
            self._stop()

    @property
    def pid(self) -> int | None:
        return self._proc.pid if self._proc is not None else None


def install() -> SymbolicWorker:
    """A worker, installed as the grader's symbolic runner."""
    worker = SymbolicWorker()
    symbolic.use(worker.run)
    return worker
