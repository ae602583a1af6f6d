"""Serial bridge numbers against the real-time virtual device (Δt = 1 ms).

Run with ``.venv/bin/python bench/bench_hardware.py`` (``--duration S`` of the throughput
run, default 20; ``--reps N`` for the latencies, default 30). Writes
``bench/results/hardware-<date>.json`` and prints a table.

What is measured (the app's own bridge, ``app.services.hardware``, on an in-process
``virtual:cart`` at speed 1, so Δt is wall-clock time; no HTTP):

* telemetry throughput: a fig. 5.14 run of ``--duration`` s; samples/s reaching the
  websocket fan-out queue, bytes/s on the serial link, lost frames, and the arrival jitter
  of telemetry frames (host wall clock against the device clock ``t_us``);
* e-stop latency: ``DeviceSession.estop()`` called → the device's output is 0, taken from
  the virtual device's feed log (wall time of the feed that zeroed the output) and, on the
  device clock, FAULT ``t_us`` minus the tick before the ESTOP bytes arrived (0: zeroed
  between two samples, not at the next one);
* parameter-update latency: SET_CONTROLLER → ACK round trip through the bridge.

Benchmarks are never timed assertions in the test suite; this script only reports.
"""

from __future__ import annotations

import argparse
import asyncio
import datetime as dt
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sqlalchemy import create_engine  # noqa: E402

from app.services.hardware import HardwareService  # noqa: E402
from hardware import protocol as pr  # noqa: E402
from hardware.upload import build_upload  # noqa: E402


def _stats(x: list[float]) -> dict[str, float]:
    a = np.asarray(x, float)
    return {"n": int(a.size), "median": float(np.median(a)), "p10": float(np.percentile(a, 10)),
            "p90": float(np.percentile(a, 90)), "min": float(a.min()), "max": float(a.max())}


async def _bench(duration: float, reps: int) -> dict[str, Any]:
    tmp = tempfile.mkdtemp()
    svc = HardwareService(create_engine(f"sqlite:///{tmp}/bench.db"))
    dev = await svc.connect("virtual:cart", 1.0)
    out: dict[str, Any] = {}
    try:
        assert dev.hello is not None
        upload = build_upload("fig5.14", None, None, duration, dev.hello, virtual_kind="cart")
        q = dev.subscribe()
        rx0, t_start = dev.link.rx_bytes, time.monotonic()
        run_id = await dev.start_run(upload)
        n = 0
        arrivals: list[tuple[float, float]] = []  # (wall, device t of the last sample)
        while True:
            m = await q.get()
            if m is None:
                break
            if m["type"] == "telemetry":
                n += m["n"]
                arrivals.append((time.monotonic(), m["t_device"][-1]))
            elif m["type"] == "run_end":
                break
        wall = time.monotonic() - t_start
        rx = dev.link.rx_bytes - rx0
        run = dev.run
        w = np.array([a[0] for a in arrivals])
        d = np.array([a[1] for a in arrivals])
        lag = (w - w[0]) - (d - d[0])  # arrival delay beyond the device clock, s
        out["throughput"] = {
            "duration_s": duration, "wall_s": wall, "samples": n,
            "samples_per_s": n / wall, "bytes_per_s": rx / wall,
            "ws_messages_per_s": len(arrivals) / wall,
            "lost_frames": run.lost_frames if run else None,
            "arrival_lag_ms": _stats(list((lag - lag.min()) * 1e3)),
            "slips": dev.virtual.slips, "run": run_id,
        }
        dev.unsubscribe(q)

        # e-stop latency
        est_wall, est_dev = [], []
        for _ in range(reps):
            await dev.command(pr.Msg.ARM)
            await dev.command(pr.Msg.START)
            await asyncio.sleep(0.05)
            v = dev.virtual
            before = len(v.feed_log)
            t0 = time.monotonic()
            await dev.estop()
            feed = next(f for f in list(v.feed_log)[before - 1:] if f[1] == pr.State.ESTOPPED)
            est_wall.append((feed[3] - t0) * 1e3)
            fault = next(f for f in reversed(dev.faults) if f["code"] == "estop")
            est_dev.append((fault["t_us"] - feed[0]) / 1e3)
        out["estop_latency_ms"] = _stats(est_wall)
        out["estop_device_time_ms"] = {
            **_stats(est_dev),
            "note": "device clock: FAULT t_us minus the last tick before the ESTOP bytes "
                    "arrived; 0 = zeroed in the same inter-sample gap, before the next tick"}

        # parameter update
        await dev.command(pr.Msg.ARM)
        await dev.command(pr.Msg.STOP)
        payload = pr.set_controller(upload.controller_id, upload.dt_us, upload.params)
        lat = []
        for _ in range(reps * 3):
            t0 = time.perf_counter()
            await dev.command(pr.Msg.SET_CONTROLLER, payload)
            lat.append((time.perf_counter() - t0) * 1e3)
        out["set_controller_ack_ms"] = _stats(lat)
    finally:
        await svc.close()
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--reps", type=int, default=30)
    args = ap.parse_args()
    res = asyncio.run(_bench(args.duration, args.reps))
    import numba
    import serial

    machine = {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
               "python": platform.python_version(), "numpy": np.__version__,
               "numba": numba.__version__, "pyserial": serial.__version__,
               "platform": platform.platform(),
               "loadavg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                machine["cpu"] = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    doc = {"benchmark": "hardware", "date": dt.datetime.now().isoformat(timespec="seconds"),
           "machine": machine, "dt_us": 1000, "results": res}
    path = ROOT / "bench" / "results" / f"hardware-{dt.date.today().isoformat()}.json"
    path.write_text(json.dumps(doc, indent=1) + "\n")
    tp = res["throughput"]
    print(f"machine: {machine['cpu']}, {machine['cores']} cores, Python {machine['python']}")
    print(f"throughput ({tp['duration_s']:g} s run, real time, Δt = 1 ms): "
          f"{tp['samples_per_s']:.0f} samples/s, {tp['bytes_per_s'] / 1e3:.1f} kB/s, "
          f"{tp['ws_messages_per_s']:.0f} ws msgs/s, lost frames {tp['lost_frames']}, "
          f"clock slips {tp['slips']}")
    print(f"{'quantity':34s} {'median':>8s} {'p10':>8s} {'p90':>8s} {'max':>8s}")
    for key, label in (("arrival_lag_ms", "telemetry arrival lag [ms]"),):
        s = tp[key]
        print(f"{label:34s} {s['median']:8.2f} {s['p10']:8.2f} {s['p90']:8.2f} {s['max']:8.2f}")
    for key, label in (("estop_latency_ms", "e-stop sent → output 0 [ms]"),
                       ("estop_device_time_ms", "e-stop, device clock [ms]"),
                       ("set_controller_ack_ms", "SET_CONTROLLER → ACK [ms]")):
        s = res[key]
        print(f"{label:34s} {s['median']:8.2f} {s['p10']:8.2f} {s['p90']:8.2f} {s['max']:8.2f}")
    print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
