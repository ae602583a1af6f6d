"""Fast host-side receiver of the serial protocol (same rule as ``hardware.protocol``).

:class:`hardware.protocol.FrameParser` is the byte-by-byte reference; at Δt = 1 ms and an
accelerated virtual device the bridge sees thousands of frames per second, so this parser
splits on 0x00 with ``bytes.split`` and checks the CRC with ``binascii.crc_hqx`` (CRC-16
poly 0x1021; init 0xFFFF makes it CCITT-FALSE). Resync follows PROTOCOL.md §2.3 exactly:
a bad frame is dropped at its delimiter, an overlong buffer (≥ 519 bytes without 0x00) is
discarded up to and including the next 0x00.
"""

from __future__ import annotations

import binascii
import struct

from hardware.protocol import MAX_ENCODED, Frame, cobs_decode


class FastFrameParser:
    """Resynchronizing frame receiver; ``errors`` counts dropped frames."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._skipping = False
        self.errors = 0
        self.frames = 0

    def feed(self, data: bytes) -> list[Frame]:
        """Every valid frame completed by ``data``."""
        out: list[Frame] = []
        parts = bytes(data).split(b"\x00")
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            if self._skipping:
                if not last:
                    self._skipping = False
                continue
            self._buf += part
            if len(self._buf) > MAX_ENCODED:  # overlong: drop, skip through the next 0x00
                self.errors += 1
                self._buf.clear()
                self._skipping = last
                continue
            if last:
                break
            buf = bytes(self._buf)
            self._buf.clear()
            if not buf:
                continue
            frame = self._decode(buf)
            if frame is None:
                self.errors += 1
            else:
                self.frames += 1
                out.append(frame)
        return out

    @staticmethod
    def _decode(buf: bytes) -> Frame | None:
        try:
            raw = cobs_decode(buf)
        except ValueError:
            return None
        if len(raw) < 4:
            return None
        if binascii.crc_hqx(raw[:-2], 0xFFFF) != struct.unpack("<H", raw[-2:])[0]:
            return None
        return Frame(raw[0], raw[1], raw[2:-2])
