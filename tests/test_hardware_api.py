"""The serial bridge end to end: REST + websocket against in-process virtual devices.

Connect ``virtual:cart``, run fig. 5.14's controller, watch the telemetry, e-stop, find the
run recorded and overlaid on its simulation; every fault case leaves a clear state in the
API, the server keeps serving and the data up to the fault stays recorded. Accelerated
virtual devices wherever the property does not depend on wall time. Every request is an
instructor's (hardware control needs a login); who may do what is test_hardware_access.py.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

import sims
from app.services.accounts import create_instructor
from hardware import protocol as pr
from hardware.upload import LIMIT_KEYS

pytestmark = pytest.mark.skipif(shutil.which("g++") is None or shutil.which("make") is None,
                                reason="g++ or make missing (the core is built on demand)")

SPEED = 10.0
PASSWORD = "hardware pass 1"


@pytest.fixture(autouse=True, scope="module")
def _fast_thread_switching() -> Iterator[None]:
    # device thread, serial reader, event loop and test thread share one GIL; at an
    # accelerated device clock a 5 ms switch interval is 100 ms of device time
    old = sys.getswitchinterval()
    sys.setswitchinterval(0.0005)
    yield
    sys.setswitchinterval(old)


def _login(session_client: TestClient, *, instructor: bool) -> TestClient:
    """A logged-in client of the session's app, on its event loop (where the devices live):
    an instructor (created here) or a student registered in DEMO."""
    c = TestClient(session_client.app)
    c.portal = session_client.portal
    name = f"hw-{uuid.uuid4().hex[:8]}"
    if instructor:
        create_instructor(session_client.app.state.db, name, PASSWORD)
        r = c.post("/api/auth/login", json={"username": name, "password": PASSWORD})
    else:
        r = c.post("/api/auth/register", json={"course_code": "DEMO", "student_id": name,
                                               "password": PASSWORD})
    assert r.status_code in (200, 201), r.text
    c.headers["X-CSRF-Token"] = c.cookies.get("csrf_token") or ""
    return c


@pytest.fixture(scope="module")
def client(session_client: TestClient) -> TestClient:
    """The session's app, as an instructor (every port is theirs to use)."""
    return _login(session_client, instructor=True)


def _svc(client: TestClient):
    return client.app.state.hardware


def _connect(client: TestClient, speed: float = SPEED, port: str = "virtual:cart",
             **options: Any) -> tuple[str, str]:
    body: dict[str, Any] = {"port": port, "speed": speed}
    if options:
        body["options"] = options
    r = client.post("/api/hardware/connect", json=body)
    assert r.status_code == 200, r.text
    return r.json()["device"], r.json()["lease"]


def _disconnect(client: TestClient, dev: str, lease: str) -> None:
    client.post(f"/api/hardware/{dev}/disconnect", json={"lease": lease})


#: the firmware watchdog of the runs here: at SPEED 10 the default 200 ms of device time is
#: 20 ms of wall time, which a loaded test machine's GIL can starve the heartbeat thread of
#: (the watchdog tests set their own)
TEST_WATCHDOG_MS = 1000


def _run(client: TestClient, dev: str, lease: str, duration: float = 2.0,
         scenario: str = "fig5.14", **extra: Any) -> str:
    extra.setdefault("limits", {"watchdog_ms": TEST_WATCHDOG_MS})
    r = client.post(f"/api/hardware/{dev}/run", json={
        "scenario": scenario, "duration": duration, "lease": lease, **extra})
    assert r.status_code == 200, r.text
    return r.json()["run"]


def _wait(pred: Callable[[], Any], timeout: float = 60.0) -> Any:
    # a ceiling, not a duration: a run's end may wait for numba to compile the overlay's
    # kernel on a fresh machine (seconds, more under load); a stuck run still fails here
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(0.02)
    raise AssertionError("condition not met in time")


def _assert_recorded_is_simulated(detail: dict[str, Any], signals: dict[str, str]) -> None:
    """Each recorded device signal (``y``, ``y1``, ``u``) equals the run detail's simulation
    of its scenario signal: float32 telemetry of the same double-precision loop."""
    sim = detail["simulation"]
    assert sim is not None
    for dev_name, name in signals.items():
        rec = np.asarray(detail["signals"][dev_name])
        want = np.interp(detail["t"], sim["t"], sim["signals"][name])
        np.testing.assert_allclose(rec, want, atol=2e-6 * max(1.0, np.abs(want).max()))


def _state(client: TestClient, dev: str) -> dict[str, Any]:
    r = client.get(f"/api/hardware/{dev}")
    assert r.status_code == 200
    return r.json()


def _samples(client: TestClient, dev: str) -> int:
    run = _state(client, dev)["run"]
    return run["samples"] if run else 0


def _run_meta(client: TestClient, run: str) -> dict[str, Any]:
    return next(r for r in client.get("/api/hardware/runs").json() if r["run"] == run)


def _ended(client: TestClient, run: str) -> dict[str, Any] | None:
    meta = _run_meta(client, run)
    return meta if meta["status"] != "running" else None


def test_ports_list_virtual_and_serial(client: TestClient) -> None:
    ports = client.get("/api/hardware/ports").json()
    virtual = {p["port"] for p in ports if p["kind"] == "virtual"}
    assert {"virtual:cart", "virtual:rc", "virtual:tank"} <= virtual
    assert all("in_use" in p for p in ports)


def test_run_watch_estop_record_overlay(client: TestClient) -> None:
    dev, lease = _connect(client)
    try:
        with client.websocket_connect(f"/ws/hardware/{dev}") as ws:
            first = ws.receive_json()
            assert first["type"] == "state" and first["state"] == "disarmed"
            run = _run(client, dev, lease, duration=30.0)
            seq, n = None, 0
            while n < 1500:
                m = ws.receive_json()
                if m["type"] == "telemetry":
                    assert seq is None or m["seq_first"] == seq
                    seq = m["seq_first"] + m["n"]
                    n += m["n"]
                    assert set(m["signals"]) == {"y", "u", "r"} and len(m["t"]) == m["n"]
            r = client.post(f"/api/hardware/{dev}/estop")
            assert r.status_code == 200 and r.json()["state"] == "estopped"
            types = []
            while "run_end" not in types:
                types.append(ws.receive_json()["type"])
            assert "fault" in types
        meta = _wait(lambda: _ended(client, run))
        assert (meta["status"], meta["end_reason"]) == ("aborted", "estop")
        assert meta["n_samples"] >= 1500
        # START is refused until ARM: a run now answers 409 with the reason
        r = client.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14",
                                                          "lease": lease, "duration": 1})
        assert r.status_code == 409 and "arm" in r.json()["detail"]
        assert client.post(f"/api/hardware/{dev}/arm", json={"lease": lease}).json()[
            "state"] == "armed"
        run2 = _run(client, dev, lease, duration=1.0)
        meta2 = _wait(lambda: _ended(client, run2))
        assert meta2["status"] == "completed" and meta2["n_samples"] == 1001
        detail = client.get(f"/api/hardware/runs/{run2}?max_points=2000").json()
        sim = detail["simulation"]
        assert detail["n_samples"] == 1001 and sim is not None
        y_sim = np.interp(detail["t"], sim["t"], sim["signals"]["y"])
        np.testing.assert_allclose(detail["signals"]["y"], y_sim, atol=1e-6)
        assert detail["signal_map"] == {"y": "y", "u": "v", "r": "r"}
        assert detail["run"]["output_delay_samples"] == 0  # ch. 5: no dead time
        csv = client.get(f"/api/hardware/runs/{run2}.csv")
        assert csv.status_code == 200
        lines = csv.text.strip().splitlines()
        assert lines[1] == "k,t,t_device,y,u,r,flags" and len(lines) == 1001 + 2
    finally:
        _disconnect(client, dev, lease)


def test_fig65_dead_time_in_firmware(client: TestClient) -> None:
    """Fig. 6.5 on virtual:cart_delay: the app sends N = setup.in_delay = 100 in
    SET_CONTROLLER, the firmware delays v, the virtual plant has no delay; the recorded y
    equals the sims closed loop (the overlay) sample for sample."""
    dev, lease = _connect(client, port="virtual:cart_delay")
    try:
        r = client.post(f"/api/hardware/{dev}/run", json={
            "scenario": "fig6.5", "duration": 10.0, "lease": lease})
        assert r.status_code == 200, r.text
        run = r.json()["run"]
        assert _svc(client).devices[dev].virtual.output_delay() == 100
        meta = _wait(lambda: _ended(client, run), timeout=30)
        assert meta["status"] == "completed" and meta["n_samples"] == 1001
        assert meta["output_delay_samples"] == 100
        detail = client.get(f"/api/hardware/runs/{run}?max_points=2000").json()
        sim = detail["simulation"]
        assert sim is not None
        y_sim = np.interp(detail["t"], sim["t"], sim["signals"]["y"])
        np.testing.assert_allclose(detail["signals"]["y"], y_sim, atol=1e-6)
        u = np.array(detail["signals"]["u"])  # the actuator: v delayed by L = 1 s
        assert np.all(u[:100] == 0.0)
        v_sim = np.interp(detail["t"], sim["t"], sim["signals"]["v"])
        np.testing.assert_allclose(u[100:], v_sim[:-100], atol=1e-6)
        # the overlay pairs the actuator with the simulation's delayed input
        assert detail["signal_map"]["u"] == "v_delayed"
        v_delayed = np.interp(detail["t"], sim["t"], sim["signals"]["v_delayed"])
        np.testing.assert_allclose(u, v_delayed, atol=1e-6)
        assert max(detail["signals"]["y"]) > 0.1
    finally:
        _disconnect(client, dev, lease)


@pytest.mark.parametrize(("scenario", "kind", "duration"), [
    ("fig1.2", "rc1", 6.0), ("fig1.4", "rc2", 6.0), ("fig4.7", "cart_drive", 5.0),
    ("fig4.12", "cart", 5.0), ("fig4.14", "cart", 5.0)])
def test_open_loop_identification_end_to_end(client: TestClient, scenario: str, kind: str,
                                             duration: float) -> None:
    """The identification experiments of chs. 1 and 4 (issue 15 item 8) through the
    open-loop controller (wire id 10, u = r): the firmware generates the step or the sine
    (4.5)/(4.20)/(4.21), the recorded output and input are the simulation's (figs. 4.12,
    4.14: v_0 into the compensated cart, ``virtual:cart``)."""
    dev, lease = _connect(client, port=f"virtual:{kind}")
    try:
        run = _run(client, dev, lease, duration=duration, scenario=scenario)
        meta = _wait(lambda: _ended(client, run), timeout=30)
        assert meta["status"] == "completed", (meta["end_reason"], meta.get("message"))
        assert meta["controller"] == "open_loop"
        detail = client.get(f"/api/hardware/runs/{run}?max_points=10000").json()
        assert meta["n_samples"] == len(detail["t"])
        mapping = {k: v for k, v in detail["signal_map"].items() if k in ("y", "u")}
        assert set(mapping) == {"y", "u"}, detail["signal_map"]
        _assert_recorded_is_simulated(detail, mapping)
        assert np.ptp(detail["signals"]["y"]) > 0.05  # the plant moved
        identifies = sims.get_scenario(scenario).identifies
        assert set(detail.get("identified", {})) >= set(identifies)
        for key in identifies:  # the lecture's reading of the record is the simulation's
            assert detail["identified"][key] == pytest.approx(
                detail["simulation"]["design"][key], rel=1e-4, abs=1e-6), key
    finally:
        _disconnect(client, dev, lease)


def test_fig4_7_identifies_the_drive_the_device_has(client: TestClient) -> None:
    """The identification path on a device (issue 16): fig. 4.7's least squares (4.7) on
    the record of a drive whose gain is not the lecture's finds that drive's gain, not the
    lecture's 0.083 (the overlay simulates the virtual device's own drive, so it agrees)."""
    dev, lease = _connect(client, port="virtual:cart_drive", k_true=0.05)
    try:
        run = _run(client, dev, lease, duration=5.0, scenario="fig4.7")
        meta = _wait(lambda: _ended(client, run), timeout=30)
        assert meta["status"] == "completed", (meta["end_reason"], meta.get("message"))
        detail = client.get(f"/api/hardware/runs/{run}?max_points=10000").json()
        assert detail["identified"]["k_identified"] == pytest.approx(0.05, rel=1e-3)
        assert sims.run("fig4.7", duration=5.0).design["k_identified"] == pytest.approx(
            0.083, rel=1e-3)
    finally:
        _disconnect(client, dev, lease)


def test_fig4_16_sine_sweep_measures_the_compensated_cart(client: TestClient) -> None:
    """Fig. 4.16's experiment on ``virtual:cart`` (issue 15 item 8): the firmware's SWEEP
    generator drives v_0 (the host's ReferenceSpec, sample for sample), and the run detail
    reads |y/v_0| off the record. A drive gain 40 % below the design (k_true) makes the
    compensated cart 1.36 dB slower than the 1/s of (4.17), in the record as in the
    simulation: the estimate comes from the data."""
    from sims.plants.cart import velocity_loop_gain
    from sims.references import ReferenceSpec, times

    dev, lease = _connect(client, port="virtual:cart", k_true=0.05)
    try:
        params = {"omega_start": 1.0, "omega_end": 20.0}
        run = _run(client, dev, lease, duration=30.0, scenario="fig4.16", params=params)
        meta = _wait(lambda: _ended(client, run), timeout=60)
        assert meta["status"] == "completed", (meta["end_reason"], meta.get("message"))
        assert meta["reference"]["kind"] == "sweep"
        detail = client.get(f"/api/hardware/runs/{run}?max_points=40000").json()
        assert len(detail["t"]) == 30_001
        ref = meta["reference"]
        spec = ReferenceSpec("sweep", ref["a"], ref["b"], ref["d"])
        np.testing.assert_allclose(detail["signals"]["r"], spec.samples(times(30.0, 0.001)),
                                   rtol=0, atol=1e-8)  # float32 telemetry of a 0.03 m/s sine
        _assert_recorded_is_simulated(detail, {"y": "y", "u": "v0"})
        rec, sim = detail["frequency_response"], detail["simulation"]["design"][
            "frequency_response"]
        omega = np.asarray(rec["omega"])
        assert omega[0] > 1.0 and omega[-1] < 20.0 and len(omega) >= 10
        gain_db = np.asarray(rec["magnitude_db"]["y_v0"]) - np.asarray(
            rec["magnitude_db"]["ideal"])
        K_a = velocity_loop_gain(35.0, 0.083)
        slow = 20 * np.log10(0.05 * 35.0 / (1 + 35.0 * 0.05) / K_a)  # ẏ/v_0 (4.11), (4.16)
        assert slow == pytest.approx(-1.36, abs=0.01)
        # a fast sweep (1 cycle an octave at its start) smears the first window by 0.16 dB
        np.testing.assert_allclose(gain_db, slow, atol=0.2)
        np.testing.assert_allclose(gain_db[omega > 3.0], slow, atol=0.05)
        np.testing.assert_allclose(rec["phase_deg"]["y_v0"], -90.0, atol=5.0)
        np.testing.assert_allclose(rec["magnitude_db"]["y_v0"], sim["magnitude_db"]["y_v0"],
                                   atol=1e-3)
    finally:
        _disconnect(client, dev, lease)


def test_tank_in_deviations_and_in_absolute_levels(client: TestClient) -> None:
    """``virtual:tank``'s sensor reads the absolute level, as a real tank's (12.2). Ch. 13's
    loops measure y from h_init = 0.05 m: the firmware subtracts it (SET_CONTROLLER's
    operating point) and the recording is the simulation. Fig. 12.6 is in absolute levels
    (no operating point): the tank, homed to the scenario's y(0) = 0.03 m as an operator
    would fill it, rises under u = 0.8 V as simulated."""
    dev, lease = _connect(client, port="virtual:tank")
    try:
        run = _run(client, dev, lease, duration=60.0, scenario="fig13.5")
        meta = _wait(lambda: _ended(client, run), timeout=60)
        assert meta["status"] == "completed", (meta["end_reason"], meta.get("message"))
        assert meta["operating_point"] == {"u": 0.0, "y": 0.05}
        detail = client.get(f"/api/hardware/runs/{run}?max_points=10000").json()
        _assert_recorded_is_simulated(detail, {"y": "y"})
        # the pump's deviation is the controller's v delayed by the dead time L (N samples)
        n = meta["output_delay_samples"]
        sim = detail["simulation"]
        v_sim = np.interp(detail["t"], sim["t"], sim["signals"]["v"])
        np.testing.assert_allclose(np.asarray(detail["signals"]["u"])[n:], v_sim[:len(v_sim) - n],
                                   atol=2e-6)
        assert max(detail["signals"]["y"]) > 0.04  # the step r_f = 0.06 m above h_init
        plant = _svc(client).devices[dev].virtual.plant
        assert plant.measure() == pytest.approx(0.05 + plant.position(), abs=1e-12)

        run = _run(client, dev, lease, duration=30.0, scenario="fig12.6",
                   params={"h_start": 0.03})
        meta = _wait(lambda: _ended(client, run), timeout=60)
        assert meta["status"] == "completed", (meta["end_reason"], meta.get("message"))
        assert meta["operating_point"] is None and meta["initial_level"] == 0.03
        detail = client.get(f"/api/hardware/runs/{run}?max_points=10000").json()
        _assert_recorded_is_simulated(detail, {"y": "y", "u": "u"})
        y = np.asarray(detail["signals"]["y"])
        assert y[0] == pytest.approx(0.03, abs=1e-6)
        assert y[-1] == pytest.approx(0.03 + 0.0012 * 0.8 * 30.0, abs=1e-5)  # (12.3)

        # fig. 12.5's calibration: drained from h_0 = 0.169 m, the raw reading x = A0/500
        # recorded beside the level, as the sketch's tank rig sends both (12.2)
        run = _run(client, dev, lease, duration=30.0, scenario="fig12.5")
        meta = _wait(lambda: _ended(client, run), timeout=60)
        assert meta["status"] == "completed", (meta["end_reason"], meta.get("message"))
        assert meta["n_y"] == 2 and meta["initial_level"] == 0.169
        detail = client.get(f"/api/hardware/runs/{run}?max_points=10000").json()
        assert (detail["signal_map"]["y"], detail["signal_map"]["y1"]) == ("y_lecture", "x")
        _assert_recorded_is_simulated(detail, {"y": "y_lecture", "y1": "x", "u": "u"})
        x, y = np.asarray(detail["signals"]["y1"]), np.asarray(detail["signals"]["y"])
        np.testing.assert_allclose(0.160 + x * (0.369 + x * (-0.664 + x * 0.190)), y,
                                   atol=1e-6)  # (12.2) maps the one to the other
        assert y[0] == pytest.approx(0.169, abs=1e-6) and y[-1] < 0.15
    finally:
        _disconnect(client, dev, lease)


def test_leaky_tank_around_its_operating_point(client: TestClient) -> None:
    """Ch. 14 (fig. 14.6, Δt = 1 s, L = 50 s) on ``virtual:tank_leaky``, whose sensor reads
    the absolute level and whose pump takes the absolute voltage, as a real tank's: the
    firmware (0.4.1) subtracts y_op = 0.07 m and adds u_op = 0.8 V (SET_CONTROLLER's
    operating point), so the recording, in deviation variables, is the simulation."""
    dev, lease = _connect(client, port="virtual:tank_leaky")
    try:
        run = _run(client, dev, lease, duration=120.0, scenario="fig14.6")
        meta = _wait(lambda: _ended(client, run), timeout=60)
        assert meta["status"] == "completed", (meta["end_reason"], meta.get("message"))
        detail = client.get(f"/api/hardware/runs/{run}?max_points=10000").json()
        assert len(detail["t"]) == 121
        assert detail["signal_map"]["y"] == "y"
        _assert_recorded_is_simulated(detail, {"y": "y"})
        # the pump's deviation is the controller's v delayed by L = 50 s (N = 50)
        sim = detail["simulation"]
        u = np.asarray(detail["signals"]["u"])
        v_sim = np.interp(detail["t"], sim["t"], sim["signals"]["v"])
        assert np.all(u[:50] == 0.0) and np.ptp(u) > 0.01
        np.testing.assert_allclose(u[50:], v_sim[:-50], atol=2e-6)
        y = np.asarray(detail["signals"]["y"])
        assert np.all(np.abs(y[:50]) < 1e-9) and y[-1] > 1e-3  # dead time, then it rose
        # the apparatus itself sat at the operating point and moved from it
        plant = _svc(client).devices[dev].virtual.plant
        assert plant.measure() == pytest.approx(0.07 + plant.position(), abs=1e-12)
    finally:
        _disconnect(client, dev, lease)


@pytest.mark.parametrize("scenario", ["fig7.6", "fig8.9"])
def test_pendulum_end_to_end(client: TestClient, scenario: str) -> None:
    """Figs. 7.6 (method (1)) and 8.9 (LQR with integral action) on virtual:pendulum: the
    state feedback with its observer runs in the firmware on the two encoders [r, θ];
    every sample arrives (no lost frame, no GAP), over the websocket too, and the recording
    is the simulation of the same run."""
    dev, lease = _connect(client, port="virtual:pendulum")
    try:
        assert _svc(client).devices[dev].hello.apparatus == "pendulum"
        with client.websocket_connect(f"/ws/hardware/{dev}") as ws:
            run = _run(client, dev, lease, duration=8.0, scenario=scenario)
            seen: list[int] = []
            while True:
                msg = ws.receive_json()
                if msg["type"] == "telemetry" and msg["run"] == run:
                    assert set(msg["signals"]) == {"y", "y1", "u", "r"}
                    seen += range(msg["seq_first"], msg["seq_first"] + msg["n"])
                if msg["type"] == "run_end":
                    break
        # how the run ended first: an abort (e.g. on a stalled machine) is not a lost frame
        meta = _wait(lambda: _ended(client, run))
        assert (meta["status"], meta.get("end_reason")) == ("completed", "completed"), meta
        assert seen == list(range(8001))  # gap-free, in order
        assert meta["n_samples"] == 8001, meta
        assert (meta["lost_frames"], meta["gap_flags"]) == (0, 0)
        assert meta["n_y"] == 2 and meta["controller"] == "state_feedback"
        assert meta["windows"][1] == [-np.pi / 2, np.pi / 2]  # the fallen pendulum stops it
        detail = client.get(f"/api/hardware/runs/{run}?max_points=9000").json()
        assert detail["signal_map"] == {"y": "r_cart", "y1": "theta", "u": "v0", "r": "r_0"}
        _assert_recorded_is_simulated(detail, {"y": "r_cart", "y1": "theta", "u": "v0"})
        theta = np.asarray(detail["signals"]["y1"])
        assert 1e-3 < np.abs(theta).max() < 0.2  # it balanced while the cart moved
        lines = client.get(f"/api/hardware/runs/{run}.csv").text.strip().splitlines()
        assert lines[1] == "k,t,t_device,y,u,r,flags,y1" and len(lines) == 8001 + 2
    finally:
        _disconnect(client, dev, lease)


def test_pendulum_falls_and_the_firmware_stops_it(client: TestClient) -> None:
    """A right-half-plane pole: the loop diverges and the firmware's state windows (the rail
    ±0.5 m, θ ±π/2) fault the run at the sample where the simulation says it diverged; what
    was recorded up to there is kept."""
    import sims

    poles = [[-5.0, 0.0], [-5.0, 0.0], [3.0, 0.0], [-6.22, 0.0]]
    sim = sims.run("fig7.6", poles=poles, duration=20.0)
    assert sim.metrics["stable"] is False and sim.diverged_at is not None
    dev, lease = _connect(client, port="virtual:pendulum")
    try:
        r = client.post(f"/api/hardware/{dev}/run", json={
            "scenario": "fig7.6", "duration": 20.0, "lease": lease,
            "params": {"poles": poles}})
        assert r.status_code == 200, r.text
        meta = _wait(lambda: _ended(client, r.json()["run"]), timeout=30)
        assert (meta["status"], meta["end_reason"]) == ("aborted", "fault:state_limit"), meta
        fault = next(f for f in meta["faults"] if f["code"] == "state_limit")
        assert abs(fault["value"]) >= 0.5  # the cart reached its rail (before θ did π/2)
        assert meta["n_samples"] == fault["sample"]  # every sample up to the fault kept
        detail = client.get(f"/api/hardware/runs/{r.json()['run']}?max_points=30000").json()
        t, y = np.asarray(detail["t"]), np.asarray(detail["signals"]["y"])
        clamped = np.flatnonzero(np.asarray(detail["flags"]) & pr.SAMPLE_CLAMPED)
        # the same loop as the simulation until the firmware's clamp |v_0| ≤ u_max acts
        # (the simulation has none), which then slows the run-away to the rail
        assert len(clamped) and 0 < clamped[0] < len(t)
        want = np.interp(t[:clamped[0]], sim.t, sim.signals["r_cart"])
        np.testing.assert_allclose(y[:clamped[0]], want, atol=1e-6)
        assert fault["sample"] * 1e-3 >= sim.diverged_at - 1e-3
        # a cart board is no pendulum: the run is refused before anything is sent
        r = client.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14",
                                                          "lease": lease})
        assert r.status_code == 422 and "plant" in r.json()["detail"]
    finally:
        _disconnect(client, dev, lease)


def test_fig165_two_wheel_end_to_end(client: TestClient) -> None:
    """Fig. 16.5 on virtual:two_wheel: the recording is the simulation."""
    dev, lease = _connect(client, port="virtual:two_wheel")
    try:
        run = _run(client, dev, lease, duration=5.0, scenario="fig16.5")
        meta = _wait(lambda: _ended(client, run), timeout=30)
        assert meta["status"] == "completed" and meta["n_samples"] == 5001, meta
        detail = client.get(f"/api/hardware/runs/{run}?max_points=6000").json()
        _assert_recorded_is_simulated(detail, {"y": "r_wheel", "y1": "theta"})
    finally:
        _disconnect(client, dev, lease)


def test_fig911_ball_beam_end_to_end(client: TestClient) -> None:
    """Fig. 9.11 on virtual:ball_beam: the state feedback with its IP loop and |v| ≤ 0.05 in
    the firmware on [r, θ], every sample recorded, the recording the simulation."""
    dev, lease = _connect(client, port="virtual:ball_beam")
    try:
        assert _svc(client).devices[dev].hello.apparatus == "ball_beam"
        run = _run(client, dev, lease, duration=5.0, scenario="fig9.11")
        meta = _wait(lambda: _ended(client, run), timeout=30)
        assert meta["status"] == "completed" and meta["n_samples"] == 5001, meta
        assert (meta["lost_frames"], meta["gap_flags"]) == (0, 0) and meta["n_y"] == 2
        detail = client.get(f"/api/hardware/runs/{run}?max_points=6000").json()
        assert detail["signal_map"] == {"y": "r", "y1": "theta", "u": "u0", "r": "r_0"}
        _assert_recorded_is_simulated(detail, {"y": "r", "y1": "theta", "u": "u0"})
        assert 0.01 < np.max(np.asarray(detail["signals"]["y"])) < 0.2  # the ball moved
    finally:
        _disconnect(client, dev, lease)


@pytest.mark.parametrize("scenario, controller", [("fig15.10", "state_feedback"),
                                                  ("fig15.22", "crane_ip")])
def test_crane_end_to_end(client: TestClient, scenario: str, controller: str) -> None:
    """Method (1) (the state-feedback step) and method (3) (the crane's own step, q = r −
    Lθ) on virtual:crane: three measured signals [r, θ, L], the rope hoisted by the plant's
    own loop while the cart moves, every sample recorded, the recording the simulation."""
    dev, lease = _connect(client, port="virtual:crane")
    try:
        assert _svc(client).devices[dev].hello.apparatus == "crane"
        run = _run(client, dev, lease, duration=6.0, scenario=scenario)
        meta = _wait(lambda: _ended(client, run), timeout=40)
        assert meta["status"] == "completed" and meta["n_samples"] == 6001, meta
        assert (meta["lost_frames"], meta["gap_flags"]) == (0, 0) and meta["n_y"] == 3
        assert meta["controller"] == controller
        detail = client.get(f"/api/hardware/runs/{run}?max_points=7000").json()
        assert detail["signal_map"] == {"y": "r", "y1": "theta", "y2": "L", "u": "u",
                                        "r": "r_0"}
        _assert_recorded_is_simulated(detail, {"y": "r", "y1": "theta", "y2": "L", "u": "u"})
        assert np.min(np.asarray(detail["signals"]["y2"])) < 0.5  # hoisted from 0.72 m
        assert 0.1 < np.max(np.asarray(detail["signals"]["y"])) < 0.25  # the cart moved
    finally:
        _disconnect(client, dev, lease)


def test_lease_second_client_watches(client: TestClient, session_client: TestClient) -> None:
    dev, lease = _connect(client)
    try:
        # the same user again (another tab): 409 naming the device to watch
        again = client.post("/api/hardware/connect", json={"port": "virtual:cart"})
        assert again.status_code == 409 and dev in again.json()["detail"]
        body = {"scenario": "fig5.14", "duration": 1.0}
        assert client.post(f"/api/hardware/{dev}/run", json=body).status_code == 401
        r = client.post(f"/api/hardware/{dev}/run", json=body, headers={"X-Lease": "nope"})
        assert r.status_code == 403 and "another client" in r.json()["detail"]
        assert client.post(f"/api/hardware/{dev}/stop", json={"lease": "x"}).status_code == 403
        # another user: 403, the lease token alone is not enough
        other = _login(session_client, instructor=False)
        r = other.post(f"/api/hardware/{dev}/run", json={**body, "lease": lease})
        assert r.status_code == 403 and "in use by another user" in r.json()["detail"]
        assert other.post("/api/hardware/connect",
                          json={"port": "virtual:cart"}).status_code == 403
        with other.websocket_connect(f"/ws/hardware/{dev}") as ws:  # any user may watch
            assert ws.receive_json()["type"] == "state"
            _run(client, dev, lease, duration=0.5)
            while ws.receive_json()["type"] != "telemetry":
                pass
    finally:
        _disconnect(client, dev, lease)


@pytest.mark.parametrize("action", ["arm", "stop", "disconnect"])
def test_control_endpoints_need_the_lease(client: TestClient, action: str) -> None:
    """Kills «no lease check on disconnect / arm»: a watcher without the lease, or with a
    wrong one, cannot close, stop or re-arm another client's device; the holder can."""
    dev, lease = _connect(client)
    try:
        url = f"/api/hardware/{dev}/{action}"
        assert client.post(url, json={}).status_code == 401
        r = client.post(url, json={"lease": "not-the-lease"})
        assert r.status_code == 403 and "another client" in r.json()["detail"]
        # one character off (a lease that ends in "x" must not get "x" back: that is itself)
        wrong = lease[:-1] + ("y" if lease.endswith("x") else "x")
        r = client.post(url, json={}, headers={"X-Lease": wrong})
        assert r.status_code == 403
        if action == "arm":  # an e-stopped device (with a controller loaded) is what ARM is for
            run = _run(client, dev, lease, duration=5.0)
            assert client.post(f"/api/hardware/{dev}/estop").json()["state"] == "estopped"
            _wait(lambda: _ended(client, run))  # the aborted run is closed before re-arming
        assert client.get(f"/api/hardware/{dev}").status_code == 200  # still open
        r = client.post(url, json={"lease": lease})
        assert r.status_code == 200, r.text
        if action == "disconnect":
            assert client.get(f"/api/hardware/{dev}").status_code == 404
        if action == "arm":
            assert r.json()["state"] == "armed"
    finally:
        _disconnect(client, dev, lease)


def test_run_of_an_unknown_scenario_is_404(client: TestClient) -> None:
    dev, lease = _connect(client)
    try:
        r = client.post(f"/api/hardware/{dev}/run", json={"scenario": "fig99.9",
                                                          "lease": lease})
        assert r.status_code == 404 and "fig99.9" in r.json()["detail"]
    finally:
        _disconnect(client, dev, lease)


def test_refused_runs_422(client: TestClient) -> None:
    dev, lease = _connect(client)
    try:
        r = client.post(f"/api/hardware/{dev}/run", json={"scenario": "fig2.4",
                                                          "lease": lease})
        assert r.status_code == 422 and "plant" in r.json()["detail"]
        r = client.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14",
                                                          "params": {"T": -1}, "lease": lease})
        assert r.status_code == 422
        sess = _svc(client).devices[dev]
        full = sess.hello
        sess.hello = dataclasses.replace(full, controllers={
            k: v for k, v in full.controllers.items() if k != "imc_p"})
        r = client.post(f"/api/hardware/{dev}/run", json={"scenario": "fig5.14",
                                                          "lease": lease})
        assert r.status_code == 422 and "does not offer controller 'imc_p'" in r.json()[
            "detail"]
        sess.hello = full
    finally:
        _disconnect(client, dev, lease)


def test_protocol_mismatch_refused(client: TestClient, monkeypatch) -> None:
    from hardware.virtual import VirtualDevice

    monkeypatch.setattr(VirtualDevice, "hello_version", 2)  # a v2 firmware (one signal)
    r = client.post("/api/hardware/connect", json={"port": "virtual:cart"})
    assert r.status_code == 502
    assert "protocol version mismatch" in r.json()["detail"]
    assert "v2" in r.json()["detail"] and f"v{pr.PROTOCOL_VERSION}" in r.json()["detail"]


def _fault_case(client: TestClient, inject: Callable[[Any], None], expect_state: str,
                expect_reason: str | None, duration: float = 20.0) -> tuple[str, str, str]:
    dev, lease = _connect(client)
    run = _run(client, dev, lease, duration=duration)
    _wait(lambda: _samples(client, dev) > 500)
    inject(_svc(client).devices[dev])
    if expect_reason is None:
        return dev, lease, run
    meta = _wait(lambda: _ended(client, run))
    assert meta["end_reason"] == expect_reason, meta
    assert meta["n_samples"] > 500  # what arrived before the fault is kept
    st = _wait(lambda: (s := _state(client, dev))["state"] == expect_state and s)
    assert st["state_words"]["ja"] and st["state_words"]["en"]
    assert client.get("/api/hardware/ports").status_code == 200  # still serving
    return dev, lease, run


def test_device_disappears(client: TestClient) -> None:
    dev, lease, run = _fault_case(client, lambda s: s.virtual.disappear(), "lost",
                                  "device_lost")
    assert _state(client, dev)["faults"][-1]["code"] == "device_lost"
    assert client.get(f"/api/hardware/runs/{run}?simulate=false").json()["n_samples"] > 500
    dev2, lease2 = _connect(client)  # the dead device is replaced
    _disconnect(client, dev2, lease2)


def test_device_reset_mid_run(client: TestClient) -> None:
    dev, lease, _ = _fault_case(client, lambda s: s.virtual.reset(), "disarmed",
                                "device_reset")
    try:
        assert any(f["code"] == "device_reset" for f in _state(client, dev)["faults"])
        run = _run(client, dev, lease, duration=0.5)  # usable again
        assert _wait(lambda: _ended(client, run))["status"] == "completed"
    finally:
        _disconnect(client, dev, lease)


def test_heartbeat_pause_watchdog(client: TestClient) -> None:
    def pause(s: Any) -> None:
        s.heartbeat_paused = True

    dev, lease, _ = _fault_case(client, pause, "fault", "fault:watchdog")
    try:
        assert _state(client, dev)["faults"][-1]["code"] == "watchdog"
        _svc(client).devices[dev].heartbeat_paused = False
        run = _run(client, dev, lease, duration=0.5)  # a run re-arms from FAULT
        assert _wait(lambda: _ended(client, run))["status"] == "completed"
    finally:
        _disconnect(client, dev, lease)


def test_device_stops_answering(client: TestClient) -> None:
    dev, lease, _ = _fault_case(client, lambda s: s.virtual.mute(), "unresponsive",
                                "no_response")
    try:
        _svc(client).devices[dev].virtual.mute(False)
        # the firmware's watchdog fired meanwhile (device time ran on in its thread or not)
        _wait(lambda: _state(client, dev)["state"] != "unresponsive")
    finally:
        _disconnect(client, dev, lease)


@pytest.mark.parametrize("mode", ["garbage", "corrupt", "truncate"])
def test_damaged_bytes_recover(client: TestClient, mode: str) -> None:
    def damage(s: Any) -> None:
        if mode == "garbage":
            s.virtual.inject(b"\x13\x37\xde\xad\xbe\xef" * 20 + b"\x00")
        else:
            s.virtual.corrupt_next(mode, pr.Msg.TELEMETRY)

    dev, lease, run = _fault_case(client, damage, "", None, duration=3.0)
    try:
        meta = _wait(lambda: _ended(client, run))
        assert meta["status"] == "completed"
        st = _state(client, dev)
        assert st["link"]["rx_errors"] >= 1
        lost = 0 if mode == "garbage" else 1
        assert meta["lost_frames"] == lost
        assert meta["n_samples"] == 3001 - 10 * lost
    finally:
        _disconnect(client, dev, lease)


def test_estop_while_saturated(client: TestClient) -> None:
    dev, lease = _connect(client)
    try:
        with client.websocket_connect(f"/ws/hardware/{dev}") as ws:
            run = _run(client, dev, lease, duration=20.0, limits={"u_max": 0.005})
            while True:
                m = ws.receive_json()
                if m["type"] == "telemetry" and any(f & pr.SAMPLE_CLAMPED for f in m["flags"]):
                    break
            assert client.post(f"/api/hardware/{dev}/estop").status_code == 200
        virtual = _svc(client).devices[dev].virtual
        assert virtual.output() == 0.0
        meta = _wait(lambda: _ended(client, run))
        assert meta["end_reason"] == "estop" and meta["clamped"] > 0
        rows = client.get(f"/api/hardware/runs/{run}?simulate=false&max_points=200000").json()
        assert abs(rows["signals"]["u"][-1]) == pytest.approx(0.005)  # clamped until e-stop
        assert _state(client, dev)["state"] == "estopped"
    finally:
        _disconnect(client, dev, lease)


def test_60s_run_no_sequence_gap(client: TestClient) -> None:
    """60 s at Δt = 1 ms (60001 samples) reach the websocket contiguously (speed 4: 15 s).

    The virtual device's clock runs ``speed`` times faster than the wall, so the 250 ms
    watchdog (the firmware's maximum) is 250/speed ms of wall time: at speed 10 a loaded
    2-core machine (the suite under coverage next to other jobs) sometimes delayed a
    heartbeat 25 ms — a genuine watchdog fault, not a gap; at 4 the margin is 62 ms. The
    real-time case is bench/bench_hardware.py."""
    dev, lease = _connect(client, speed=4.0)
    try:
        with client.websocket_connect(f"/ws/hardware/{dev}") as ws:
            ws.receive_json()
            run = _run(client, dev, lease, duration=60.0, limits={"watchdog_ms": 250})
            nxt, n, msgs = 0, 0, 0
            while True:
                m = ws.receive_json()
                if m["type"] == "telemetry":
                    assert m["seq_first"] == nxt, (m["seq_first"], nxt)
                    nxt += m["n"]
                    n += m["n"]
                    msgs += 1
                elif m["type"] == "run_end":
                    end = m
                    break
        assert n == 60001, end
        meta = _wait(lambda: _ended(client, run))
        assert meta["status"] == "completed" and meta["lost_frames"] == 0
        assert meta["n_samples"] == 60001
    finally:
        _disconnect(client, dev, lease)


def test_parallel_fig13_end_to_end(client: TestClient) -> None:
    """Seed 000's LQR with its dual-LQR observer (40)–(43) on virtual:parallel: the
    firmware estimates the velocities from the three encoders. From the apparatus's 10°
    the twin falls (the scenario's known gap): the firmware's state limit stops the run
    as the first pendulum passes 90°, at the sample where the simulation diverges, and
    every sample until then is recorded and equals the simulation."""
    dev, lease = _connect(client, port="virtual:parallel")
    try:
        assert _svc(client).devices[dev].hello.apparatus == "parallel"
        run = _run(client, dev, lease, duration=5.0, scenario="parallel-fig13")
        meta = _wait(lambda: _ended(client, run), timeout=60)
        assert (meta["status"], meta["end_reason"]) == ("aborted", "fault:state_limit"), meta
        assert (meta["lost_frames"], meta["gap_flags"]) == (0, 0) and meta["n_y"] == 3
        sim = sims.run("parallel-fig13", duration=5.0)
        assert sim.diverged_at is not None
        assert meta["n_samples"] == round(sim.diverged_at / 0.001)
        assert abs(meta["faults"][0]["value"]) > math.pi / 2
        detail = client.get(f"/api/hardware/runs/{run}?max_points=6000").json()
        assert detail["signal_map"] == {"y": "phi", "y1": "theta_1", "y2": "theta_2",
                                        "u": "u", "r": "r"}
        _assert_recorded_is_simulated(detail, {"y": "phi", "y1": "theta_1", "y2": "theta_2",
                                               "u": "u"})
        assert abs(detail["signals"]["y1"][0] - math.radians(10)) < 1e-6
    finally:
        _disconnect(client, dev, lease)


def test_smc_fig2_rotary_end_to_end(client: TestClient) -> None:
    """Seed 001's sliding mode on virtual:rotary: the law (26) with its smoothed sign (29),
    the integral ζ and the filtered difference quotients in the firmware on [φ, θ], every
    sample recorded, the recording the simulation (the disturbance w is the plant's)."""
    dev, lease = _connect(client, port="virtual:rotary")
    try:
        assert _svc(client).devices[dev].hello.apparatus == "rotary"
        # the true velocities are the simulation's: a device differentiates (sec. 7.2)
        r = client.post(f"/api/hardware/{dev}/run", json={
            "scenario": "smc-fig2", "duration": 5.0, "lease": lease})
        assert r.status_code == 422 and "4 signals" in r.json()["detail"], r.text
        assert "rotary" in r.json()["detail"]
        run = _run(client, dev, lease, duration=5.0, scenario="smc-fig2",
                   params={"velocity": "filtered"})
        meta = _wait(lambda: _ended(client, run), timeout=60)
        assert meta["status"] == "completed" and meta["n_samples"] == 5001, meta
        assert (meta["lost_frames"], meta["gap_flags"]) == (0, 0) and meta["n_y"] == 2
        detail = client.get(f"/api/hardware/runs/{run}?max_points=6000").json()
        assert detail["signal_map"] == {"y": "phi", "y1": "theta", "u": "V", "r": "r"}
        _assert_recorded_is_simulated(detail, {"y": "phi", "y1": "theta", "u": "V"})
        theta = np.asarray(detail["signals"]["y1"])
        assert abs(theta[0] - 0.082) < 1e-6 and np.abs(theta[-1000:]).max() < 0.01  # upright
    finally:
        _disconnect(client, dev, lease)


def test_frozen_device_is_stopped_not_a_zombie(client: TestClient) -> None:
    """Issue 15 item 3: the device stops (SIGSTOP) for 1.6 s mid-run. The bridge aborts the
    run as ``no_response`` after 1 s, stops its heartbeat and sends STOP; when the device
    resumes it finds STOP in its input: DISARMED, output 0, not RUNNING unrecorded."""
    dev, lease = _connect(client)
    try:
        run = _run(client, dev, lease, duration=20.0)
        _wait(lambda: _samples(client, dev) > 500)
        virtual = _svc(client).devices[dev].virtual
        virtual.freeze(1.6)
        meta = _wait(lambda: _ended(client, run))
        assert meta["end_reason"] == "no_response", meta
        assert not _svc(client).devices[dev].beating  # no heartbeat feeds its watchdog
        assert _wait(lambda: not virtual.frozen, timeout=5)
        assert _wait(lambda: virtual.state() == int(pr.State.DISARMED), timeout=5)
        time.sleep(0.2)
        assert virtual.state() != int(pr.State.RUNNING) and not virtual.drive_enabled()
    finally:
        _disconnect(client, dev, lease)


@pytest.mark.parametrize(("limits", "field"), [
    ({"y_min": -1e300, "y_max": 1e300}, "y_min"), ({"u_max": 1e300}, "u_max"),
    ({"u_max": "inf"}, "u_max"), ({"u_fault": "Infinity"}, "u_fault"),
    ({"watchdog_ms": 20}, "watchdog_ms"), ({"watchdog_ms": 40}, "watchdog_ms"),
    ({"u_max": -1.0}, "u_max"), ({"anything": 1.0}, "anything")])
def test_limits_cannot_be_lifted(client: TestClient, limits: dict[str, Any],
                                 field: str) -> None:
    """Issue 15 items 4, 5: a run's limits can only narrow the apparatus's ceilings; a
    non-finite, out-of-range or unknown limit (or a watchdog below 2 × the heartbeat) is a
    422 naming the field, and nothing is sent to the device."""
    dev, lease = _connect(client)
    try:
        r = client.post(f"/api/hardware/{dev}/run", json={
            "scenario": "fig5.14", "duration": 1.0, "lease": lease, "limits": limits})
        assert r.status_code == 422, r.text
        detail = r.json()["detail"]
        assert isinstance(detail, list) and any(field in str(e.get("loc")) for e in detail), \
            detail
        if all(isinstance(v, (int, float)) for v in limits.values()) and field in LIMIT_KEYS:
            # a number out of range: the entry gives the allowed range, finite bounds
            entry = next(e for e in detail if e.get("field") == field)
            assert {"min", "max"} <= set(entry["allowed"]) and field in entry["msg"], entry
        assert _state(client, dev)["run"] is None
    finally:
        _disconnect(client, dev, lease)

