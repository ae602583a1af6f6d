"""The hardware service of the app: port discovery, devices, recorded runs.

``app.state.hardware`` holds one :class:`HardwareService`. Devices are real serial ports
(an Arduino Due on its native USB port, 2341:003d) or ``virtual:<plant>`` pseudo-ports:
on connect the app starts a :class:`hardware.virtual.VirtualDevice` in-process (its own
thread, on its own pty) and opens the pty like any serial port.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import uuid
from typing import Any

from serial.tools import list_ports
from sqlalchemy.engine import Engine

from hardware.plants import KINDS

from .session import DeviceError, DeviceSession
from .store import HardwareStore

log = logging.getLogger(__name__)

ARDUINO_VID = 0x2341
DUE_NATIVE_PID = 0x003D
DUE_PROGRAMMING_PID = 0x003E
VIRTUAL_PREFIX = "virtual:"
MAX_SPEED = 100.0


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
    """Devices by id, one per port; recorded runs in the app's database."""

    def __init__(self, engine: Engine):
        self.store = HardwareStore(engine)
        self.devices: dict[str, DeviceSession] = {}
        self._lock = asyncio.Lock()

    async def start(self) -> None:
        n = await asyncio.to_thread(self.store.mark_interrupted)
        if n:
            log.info("%d hardware run(s) interrupted by the last shutdown", n)

    async def close(self) -> None:
        for dev in list(self.devices.values()):
            with contextlib.suppress(Exception):
                await dev.close("server_shutdown")
        self.devices.clear()

    # ------------------------------------------------------------------ ports

    def ports(self) -> list[dict[str, Any]]:
        in_use = {d.virtual_port or d.port: d.id for d in self.devices.values() if d.alive}
        ports = list_serial_ports()
        for p in ports:
            p["in_use"] = in_use.get(p["port"])
        for name, kind in KINDS.items():
            port = VIRTUAL_PREFIX + name
            ports.append({"port": port, "kind": "virtual", "plant": name,
                          "description": kind.description, "scenario": kind.scenario,
                          "recommended": False, "in_use": in_use.get(port),
                          "note": {"ja": "仮想デバイス (ファームウェア core + シミュレーション)",
                                   "en": "virtual device (firmware core + simulated plant)"}})
        return ports

    # ------------------------------------------------------------------ devices

    def get(self, device: str) -> DeviceSession:
        dev = self.devices.get(device)
        if dev is None:
            raise DeviceError(404, f"unknown device {device!r}")
        return dev

    async def connect(self, port: str, speed: float = 1.0,
                      options: dict[str, Any] | None = None) -> DeviceSession:
        """Open ``port`` (or spawn ``virtual:<plant>``), handshake; DeviceError otherwise."""
        async with self._lock:
            for dev in list(self.devices.values()):
                if port in (dev.port, dev.virtual_port):
                    if dev.alive and dev.state != "unresponsive":
                        raise DeviceError(409, f"{port} is already connected as device "
                                               f"{dev.id}; watch it on /ws/hardware/{dev.id}")
                    await dev.close("replaced")
                    self.devices.pop(dev.id, None)
            device_id = uuid.uuid4().hex[:12]
            virtual, kind, realism = None, None, dict(options or {})
            path = port
            if port.startswith(VIRTUAL_PREFIX):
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
            try:
                await dev.open()
            except DeviceError:
                if virtual is not None:
                    await asyncio.to_thread(virtual.stop)
                raise
            self.devices[device_id] = dev
            return dev

    async def disconnect(self, device: str) -> None:
        dev = self.get(device)
        await dev.close("disconnected")
        self.devices.pop(device, None)
