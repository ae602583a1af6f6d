"""Untrusted grading in worker processes: a hard time limit per task, a fair share per user.

Parsing a student's answer and comparing it with the key (numerically, then with
``sympy.simplify``) can take unbounded time on a hostile answer, and a thread cannot be
stopped. :class:`GradingPool` therefore runs every such task (one part of a submission or
of a preview) in a small pool of worker processes:

- a task that exceeds its time limit has its worker killed (``SIGKILL``) and answers
  :class:`GradingLimitError` (``reason="timeout"``); only that worker is replaced, the others
  keep computing. A worker that dies by itself (killed from outside, out of memory) is
  replaced and its task run once more on the new one; a second death answers
  :class:`GradingLimitError` (``reason="crashed"``). :func:`limit_result` is the grade the
  service stores then: ``unverified``, "could not be checked", never ``error``;
- the queue is fair: tasks wait per user (first in, first out), users take turns
  (round-robin) and at most ``share`` tasks of one user (default 1) compute at once, so
  a user's slow answers queue behind each other instead of occupying every worker;
  a user with ``max_queued`` tasks waiting gets :class:`GradingLimitError` (``"busy"``);
- workers are forked from a ``forkserver`` that has imported the grader and the
  exercise bank once (:data:`multiprocessing` preload), so a replacement is ready within
  tens of milliseconds; each worker ends with the server
  (:func:`app.services.lifeline.exit_with_parent`).

Inside a worker the grader's symbolic step runs in-process, each ``simplify`` bounded by
the answer kind's ``symbolic_timeout`` through ``SIGALRM`` (verdict ``"timeout"``, the
grade ``unverified``, as before); a worker so interrupted is replaced after the task.

Tasks are ``fn(*args)`` sent with :mod:`cloudpickle`; an exercise of the bank travels by
its id (the workers have the bank), any other one (a test's) by value. One pool per size
is shared by every :class:`~app.services.exercises.ExerciseService` of a process
(:func:`acquire`/:func:`release`); its processes start on first use.

:class:`SymbolicWorker` is the older runner for grading in the calling process: only the
symbolic step in one separate process (:func:`install`), for scripts and tests that call
the grader directly.
"""

from __future__ import annotations

import asyncio
import io
import logging
import multiprocessing as mp
import os
import pickle
import pkgutil
import resource
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Hashable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

import cloudpickle
import sympy

from exercises import symbolic

log = logging.getLogger(__name__)

DEFAULT_WORKERS = 2
DEFAULT_TIMEOUT = 10.0
DEFAULT_SHARE = 1
DEFAULT_MAX_QUEUED = 64
#: a worker whose peak resident memory passed this (KiB) is replaced after its task
RECYCLE_RSS_KB = 1_500_000
#: seconds a started worker may take to say it is ready before it is replaced
START_TIMEOUT = 60.0

LIMIT_EN = ("could not be checked: it takes too long (or too much memory) to check — your "
            "answer is saved; try a simpler form")
LIMIT_JA = ("確認できませんでした（確認に時間またはメモリがかかりすぎます）。解答は保存されて"
            "います。より簡単な形で入力してください")
BUSY_EN = ("could not be checked: too many of your answers are waiting — your answer is "
           "saved; submit again in a moment")
BUSY_JA = ("確認できませんでした（確認待ちの解答が多すぎます）。解答は保存されています。"
           "少し待ってから再提出してください")


class GradingLimitError(Exception):
    """A task not computed to its end: ``reason`` is ``"timeout"``, ``"crashed"`` or
    ``"busy"`` (the user's queue is full); ``seconds`` is the time limit."""

    def __init__(self, reason: str, seconds: float = 0.0):
        super().__init__(f"grading {reason}" + (f" ({seconds:g} s)" if seconds else ""))
        self.reason = reason
        self.seconds = seconds


class GradingError(RuntimeError):
    """The task raised in the worker (its message is the exception's), could not be sent,
    or the pool is shutting down."""


def limit_result(max_score: float, exc: GradingLimitError) -> Any:
    """The grade of a part the pool did not finish: ``unverified``, score 0, ja/en feedback.

    Returns
    -------
    exercises.grading.GradeResult
        ``details`` is ``{"limit": exc.reason}``.
    """
    from exercises.grading import GradeResult

    en, ja = (BUSY_EN, BUSY_JA) if exc.reason == "busy" else (LIMIT_EN, LIMIT_JA)
    return GradeResult(None, 0.0, float(max_score), "unverified", en, ja,
                       details={"limit": exc.reason})


def preview_part(ex: Any, part_id: str, text: str) -> dict[str, Any]:
    """:func:`exercises.grading.preview` of one part of ``ex`` (what a worker runs)."""
    from exercises.grading import preview

    return preview(text, ex.part(part_id).kind)


# --------------------------------------------------------------------------------------------
# tasks on the wire
# --------------------------------------------------------------------------------------------


def _bank_own() -> dict[str, Any]:
    """The exercises the bank's modules define, by id: a worker has these very ones."""
    own: dict[str, Any] = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("exercises.bank.") and module is not None:
            for ex in getattr(module, "EXERCISES", ()) or ():
                own[getattr(ex, "id", "")] = ex
    return own


class _Pickler(cloudpickle.Pickler):
    """cloudpickle, but an exercise of the bank by its id (its keys hold caches and
    closures that cloudpickle cannot send, and the workers have it already)."""

    def __init__(self, file: io.BytesIO):
        from exercises.bank.base import Exercise

        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self._exercise = Exercise
        self._own = _bank_own()

    def persistent_id(self, obj: Any) -> Any:  # noqa: D102 - pickle's hook
        if isinstance(obj, self._exercise) and self._own.get(obj.id) is obj:
            return ("exercise", obj.id)
        return None


class _Unpickler(pickle.Unpickler):
    def persistent_load(self, pid: Any) -> Any:  # noqa: D102 - pickle's hook
        kind, ex_id = pid
        if kind != "exercise":
            raise pickle.UnpicklingError(f"unknown persistent id {kind!r}")
        from exercises import bank

        return bank.get_exercise(ex_id)


def _dumps(obj: Any) -> bytes:
    buf = io.BytesIO()
    _Pickler(buf).dump(obj)
    return buf.getvalue()


# --------------------------------------------------------------------------------------------
# the worker process
# --------------------------------------------------------------------------------------------


class _Alarm(BaseException):
    """Raised by SIGALRM; a BaseException, so that sympy's ``except Exception`` passes it."""


_tainted = False  # a simplify was interrupted: the process is replaced after its task


def _on_alarm(signum: int, frame: Any) -> None:  # pragma: no cover - in the worker
    raise _Alarm


def _alarm_runner(op: str, a: sympy.Expr, b: sympy.Expr, timeout: float) -> str:
    """A :data:`exercises.symbolic.SymbolicRunner` bounded by ``SIGALRM`` (the worker's)."""
    global _tainted
    try:
        signal.setitimer(signal.ITIMER_REAL, max(float(timeout), 1e-3))
        try:
            return symbolic.symbolic_verdict(op, a, b)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
    except _Alarm:
        # sympy was stopped at an arbitrary point: do not trust this process's caches
        _tainted = True
        return "timeout"
    except Exception:  # noqa: BLE001 - a failed simplify is just "unknown"
        return "unknown"


def _rss_kb() -> int:
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def _pool_main(conn: Connection) -> None:  # pragma: no cover - runs in the child process
    """A worker: ``fn(*args)`` for each task received, answered ``(status, value, recycle)``."""
    global _tainted
    from .lifeline import exit_with_parent

    exit_with_parent()  # its parent is the forkserver, which ends with the server
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # ^C stops the server, which stops us
    signal.signal(signal.SIGALRM, _on_alarm)
    symbolic.use(_alarm_runner)
    try:
        conn.send_bytes(pickle.dumps(("ready", os.getpid(), False)))
    except OSError:  # the server is gone already
        return
    while True:
        try:
            payload = conn.recv_bytes()
        except (EOFError, OSError):
            return
        _tainted = False
        try:
            fn, args = _Unpickler(io.BytesIO(payload)).load()
            reply: tuple[str, Any] = ("ok", fn(*args))
        except (Exception, _Alarm) as exc:  # noqa: BLE001 - reported to the parent
            reply = ("error", f"{type(exc).__name__}: {exc}"[:2000])
        recycle = _tainted or _rss_kb() > RECYCLE_RSS_KB
        try:
            data = pickle.dumps((*reply, recycle))
        except Exception as exc:  # noqa: BLE001 - a result that cannot be sent
            data = pickle.dumps(("error", f"unpicklable result: {exc!r}"[:2000], recycle))
        try:
            conn.send_bytes(data)
        except OSError:  # the server is gone (or stopped this worker)
            return
        if recycle:
            return


def preload_modules() -> list[str]:
    """What the forkserver imports once for every worker: the grader, the exercise bank,
    the service (whose ``grade_answer`` the tasks call) and the main module."""
    from exercises import bank

    bank_modules = [f"exercises.bank.{m.name}" for m in pkgutil.iter_modules(bank.__path__)]
    return ["__main__", "exercises.grading", *bank_modules, "app.services.exercises"]


_context_lock = threading.Lock()
_context: Any = None


def _mp_context(preload: Sequence[str] | None) -> Any:
    """The forkserver context, its preload set once (before the server starts)."""
    global _context
    with _context_lock:
        if _context is None:
            if "forkserver" in mp.get_all_start_methods():
                ctx = mp.get_context("forkserver")
                ctx.set_forkserver_preload(list(preload_modules() if preload is None
                                                else preload))
            else:  # pragma: no cover - no forkserver on this platform: slower restarts
                ctx = mp.get_context("spawn")
            _context = ctx
        return _context


# --------------------------------------------------------------------------------------------
# the pool
# --------------------------------------------------------------------------------------------


@dataclass(eq=False)
class _Task:
    user: Hashable
    payload: bytes
    future: Future[Any]
    timeout: float
    tries: int = 0
    running: bool = False  # its future is marked running (it can no longer be cancelled)


@dataclass(eq=False)
class _Worker:
    proc: Any
    conn: Connection
    started: float = field(default_factory=time.monotonic)
    ready: bool = False
    task: _Task | None = None
    deadline: float = 0.0


class GradingPool:
    """Worker processes for untrusted grading, a fair queue in front of them.

    Parameters
    ----------
    workers : int
        Worker processes (started on first use).
    timeout : float
        Default time limit of one task in seconds (:meth:`submit` may give another).
    share : int
        Tasks of one user computing at once; the user's further tasks wait.
    max_queued : int
        Tasks one user may have waiting; beyond, :class:`GradingLimitError` ``"busy"`` at once.
    preload : sequence of str, optional
        Modules the forkserver imports (default :func:`preload_modules`); only the first
        pool of a process sets them.
    """

    def __init__(self, workers: int = DEFAULT_WORKERS, timeout: float = DEFAULT_TIMEOUT,
                 share: int = DEFAULT_SHARE, max_queued: int = DEFAULT_MAX_QUEUED,
                 preload: Sequence[str] | None = None):
        self.size = max(1, int(workers))
        self.timeout = float(timeout)
        self.share = max(1, int(share))
        self.max_queued = max(1, int(max_queued))
        self.preload = preload
        self.replaced = 0  # workers replaced after a timeout, a death or a recycle
        self._lock = threading.Lock()
        # shared with submit(): waiting tasks per user, the users whose turn may come (a
        # task waiting and their share not used up), the tasks computing per user
        self._queues: dict[Hashable, deque[_Task]] = {}
        self._turns: deque[Hashable] = deque()
        self._in_turns: set[Hashable] = set()
        self._in_flight: dict[Hashable, int] = {}
        self._closing = False
        self._thread: threading.Thread | None = None
        # wakes the dispatcher; kept for the pool's life, so a late write never hits a
        # closed (or reused) descriptor
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        os.set_blocking(self._wake_w, False)
        # the dispatcher thread's own
        self._workers: list[_Worker] = []

    def __del__(self) -> None:
        # unreachable, so no dispatcher thread and no submit can still use the pipe
        for fd in (getattr(self, "_wake_r", -1), getattr(self, "_wake_w", -1)):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass

    # -- submitting ---------------------------------------------------------------------------

    def submit(self, user: Hashable, fn: Callable[..., Any], *args: Any,
               timeout: float | None = None) -> Future[Any]:
        """Queue ``fn(*args)`` for ``user``; the future's result is its return value.

        Raises (through the future) :class:`GradingLimitError` when the task timed out, its
        worker died twice or the user's queue is full, :class:`GradingError` when it
        raised or could not be sent.
        """
        fut: Future[Any] = Future()
        try:
            payload = _dumps((fn, args))
        except Exception as exc:  # noqa: BLE001 - reported through the future
            fut.set_exception(GradingError(f"cannot send the task: {exc!r}"))
            return fut
        task = _Task(user, payload, fut, self.timeout if timeout is None else float(timeout))
        with self._lock:
            if self._closing:
                fut.set_exception(GradingError("the grading pool is shutting down"))
                return fut
            queue = self._queues.setdefault(user, deque())
            if len(queue) >= self.max_queued:
                fut.set_exception(GradingLimitError("busy"))
                return fut
            queue.append(task)
            self._offer(user)
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="grading-dispatch",
                                                daemon=True)
                self._thread.start()
        self._wake()
        return fut

    async def run(self, user: Hashable, fn: Callable[..., Any], *args: Any,
                  timeout: float | None = None) -> Any:
        """:meth:`submit`, awaited (cancelling it drops the task if it is still waiting)."""
        return await asyncio.wrap_future(self.submit(user, fn, *args, timeout=timeout))

    def pids(self) -> list[int]:
        """Process ids of the live workers."""
        return [w.proc.pid for w in list(self._workers) if w.proc.pid is not None]

    def running(self) -> dict[int, Hashable]:
        """Worker pid → user of the task it is computing."""
        out = {}
        for w in list(self._workers):
            task = w.task  # read once: the dispatcher may finish it meanwhile
            if task is not None:
                out[w.proc.pid] = task.user
        return out

    def waiting(self) -> dict[Hashable, int]:
        """User → tasks waiting."""
        with self._lock:
            return {u: len(q) for u, q in self._queues.items() if q}

    def close(self) -> None:
        """Stop the workers; waiting and computing tasks fail with :class:`GradingError`.

        A later :meth:`submit` starts the pool again.
        """
        with self._lock:
            thread = self._thread
            if thread is None:
                return
            self._closing = True
        self._wake()
        thread.join(30.0)  # its last act resets the pool (_shut_down)

    # -- the fair queue (callers hold self._lock) ---------------------------------------------

    def _offer(self, user: Hashable, first: bool = False) -> None:
        """Give ``user`` a turn if a task of theirs waits and their share allows one more."""
        if (user not in self._in_turns and self._queues.get(user)
                and self._in_flight.get(user, 0) < self.share):
            (self._turns.appendleft if first else self._turns.append)(user)
            self._in_turns.add(user)

    def _take(self) -> _Task | None:
        """The next task in round-robin order (its user's share taken), or None."""
        while self._turns:
            user = self._turns.popleft()
            self._in_turns.discard(user)
            queue = self._queues[user]
            task = queue.popleft()
            if not queue:
                del self._queues[user]
            if not task.running:
                if not task.future.set_running_or_notify_cancel():
                    self._offer(user)  # cancelled while waiting (its request went away)
                    continue
                task.running = True
            self._in_flight[user] = self._in_flight.get(user, 0) + 1
            self._offer(user)  # to the back of the round, if more of theirs wait
            return task
        return None

    def _done(self, task: _Task) -> None:
        n = self._in_flight.get(task.user, 1) - 1
        if n:
            self._in_flight[task.user] = n
        else:
            self._in_flight.pop(task.user, None)
        self._offer(task.user)

    def _requeue(self, task: _Task) -> None:
        """Put a task whose worker died back at the head of its user's queue."""
        self._done(task)
        self._queues.setdefault(task.user, deque()).appendleft(task)
        self._in_turns.discard(task.user)
        try:
            self._turns.remove(task.user)
        except ValueError:
            pass
        self._offer(task.user, first=True)

    def _wake(self) -> None:
        try:
            os.write(self._wake_w, b"x")
        except (BlockingIOError, OSError):
            pass  # a full pipe wakes the dispatcher as well

    # -- the dispatcher thread ----------------------------------------------------------------

    def _start_worker(self) -> None:
        ctx = _mp_context(self.preload)
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_pool_main, args=(child,), daemon=True,
                           name="grading-worker")
        try:
            proc.start()  # the first one starts the forkserver (it imports the bank)
        finally:
            child.close()
        self._workers.append(_Worker(proc, parent))

    def _stop_worker(self, w: _Worker) -> None:
        if w in self._workers:
            self._workers.remove(w)
        try:
            w.proc.kill()
            w.proc.join(5.0)
        except Exception:  # noqa: BLE001 - already gone
            log.debug("stopping a grading worker", exc_info=True)
        w.conn.close()

    def _replace(self, w: _Worker) -> None:
        self._stop_worker(w)
        self.replaced += 1

    def _fill(self) -> bool:
        """Start workers up to the pool's size; False if they cannot be started."""
        try:
            while len(self._workers) < self.size:
                self._start_worker()
        except Exception:  # noqa: BLE001 - no worker: the waiting tasks fail below
            log.exception("cannot start a grading worker")
            return False
        return True

    def _run(self) -> None:
        next_start = 0.0  # after a failed start, the next try waits a second
        try:
            while True:
                settle: list[tuple[Future[Any], bool, Any]] = []
                if len(self._workers) < self.size and time.monotonic() >= next_start \
                        and not self._fill():
                    next_start = time.monotonic() + 1.0
                    if not self._workers:
                        with self._lock:  # nothing can compute them: answer now, not never
                            while (task := self._take()) is not None:
                                self._done(task)
                                settle.append((task.future, False, GradingError(
                                    "no grading worker could start")))
                with self._lock:
                    if self._closing:
                        break
                    for w in self._workers:
                        if w.ready and w.task is None:
                            task = self._take()
                            if task is None:
                                break
                            self._send(w, task)
                _settle(settle)
                settle = []
                now = time.monotonic()
                deadlines = [w.deadline if w.task is not None else w.started + START_TIMEOUT
                             for w in self._workers if w.task is not None or not w.ready]
                if len(self._workers) < self.size:
                    deadlines.append(next_start)
                timeout = max(0.0, min(deadlines) - now) if deadlines else None
                objects: list[Any] = [self._wake_r]
                for w in self._workers:
                    objects += [w.conn, w.proc.sentinel]
                ready = set(wait(objects, timeout))
                if self._wake_r in ready:
                    try:
                        os.read(self._wake_r, 4096)
                    except OSError:
                        pass
                for w in list(self._workers):
                    if w.conn in ready or w.proc.sentinel in ready:
                        self._receive(w, settle)
                now = time.monotonic()
                for w in list(self._workers):
                    if w.task is not None and now >= w.deadline:
                        self._timed_out(w, settle)
                    elif not w.ready and now >= w.started + START_TIMEOUT:
                        log.error("grading worker %s did not start", w.proc.pid)
                        self._replace(w)
                _settle(settle)
        except Exception:  # pragma: no cover - a bug here must not hang every request
            log.exception("grading dispatcher failed")
        finally:
            self._shut_down()

    def _send(self, w: _Worker, task: _Task) -> None:
        """Hand ``task`` to the idle worker ``w`` (caller holds the lock)."""
        try:
            w.conn.send_bytes(task.payload)
        except OSError:  # died while idle: the next round notices and replaces it
            self._requeue(task)
            w.ready = False
            return
        w.task, w.deadline = task, time.monotonic() + task.timeout

    def _receive(self, w: _Worker, settle: list[Any]) -> None:
        """A message from ``w``, or its death."""
        msg: Any = None
        if w.conn.poll():
            try:
                data = w.conn.recv_bytes()
            except (EOFError, OSError):
                data = None
            if data is not None:
                try:
                    msg = pickle.loads(data)
                except Exception as exc:  # noqa: BLE001 - the task's failure, not the pool's
                    msg = ("error", f"undecodable result: {exc!r}", False)
        if msg is None:  # the process ended
            task = w.task
            w.task = None
            self._replace(w)
            log.warning("grading worker %s died (exit code %s)", w.proc.pid,
                        w.proc.exitcode)
            if task is not None:
                with self._lock:
                    if task.tries == 0:  # killed from outside? give it one more go
                        task.tries = 1
                        self._requeue(task)
                    else:
                        self._done(task)
                        settle.append((task.future, False,
                                       GradingLimitError("crashed", task.timeout)))
            return
        status, value, recycle = msg
        if status == "ready":
            w.ready = True
        elif w.task is not None:
            task, w.task = w.task, None
            with self._lock:
                self._done(task)
            if status == "ok":
                settle.append((task.future, True, value))
            else:
                settle.append((task.future, False, GradingError(value)))
        if recycle:
            self._replace(w)

    def _timed_out(self, w: _Worker, settle: list[Any]) -> None:
        task = w.task
        assert task is not None
        w.task = None
        log.warning("grading task of user %r exceeded %g s: worker %s killed", task.user,
                    task.timeout, w.proc.pid)
        self._replace(w)
        with self._lock:
            self._done(task)
        settle.append((task.future, False, GradingLimitError("timeout", task.timeout)))

    def _shut_down(self) -> None:
        """Stop the workers, fail every task, and let a later submit start afresh."""
        settle: list[Any] = []
        for w in list(self._workers):
            if w.task is not None:
                settle.append((w.task.future, False,
                               GradingError("the grading pool is shutting down")))
                w.task = None
            self._stop_worker(w)
        with self._lock:  # in one go with the reset: no task can slip in unanswered
            while (task := self._take()) is not None:
                self._done(task)
                settle.append((task.future, False,
                               GradingError("the grading pool is shutting down")))
            self._in_flight.clear()
            self._thread, self._closing = None, False
        _settle(settle)


def _settle(settle: Sequence[tuple[Future[Any], bool, Any]]) -> None:
    """Resolve futures outside the lock (their callbacks run here)."""
    for fut, ok, value in settle:
        if fut.done():
            continue
        if ok:
            fut.set_result(value)
        else:
            fut.set_exception(value)


# --------------------------------------------------------------------------------------------
# one pool per size in a process
# --------------------------------------------------------------------------------------------

_shared_lock = threading.Lock()
_shared: dict[int, GradingPool] = {}
_holders: dict[int, int] = {}


def acquire(workers: int = DEFAULT_WORKERS) -> GradingPool:
    """The process's pool of ``workers`` processes (created on first call, its processes
    on first use); every :func:`acquire` is matched by a :func:`release`."""
    workers = max(1, int(workers))
    with _shared_lock:
        pool = _shared.get(workers)
        if pool is None:
            pool = _shared[workers] = GradingPool(workers)
        _holders[workers] = _holders.get(workers, 0) + 1
        return pool


def release(pool: GradingPool) -> None:
    """Give back a pool from :func:`acquire`; the last holder stops its processes."""
    with _shared_lock:
        n = _holders.get(pool.size, 0) - 1
        if _shared.get(pool.size) is not pool:
            return
        if n > 0:
            _holders[pool.size] = n
            return
        _holders.pop(pool.size, None)
    pool.close()


# --------------------------------------------------------------------------------------------
# the symbolic step alone, for grading in the calling process
# --------------------------------------------------------------------------------------------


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
    """One persistent spawn-context process for the symbolic step of an in-process grade;
    killed and restarted after a timeout (jobs one at a time)."""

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
    """A worker, installed as the grader's symbolic runner (for in-process grading)."""
    worker = SymbolicWorker()
    symbolic.use(worker.run)
    return worker
