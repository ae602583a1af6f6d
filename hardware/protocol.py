"""Host side of the Control Lab serial protocol v4 (``hardware/PROTOCOL.md``; v4 added
SET_LIMITS ``max_samples``, SET_REFERENCE's offset and sine sweep, HELLO_REPLY's polarity,
ceilings and watchdog range, NAK ESTOP_ACTIVE and the open-loop controller).

Framing (COBS + CRC-16/CCITT-FALSE, 0x00 delimiter), message builders for the host →
device commands and decoders for the device → host replies. The firmware core
(``hardware/firmware/core``) is the reference; ``tests/test_hardware_core.py`` checks this
codec against it through the C ABI.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

PROTOCOL_VERSION = 4
MAX_PAYLOAD = 2048
#: longest output delay line N of firmware 0.3/0.4 (samples of f64: 32 KB of the Due's SRAM)
MAX_OUTPUT_DELAY = 4096
#: sample periods firmware 0.4 accepts (HELLO_REPLY dt_min_us, dt_max_us): up to ch. 14's 1 s
DT_MIN_US, DT_MAX_US = 500, 1_000_000
#: watchdog timeouts firmware 0.4 accepts (HELLO_REPLY watchdog_min_ms, watchdog_max_ms): the
#: floor is twice the host's 50 ms heartbeat
WATCHDOG_MIN_MS, WATCHDOG_MAX_MS, WATCHDOG_DEFAULT_MS = 100, 1000, 200
#: apparatus polarity (HELLO_REPLY): |u| on the DAC and the sign on a direction pin, or a
#: pump that only takes u >= 0 (the core clamps u < 0 to 0 and flags CLAMPED)
BIPOLAR, UNIPOLAR = 0, 1
#: measured signals per TELEMETRY sample (HELLO_REPLY max_signals)
MAX_SIGNALS = 4
FIRMWARE_VERSION = "control-lab-fw 0.4.2"  # 0.4.1: the operating point; 0.4.2: open-loop n_y
#: TELEMETRY header: seq:u32 first_sample:u32 n:u8 n_y:u8
TELEMETRY_HEADER = 10


def telemetry_sample(n_y: int) -> struct.Struct:
    """A TELEMETRY sample with ``n_y`` measured signals:
    ``t_us:u32 y:f32[n_y] v:f32 u:f32 r:f32 flags:u8``."""
    return struct.Struct(f"<I{n_y}ffffB")


TELEMETRY_SAMPLE = telemetry_sample(1)
MAX_DECODED = MAX_PAYLOAD + 4
MAX_ENCODED = MAX_DECODED + MAX_DECODED // 254 + 1


class Msg(IntEnum):
    """Message types (PROTOCOL.md §4)."""

    HELLO = 0x01
    SET_CONTROLLER = 0x02
    SET_LIMITS = 0x03
    SET_REFERENCE = 0x04
    ARM = 0x05
    START = 0x06
    STOP = 0x07
    ESTOP = 0x08
    HEARTBEAT = 0x09
    GET_STATUS = 0x0A
    HELLO_REPLY = 0x81
    ACK = 0x82
    NAK = 0x83
    TELEMETRY = 0x84
    FAULT = 0x85
    STATUS = 0x86


class State(IntEnum):
    """Device states (PROTOCOL.md §3)."""

    DISARMED = 0
    ARMED = 1
    RUNNING = 2
    FAULT = 3
    ESTOPPED = 4


class Fault(IntEnum):
    """FAULT codes."""

    NONE = 0
    WATCHDOG = 1
    ESTOP = 2
    OUTPUT_LIMIT = 3
    STATE_LIMIT = 4
    INVALID_PARAMS = 5
    OVERRUN = 6
    SENSOR = 7


class Nak(IntEnum):
    """NAK reasons."""

    OK = 0
    BAD_STATE = 1
    UNKNOWN_CONTROLLER = 2
    BAD_PARAM_COUNT = 3
    BAD_PARAM_VALUE = 4
    BAD_LENGTH = 5
    UNKNOWN_TYPE = 6
    NO_CONTROLLER = 7
    BAD_DT = 8
    ESTOP_LATCHED = 9
    FAULT_LATCHED = 10
    NOT_ARMED = 11
    BAD_LIMITS = 12
    BAD_REFERENCE = 13
    BAD_DELAY = 14
    BAD_VERSION = 15
    BAD_SIGNALS = 16
    ESTOP_ACTIVE = 17  # v4: the e-stop loop is open (button pressed, wire broken)


class Controller(IntEnum):
    """Controller ids of firmware 0.4 (packed layouts: PROTOCOL.md §5).

    The ids are the wire ids of the sims controller cards (``sims/controllers/cards.py``);
    ``tests/test_controller_cards.py`` checks this enum against them, so the codec stays
    importable without sims.
    """

    CART_VELOCITY = 0
    P = 1
    PI = 2
    IP = 3
    IMC_P = 4
    MODE_IMC = 5
    PI_AW = 6
    STATE_FEEDBACK = 7
    CRANE_LINEARIZING = 8
    CRANE_IP = 9
    OPEN_LOOP = 10  # v4: u = r, the identification experiments (chs. 1, 4, 6)


class Ref(IntEnum):
    """Reference generator kinds of SET_REFERENCE."""

    CONSTANT = 0
    STEP = 1
    SQUARE = 2
    SINE = 3
    SWEEP = 4  # v4: a·sin((b/d)(e^{dt} − 1)), ω(t) = b e^{dt} (fig. 4.16)


FLAG_CASCADE_VELOCITY_LOOP = 0x01
#: 0.4.1: ``+[u_op, y_op]``: the controller sees ``y[0] − y_op``, the actuator gets
#: ``u_op + u`` (a plant in deviation variables: ch. 14's leaky tank)
FLAG_OPERATING_POINT = 0x02
SAMPLE_CLAMPED, SAMPLE_GAP, SAMPLE_HOST_QUIET, SAMPLE_REF_CHANGED = 0x01, 0x02, 0x04, 0x08


def crc16(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF); ``crc16(b"123456789") == 0x29B1``."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def cobs_encode(data: bytes) -> bytes:
    """Consistent Overhead Byte Stuffing: the result contains no 0x00."""
    out = bytearray([0])
    code_at, code = 0, 1
    for byte in data:
        if byte == 0:
            out[code_at] = code
            code_at, code = len(out), 1
            out.append(0)
        else:
            out.append(byte)
            code += 1
            if code == 0xFF:
                out[code_at] = code
                code_at, code = len(out), 1
                out.append(0)
    out[code_at] = code
    return bytes(out)


def cobs_decode(data: bytes) -> bytes:
    """Inverse of :func:`cobs_encode`; ``ValueError`` on malformed input."""
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        i += 1
        if code == 0 or i + code - 1 > len(data):
            raise ValueError("malformed COBS block")
        block = data[i:i + code - 1]
        if 0 in block:
            raise ValueError("zero inside a COBS block")
        out += block
        i += code - 1
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def encode_frame(msg_type: int, tag: int, payload: bytes = b"") -> bytes:
    """One wire frame: ``COBS(type, tag, payload, crc16 LE) + 0x00``."""
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes > {MAX_PAYLOAD}")
    raw = bytes([msg_type, tag & 0xFF]) + payload
    return cobs_encode(raw + struct.pack("<H", crc16(raw))) + b"\x00"


@dataclass(frozen=True)
class Frame:
    """A decoded frame."""

    type: int
    tag: int
    payload: bytes


class FrameParser:
    """Byte-stream receiver that resynchronizes at every 0x00 (PROTOCOL.md §2.3)."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._skipping = False
        self.errors = 0

    def feed(self, data: bytes) -> Iterator[Frame]:
        """Yield every valid frame completed by ``data``; bad frames are counted and dropped."""
        for byte in data:
            if byte == 0:
                buf, skipping = bytes(self._buf), self._skipping
                self._buf.clear()
                self._skipping = False
                if skipping or not buf:
                    continue
                frame = self._decode(buf)
                if frame is None:
                    self.errors += 1
                else:
                    yield frame
            elif not self._skipping:
                if len(self._buf) >= MAX_ENCODED:
                    self.errors += 1
                    self._skipping = True
                    self._buf.clear()
                else:
                    self._buf.append(byte)

    @staticmethod
    def _decode(buf: bytes) -> Frame | None:
        try:
            raw = cobs_decode(buf)
        except ValueError:
            return None
        if len(raw) < 4 or crc16(raw[:-2]) != struct.unpack("<H", raw[-2:])[0]:
            return None
        return Frame(raw[0], raw[1], raw[2:-2])


# ------------------------------------------------------------- host -> device payloads


def hello(version: int = PROTOCOL_VERSION) -> bytes:
    """HELLO payload."""
    return bytes([version])


def set_controller(controller: int, dt_us: int, params: Sequence[float],
                   cascade: tuple[float, float] | None = None,
                   output_delay: int = 0, n_y: int = 1,
                   operating_point: tuple[float, float] | None = None) -> bytes:
    """SET_CONTROLLER payload (v3, unchanged in v4; firmware 0.4.1 adds the operating point).

    ``cascade=(F_v, K_a)`` routes the output through fig. 4.11; ``output_delay`` is N, the
    samples the controller output is delayed by before it reaches the actuator (the plant's
    dead time ``L = NΔt`` made by the program), ``0 ≤ N ≤ MAX_OUTPUT_DELAY``; ``n_y`` the
    measured signals the controller reads (its card's count for these params);
    ``operating_point=(u_op, y_op)`` (flag 0x02, 16 bytes after the cascade's): the
    controller works in deviation variables, the actuator gets ``u_op + u``.
    """
    if not 0 <= int(output_delay) <= 0xFFFF:
        raise ValueError(f"output_delay {output_delay} does not fit u16")
    if len(params) > 255:
        raise ValueError(f"{len(params)} parameters: SET_CONTROLLER carries at most 255")
    flags = (FLAG_CASCADE_VELOCITY_LOOP if cascade else 0) | (
        FLAG_OPERATING_POINT if operating_point else 0)
    out = struct.pack("<BBIHBB", controller, flags, dt_us, int(output_delay), int(n_y),
                      len(params))
    out += struct.pack(f"<{len(params)}d", *params)
    if cascade:
        out += struct.pack("<2d", *cascade)
    if operating_point:
        out += struct.pack("<2d", *operating_point)
    return out


def set_limits(u_max: float, windows: Sequence[tuple[float, float]], u_fault: float = 0.0,
               watchdog_ms: int = WATCHDOG_DEFAULT_MS, max_samples: int = 100_000) -> bytes:
    """SET_LIMITS payload (v4, 23 + 16 n bytes): the clamp, the hard limit (0: the
    apparatus's ceiling), the watchdog, the samples after which the run ends by itself, and
    one state window ``(y_min, y_max)`` per measured signal (``y_0`` first; the signals
    beyond the windows given get the apparatus's ceiling windows).

    A run gives its own ``n_samples`` as ``max_samples``; the default (100 s at Δt = 1 ms)
    is for tests. START is refused (NAK BAD_LIMITS, detail 3) if ``max_samples × Δt``
    exceeds the apparatus's ``max_run_s``.
    """
    if not 0 <= int(watchdog_ms) <= 0xFFFF:
        raise ValueError(f"watchdog_ms {watchdog_ms} does not fit u16")
    if not 0 <= int(max_samples) <= 0xFFFFFFFF:
        raise ValueError(f"max_samples {max_samples} does not fit u32")
    out = struct.pack("<2dHIB", u_max, u_fault, int(watchdog_ms), int(max_samples),
                      len(windows))
    for lo, hi in windows:
        out += struct.pack("<2d", lo, hi)
    return out


def set_reference(kind: int, a: float, b: float = 0.0, c: float = 0.0, d: float = 0.0
                  ) -> bytes:
    """SET_REFERENCE payload (v4, 33 bytes): ``r(t) = c + shape(t)``, the shape constant
    ``a``, step ``a`` at ``b``, ``a sgn(sin bt)``, ``a sin bt``, or the sweep
    ``a sin((b/d)(e^{dt} − 1))`` (``d = 0``: ``a sin bt``)."""
    return struct.pack("<B4d", kind, a, b, c, d)


# ------------------------------------------------------------- device -> host payloads


@dataclass(frozen=True)
class Sample:
    """One telemetry sample: ``y`` the first measured signal (``ys`` all of them), ``v`` the
    controller output, ``u`` the actuator value (``v`` delayed by the output delay N, then
    clamped)."""

    t_us: int
    y: float
    v: float
    u: float
    r: float
    flags: int
    ys: tuple[float, ...] = ()


@dataclass(frozen=True)
class Telemetry:
    """A TELEMETRY frame: ``seq``, index of its first sample, the samples."""

    seq: int
    first_sample: int
    samples: tuple[Sample, ...]


def parse_telemetry(payload: bytes) -> Telemetry:
    """Decode a TELEMETRY payload."""
    seq, first, n, n_y = struct.unpack_from("<IIBB", payload)
    layout = telemetry_sample(n_y)
    if not 1 <= n_y <= MAX_SIGNALS or len(payload) != TELEMETRY_HEADER + layout.size * n:
        raise ValueError("bad TELEMETRY length")
    samples = []
    for i in range(n):
        t_us, *ys, v, u, r, flags = layout.unpack_from(payload, TELEMETRY_HEADER + layout.size * i)
        samples.append(Sample(t_us, ys[0], v, u, r, flags, tuple(ys)))
    return Telemetry(seq, first, tuple(samples))


@dataclass(frozen=True)
class HelloReply:
    """HELLO_REPLY contents."""

    protocol_version: int
    firmware: str
    dt_min_us: int
    dt_max_us: int
    max_payload: int
    state: State
    controllers: dict[str, tuple[int, int, int, int]]  # name -> (id, min, max, dt index)
    max_output_delay: int = 0  # v2: longest output delay N (0 from a v1 device)
    max_signals: int = 1  # v3: measured signals per sample
    sensors: int = 1  # v3: the apparatus's sensors
    apparatus: str = ""  # v3: what the board is wired to ("cart", "pendulum", ...)
    # v4: the apparatus's own ceilings (a run can only narrow them) and the watchdog range
    polarity: int = BIPOLAR
    u_max_ceiling: float = math.inf
    u_fault_ceiling: float = math.inf
    max_run_s: float = math.inf
    watchdog_min_ms: int = WATCHDOG_MIN_MS
    watchdog_max_ms: int = WATCHDOG_MAX_MS
    #: ceiling window of each signal; signals beyond them: (-inf, inf)
    windows: tuple[tuple[float, float], ...] = ()

    def ceiling_window(self, i: int) -> tuple[float, float]:
        """The ceiling window of measured signal ``i``."""
        return self.windows[i] if i < len(self.windows) else (-math.inf, math.inf)


def parse_hello_reply(payload: bytes) -> HelloReply:
    """Decode a HELLO_REPLY payload."""
    version, n = payload[0], payload[1]
    firmware = payload[2:2 + n].decode()
    i = 2 + n
    dt_min, dt_max, max_payload, state, count = struct.unpack_from("<IIHBB", payload, i)
    i += 12
    controllers = {}
    for _ in range(count):
        cid, lo, hi, dt_index, name_len = struct.unpack_from("<5B", payload, i)
        i += 5
        controllers[payload[i:i + name_len].decode()] = (cid, lo, hi, dt_index)
        i += name_len
    max_delay = struct.unpack_from("<H", payload, i)[0] if len(payload) >= i + 2 else 0
    i += 2
    max_signals, sensors, apparatus = 1, 1, ""
    v4: dict[str, Any] = {}
    if len(payload) >= i + 3:  # v3
        max_signals, sensors, name_len = payload[i], payload[i + 1], payload[i + 2]
        apparatus = payload[i + 3:i + 3 + name_len].decode()
        i += 3 + name_len
        if len(payload) >= i + 30:  # v4
            pol, u_max, u_fault, run_s, wd_lo, wd_hi, n_win = struct.unpack_from(
                "<BdddHHB", payload, i)
            i += 30
            windows = tuple(struct.unpack_from("<2d", payload, i + 16 * k)
                            for k in range(n_win))
            v4 = {"polarity": pol, "u_max_ceiling": u_max, "u_fault_ceiling": u_fault,
                  "max_run_s": run_s, "watchdog_min_ms": wd_lo, "watchdog_max_ms": wd_hi,
                  "windows": windows}
    return HelloReply(version, firmware, dt_min, dt_max, max_payload, State(state),
                      controllers, max_delay, max_signals, sensors, apparatus, **v4)


@dataclass(frozen=True)
class FaultReport:
    """A FAULT frame."""

    code: Fault
    previous_state: State
    t_us: int
    sample: int
    value: float


def parse_fault(payload: bytes) -> FaultReport:
    """Decode a FAULT payload."""
    code, prev, t_us, k, value = struct.unpack("<BBIId", payload)
    return FaultReport(Fault(code), State(prev), t_us, k, value)


def parse_status(payload: bytes) -> dict[str, int]:
    """Decode a STATUS payload."""
    keys = ("state", "fault", "controller", "dt_us", "sample", "rx_ok", "rx_errors",
            "tx_dropped")
    return dict(zip(keys, struct.unpack("<BBBIIIII", payload), strict=True))
