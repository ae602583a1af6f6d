"""``/api/hardware`` and ``/ws/hardware/{device}``: live experiments on a device.

One client controls a device (the lease token returned by connect, sent as the
``X-Lease`` header or the ``lease`` body field); everyone may watch the websocket, read
the state, list runs and press the e-stop. Documented in ``docs/hardware-api.md``.
"""

from __future__ import annotations

import asyncio
import contextlib
import csv
import io
from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, Body, Header, Query, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import JSONResponse, Response
from pydantic import BaseModel, Field

from hardware.upload import UploadError, build_upload
from sims import ParamError, encoding
from sims.encoding import clean

from ..services.hardware import DeviceError, DeviceSession, HardwareService
from ..services.hardware.store import COLUMNS

router = APIRouter(tags=["hardware"])


class ConnectRequest(BaseModel):
    """``POST /api/hardware/connect``."""

    port: str
    speed: float = Field(1.0, description="virtual devices: time scale (1 = real time)")
    options: dict[str, Any] | None = Field(
        None, description="virtual devices: sims plant settings, e.g. {\"dead_zone\": 0.12}")


class LeaseBody(BaseModel):
    """Body of the control endpoints (the lease may also come as ``X-Lease``)."""

    lease: str | None = None


class RunBody(LeaseBody):
    """``POST /api/hardware/{device}/run``."""

    scenario: str
    params: dict[str, Any] | None = None
    plant: dict[str, Any] | None = None
    duration: float | None = None
    limits: dict[str, float] | None = None
    cascade: bool | None = None


def _svc(request: Request) -> HardwareService:
    return request.app.state.hardware


def _error(exc: DeviceError) -> JSONResponse:
    return JSONResponse({"detail": exc.message}, exc.status)


def _device(svc: HardwareService, device: str) -> DeviceSession:
    return svc.get(device)


def _check_lease(dev: DeviceSession, body_lease: str | None, header: str | None) -> None:
    token = body_lease or header
    if not token:
        raise DeviceError(401, "this endpoint needs the device's lease (X-Lease header or "
                               "\"lease\" field) returned by connect")
    if token != dev.lease:
        raise DeviceError(403, f"device {dev.id} is controlled by another client; you may "
                               f"watch it on /ws/hardware/{dev.id}")


@router.get("/api/hardware/ports")
async def ports(request: Request) -> list[dict[str, Any]]:
    """Serial ports (Arduino Due marked) and the ``virtual:<plant>`` pseudo-ports."""
    return await asyncio.to_thread(_svc(request).ports)


@router.post("/api/hardware/connect")
async def connect(request: Request, body: ConnectRequest) -> JSONResponse:
    """Open a port, handshake (protocol version checked); the caller gets the lease."""
    try:
        dev = await _svc(request).connect(body.port, body.speed, body.options)
    except DeviceError as exc:
        return _error(exc)
    hello = dev.hello
    assert hello is not None
    return JSONResponse({
        "device": dev.id, "lease": dev.lease, "port": body.port, "path": dev.port,
        "firmware": hello.firmware, "protocol": hello.protocol_version,
        "dt_min_us": hello.dt_min_us, "dt_max_us": hello.dt_max_us,
        "controllers": [{"name": n, "id": c[0], "min_params": c[1], "max_params": c[2]}
                        for n, c in hello.controllers.items()],
        "virtual": dev.virtual is not None, "plant": dev.kind, "speed": dev.speed,
        "state": dev.state,
    })


@router.get("/api/hardware/runs")
async def runs(request: Request, limit: Annotated[int, Query(ge=1, le=1000)] = 200
               ) -> list[dict[str, Any]]:
    """Recorded runs, newest first."""
    return await asyncio.to_thread(_svc(request).store.list_runs, limit)


@router.get("/api/hardware/runs/{run_id}.csv")
async def run_csv(request: Request, run_id: str) -> Response:
    """Every recorded sample of a run as CSV (``k,t,t_device,y,u,r,flags``, then ``y1, …``
    for the further measured signals)."""
    svc = _svc(request)
    meta = await asyncio.to_thread(svc.store.get_run, run_id)
    if meta is None:
        return JSONResponse({"detail": f"unknown run {run_id!r}"}, 404)
    rows = await asyncio.to_thread(svc.store.samples, run_id)
    buf = io.StringIO()
    buf.write(f"# control-lab hardware run {run_id} scenario={meta['scenario']} "
              f"dt={meta['dt']!r} status={meta['status']} reason={meta['end_reason']}\n")
    w = csv.writer(buf, lineterminator="\n")
    extra = [f"y{i}" for i in range(1, rows.shape[1] - 5)] if rows.ndim == 2 else []
    w.writerow(["k", "t", "t_device", "y", "u", "r", "flags", *extra])
    dt = float(meta["dt"])
    for k, t_dev, y, u, r, fl, *ys in rows.tolist():
        w.writerow([int(k), repr(round(k * dt, 9)), repr(t_dev * 1e-6), repr(y), repr(u),
                    repr(r), int(fl), *(repr(v) for v in ys)])
    return Response(buf.getvalue(), media_type="text/csv", headers={
        "Content-Disposition": f'attachment; filename="hardware-{run_id}.csv"'})


@router.get("/api/hardware/runs/{run_id}")
async def run_detail(request: Request, run_id: str,
                     max_points: Annotated[int, Query(ge=10, le=200_000)] = 5000,
                     simulate: bool = True) -> JSONResponse:
    """The recorded samples and the simulation of the same scenario/params (overlay)."""
    svc = _svc(request)
    meta = await asyncio.to_thread(svc.store.get_run, run_id)
    if meta is None:
        return JSONResponse({"detail": f"unknown run {run_id!r}"}, 404)
    rows = await asyncio.to_thread(svc.store.samples, run_id)
    idx = np.arange(len(rows))
    if len(rows) > max_points:
        idx = np.unique(np.linspace(0, len(rows) - 1, max_points).round().astype(int))
    sel = rows[idx]
    dt = float(meta["dt"])
    out: dict[str, Any] = {
        "run": clean(meta),
        "n_samples": len(rows),
        "t": np.round(sel[:, 0] * dt, 9).tolist(),
        "signals": {**{name: sel[:, i].tolist() for i, name in enumerate(COLUMNS) if name in
                       ("y", "u", "r")},
                    **{f"y{i}": sel[:, 5 + i].tolist() for i in range(1, sel.shape[1] - 5)}},
        "flags": sel[:, 5].astype(int).tolist(),
        "signal_map": meta.get("signal_map"),
        "simulation": None,
    }
    if simulate:
        pool = request.app.state.pool
        try:
            out["simulation"] = await pool.run(meta["scenario"], meta.get("params"),
                                               meta.get("plant"), meta.get("duration"),
                                               max_points)
        except Exception as exc:  # noqa: BLE001 - the recording is still worth returning
            out["simulation_error"] = str(exc)
    return JSONResponse(out)


@router.get("/api/hardware/{device}")
async def device_state(request: Request, device: str) -> JSONResponse:
    """State (in words, ja/en), current run, faults, link counters."""
    try:
        return JSONResponse(clean(_device(_svc(request), device).describe()))
    except DeviceError as exc:
        return _error(exc)


@router.post("/api/hardware/{device}/run")
async def run(request: Request, device: str, body: RunBody,
              x_lease: Annotated[str | None, Header()] = None) -> JSONResponse:
    """Upload the scenario's controller, reference and limits; ARM; START."""
    svc = _svc(request)
    try:
        dev = _device(svc, device)
        _check_lease(dev, body.lease, x_lease)
        if dev.hello is None:
            raise DeviceError(409, "device not ready")
        try:
            upload = build_upload(body.scenario, body.params, body.plant, body.duration,
                                  dev.hello, virtual_kind=dev.kind, virtual_realism=dev.realism,
                                  cascade=body.cascade, limits=body.limits)
        except KeyError:
            return JSONResponse({"detail": f"unknown scenario {body.scenario!r}"}, 404)
        except ParamError as exc:
            return JSONResponse({"detail": exc.errors}, 422)
        except UploadError as exc:
            return JSONResponse({"detail": str(exc)}, 422)
        run_id = await dev.start_run(upload)
    except DeviceError as exc:
        return _error(exc)
    return JSONResponse({"run": run_id, "device": dev.id, "state": dev.state,
                         "scenario": upload.scenario, "controller": upload.controller,
                         "n_samples": upload.n_samples, "dt": upload.dt,
                         "reference": upload.meta()["reference"],
                         "limits": upload.meta()["limits"],
                         "cascade": upload.meta()["cascade"],
                         "signal_map": upload.signal_map})


async def _control(request: Request, device: str, body: LeaseBody | None,
                   x_lease: str | None, action: str, need_lease: bool = True) -> JSONResponse:
    try:
        dev = _device(_svc(request), device)
        if need_lease:
            _check_lease(dev, body.lease if body else None, x_lease)
        await getattr(dev, action)()
    except DeviceError as exc:
        return _error(exc)
    return JSONResponse(clean(dev.describe()))


@router.post("/api/hardware/{device}/stop")
async def stop(request: Request, device: str, body: Annotated[LeaseBody | None, Body()] = None,
               x_lease: Annotated[str | None, Header()] = None) -> JSONResponse:
    """STOP the run (output 0, DISARMED)."""
    return await _control(request, device, body, x_lease, "stop")


@router.post("/api/hardware/{device}/estop")
async def estop(request: Request, device: str) -> JSONResponse:
    """Emergency stop: no lease needed; the firmware zeroes the output and latches."""
    return await _control(request, device, None, None, "estop", need_lease=False)


@router.post("/api/hardware/{device}/arm")
async def arm(request: Request, device: str, body: Annotated[LeaseBody | None, Body()] = None,
              x_lease: Annotated[str | None, Header()] = None) -> JSONResponse:
    """Re-arm after an e-stop or a fault (ARMED; a run then starts it)."""
    return await _control(request, device, body, x_lease, "arm")


@router.post("/api/hardware/{device}/disconnect")
async def disconnect(request: Request, device: str,
                     body: Annotated[LeaseBody | None, Body()] = None,
                     x_lease: Annotated[str | None, Header()] = None) -> JSONResponse:
    """Stop any run, close the port (and the virtual device); the lease ends."""
    svc = _svc(request)
    try:
        dev = _device(svc, device)
        _check_lease(dev, body.lease if body else None, x_lease)
        await svc.disconnect(device)
    except DeviceError as exc:
        return _error(exc)
    return JSONResponse({"device": device, "state": "closed"})


@router.websocket("/ws/hardware/{device}")
async def watch(ws: WebSocket, device: str) -> None:
    """Telemetry (batched, ≤ 50 messages/s), state, fault and run_end messages."""
    svc: HardwareService = ws.app.state.hardware
    dev = svc.devices.get(device)
    await ws.accept()
    if dev is None:
        await ws.send_json({"type": "error", "detail": f"unknown device {device!r}"})
        await ws.close(code=4404)
        return
    q = dev.subscribe()

    async def drain_client() -> None:
        with contextlib.suppress(WebSocketDisconnect, RuntimeError):
            while True:
                await ws.receive_text()  # read-only socket: ignore what the client says

    reader = asyncio.create_task(drain_client())
    try:
        while True:
            getter = asyncio.create_task(q.get())
            done, _ = await asyncio.wait({getter, reader}, return_when=asyncio.FIRST_COMPLETED)
            if reader in done:
                getter.cancel()
                break
            msg = getter.result()
            if msg is None:
                await ws.close()
                break
            await ws.send_text(encoding.dumps(msg).decode())  # NaN/inf as null
    except (WebSocketDisconnect, RuntimeError):
        pass
    finally:
        reader.cancel()
        dev.unsubscribe(q)
