"""One serial port (pyserial) with a reader thread that parses frames.

The reader calls ``on_frames(frames, n_bytes)`` from its thread for every read that
completed frames and ``on_lost(reason)`` once if the port fails (device unplugged, pty
closed). Writes are whole frames under a lock.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import serial

from hardware.protocol import Frame

from .codec import FastFrameParser


class SerialLink:
    """A pyserial port opened like ``/dev/ttyACM0`` (baud ignored by USB CDC and ptys)."""

    def __init__(self, port: str, on_frames: Callable[[list[Frame], int], None],
                 on_lost: Callable[[str], None]):
        self.port = port
        self.ser = serial.Serial(port, baudrate=115200, timeout=0.05, write_timeout=1.0)
        self.parser = FastFrameParser()
        self._on_frames, self._on_lost = on_frames, on_lost
        self._wlock = threading.Lock()
        self._closing = False
        self.rx_bytes = self.tx_bytes = 0
        self._thread = threading.Thread(target=self._read, name=f"serial-{port}", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def write(self, data: bytes) -> None:
        """Write bytes; ``serial.SerialException``/``OSError`` if the port is gone."""
        with self._wlock:
            self.ser.write(data)
            self.tx_bytes += len(data)

    def close(self) -> None:
        self._closing = True
        try:
            self.ser.close()
        except Exception:  # noqa: BLE001 - closing a dead port
            pass
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)

    def _read(self) -> None:
        try:
            while not self._closing:
                data = self.ser.read(max(1, self.ser.in_waiting))
                if not data:
                    continue
                self.rx_bytes += len(data)
                frames = self.parser.feed(data)
                if frames:
                    self._on_frames(frames, len(data))
        except Exception as exc:  # noqa: BLE001 - any failure of the port ends the link
            if not self._closing:
                self._on_lost(f"{type(exc).__name__}: {exc}")
