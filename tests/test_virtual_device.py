"""The virtual device on a pty, driven through pyserial like a Due on /dev/ttyACM0.

Handshake; a short fig. 5.14 run whose telemetry is contiguous and equals the sims closed
loop (same controller, same plant); a fig. 6.5 run whose dead time L = 1 s is made by the
firmware's output delay line (N = 100), not by the virtual plant; watchdog; e-stop while
the output is clamped.
Accelerated where the property does not depend on wall time.
"""

from __future__ import annotations

import queue
import shutil
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest
import serial

from hardware import protocol as pr
from sims.engine import simulate
from sims.runner import resolve_plant
from sims.scenarios import get_scenario

pytestmark = pytest.mark.skipif(shutil.which("g++") is None or shutil.which("make") is None,
                                reason="g++ or make missing (the core is built on demand)")


class Host:
    """A minimal host: pyserial, a reader thread, tagged requests, optional heartbeats."""

    def __init__(self, port: str, heartbeat_s: float | None = None):
        self.ser = serial.Serial(port, timeout=0.02)
        self.parser = pr.FrameParser()
        self.frames: queue.Queue[pr.Frame] = queue.Queue()
        self.tag = 0
        self.lock = threading.Lock()
        self.heartbeat_s = heartbeat_s
        self.beating = heartbeat_s is not None
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._read, daemon=True)]
        if heartbeat_s:
            self._threads.append(threading.Thread(target=self._beat, daemon=True))
        for t in self._threads:
            t.start()
        self.write(b"\x00")

    def write(self, data: bytes) -> None:
        with self.lock:
            self.ser.write(data)

    def _read(self) -> None:
        while not self._stop.is_set():
            try:
                data = self.ser.read(max(1, self.ser.in_waiting))
            except (serial.SerialException, OSError, TypeError):
                return
            for f in self.parser.feed(data):
                self.frames.put(f)

    def _beat(self) -> None:
        wire = pr.encode_frame(pr.Msg.HEARTBEAT, 0)
        while not self._stop.wait(self.heartbeat_s):
            if self.beating:
                self.write(wire)

    def request(self, msg: int, payload: bytes = b"", timeout: float = 1.0
                ) -> tuple[pr.Frame, list[pr.Frame]]:
        """Send; return the answer and the other frames received meanwhile."""
        self.tag = self.tag % 255 + 1
        self.write(pr.encode_frame(msg, self.tag, payload))
        others: list[pr.Frame] = []
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                f = self.frames.get(timeout=0.05)
            except queue.Empty:
                continue
            if f.tag == self.tag and f.type in (pr.Msg.ACK, pr.Msg.NAK, pr.Msg.HELLO_REPLY,
                                                pr.Msg.STATUS):
                return f, others
            others.append(f)
        raise TimeoutError(f"no answer to {pr.Msg(msg).name}")

    def ack(self, msg: int, payload: bytes = b"") -> list[pr.Frame]:
        reply, others = self.request(msg, payload)
        assert reply.type == pr.Msg.ACK, (pr.Msg(msg).name, reply)
        return others

    def collect(self, until, timeout: float = 10.0) -> list[pr.Frame]:
        out: list[pr.Frame] = []
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                f = self.frames.get(timeout=0.05)
            except queue.Empty:
                continue
            out.append(f)
            if until(f, out):
                return out
        raise TimeoutError(f"condition not met; {len(out)} frames")

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout=1)
        self.ser.close()


@pytest.fixture
def device() -> Iterator:
    from hardware.virtual import VirtualDevice

    dev = VirtualDevice("cart", speed=10.0).start()
    yield dev
    dev.stop()


def _fig514(duration: float):
    sc = get_scenario("fig5.14")
    values = {p.name: p.value for p in sc.params}
    plant = resolve_plant(sc, {})
    return sc, values, sc.build(values, plant, sc.dt, duration)


def _upload(host: Host, setup, values, u_max: float = 0.1, watchdog_ms: int = 200) -> None:
    host.ack(pr.Msg.SET_LIMITS, pr.set_limits(u_max, [(-0.3, 0.3)], watchdog_ms=watchdog_ms))
    host.ack(pr.Msg.SET_CONTROLLER, pr.set_controller(pr.Controller.IMC_P, 1000,
                                                      list(setup.controller.params)))
    host.ack(pr.Msg.SET_REFERENCE, pr.set_reference(pr.Ref.SQUARE, values["a0"],
                                                    values["omega"]))


def _telemetry(frames: list[pr.Frame]) -> list[pr.Telemetry]:
    return [pr.parse_telemetry(f.payload) for f in frames if f.type == pr.Msg.TELEMETRY]


def test_handshake(device) -> None:
    host = Host(device.port)
    try:
        reply, _ = host.request(pr.Msg.HELLO, pr.hello())
        hello = pr.parse_hello_reply(reply.payload)
        assert hello.protocol_version == pr.PROTOCOL_VERSION
        assert hello.state == pr.State.DISARMED
        assert "imc_p" in hello.controllers and hello.dt_min_us <= 1000 <= hello.dt_max_us
    finally:
        host.close()


def test_fig514_run_matches_sims(device) -> None:
    duration = 3.0
    sc, values, setup = _fig514(duration)
    n = int(round(duration / sc.dt)) + 1
    host = Host(device.port, heartbeat_s=0.05 / device.speed)
    try:
        _upload(host, setup, values)
        host.ack(pr.Msg.ARM)
        frames = host.ack(pr.Msg.START)
        frames += host.collect(lambda f, out: sum(len(t.samples) for t in _telemetry(out))
                               + sum(len(t.samples) for t in _telemetry(frames)) >= n)
        frames += host.ack(pr.Msg.STOP)
    finally:
        host.close()
    tel = _telemetry(frames)
    assert [t.seq for t in tel] == list(range(len(tel)))  # no frame lost
    samples = [s for t in tel for s in t.samples][:n]
    assert [t.first_sample for t in tel][:3] == [0, 10, 20]
    assert not any(s.flags & pr.SAMPLE_GAP for s in samples)
    y = np.array([s.y for s in samples])
    u = np.array([s.u for s in samples])
    sim = simulate(setup.plant, setup.controller, setup.ref, sc.dt, sensor=setup.sensor,
                   in_delay=setup.in_delay, out_delay=setup.out_delay)
    # same controller arithmetic, same plant integration: equal up to the float32 telemetry
    np.testing.assert_allclose(y, sim.y_meas[:n, 0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(u, sim.u[:n, 0], rtol=0, atol=1e-7)
    assert np.max(np.abs(y)) > 0.01  # the cart actually moved
    dt_us = [b.t_us - a.t_us for a, b in zip(samples, samples[1:], strict=False)]
    assert set(dt_us) == {1000}  # device clock: one Δt per sample


def test_virtual_plant_has_no_input_delay() -> None:
    """The virtual plant is the physical plant: the dead time is the firmware's."""
    from hardware.plants import VirtualPlant

    for kind, n in (("cart_delay", 100), ("rc", 10), ("tank", 100)):
        plant = VirtualPlant(kind)
        assert plant.dead_time_samples == n  # what the scenario asks the firmware for
        x0 = plant.x.copy()
        plant.measure()
        plant.advance(1.0)
        assert not np.array_equal(plant.x, x0), kind  # the input acts at once


def test_fig65_dead_time_made_by_firmware() -> None:
    """Fig. 6.5 on ``virtual:cart_delay``: SET_CONTROLLER carries N = 100 (L = 1 s at
    Δt = 10 ms); telemetry y, v (controller output) and u (actuator, v delayed) equal the
    sims closed loop with its in_delay = 100."""
    from hardware.virtual import VirtualDevice

    sc = get_scenario("fig6.5")
    duration = 12.0
    values = {p.name: p.value for p in sc.params}
    setup = sc.build(values, resolve_plant(sc, {}), sc.dt, duration)
    n, dt_us = int(round(duration / sc.dt)) + 1, int(round(sc.dt * 1e6))
    assert setup.in_delay == 100 and dt_us == 10000
    dev = VirtualDevice("cart_delay", speed=10.0).start()
    host = Host(dev.port, heartbeat_s=0.05 / dev.speed)
    try:
        host.ack(pr.Msg.SET_LIMITS, pr.set_limits(3.3, [(-0.3, 0.3)]))
        host.ack(pr.Msg.SET_CONTROLLER, pr.set_controller(
            pr.Controller.MODE_IMC, dt_us, list(setup.controller.params),
            output_delay=setup.in_delay))
        assert dev.output_delay() == 100
        host.ack(pr.Msg.SET_REFERENCE, pr.set_reference(pr.Ref.CONSTANT, values["r_f"]))
        host.ack(pr.Msg.ARM)
        frames = host.ack(pr.Msg.START)
        frames += host.collect(lambda f, out: sum(len(t.samples) for t in _telemetry(out))
                               + sum(len(t.samples) for t in _telemetry(frames)) >= n,
                               timeout=20)
        frames += host.ack(pr.Msg.STOP)
    finally:
        host.close()
        dev.stop()
    tel = _telemetry(frames)
    assert [t.seq for t in tel] == list(range(len(tel)))
    samples = [s for t in tel for s in t.samples][:n]
    assert len(samples) == n
    y, v, u = (np.array([getattr(s, a) for s in samples]) for a in ("y", "v", "u"))
    sim = simulate(setup.plant, setup.controller, setup.ref, sc.dt, sensor=setup.sensor,
                   in_delay=setup.in_delay, out_delay=setup.out_delay)
    np.testing.assert_allclose(y, sim.y_meas[:n, 0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(v, sim.u[:n, 0], rtol=0, atol=1e-7)  # controller output
    np.testing.assert_allclose(u, sim.u_applied[:n, 0], rtol=0, atol=1e-7)  # delayed
    assert np.all(u[:100] == 0.0) and np.any(v[:100] != 0.0)
    assert np.max(y) > 0.1  # the cart went to r_f = 0.2 m


def test_watchdog_zeroes_output(device) -> None:
    _, values, setup = _fig514(1.0)
    host = Host(device.port, heartbeat_s=0.05 / device.speed)
    try:
        _upload(host, setup, values)
        host.ack(pr.Msg.ARM)
        host.ack(pr.Msg.START)
        host.collect(lambda f, out: len(_telemetry(out)) >= 30)  # running, output non-zero
        assert device.output() != 0.0
        host.beating = False  # the host goes quiet
        frames = host.collect(lambda f, out: f.type == pr.Msg.FAULT, timeout=5)
    finally:
        host.close()
    fault = pr.parse_fault(frames[-1].payload)
    assert fault.code == pr.Fault.WATCHDOG
    assert fault.t_us - device.last_feed_us <= 250_000  # device time
    assert device.output() == 0.0
    assert device.state() == pr.State.FAULT
    tel = _telemetry(frames)
    assert all(s.t_us <= fault.t_us for t in tel for s in t.samples)


def test_estop_while_saturated(device) -> None:
    _, values, setup = _fig514(1.0)
    host = Host(device.port, heartbeat_s=0.05 / device.speed)
    try:
        _upload(host, setup, values, u_max=0.005)  # v_max 0.015 > u_max: clamped
        host.ack(pr.Msg.ARM)
        host.ack(pr.Msg.START)
        frames = host.collect(lambda f, out: any(
            s.flags & pr.SAMPLE_CLAMPED for t in _telemetry([f]) for s in t.samples))
        assert abs(device.output()) == pytest.approx(0.005)
        frames = host.ack(pr.Msg.ESTOP)
        _, state, u_after, _ = device.feed_log[-1]
        assert (state, u_after) == (pr.State.ESTOPPED, 0.0)  # zero in the same feed
        assert device.output() == 0.0
        faults = [pr.parse_fault(f.payload) for f in frames if f.type == pr.Msg.FAULT]
        assert faults and faults[0].code == pr.Fault.ESTOP
        assert faults[0].previous_state == pr.State.RUNNING
        reply, _ = host.request(pr.Msg.START)
        assert reply.type == pr.Msg.NAK and reply.payload[1] == pr.Nak.ESTOP_LATCHED
        host.ack(pr.Msg.ARM)
        host.ack(pr.Msg.START)
        host.collect(lambda f, out: len(_telemetry(out)) >= 3)
        assert device.output() != 0.0
        host.ack(pr.Msg.STOP)
    finally:
        host.close()
