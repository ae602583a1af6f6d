"""One connected device: handshake, lease, heartbeat, runs, telemetry fan-out, recording.

The lease belongs to a :class:`Holder` (the logged-in user who connected) and its token;
it ends after ``lease_idle`` seconds with no control request and no run going
(:meth:`DeviceSession.expired`; the service then stops and closes the device).

All state lives in the event loop; the serial reader thread hands parsed frames over with
``loop.call_soon_threadsafe``. Requests carry a tag (1…255) and are resent with the same
tag after ``REQUEST_TIMEOUT`` (PROTOCOL.md §2.3: commands are idempotent or
state-checked). The firmware does the safety; this class only asks and reports.

Heartbeat rule (protocol v4): HEARTBEAT goes out only while a run is being recorded (from
ARM until the run ends) or while the device reports ARMED (a re-arm waiting for START: the
firmware's watchdog runs there, its output is 0). Every abort stops it; every abort the
device did not make itself (``no_response``, ``refused``, ``device_reset``, a close; not
``fault:*`` or ``estop``, where the device is already latched at output 0) also sends STOP
(resent, best effort), so
a device that comes back after the bridge gave up finds STOP in its input and no heartbeat
keeping its watchdog fed; SET_LIMITS ``max_samples`` is the run's ``n_samples``, so the
firmware ends the run by itself (DISARMED after the last sample: ``completed``) whatever the
host does.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import secrets
import struct
import threading
import time
import uuid
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hardware import protocol as pr
from hardware.upload import Upload
from sims.encoding import clean

from .link import SerialLink
from .store import HardwareStore

log = logging.getLogger(__name__)

REQUEST_TIMEOUT = 0.1  # s, then resend (PROTOCOL.md §2.3)
REQUEST_TRIES = 4
STOP_TRIES = 6  # STOP after an abort: resent over 0.6 s (a device that stalls finds it queued)
HEARTBEAT_S = 0.05  # device time between heartbeats
STATUS_POLL_S = 0.25  # device time between GET_STATUS polls (reset detection)
SILENCE_S = 1.0  # wall time without any frame from the device -> "no_response"
PUMP_S = 0.02  # websocket batches: <= 50 messages/s
FLUSH_S = 0.5  # storage chunks: at least twice per second
SUBSCRIBER_QUEUE = 2000



def sample_dtype(n_y: int) -> np.dtype:
    """A protocol v3 TELEMETRY sample with ``n_y`` measured signals: v = controller output,
    u = actuator value (v delayed by the firmware's output delay N, then clamped); the
    recording keeps y (each signal), u (actuator), r, flags."""
    ys = [("y", "<f4")] + [(f"y{i}", "<f4") for i in range(1, n_y)]
    dtype = np.dtype([("t", "<u4"), *ys, ("v", "<f4"), ("u", "<f4"), ("r", "<f4"),
                      ("flags", "u1")])
    assert dtype.itemsize == pr.telemetry_sample(n_y).size
    return dtype


SAMPLE_DTYPE = sample_dtype(1)
_DTYPES = {n: sample_dtype(n) for n in range(1, pr.MAX_SIGNALS + 1)}

STATE_WORDS: dict[str, dict[str, str]] = {
    "connecting": {"ja": "接続中", "en": "connecting"},
    "disarmed": {"ja": "停止中 (未準備)", "en": "disarmed"},
    "armed": {"ja": "準備完了", "en": "armed"},
    "running": {"ja": "実行中", "en": "running"},
    "fault": {"ja": "異常停止 (再準備で復帰)", "en": "fault (re-arm to continue)"},
    "estopped": {"ja": "非常停止中 (再準備が必要)", "en": "emergency stop latched (re-arm)"},
    "lost": {"ja": "デバイスとの接続が切れました", "en": "device lost"},
    "unresponsive": {"ja": "デバイスが応答しません", "en": "device not responding"},
    "closed": {"ja": "切断済み", "en": "disconnected"},
}

FAULT_WORDS: dict[str, dict[str, str]] = {
    "watchdog": {"ja": "ウォッチドッグ: ホストからの通信が途絶えたため出力を 0 にしました",
                 "en": "watchdog: no frame from the host in time, output set to 0"},
    "estop": {"ja": "非常停止", "en": "emergency stop"},
    "output_limit": {"ja": "出力が制限を超えました", "en": "controller output beyond u_fault"},
    "state_limit": {"ja": "出力 y が許容範囲 (走行範囲・水位) を外れました",
                    "en": "y left the allowed window (track ends, water level)"},
    "invalid_params": {"ja": "パラメータが不正です", "en": "invalid parameters"},
    "overrun": {"ja": "サンプリング周期に間に合いませんでした", "en": "sample overrun"},
    "sensor": {"ja": "センサ値が不正です", "en": "sensor reading not finite"},
    "device_lost": {"ja": "デバイスが切断されました (USB)", "en": "device disappeared (USB)"},
    "device_reset": {"ja": "デバイスがリセットされました: 実行は終了しました",
                     "en": "the device was reset: the run is over"},
    "no_response": {"ja": "デバイスが応答しません", "en": "the device stopped answering"},
    "telemetry_gap": {"ja": "テレメトリの欠落", "en": "telemetry frames lost"},
}

NAK_WORDS = {r: r.name.lower() for r in pr.Nak}


@dataclass(frozen=True)
class Holder:
    """A logged-in user as the hardware rules see them (who holds a lease, or asks).

    Attributes
    ----------
    user_id : int
        The user's id.
    username : str
        Login name (shown to instructors only).
    instructor : bool
        Whether the user is an instructor.
    courses : frozenset of int
        Ids of the courses the user is enrolled in (a student's bench rule).
    """

    user_id: int
    username: str
    instructor: bool
    courses: frozenset[int] = frozenset()


LEASE_END_WORDS: dict[str, dict[str, str]] = {
    "expired": {"ja": "操作がない時間が続いたため、接続を終了しました",
                "en": "the lease expired after a period without activity"},
    "revoked": {"ja": "教員が接続を終了しました", "en": "an instructor ended the lease"},
    "bench_closed": {"ja": "教員が実験台を閉じたため、接続を終了しました",
                     "en": "an instructor closed the bench"},
}


class DeviceError(Exception):
    """A device-side refusal or failure; ``status`` is the HTTP status to answer, ``code``
    an optional word for clients (``bench_closed``, ``in_use``, ``unknown_port``,
    ``lease_ended``) that say it in their own language."""

    def __init__(self, status: int, message: str, code: str | None = None):
        super().__init__(message)
        self.status = status
        self.message = message
        self.code = code


@dataclass
class ActiveRun:
    """The run in progress."""

    id: str
    upload: Upload
    started: float = field(default_factory=time.monotonic)
    pending: list[np.ndarray] = field(default_factory=list)  # not yet stored
    chunks: int = 0
    n: int = 0  # samples received
    next_k: int = 0
    lost_frames: int = 0
    gap_flags: int = 0
    clamped: int = 0
    t0_us: int | None = None
    t_wrap: int = 0
    t_last: int = 0
    finishing: bool = False
    ending: bool = False
    ended: bool = False
    reported: bool = False  # run_end sent (or the end failed): the lease's idle time starts
    faults: list[dict[str, Any]] = field(default_factory=list)


class DeviceSession:
    """A connected device (real port or an in-process virtual device)."""

    def __init__(self, device_id: str, port: str, store: HardwareStore,
                 virtual: Any = None, speed: float = 1.0, kind: str | None = None,
                 realism: dict[str, Any] | None = None):
        self.id = device_id
        self.port = port
        self.store = store
        self.virtual = virtual
        self.speed = speed
        self.kind = kind
        self.realism = dict(realism or {})
        self.virtual_port: str | None = None  # "virtual:cart" for a virtual device
        self.lease = secrets.token_urlsafe(18)
        self.loop = asyncio.get_running_loop()
        self.link: SerialLink | None = None
        self.hello: pr.HelloReply | None = None
        self.state = "connecting"
        self.device_state: pr.State | None = None
        self.status: dict[str, int] = {}
        self.faults: deque[dict[str, Any]] = deque(maxlen=50)
        self.run: ActiveRun | None = None
        self.last_run_id: str | None = None
        self.heartbeat_paused = False  # test hook: the host goes quiet (no heartbeat, no poll)
        self.beating = False  # a run is being recorded: HEARTBEAT goes out
        self.subscribers: set[asyncio.Queue[dict[str, Any] | None]] = set()
        self._ws_pending: list[np.ndarray] = []
        self._ws_dt = 0.0
        self._tag = 0
        self._waiters: dict[int, tuple[asyncio.Future[pr.Frame], tuple[int, ...]]] = {}
        self._tasks: list[asyncio.Task[Any]] = []
        self._cmd_lock = asyncio.Lock()
        self._flush_lock = asyncio.Lock()
        self.last_rx = time.monotonic()
        self.rx_frames = 0
        self.lost_frames_total = 0
        self.parse_errors = 0
        self.connected_at = time.time()
        self.estop_sent: float | None = None
        self.telemetry_seq: int | None = None
        self.holder: Holder | None = None  # None: opened by a script, not through the API
        self.lease_idle: float | None = None  # s; None: the lease never expires
        self.last_active = time.monotonic()

    # ------------------------------------------------------------------ lease

    def touch(self) -> None:
        """A control request of the holder: the idle time starts again."""
        self.last_active = time.monotonic()

    def expired(self, now: float | None = None) -> bool:
        """Whether the lease has been idle for ``lease_idle`` seconds (a run going counts
        as activity until its ``run_end`` is sent: storing the last chunk may take longer
        than the idle time on a loaded machine, and the watchers must hear the run end
        before the lease does)."""
        now = time.monotonic() if now is None else now
        run = self.run
        if run is not None and not run.reported:
            self.last_active = now
            return False
        return self.lease_idle is not None and now - self.last_active >= self.lease_idle

    def lease_end(self, reason: str) -> None:
        """Tell the watchers why the device is about to close (``lease_end`` message)."""
        self._broadcast({"type": "lease_end", "device": self.id, "reason": reason,
                         "message": LEASE_END_WORDS.get(reason, {"ja": reason, "en": reason})})

    # ------------------------------------------------------------------ connect

    async def open(self) -> None:
        """Open the port, HELLO, check the protocol version, start the background tasks.

        Raises
        ------
        DeviceError
            502 when nothing answers or the protocol version differs (with the reason).
        """
        try:
            self.link = await asyncio.to_thread(SerialLink, self.port, self._frames_from_thread,
                                                self._lost_from_thread)
        except Exception as exc:  # noqa: BLE001 - pyserial raises several types
            raise DeviceError(502, f"cannot open {self.port}: {exc}") from exc
        self.link.start()
        self._write(b"\x00")  # flush the device's receiver (PROTOCOL.md §2.2)
        # a Due answers within milliseconds; a virtual device is a thread of this process,
        # sharing its GIL (and a loaded machine's cores): it gets 5 × 1 s
        reply = await self.request(pr.Msg.HELLO, pr.hello(), (pr.Msg.HELLO_REPLY, pr.Msg.NAK),
                                   tries=5, timeout=0.2 if self.virtual is None else 1.0)
        if reply is None or reply.type != pr.Msg.HELLO_REPLY:
            await self.close("no_handshake")
            raise DeviceError(502, f"no Control Lab firmware answered on {self.port} "
                                   "(no HELLO_REPLY); is the sketch flashed and is this the "
                                   "native USB port?")
        try:
            hello = pr.parse_hello_reply(reply.payload)
        except Exception as exc:  # noqa: BLE001
            await self.close("bad_handshake")
            raise DeviceError(502, f"unreadable HELLO_REPLY from {self.port}: {exc}") from exc
        if hello.protocol_version != pr.PROTOCOL_VERSION:
            await self.close("protocol_mismatch")
            raise DeviceError(502, f"protocol version mismatch: the firmware "
                                   f"{hello.firmware!r} speaks v{hello.protocol_version}, this "
                                   f"app speaks v{pr.PROTOCOL_VERSION}; flash the matching "
                                   "firmware (hardware/README.md)")
        self.hello = hello
        self._set_device_state(hello.state)
        self._tasks = [asyncio.create_task(self._heartbeat(), name=f"hb-{self.id}"),
                       asyncio.create_task(self._poll(), name=f"poll-{self.id}"),
                       asyncio.create_task(self._pump(), name=f"pump-{self.id}")]

    @property
    def alive(self) -> bool:
        return self.state not in ("lost", "closed")

    # ------------------------------------------------------------------ transport

    def _write(self, data: bytes) -> bool:
        if self.link is None or not self.alive:
            return False
        try:
            self.link.write(data)
            return True
        except Exception as exc:  # noqa: BLE001
            self._lost(f"write failed: {exc}")
            return False

    def _next_tag(self) -> int:
        self._tag = self._tag % 255 + 1
        while self._tag in self._waiters:
            self._tag = self._tag % 255 + 1
        return self._tag

    async def request(self, msg: int, payload: bytes = b"",
                      expect: tuple[int, ...] = (pr.Msg.ACK, pr.Msg.NAK), *,
                      tries: int = REQUEST_TRIES, timeout: float = REQUEST_TIMEOUT
                      ) -> pr.Frame | None:
        """Send a request and wait for its answer (resent with the same tag); None if none."""
        tag = self._next_tag()
        fut: asyncio.Future[pr.Frame] = self.loop.create_future()
        self._waiters[tag] = (fut, tuple(int(e) for e in expect))
        wire = pr.encode_frame(msg, tag, payload)
        try:
            for _ in range(tries):
                if not self._write(wire):
                    return None
                with contextlib.suppress(TimeoutError):
                    return await asyncio.wait_for(asyncio.shield(fut), timeout)
            return None
        finally:
            self._waiters.pop(tag, None)
            if not fut.done():
                fut.cancel()

    async def command(self, msg: int, payload: bytes = b"") -> None:
        """A request that must be ACKed; DeviceError with the NAK reason otherwise."""
        reply = await self.request(msg, payload)
        name = pr.Msg(msg).name
        if reply is None:
            if not self.alive:
                raise DeviceError(409, f"device {self.state}: {name} not sent")
            raise DeviceError(504, f"no answer from the device to {name}")
        if reply.type == pr.Msg.NAK:
            reason = pr.Nak(reply.payload[1]) if reply.payload[1] in pr.Nak._value2member_map_ \
                else reply.payload[1]
            detail = reply.payload[2]
            where = "" if detail == 0xFF else f" (field {detail})"
            rname = reason.name if isinstance(reason, pr.Nak) else str(reason)
            raise DeviceError(409 if rname in ("BAD_STATE", "ESTOP_LATCHED", "FAULT_LATCHED",
                                               "NOT_ARMED", "NO_CONTROLLER") else 422,
                              f"the firmware refused {name}: {rname}{where}")

    # ------------------------------------------------------------------ receive

    def _frames_from_thread(self, frames: list[pr.Frame], _n: int) -> None:
        with contextlib.suppress(RuntimeError):  # loop closed at shutdown
            self.loop.call_soon_threadsafe(self._on_frames, frames)

    def _lost_from_thread(self, reason: str) -> None:
        with contextlib.suppress(RuntimeError):
            self.loop.call_soon_threadsafe(self._lost, reason)

    def _on_frames(self, frames: list[pr.Frame]) -> None:
        self.last_rx = time.monotonic()
        if self.state == "unresponsive" and self.device_state is not None:
            self.state = self.device_state.name.lower()
            self._broadcast_state()
        for f in frames:
            self.rx_frames += 1
            try:
                self._on_frame(f)
            except Exception:  # noqa: BLE001 - a malformed payload must not stop the bridge
                self.parse_errors += 1
                log.exception("bad frame %r from %s", f.type, self.port)

    def _on_frame(self, f: pr.Frame) -> None:
        if f.tag and f.tag in self._waiters:
            fut, expect = self._waiters[f.tag]
            if f.type in expect and not fut.done():
                fut.set_result(f)
                if f.type != pr.Msg.STATUS:
                    return
        if f.type == pr.Msg.TELEMETRY:
            self._on_telemetry(f.payload)
        elif f.type == pr.Msg.STATUS:
            st = pr.parse_status(f.payload)
            self._check_reset(st)
            self.status = st
            self._set_device_state(pr.State(st["state"]))
        elif f.type == pr.Msg.FAULT:
            rep = pr.parse_fault(f.payload)
            code = rep.code.name.lower()
            self._fault(code, {"t_us": rep.t_us, "sample": rep.sample, "value": rep.value,
                               "previous_state": rep.previous_state.name.lower()})

    def _on_telemetry(self, payload: bytes) -> None:
        seq, first, n, n_y = struct.unpack_from("<IIBB", payload)
        dtype = _DTYPES.get(n_y)
        if dtype is None or len(payload) != pr.TELEMETRY_HEADER + dtype.itemsize * n:
            self.parse_errors += 1
            return
        if self.telemetry_seq is not None and seq != self.telemetry_seq and seq != 0:
            lost = (seq - self.telemetry_seq) & 0xFFFFFFFF
            self.lost_frames_total += lost
            if self.run is not None:
                self.run.lost_frames += lost
        self.telemetry_seq = seq + 1
        run = self.run
        if run is None or run.ended:
            return
        if n_y != run.upload.n_y:  # not the run's controller: not its samples
            self.parse_errors += 1
            return
        s = np.frombuffer(payload, dtype, count=n, offset=pr.TELEMETRY_HEADER)
        k = first + np.arange(n, dtype=np.int64)
        keep = k < run.upload.n_samples
        if not np.all(keep):
            s, k = s[keep], k[keep]
        if len(k) == 0:
            self._maybe_finish(run)
            return
        t = s["t"].astype(np.int64)
        if run.t0_us is None:
            run.t0_us = int(t[0])
            run.t_last = int(t[0])
        # unwrap the 32-bit device clock
        prev = np.concatenate([[run.t_last], t[:-1]])
        wraps = np.cumsum(t < prev) + run.t_wrap
        run.t_wrap = int(wraps[-1])
        run.t_last = int(t[-1])
        t_rel = t + wraps * (1 << 32) - run.t0_us
        # rows of the store's COLUMNS, the further measured signals after them
        rows = np.column_stack([k, t_rel, s["y"], s["u"], s["r"], s["flags"],
                                *(s[f"y{i}"] for i in range(1, n_y))]).astype(float)
        run.gap_flags += int(np.count_nonzero(s["flags"] & pr.SAMPLE_GAP))
        run.clamped += int(np.count_nonzero(s["flags"] & pr.SAMPLE_CLAMPED))
        run.pending.append(rows)
        run.n += len(rows)
        run.next_k = int(k[-1]) + 1
        self._ws_pending.append(rows)
        self._maybe_finish(run)

    def _maybe_finish(self, run: ActiveRun) -> None:
        if run.next_k >= run.upload.n_samples and not run.finishing:
            run.finishing = True
            asyncio.ensure_future(self._complete(run))

    def _schedule_end(self, run: ActiveRun, status: str, reason: str,
                      message: str | None) -> None:
        if run.finishing or run.ended:
            return
        run.finishing = True
        self.beating = False
        if status == "aborted":
            self._abort_stop(reason)
        asyncio.ensure_future(self._end_run(run, status, reason, message))

    def _abort_stop(self, reason: str) -> None:
        """The heartbeat stops and STOP goes out (resent) after an abort; not after an
        e-stop (the latch is the stop; STOP would be NAKed), a fault the device reported
        (it stopped itself: its output is 0 and STOP would clear the FAULT latch the
        student needs to see) or a lost port."""
        self.beating = False
        if reason in ("estop", "device_lost") or reason.startswith("fault:") \
                or not self.alive:
            return
        asyncio.ensure_future(self._send_stop())

    async def _send_stop(self) -> None:
        with contextlib.suppress(Exception):  # best effort: the device may be gone
            await self.request(pr.Msg.STOP, b"", tries=STOP_TRIES)

    async def _complete(self, run: ActiveRun) -> None:
        with contextlib.suppress(DeviceError):
            await self.command(pr.Msg.STOP)
        await self._end_run(run, "completed", "completed", None)

    def _set_device_state(self, st: pr.State) -> None:
        changed = st != self.device_state
        self.device_state = st
        if self.state in ("lost", "closed"):
            return
        self.state = st.name.lower()
        if changed:
            self._broadcast_state()
        run = self.run
        if run is not None and self._run_started and \
                st in (pr.State.DISARMED, pr.State.FAULT, pr.State.ESTOPPED):
            if st == pr.State.FAULT:
                code = self.status.get("fault", 0)
                name = pr.Fault(code).name.lower() if code in pr.Fault._value2member_map_ \
                    else str(code)
                self._schedule_end(run, "aborted", f"fault:{name}",
                                   FAULT_WORDS.get(name, {}).get("en"))
            elif st == pr.State.ESTOPPED:
                self._schedule_end(run, "aborted", "estop", "emergency stop")
            elif self.status.get("sample", 0) >= run.upload.n_samples:
                # the firmware's own end (max_samples): every sample was taken, even if
                # the last telemetry did not arrive
                self._schedule_end(run, "completed", "completed", None)
            else:
                self._schedule_end(run, "stopped", "stopped", None)

    _run_started = False

    def _check_reset(self, st: dict[str, int]) -> None:
        prev = self.status
        if not prev:
            return
        if st["rx_ok"] < prev.get("rx_ok", 0):
            self._fault("device_reset", {"rx_ok_before": prev.get("rx_ok"),
                                         "rx_ok_now": st["rx_ok"]})
            self.telemetry_seq = None
            run = self.run
            if run is not None:
                self._schedule_end(run, "aborted", "device_reset",
                                   "the device was reset during the run")
            asyncio.ensure_future(self._rehello())

    async def _rehello(self) -> None:
        reply = await self.request(pr.Msg.HELLO, pr.hello(), (pr.Msg.HELLO_REPLY,))
        if reply is not None:
            with contextlib.suppress(Exception):
                self.hello = pr.parse_hello_reply(reply.payload)

    def _fault(self, code: str, info: dict[str, Any]) -> None:
        words = FAULT_WORDS.get(code, {"ja": code, "en": code})
        entry = {"code": code, "message": words, "time": time.time(), **info}
        self.faults.append(entry)
        if self.run is not None and not self.run.ended:
            self.run.faults.append(entry)
        self._broadcast({"type": "fault", "code": code, "message": words, **info})

    def _lost(self, reason: str) -> None:
        if not self.alive:
            return
        self.state = "lost"
        self._fault("device_lost", {"detail": reason})
        self._broadcast_state()
        run = self.run
        if run is not None:
            self._schedule_end(run, "aborted", "device_lost", reason)

    # ------------------------------------------------------------------ background

    async def _heartbeat(self) -> None:
        # a thread, not a loop task: a busy event loop (JSON of telemetry batches) must not
        # delay the heartbeat into the firmware's watchdog, least of all at an accelerated
        # device clock (speed 20: the 200 ms watchdog is 10 ms of wall time)
        stop = threading.Event()
        thread = threading.Thread(target=self._beat, args=(stop,), daemon=True,
                                  name=f"heartbeat-{self.id}")
        thread.start()
        try:
            while self.alive:
                await asyncio.sleep(0.1)
        finally:
            stop.set()

    def _beat(self, stop: threading.Event) -> None:
        period = HEARTBEAT_S / self.speed
        wire = pr.encode_frame(pr.Msg.HEARTBEAT, 0)
        link = self.link
        while not stop.wait(period):
            # a recorded run, or an ARMED device (re-armed after an e-stop or a fault, waiting
            # for START: its watchdog runs, its output is 0)
            wanted = self.beating or self.state == "armed"
            if not wanted or self.heartbeat_paused or link is None or not self.alive:
                continue
            try:
                link.write(wire)
            except Exception:  # noqa: BLE001 - the reader reports the lost port
                return

    async def _poll(self) -> None:
        period = STATUS_POLL_S / self.speed
        while self.alive:
            await asyncio.sleep(period)
            if self.heartbeat_paused:
                continue
            await self.request(pr.Msg.GET_STATUS, b"", (pr.Msg.STATUS,), tries=1,
                               timeout=max(period, 0.05))
            if self.alive and time.monotonic() - self.last_rx > SILENCE_S \
                    and self.state != "unresponsive":
                self.state = "unresponsive"
                self._fault("no_response", {"silent_s": round(time.monotonic() - self.last_rx,
                                                              3)})
                self._broadcast_state()
                run = self.run
                if run is not None:
                    self._schedule_end(run, "aborted", "no_response",
                                       f"no frame from the device for {SILENCE_S:g} s")

    async def _pump(self) -> None:
        last_flush = time.monotonic()
        while True:
            await asyncio.sleep(PUMP_S)
            self._send_telemetry()
            if time.monotonic() - last_flush >= FLUSH_S:
                last_flush = time.monotonic()
                run = self.run
                if run is not None and run.pending:
                    await self._flush(run)
            if not self.alive and not self._ws_pending:
                return

    def _send_telemetry(self) -> None:
        if not self._ws_pending:
            return
        rows = np.concatenate(self._ws_pending)
        self._ws_pending.clear()
        run = self.run
        dt = run.upload.dt if run is not None else 1e-3
        # one message per contiguous block of sample indices
        k = rows[:, 0].astype(np.int64)
        cuts = np.nonzero(np.diff(k) != 1)[0] + 1
        for block in np.split(rows, cuts):
            self._broadcast({
                "type": "telemetry", "run": run.id if run else None,
                "signal_map": run.upload.signal_map if run else None,
                "seq_first": int(block[0, 0]), "n": len(block),
                "t": np.round(block[:, 0] * dt, 9).tolist(),
                "t_device": (block[:, 1] * 1e-6).tolist(),
                "signals": {"y": block[:, 2].tolist(), "u": block[:, 3].tolist(),
                            "r": block[:, 4].tolist(),
                            **{f"y{i}": block[:, 5 + i].tolist()
                               for i in range(1, block.shape[1] - 5)}},
                "flags": block[:, 5].astype(int).tolist(),
            })

    async def _flush(self, run: ActiveRun) -> None:
        async with self._flush_lock:
            if not run.pending:
                return
            rows = np.concatenate(run.pending)
            run.pending.clear()
            idx = run.chunks
            run.chunks += 1
            try:
                await asyncio.to_thread(self.store.append, run.id, idx, rows)
            except Exception:  # noqa: BLE001 - keep running; the data stays in the log
                log.exception("storing run %s chunk %d failed", run.id, idx)

    # ------------------------------------------------------------------ fan-out

    def subscribe(self) -> asyncio.Queue[dict[str, Any] | None]:
        q: asyncio.Queue[dict[str, Any] | None] = asyncio.Queue(SUBSCRIBER_QUEUE)
        q.put_nowait(self.state_message())
        self.subscribers.add(q)
        return q

    def unsubscribe(self, q: asyncio.Queue[dict[str, Any] | None]) -> None:
        self.subscribers.discard(q)

    def _broadcast(self, msg: dict[str, Any] | None) -> None:
        for q in list(self.subscribers):
            try:
                q.put_nowait(msg)
            except asyncio.QueueFull:  # a client that does not read is dropped
                self.subscribers.discard(q)
                with contextlib.suppress(asyncio.QueueEmpty):
                    q.get_nowait()
                q.put_nowait(None)

    def _broadcast_state(self) -> None:
        self._broadcast(self.state_message())

    def state_message(self) -> dict[str, Any]:
        return {"type": "state", **self.describe()}

    def describe(self) -> dict[str, Any]:
        run = self.run
        return {
            "device": self.id, "port": self.virtual_port or self.port, "path": self.port,
            "virtual": self.virtual is not None,
            "plant": self.kind, "speed": self.speed, "state": self.state,
            "lease_idle": self.lease_idle,
            "state_words": STATE_WORDS.get(self.state, {"ja": self.state, "en": self.state}),
            "firmware": self.hello.firmware if self.hello else None,
            "protocol": self.hello.protocol_version if self.hello else None,
            "run": None if run is None else {
                "run": run.id, "scenario": run.upload.scenario, "ended": run.ended,
                "samples": run.n, "n_target": run.upload.n_samples,
                "lost_frames": run.lost_frames, "gap_flags": run.gap_flags,
                "clamped": run.clamped, "signal_map": run.upload.signal_map},
            "last_run": self.last_run_id,
            "faults": list(self.faults)[-10:],
            "status": self.status,
            "link": {"rx_frames": self.rx_frames,
                     "rx_errors": self.link.parser.errors if self.link else 0,
                     "lost_frames": self.lost_frames_total,
                     "heartbeat_paused": self.heartbeat_paused,
                     "heartbeat": self.beating and not self.heartbeat_paused},
        }

    # ------------------------------------------------------------------ runs

    async def start_run(self, upload: Upload) -> str:
        """Upload limits, controller and reference, ARM, START; returns the run id."""
        async with self._cmd_lock:
            if not self.alive or self.state == "unresponsive":
                raise DeviceError(409, f"device {self.state}")
            if self.run is not None and not self.run.ended:
                raise DeviceError(409, f"run {self.run.id} is in progress; stop it first")
            if self.device_state == pr.State.ESTOPPED:
                raise DeviceError(409, "emergency stop latched: re-arm first "
                                       f"(POST /api/hardware/{self.id}/arm)")
            if self.device_state in (pr.State.ARMED, pr.State.RUNNING):
                await self.command(pr.Msg.STOP)
            lim = upload.limits
            windows = upload.windows or [(lim["y_min"], lim["y_max"])]
            await self.command(pr.Msg.SET_LIMITS, pr.set_limits(
                lim["u_max"], windows, lim["u_fault"], int(lim["watchdog_ms"]),
                max_samples=upload.max_samples))
            await self.command(pr.Msg.SET_CONTROLLER, pr.set_controller(
                upload.controller_id, upload.dt_us, upload.params, upload.cascade,
                upload.output_delay, upload.n_y, upload.operating_point))
            kind, a, b = upload.reference
            await self.command(pr.Msg.SET_REFERENCE,
                               pr.set_reference(kind, a, b, *upload.reference_cd))
            if self.virtual is not None and upload.initial_level is not None:
                # the operator's part on a real tank: fill or drain it to where the run's
                # scenario starts (the twin homes there at START)
                self.virtual.plant.home_level = upload.initial_level
            run_id = uuid.uuid4().hex[:16]
            meta = {**upload.meta(), "speed": self.speed, "plant_kind": self.kind,
                    "virtual_realism": self.realism,
                    # whose run: the runs list names it to instructors and to its owner
                    "owner": None if self.holder is None else {
                        "id": self.holder.user_id, "username": self.holder.username}}
            await asyncio.to_thread(self.store.create_run, run_id, self.id, self.port,
                                    self.hello.firmware if self.hello else "?",
                                    self.virtual is not None, upload.scenario, upload.dt, meta)
            run = ActiveRun(run_id, upload)
            self._run_started = False
            self.run = run
            self.last_run_id = run_id
            self.telemetry_seq = None
            self.beating = True  # recorded from ARM on: the watchdog is fed
            try:
                await self.command(pr.Msg.ARM)
                await self.command(pr.Msg.START)
            except DeviceError as exc:
                self._abort_stop("refused")
                await self._end_run(run, "aborted", "refused", exc.message)
                raise
            self._run_started = True
            self._broadcast_state()
            return run_id

    async def stop(self) -> None:
        """STOP (ends the run as ``stopped``)."""
        async with self._cmd_lock:
            await self.command(pr.Msg.STOP)
            run = self.run
            if run is not None:
                self._schedule_end(run, "stopped", "stopped", None)

    async def estop(self) -> None:
        """ESTOP: no lease needed (any logged-in user, the router checks); the firmware
        zeroes the output and latches."""
        self.estop_sent = time.monotonic()
        await self.command(pr.Msg.ESTOP)

    async def arm(self) -> None:
        """ARM (re-arm after an e-stop or a fault)."""
        async with self._cmd_lock:
            await self.command(pr.Msg.ARM)

    async def _end_run(self, run: ActiveRun, status: str, reason: str,
                       message: str | None) -> None:
        if run.ended or run.ending:
            return
        run.ending = True
        if self.run is run:
            self.beating = False
        await asyncio.sleep(0)  # let frames already queued (the last partial batch) land
        run.ended = True
        try:
            self._send_telemetry()
            await self._flush(run)
            extra = {"lost_frames": run.lost_frames, "gap_flags": run.gap_flags,
                     "clamped": run.clamped, "samples_received": run.n}
            try:
                await asyncio.to_thread(self.store.finish, run.id, status, reason, message,
                                        clean(run.faults), extra)
            except Exception:  # noqa: BLE001
                log.exception("finishing run %s failed", run.id)
            self._broadcast({"type": "run_end", "run": run.id, "status": status,
                             "reason": reason, "message": message, "samples": run.n})
            self._broadcast_state()
        finally:
            run.reported = True
            self.last_active = time.monotonic()  # the run's end starts the idle time

    # ------------------------------------------------------------------ close

    async def close(self, reason: str = "disconnected") -> None:
        """Stop any run (best effort), stop the tasks, close the port and the device."""
        run = self.run
        if run is not None and not run.ended:
            # the close's reason is the run's: the DISARMED state the STOP brings back must
            # not end it first as a plain "stopped"
            run.finishing = True
            self.beating = False
            if self.alive:  # unresponsive too: the STOP waits in its input (best effort)
                await self._send_stop()
            await self._end_run(run, "aborted" if reason != "disconnected" else "stopped",
                                reason, None)
        was = self.state
        self.state = "closed"
        for t in self._tasks:
            t.cancel()
        for t in self._tasks:
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await t
        if self.link is not None:
            await asyncio.to_thread(self.link.close)
        if self.virtual is not None:
            await asyncio.to_thread(self.virtual.stop)
        if was != "closed":
            self._broadcast_state()
        self._broadcast(None)
