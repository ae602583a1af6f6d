"""The hardware service of the app: port discovery, devices, recorded runs.

``app.state.hardware`` holds one :class:`HardwareService`. Devices are real serial ports
(an Arduino Due on its native USB port, 2341:003d) or ``virtual:<plant>`` pseudo-ports:
on connect the app starts a :class:`hardware.virtual.VirtualDevice` in-process (its own
thread, on its own pty) and opens the pty like any serial port. Only those are opened:
a port string that is neither an enumerated serial port (:func:`list_serial_ports`) nor
``virtual:<plant>`` is refused with one message, whatever is at that path.

Who may do what (docs/hardware-api.md, "Access"): virtual devices are open to every
logged-in user; a real port to instructors, and to students while an instructor of their
course has the bench open (:meth:`HardwareService.set_bench`). The bench state lives in
this object only: a restart closes every bench, the safe default. A lease ends after its
idle time (:meth:`HardwareService.end_lease`, run by a sweeper task): the device is
stopped and disconnected, so the port is free for the next user.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import logging
import time
import uuid
from collections import OrderedDict
from typing import Any

from serial.tools import list_ports
from sqlalchemy.engine import Engine

from hardware.plants import KINDS

from .session import LEASE_END_WORDS, DeviceError, DeviceSession, Holder
from .store import HardwareStore

log = logging.getLogger(__name__)

ARDUINO_VID = 0x2341
DUE_NATIVE_PID = 0x003D
DUE_PROGRAMMING_PID = 0x003E
VIRTUAL_PREFIX = "virtual:"
MAX_SPEED = 100.0
#: the one answer to a port that is neither enumerated nor virtual: it names no path and
#: says nothing of what is there (no file-existence oracle)
UNKNOWN_PORT = ("not a port of this server: choose a serial port or a virtual:<plant> "
                "listed by GET /api/hardware/ports")
ENDED_KEPT = 200  # ended leases remembered for their 410 answer


def list_serial_ports() -> list[dict[str, Any]]:
    """Every serial port pyserial sees, Arduino Due ports marked."""
    out = []
    for p in sorted(list_ports.comports(), key=lambda p: p.device):
        kind, note = "serial", None
        if p.vid == ARDUINO_VID and p.pid == DUE_NATIVE_PID:
            kind = "arduino_due_native"
            note = {"ja": "Arduino Due ネイティブ USB ポート (ファームウェアはここで通信)",
                    "en": "Arduino Due native USB port (the firmware talks here)"}
        elif p.vid == ARDUINO_VID and p.pid == DUE_PROGRAMMING_PID:
            kind = "arduino_due_programming"
            note = {"ja": "Arduino Due プログラミングポート (書き込み用; 通信はネイティブポート)",
                    "en": "Arduino Due programming port (for flashing; the firmware talks "
                          "on the native port)"}
        out.append({"port": p.device, "kind": kind, "description": p.description,
                    "vid": p.vid, "pid": p.pid, "serial_number": p.serial_number,
                    "recommended": kind == "arduino_due_native", "note": note})
    return out


class HardwareService:
    """Devices by id, one per port; recorded runs in the app's database; the benches.

    Parameters
    ----------
    engine : Engine
        The app's database engine (recorded runs).
    """

    def __init__(self, engine: Engine):
        self.store = HardwareStore(engine)
        self.devices: dict[str, DeviceSession] = {}
        #: course id → who opened its bench and when (in memory: a restart closes it)
        self.benches: dict[int, dict[str, Any]] = {}
        self._ended: OrderedDict[str, str] = OrderedDict()  # device id → why its lease ended
        self._lock = asyncio.Lock()
        self._sweeper: asyncio.Task[None] | None = None

    async def start(self) -> None:
        n = await asyncio.to_thread(self.store.mark_interrupted)
        if n:
            log.info("%d hardware run(s) interrupted by the last shutdown", n)

    async def close(self) -> None:
        if self._sweeper is not None:
            self._sweeper.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await self._sweeper
        for dev in list(self.devices.values()):
            with contextlib.suppress(Exception):
                await dev.close("server_shutdown")
        self.devices.clear()

    # ------------------------------------------------------------------ access

    def bench_open(self, course_id: int) -> bool:
        """Whether an instructor has opened the bench of the course."""
        return course_id in self.benches

    async def set_bench(self, course_id: int, is_open: bool, by: str) -> None:
        """Open or close a course's bench; closing it ends its students' real-port leases
        (their runs stop, output 0)."""
        if is_open:
            self.benches.setdefault(course_id, {"opened_by": by, "opened_at": time.time()})
            return
        self.benches.pop(course_id, None)
        for dev in list(self.devices.values()):
            h = dev.holder
            if dev.virtual is None and h is not None and not h.instructor \
                    and course_id in h.courses and not self._bench_allows(h):
                await self.end_lease(dev.id, "bench_closed")

    def _bench_allows(self, who: Holder) -> bool:
        return who.instructor or any(c in self.benches for c in who.courses)

    def may_see(self, who: Holder | None, dev: DeviceSession) -> bool:
        """Whether ``who`` is told the device's id: instructors and its holder."""
        if who is None:
            return False
        return who.instructor or (dev.holder is not None and dev.holder.user_id == who.user_id)

    def check_control(self, dev: DeviceSession, who: Holder, token: str | None) -> None:
        """The lease check of run/stop/arm/disconnect: the holder, with the lease token.

        Raises
        ------
        DeviceError
            403 for another user's device (not naming who, unless ``who`` is an
            instructor), 401 without a token, 403 with a wrong one (another tab).
        """
        h = dev.holder
        if h is not None and h.user_id != who.user_id:
            whose = f" ({h.username})" if who.instructor else ""
            raise DeviceError(403, f"device {dev.id} is in use by another user{whose}"
                                   + ("; revoke the lease to take it over" if who.instructor
                                      else ""), "in_use")
        if not token:
            raise DeviceError(401, "this endpoint needs the device's lease (X-Lease header or "
                                   "\"lease\" field) returned by connect")
        if not hmac.compare_digest(token.encode(), dev.lease.encode()):
            raise DeviceError(403, f"device {dev.id} is controlled by another client (another "
                                   f"tab or window); you may watch it on /ws/hardware/{dev.id}")
        dev.touch()

    # ------------------------------------------------------------------ ports

    def ports(self, viewer: Holder | None = None,
              serial: list[dict[str, Any]] | None = None) -> list[dict[str, Any]]:
        """The enumerated serial ports (``serial``, default :func:`list_serial_ports`) and
        the virtual ones; ``in_use`` is the holding device's id for those who may see it
        (:meth:`may_see`), ``true`` for the others, null for a free port; ``yours`` marks
        the viewer's own."""
        in_use = {d.virtual_port or d.port: d for d in self.devices.values() if d.alive}
        ports = [dict(p) for p in (list_serial_ports() if serial is None else serial)]
        for name, kind in KINDS.items():
            ports.append({"port": VIRTUAL_PREFIX + name, "kind": "virtual", "plant": name,
                          "description": kind.description, "scenario": kind.scenario,
                          "recommended": False,
                          "note": {"ja": "仮想デバイス (ファームウェア core + シミュレーション)",
                                   "en": "virtual device (firmware core + simulated plant)"}})
        for p in ports:
            dev = in_use.get(p["port"])
            p["in_use"] = None if dev is None else dev.id if self.may_see(viewer, dev) else True
            p["yours"] = bool(dev is not None and viewer is not None and dev.holder is not None
                              and dev.holder.user_id == viewer.user_id)
        return ports

    # ------------------------------------------------------------------ devices

    def get(self, device: str) -> DeviceSession:
        dev = self.devices.get(device)
        if dev is None:
            why = self._ended.get(device)
            if why is not None:
                raise DeviceError(410, f"device {device!r} was disconnected: "
                                       f"{LEASE_END_WORDS[why]['en']}", "lease_ended")
            raise DeviceError(404, f"unknown device {device!r}")
        return dev

    def by_port(self, port: str) -> DeviceSession:
        """The live device on ``port`` (the e-stop of a port whose device id one may not
        see); 404 when none is."""
        for dev in self.devices.values():
            if dev.alive and port in (dev.port, dev.virtual_port):
                return dev
        raise DeviceError(404, "no device is connected on that port")

    async def connect(self, port: str, speed: float = 1.0,
                      options: dict[str, Any] | None = None, holder: Holder | None = None,
                      lease_idle: float | None = None) -> DeviceSession:
        """Open ``port`` (or spawn ``virtual:<plant>``), handshake; DeviceError otherwise.

        Parameters
        ----------
        port : str
            An enumerated serial port or ``virtual:<plant>``; anything else is refused
            (404, :data:`UNKNOWN_PORT`) before any file is touched.
        speed, options
            Virtual devices: time scale and plant settings.
        holder : Holder, optional
            Who connects: the bench rule applies to them (a real port needs an instructor
            or an open bench of their course) and they hold the lease. None: a script,
            no rule.
        lease_idle : float, optional
            Seconds of inactivity after which the lease ends; None: never.
        """
        real = not port.startswith(VIRTUAL_PREFIX)
        if real and port not in {p["port"] for p in await asyncio.to_thread(list_serial_ports)}:
            raise DeviceError(404, UNKNOWN_PORT, "unknown_port")
        if holder is not None and real and not self._bench_allows(holder):
            raise DeviceError(403, "the bench is closed: a real device needs an instructor of "
                                   "your course to open the bench; virtual devices are open "
                                   "to you", "bench_closed")
        async with self._lock:
            for dev in list(self.devices.values()):
                if port in (dev.port, dev.virtual_port):
                    if dev.alive and dev.state != "unresponsive":
                        h = dev.holder
                        if holder is not None and h is not None and h.user_id != holder.user_id:
                            whose = f" by {h.username} as device {dev.id}" \
                                if holder.instructor else ""
                            raise DeviceError(403, f"{port} is in use by another user{whose}",
                                              "in_use")
                        raise DeviceError(409, f"{port} is already connected as device "
                                               f"{dev.id}; watch it on /ws/hardware/{dev.id}")
                    await dev.close("replaced")
                    self.devices.pop(dev.id, None)
            device_id = uuid.uuid4().hex[:12]
            virtual, kind, realism = None, None, dict(options or {})
            path = port
            if not real:
                kind = port[len(VIRTUAL_PREFIX):]
                if kind not in KINDS:
                    raise DeviceError(404, f"unknown virtual plant {kind!r}; choose from "
                                           f"{', '.join(VIRTUAL_PREFIX + k for k in KINDS)}")
                if not 0 < speed <= MAX_SPEED:
                    raise DeviceError(422, f"speed must be in (0, {MAX_SPEED:g}]")
                from hardware.virtual import VirtualDevice

                try:
                    virtual = await asyncio.to_thread(VirtualDevice, kind, speed, realism)
                except Exception as exc:  # noqa: BLE001 - build/plant errors
                    raise DeviceError(422, f"cannot start the virtual device: {exc}") from exc
                virtual.start()
                path = virtual.port
            elif options:
                raise DeviceError(422, "options apply to virtual devices only")
            else:
                speed = 1.0
            dev = DeviceSession(device_id, path, self.store, virtual, speed, kind, realism)
            dev.virtual_port = port if virtual is not None else None
            dev.holder = holder
            dev.lease_idle = lease_idle
            try:
                await dev.open()
            except DeviceError:
                if virtual is not None:
                    await asyncio.to_thread(virtual.stop)
                raise
            dev.touch()  # the handshake may have taken seconds
            self.devices[device_id] = dev
            self._ensure_sweeper()
            return dev

    async def disconnect(self, device: str) -> None:
        dev = self.get(device)
        await dev.close("disconnected")
        self.devices.pop(device, None)

    async def end_lease(self, device: str, reason: str) -> None:
        """End a lease (``expired``, ``revoked``, ``bench_closed``): stop any run (output 0,
        the run ends ``aborted`` with this reason), close the port and the virtual device.
        Watchers get a ``lease_end`` message, then the ``closed`` state; the device's id
        answers 410 with the reason afterwards."""
        dev = self.devices.get(device)
        if dev is None:
            return
        log.info("hardware lease of device %s ended: %s", device, reason)
        dev.lease_end(reason)
        try:
            await dev.close(reason)
        finally:
            self.devices.pop(device, None)
            self._ended[device] = reason
            while len(self._ended) > ENDED_KEPT:
                self._ended.popitem(last=False)

    # ------------------------------------------------------------------ expiry

    def _ensure_sweeper(self) -> None:
        if self._sweeper is None or self._sweeper.done():
            self._sweeper = asyncio.create_task(self._sweep(), name="hardware-leases")

    async def _sweep(self) -> None:
        # runs while devices are connected (connect starts it again); a quarter of the
        # shortest idle time between looks, within [0.05, 1] s
        while self.devices:
            idles = [d.lease_idle for d in self.devices.values() if d.lease_idle is not None]
            await asyncio.sleep(min(1.0, max(0.05, min(idles, default=4.0) / 4)))
            now = time.monotonic()
            for dev in list(self.devices.values()):
                if dev.expired(now):
                    try:
                        await self.end_lease(dev.id, "expired")
                    except Exception:  # noqa: BLE001 - the other leases still expire
                        log.exception("ending the lease of device %s failed", dev.id)
