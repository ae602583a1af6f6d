"""The firmware core of ``hardware/``: host build, sims vectors, C ABI (the virtual device's).

* ``make -C hardware test`` builds the portable C++ core and replays the committed vectors;
* the vectors' packed parameters and first samples still equal what sims produces now, so a
  change in sims that the firmware does not follow fails here;
* the shared library is driven through ctypes like the virtual device will drive it.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
import shutil
import struct
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from hardware import protocol as pr
from hardware.vectors import make_vectors as mv

ROOT = Path(__file__).resolve().parents[1]
HW = ROOT / "hardware"
LIB = HW / "build" / "libcontrol_core.so"
HAVE_TOOLCHAIN = shutil.which("g++") is not None and shutil.which("make") is not None
needs_toolchain = pytest.mark.skipif(not HAVE_TOOLCHAIN, reason="g++ or make missing")


@needs_toolchain
def test_make_hardware_test() -> None:
    """The host build with -Wall -Wextra -Werror and every C++ test and vector pass, and the
    sketch through the Arduino shim (the Cortex-M3 build is test_firmware_m3's)."""
    proc = subprocess.run(["make", "-C", str(HW), "--no-print-directory", "host-test",
                           "sketch-check"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert "0 failures" in proc.stdout
    assert proc.stdout.count("checks, 0 failed") == 2  # the cart rig and the tank rig


@pytest.mark.parametrize("case", mv.CASES, ids=[c.name for c in mv.CASES])
def test_vectors_follow_sims(case: mv.Case) -> None:
    """Stored params equal sims' current ones; the current sims step reproduces the start."""
    meta, data = mv.load_csv(HW / "vectors" / f"{case.name}.csv")
    ctrl, params, info = mv.build_case(case)
    stored = np.array([float(v) for v in meta["params"].split()])
    assert stored.shape == params.shape
    # the design is LAPACK's arithmetic, which may differ in the last bits from one CPU to
    # another (a parameter that is 0 in exact arithmetic came out 8.88e-16 on one machine
    # and 8.94e-16 on another): equal to within that roundoff, and the step replayed bit
    # for bit on the stored parameters, which are what the firmware is given
    scale = float(np.max(np.abs(params[np.isfinite(params)])))
    finite = np.isfinite(stored)
    assert np.array_equal(finite, np.isfinite(params)) and np.array_equal(
        stored[~finite], params[~finite])
    assert np.allclose(stored[finite], params[finite], rtol=1e-12, atol=1e-13 * scale), \
        "sims changed the controller's parameters: " \
        "update the firmware if needed and run `make -C hardware vectors`"
    if ctrl is not None:
        ctrl = dataclasses.replace(ctrl, params=stored)
    assert int(meta["controller"]) == mv.CONTROLLER_IDS[case.controller]
    assert int(meta["dt_us"]) == round(info["scenario"].dt * 1e6)
    n = min(500, len(data))
    col = mv.split_columns(meta, data)  # y (n_y columns), r, u, log
    y, r = np.ascontiguousarray(col["y"][:n]), np.ascontiguousarray(col["r"][:n])
    u, log, _ = mv.expected(case, ctrl, params, y, r, info["scenario"].dt)
    assert np.array_equal(u, col["u"][:n]), "sims' step arithmetic changed"
    assert np.array_equal(log, col["log"][:n, :log.shape[1]])
    if case.delay:  # the actuator column is the controller output through sims' delay line
        n_delay = int(meta["output_delay"])
        assert n_delay == info["setup"].in_delay > 0
        assert np.array_equal(mv.delayed(data[:, 2], n_delay), data[:, -1])
        assert np.all(data[:n_delay, -1] == 0.0) and np.any(data[n_delay:, -1] != 0.0)


def test_delay_vectors_exist() -> None:
    """fig. 6.5 (and fig. 13.5) with their true dead time N = 100 are replayed on the Device."""
    delay_cases = {c.scenario for c in mv.CASES if c.delay}
    assert {"fig6.5", "fig13.5"} <= delay_cases


def test_python_cobs_decode_refuses_truncated_and_zero_blocks() -> None:
    # the same rules as framing.cpp's cobs_decode (PROTOCOL.md §2.1)
    assert pr.cobs_decode(bytes([0x03, 0x11, 0x22])) == bytes([0x11, 0x22])
    for bad in (bytes([0x03, 0x11]), bytes([0x05]), bytes([0x00]), bytes([0x02, 0x11, 0x00]),
                bytes([0x03, 0x00, 0x11])):
        with pytest.raises(ValueError):
            pr.cobs_decode(bad)


def test_python_parser_counts_what_it_drops_like_the_firmware() -> None:
    # the rules of framing.cpp's FrameParser (test_framing.cpp): lone delimiters are no
    # errors, MAX_ENCODED bytes is the longest frame, one more is one overlong error and
    # everything up to the next delimiter is skipped; frames shorter than type + tag + CRC
    # are errors, never frames
    good = pr.encode_frame(pr.Msg.HELLO, 7, pr.hello())
    p = pr.FrameParser()
    assert list(p.feed(b"\x00\x00\x00")) == [] and p.errors == 0
    over = bytes([0x11]) * (pr.MAX_ENCODED + 1) + b"\x22" * 5 + b"\x00"
    got = list(p.feed(over + good))
    assert p.errors == 1 and [(f.type, f.tag) for f in got] == [(pr.Msg.HELLO, 7)]
    # a well-formed frame one byte too long on the wire is overlong, not a frame
    body = bytes([0x0A, 1]) + bytes([0x11]) * (pr.MAX_DECODED - 3)
    too_long = pr.cobs_encode(body + struct.pack("<H", pr.crc16(body)))
    assert len(too_long) == pr.MAX_ENCODED + 1
    assert list(p.feed(too_long + b"\x00")) == [] and p.errors == 2
    longest = bytes([0x11]) * pr.MAX_ENCODED + b"\x00"  # decoded, refused by its CRC
    assert list(p.feed(longest + good)) != [] and p.errors == 3
    for raw in (b"\x01", b"\x01\x02", b"\x01\x02\x03"):
        crc = pr.crc16(raw[:1]).to_bytes(2, "little")
        for short in (raw, raw[:1] + crc):
            before = p.errors
            assert list(p.feed(pr.cobs_encode(short) + b"\x00")) == []
            assert p.errors == before + 1, short


def test_python_codec_roundtrip() -> None:
    """COBS/CRC of the host codec, including resync after garbage."""
    assert pr.crc16(b"123456789") == 0x29B1
    assert pr.PROTOCOL_VERSION == 4 and pr.FIRMWARE_VERSION == "control-lab-fw 0.4.2"
    assert (pr.DT_MIN_US, pr.DT_MAX_US) == (500, 1_000_000)
    assert (pr.Ref.SWEEP, pr.Nak.ESTOP_ACTIVE) == (4, 17)
    assert pr.encode_frame(pr.Msg.HELLO, 1, pr.hello()) == bytes.fromhex("06010104198800")
    # PROTOCOL.md §6: SET_CONTROLLER v3, output_delay_samples = 100 then n_y = 1, n = 5
    sc = pr.set_controller(pr.Controller.PI_AW, 10000, [1.0, 4.0, 0.2, 0.0, 0.01],
                           output_delay=100)
    assert sc[:10] == bytes.fromhex("06001027000064" "000105")
    assert pr.encode_frame(pr.Msg.SET_CONTROLLER, 3, sc).hex().endswith("b16f00")
    # SET_LIMITS v4: max_samples after the watchdog, two windows (the rail, ±π/2)
    sl = pr.set_limits(0.1, [(-0.5, 0.5), (-math.pi / 2, math.pi / 2)], max_samples=30000)
    assert len(sl) == 23 + 2 * 16 and sl[16:23] == bytes.fromhex("c800307500" "0002")
    assert pr.encode_frame(pr.Msg.SET_LIMITS, 4, sl).hex().endswith("272600")
    # SET_REFERENCE v4: 33 bytes, r = c + shape
    assert len(pr.set_reference(pr.Ref.SWEEP, 0.5, 1.0, 0.1, 0.25)) == 33
    assert pr.set_reference(pr.Ref.CONSTANT, 0.1)[17:] == bytes(16)
    with pytest.raises(ValueError):
        pr.set_controller(pr.Controller.P, 1000, [1.0, 0.0, 1.0, 0.001], output_delay=70000)
    for payload in (b"", b"\x00" * 300, bytes(range(256)) * 2):
        parser = pr.FrameParser()
        frames = list(parser.feed(b"\x13\x37\x00" + pr.encode_frame(0x02, 5, payload)))
        assert frames == [pr.Frame(0x02, 5, payload)]
        assert parser.errors == 1


# ----------------------------------------------------------------- C ABI via ctypes


@pytest.fixture(scope="module")
def lib() -> ctypes.CDLL:
    """``hardware/build/libcontrol_core.so``, built on demand."""
    if not HAVE_TOOLCHAIN:
        pytest.skip("g++ or make missing")
    subprocess.run(["make", "-C", str(HW), "lib"], check=True, capture_output=True,
                   timeout=120)
    so = ctypes.CDLL(str(LIB))
    so.cl_device_new.restype = ctypes.c_void_p
    so.cl_device_free.argtypes = [ctypes.c_void_p]
    so.cl_device_feed.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t]
    so.cl_device_feed.restype = ctypes.c_double
    so.cl_device_tick.argtypes = [ctypes.c_void_p, ctypes.c_uint32,
                                  ctypes.POINTER(ctypes.c_double), ctypes.c_size_t]
    so.cl_device_tick.restype = ctypes.c_double
    so.cl_device_output.argtypes = [ctypes.c_void_p]
    so.cl_device_output.restype = ctypes.c_double
    so.cl_device_read.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t]
    so.cl_device_read.restype = ctypes.c_size_t
    so.cl_device_state.argtypes = [ctypes.c_void_p]
    so.cl_crc16.argtypes = [ctypes.c_char_p, ctypes.c_size_t]
    so.cl_crc16.restype = ctypes.c_uint16
    so.cl_encode_frame.argtypes = [ctypes.c_uint8, ctypes.c_uint8, ctypes.c_char_p,
                                   ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t]
    so.cl_encode_frame.restype = ctypes.c_size_t
    so.cl_device_output_delay.argtypes = [ctypes.c_void_p]
    so.cl_device_output_delay.restype = ctypes.c_uint32
    so.cl_device_controller_output.argtypes = [ctypes.c_void_p]
    so.cl_device_controller_output.restype = ctypes.c_double
    return so


class VirtualHost:
    """Talks to one ``cl_device`` the way the serial bridge will, minus the pty."""

    def __init__(self, so: ctypes.CDLL) -> None:
        self.so = so
        self.dev = so.cl_device_new()
        self.parser = pr.FrameParser()
        self.frames: list[pr.Frame] = []
        self.tag = 0
        self.now_us = 0
        self._y = (ctypes.c_double * 1)()

    def close(self) -> None:
        self.so.cl_device_free(self.dev)

    def send(self, msg: int, payload: bytes = b"") -> list[pr.Frame]:
        """Send one frame; return the frames the device answered with."""
        self.tag = (self.tag + 1) & 0xFF
        wire = pr.encode_frame(msg, self.tag, payload)
        self.so.cl_device_feed(self.dev, wire, len(wire))
        return self.drain()

    def drain(self) -> list[pr.Frame]:
        buf = ctypes.create_string_buffer(4096)
        out: list[pr.Frame] = []
        while (n := self.so.cl_device_read(self.dev, buf, len(buf))) > 0:
            out += self.parser.feed(buf.raw[:n])
        self.frames += out
        return out

    def tick(self, y: float, dt_us: int) -> float:
        self._y[0] = y
        u = self.so.cl_device_tick(self.dev, self.now_us, self._y, 1)
        self.now_us += dt_us
        return float(u)

    def state(self) -> pr.State:
        return pr.State(self.so.cl_device_state(self.dev))

    def output(self) -> float:
        return float(self.so.cl_device_output(self.dev))


def _reply(frames: list[pr.Frame], tag: int) -> pr.Frame:
    answers = [f for f in frames if f.tag == tag and f.type in (pr.Msg.ACK, pr.Msg.NAK,
                                                                pr.Msg.HELLO_REPLY)]
    assert answers, frames
    return answers[0]


def _acked(host: VirtualHost, frames: list[pr.Frame]) -> bool:
    return _reply(frames, host.tag).type == pr.Msg.ACK


@pytest.fixture
def host(lib: ctypes.CDLL) -> Iterator[VirtualHost]:
    h = VirtualHost(lib)
    yield h
    h.close()


def test_codec_matches_firmware(lib: ctypes.CDLL) -> None:
    """The Python codec and the firmware produce the same bytes."""
    payload = pr.set_controller(pr.Controller.P, 1000, [1.0, 0.0, float("inf"), 0.001],
                                output_delay=100)
    buf = ctypes.create_string_buffer(pr.MAX_ENCODED + 1)
    n = lib.cl_encode_frame(pr.Msg.SET_CONTROLLER, 9, payload, len(payload), buf, len(buf))
    assert buf.raw[:n] == pr.encode_frame(pr.Msg.SET_CONTROLLER, 9, payload)
    assert lib.cl_crc16(b"123456789", 9) == 0x29B1


def test_handshake(host: VirtualHost) -> None:
    reply = _reply(host.send(pr.Msg.HELLO, pr.hello()), host.tag)
    assert reply.type == pr.Msg.HELLO_REPLY
    hello = pr.parse_hello_reply(reply.payload)
    assert hello.protocol_version == pr.PROTOCOL_VERSION
    assert hello.state == pr.State.DISARMED
    assert hello.controllers["imc_p"] == (pr.Controller.IMC_P, 4, 4, 3)
    assert hello.controllers["mode_imc"][0] == pr.Controller.MODE_IMC
    assert set(hello.controllers) == {c.name.lower() for c in pr.Controller}
    assert hello.max_output_delay == pr.MAX_OUTPUT_DELAY == 4096


def test_fig65_dead_time_through_c_abi(host: VirtualHost) -> None:
    """Fig. 6.5 with its true L = 1 s: N = 100 in SET_CONTROLLER; the device's controller
    output v and its actuator value u (v 100 samples later) equal sims; telemetry both."""
    case = next(c for c in mv.CASES if c.name == "mode_imc_delay_fig6.5")
    meta, data = mv.load_csv(HW / "vectors" / f"{case.name}.csv")
    n_delay, dt_us = int(meta["output_delay"]), int(meta["dt_us"])
    assert n_delay == 100 and dt_us == 10000
    params = [float(p) for p in meta["params"].split()]
    assert _acked(host, host.send(pr.Msg.SET_CONTROLLER, pr.set_controller(
        pr.Controller.MODE_IMC, dt_us, params, output_delay=n_delay)))
    assert host.so.cl_device_output_delay(host.dev) == 100
    assert _acked(host, host.send(pr.Msg.SET_LIMITS, pr.set_limits(3.3, [(-0.3, 0.3)])))
    assert _acked(host, host.send(pr.Msg.SET_REFERENCE,
                                  pr.set_reference(pr.Ref.CONSTANT, float(data[0, 1]))))
    assert _acked(host, host.send(pr.Msg.ARM))
    assert _acked(host, host.send(pr.Msg.START))
    n = len(data)
    u, v = np.empty(n), np.empty(n)
    for k in range(n):
        if k % 5 == 0:
            host.send(pr.Msg.HEARTBEAT)
        u[k] = host.tick(data[k, 0], dt_us)
        v[k] = host.so.cl_device_controller_output(host.dev)
    host.drain()
    np.testing.assert_allclose(v, data[:, 2], rtol=mv.RTOL, atol=mv.ATOL)
    np.testing.assert_allclose(u, data[:, -1], rtol=mv.RTOL, atol=mv.ATOL)
    assert np.all(u[:100] == 0.0) and np.array_equal(u[100:], v[:-100])
    samples = [s for f in host.frames if f.type == pr.Msg.TELEMETRY
               for s in pr.parse_telemetry(f.payload).samples]
    assert len(samples) == n
    np.testing.assert_array_equal([s.v for s in samples], data[:, 2].astype(np.float32))
    np.testing.assert_array_equal([s.u for s in samples], data[:, -1].astype(np.float32))
    # e-stop with a full line: actuator 0 at once, nothing stale after the re-arm
    host.send(pr.Msg.ESTOP)
    assert host.output() == 0.0
    assert _acked(host, host.send(pr.Msg.ARM))
    assert _acked(host, host.send(pr.Msg.START))
    after = [host.tick(data[k, 0], dt_us) for k in range(100)]
    assert after == [0.0] * 100


def test_delay_refused_beyond_max(host: VirtualHost) -> None:
    payload = pr.set_controller(pr.Controller.P, 1000, [1.0, 0.0, 1.0, 0.001],
                                output_delay=pr.MAX_OUTPUT_DELAY + 1)
    nak = _reply(host.send(pr.Msg.SET_CONTROLLER, payload), host.tag)
    assert nak.type == pr.Msg.NAK and nak.payload[1] == pr.Nak.BAD_DELAY
    # a v1 SET_CONTROLLER (no delay field) is refused with BAD_LENGTH, never misread
    v1 = struct.pack("<BBIB4d", pr.Controller.P, 0, 1000, 4, 1.0, 0.0, 1.0, 0.001)
    nak = _reply(host.send(pr.Msg.SET_CONTROLLER, v1), host.tag)
    assert nak.type == pr.Msg.NAK and nak.payload[1] == pr.Nak.BAD_LENGTH


def test_run_matches_sims_then_watchdog(host: VirtualHost) -> None:
    """Fig. 5.14 IMC on the device equals sims; silence stops it within 250 ms."""
    case = next(c for c in mv.CASES if c.name == "imc_fig5.14")
    meta, data = mv.load_csv(HW / "vectors" / f"{case.name}.csv")
    _, params, info = mv.build_case(case)
    dt_us = int(meta["dt_us"])
    values = info["values"]
    assert _acked(host, host.send(pr.Msg.SET_CONTROLLER,
                                  pr.set_controller(pr.Controller.IMC_P, dt_us, params)))
    assert _acked(host, host.send(pr.Msg.SET_LIMITS, pr.set_limits(1.0, [(-0.4, 0.4)])))
    assert _acked(host, host.send(pr.Msg.SET_REFERENCE, pr.set_reference(
        pr.Ref.SQUARE, values["a0"], values["omega"])))
    assert _acked(host, host.send(pr.Msg.ARM))
    assert _acked(host, host.send(pr.Msg.START))
    assert host.state() == pr.State.RUNNING
    n = 2000
    u = np.empty(n)
    for k in range(n):
        if k % 50 == 0:
            host.send(pr.Msg.HEARTBEAT)
        u[k] = host.tick(data[k, 0], dt_us)
    host.drain()
    np.testing.assert_allclose(u, data[:n, 2], rtol=mv.RTOL, atol=mv.ATOL)
    telemetry = [pr.parse_telemetry(f.payload) for f in host.frames
                 if f.type == pr.Msg.TELEMETRY]
    samples = [s for t in telemetry for s in t.samples]
    assert [t.seq for t in telemetry] == list(range(len(telemetry)))
    assert len(samples) == n  # every sample at Δt = 1 ms, batches of 10
    np.testing.assert_allclose([s.u for s in samples], data[:n, 2], rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal([s.r for s in samples], data[:n, 1].astype(np.float32))
    assert [s.t_us for s in samples] == [k * dt_us for k in range(n)]
    # host goes quiet: output 0 and FAULT watchdog within 250 ms of ticks
    last = host.now_us
    for _ in range(250):
        if host.tick(0.0, dt_us) == 0.0:
            break
    assert host.output() == 0.0
    assert host.now_us - last <= 250_000
    assert host.state() == pr.State.FAULT
    faults = [pr.parse_fault(f.payload) for f in host.drain() if f.type == pr.Msg.FAULT]
    assert faults and faults[0].code == pr.Fault.WATCHDOG


def test_estop_latch(host: VirtualHost) -> None:
    params = [2.0, 0.0, float("inf"), 0.001]
    host.send(pr.Msg.SET_CONTROLLER, pr.set_controller(pr.Controller.P, 1000, params))
    host.send(pr.Msg.SET_REFERENCE, pr.set_reference(pr.Ref.CONSTANT, 0.1))
    host.send(pr.Msg.ARM)
    host.send(pr.Msg.START)
    assert host.tick(0.0, 1000) == pytest.approx(0.2)
    frames = host.send(pr.Msg.ESTOP)
    assert host.output() == 0.0  # at once, before any tick
    assert host.state() == pr.State.ESTOPPED
    assert any(f.type == pr.Msg.FAULT and pr.parse_fault(f.payload).code == pr.Fault.ESTOP
               for f in frames)
    assert host.tick(0.0, 1000) == 0.0
    nak = _reply(host.send(pr.Msg.START), host.tag)
    assert nak.type == pr.Msg.NAK and nak.payload[1] == pr.Nak.ESTOP_LATCHED
    assert _acked(host, host.send(pr.Msg.ARM))
    assert _acked(host, host.send(pr.Msg.START))
    assert host.tick(0.0, 1000) == pytest.approx(0.2)


def test_invalid_params_refused(host: VirtualHost) -> None:
    bad = pr.set_controller(pr.Controller.PI_AW, 1000, [1.0, -2.0, 1.0, 0.0, 0.001])
    nak = _reply(host.send(pr.Msg.SET_CONTROLLER, bad), host.tag)
    assert nak.type == pr.Msg.NAK
    assert (nak.payload[1], nak.payload[2]) == (pr.Nak.BAD_PARAM_VALUE, 1)
    nak = _reply(host.send(pr.Msg.ARM), host.tag)
    assert nak.payload[1] == pr.Nak.NO_CONTROLLER


def test_protocol_examples_are_the_codec() -> None:
    """Every wire example of PROTOCOL.md §6 is what the codec encodes."""
    doc = (Path(__file__).resolve().parents[1] / "hardware" / "PROTOCOL.md").read_text()
    examples = doc[doc.index("## 6. Examples"):]
    flat = "".join(examples.split()).lower()
    tel = struct.pack("<IIBB", 7, 170, 1, 1) + struct.pack("<IffffB", 1_700_000, 0.01, 0.2,
                                                             0.15, 0.2, pr.SAMPLE_CLAMPED)
    frames = [
        pr.encode_frame(pr.Msg.HELLO, 1, pr.hello()),
        pr.encode_frame(pr.Msg.ARM, 3),
        pr.encode_frame(pr.Msg.HEARTBEAT, 4),
        pr.encode_frame(pr.Msg.SET_CONTROLLER, 2, pr.set_controller(
            pr.Controller.P, 1000, [2.0, 0.0, 0.015, 0.001])),
        pr.encode_frame(pr.Msg.SET_CONTROLLER, 3, pr.set_controller(
            pr.Controller.PI_AW, 10000, [1.0, 4.0, 0.2, 0.0, 0.01], output_delay=100)),
        pr.encode_frame(pr.Msg.SET_LIMITS, 4, pr.set_limits(
            0.1, [(-0.5, 0.5), (-math.pi / 2, math.pi / 2)], max_samples=30000)),
        pr.encode_frame(pr.Msg.SET_REFERENCE, 5, pr.set_reference(pr.Ref.CONSTANT, 0.1)),
        pr.encode_frame(pr.Msg.SET_REFERENCE, 5, pr.set_reference(pr.Ref.SWEEP, 0.5, 1.0,
                                                                  0.1, 0.25)),
        pr.encode_frame(pr.Msg.ACK, 2, bytes([pr.Msg.SET_CONTROLLER])),
        pr.encode_frame(pr.Msg.NAK, 2, bytes([pr.Msg.SET_CONTROLLER, pr.Nak.BAD_VERSION, 0xFF])),
        pr.encode_frame(pr.Msg.NAK, 3, bytes([pr.Msg.SET_CONTROLLER, pr.Nak.BAD_DELAY, 0xFF])),
        pr.encode_frame(pr.Msg.NAK, 5, bytes([pr.Msg.START, pr.Nak.ESTOP_LATCHED, 0xFF])),
        pr.encode_frame(pr.Msg.NAK, 6, bytes([pr.Msg.ARM, pr.Nak.ESTOP_ACTIVE, 0xFF])),
        pr.encode_frame(pr.Msg.NAK, 7, bytes([pr.Msg.START, pr.Nak.BAD_LIMITS, 3])),
        pr.encode_frame(pr.Msg.TELEMETRY, 0, tel),
    ]
    for wire in frames:
        assert wire.hex() in flat, wire.hex(" ")
    assert pr.parse_telemetry(tel).samples[0].ys == (pytest.approx(0.01),)
