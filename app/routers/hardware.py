"""``/api/hardware`` and ``/ws/hardware/{device}``: live experiments on a device.

Everything but the port list needs a login (the session cookie; writes also the CSRF
header, as every cookie-authenticated write). One user controls a device: the lease is
the user who connected plus the token connect returned (``X-Lease`` header or ``lease``
body field). Virtual devices are open to every logged-in user; a real port to
instructors, and to students while an instructor of their course has the bench open
(``POST /api/hardware/bench``). Any logged-in user may watch a device whose id they have
(ids are told to instructors and to the holder only), list the runs and press the e-stop.
Documented in ``docs/hardware-api.md`` ("Access").
"""

from __future__ import annotations

import asyncio
import contextlib
import csv
import io
from typing import Annotated, Any
from urllib.parse import urlsplit

import numpy as np
from fastapi import (
    APIRouter,
    Body,
    Depends,
    Header,
    HTTPException,
    Query,
    Request,
    WebSocket,
    WebSocketDisconnect,
)
from fastapi.responses import JSONResponse, Response
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import select

from hardware import protocol as pr
from hardware.upload import (
    LimitError,
    UploadError,
    build_upload,
    recorded_identification,
    recorded_response,
    runs_experiment,
)
from sims import ParamError, encoding
from sims.encoding import clean

from ..db import Course, Database, Enrolment
from ..deps import get_db, get_settings
from ..services import accounts
from ..services.accounts import CurrentUser
from ..services.hardware import DeviceError, DeviceSession, HardwareService
from ..services.hardware import service as hw_service
from ..services.hardware.session import Holder
from ..services.hardware.store import COLUMNS
from .auth import SESSION_COOKIE, InstructorDep, UserDep

router = APIRouter(tags=["hardware"])
DbDep = Annotated[Database, Depends(get_db)]


class ConnectRequest(BaseModel):
    """``POST /api/hardware/connect``."""

    port: str = Field(max_length=300)
    speed: float = Field(1.0, description="virtual devices: time scale (1 = real time)")
    options: dict[str, Any] | None = Field(
        None, description="virtual devices: sims plant settings, e.g. {\"dead_zone\": 0.12}")


class BenchRequest(BaseModel):
    """``POST /api/hardware/bench``."""

    open: bool
    course: str | None = Field(None, max_length=32,
                               description="course join code (default: your first course)")


class PortEstop(BaseModel):
    """``POST /api/hardware/estop``: the e-stop of the device on a port."""

    port: str = Field(max_length=300)


class LeaseBody(BaseModel):
    """Body of the control endpoints (the lease may also come as ``X-Lease``)."""

    lease: str | None = None


class RunLimits(BaseModel):
    """``limits`` of a run: finite numbers only (no ``1e400``, ``"inf"``, ``NaN``), no other
    field. Their ranges depend on the device (the ceilings of its HELLO_REPLY) and are
    checked by :func:`hardware.upload.check_limits`: a 422 naming the field and the range."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    u_max: float | None = Field(None, description="output clamp |u| ≤ u_max (> 0, ≤ the "
                                "apparatus's ceiling)")
    u_fault: float | None = Field(None, description="hard limit (FAULT output_limit), 0 = "
                                  "the apparatus's ceiling")
    y_min: float | None = Field(None, description="state window of y (inside the "
                                "apparatus's window)")
    y_max: float | None = None
    watchdog_ms: float | None = Field(None, description="firmware watchdog, integer "
                                      "100…1000 ms")


class RunBody(LeaseBody):
    """``POST /api/hardware/{device}/run``."""

    scenario: str
    params: dict[str, Any] | None = None
    plant: dict[str, Any] | None = None
    duration: float | None = None
    limits: RunLimits | None = None
    cascade: bool | None = None


def _svc(request: Request) -> HardwareService:
    return request.app.state.hardware


# --------------------------------------------------------------------------------------------
# who asks
# --------------------------------------------------------------------------------------------


def _enrolments(db: Database, user_id: int) -> list[tuple[int, str, str]]:
    """``(course id, course code, role in it)`` of each enrolment of the user."""
    with db.session() as s:
        rows = s.execute(select(Enrolment.course_id, Course.code, Enrolment.role)
                         .join(Course, Course.id == Enrolment.course_id)
                         .where(Enrolment.user_id == user_id).order_by(Enrolment.id)).all()
    return [(int(r[0]), str(r[1]), str(r[2])) for r in rows]


def _holder(user: CurrentUser, db: Database) -> Holder:
    courses = frozenset(c for c, _, _ in _enrolments(db, user.id))
    if user.course_id is not None:
        courses |= {user.course_id}
    return Holder(user.id, user.username, user.is_instructor, courses)


def hardware_user(user: UserDep, db: DbDep) -> Holder:
    """The logged-in user (401/403 as :func:`app.routers.auth.current_user`) as the
    hardware rules see them."""
    return _holder(user, db)


def optional_user(request: Request, db: DbDep) -> Holder | None:
    """The session's user, or None without a live session (read-only routes)."""
    token = request.cookies.get(SESSION_COOKIE)
    user = accounts.session_user(db, token) if token else None
    return None if user is None else _holder(user, db)


HolderDep = Annotated[Holder, Depends(hardware_user)]
MaybeHolderDep = Annotated[Holder | None, Depends(optional_user)]


def _error(exc: DeviceError) -> JSONResponse:
    body = {"detail": exc.message}
    if exc.code:
        body["code"] = exc.code
    return JSONResponse(body, exc.status)


def _device(svc: HardwareService, device: str) -> DeviceSession:
    return svc.get(device)


#: what a device route can answer besides 200 (documented in the OpenAPI)
DEVICE_ERRORS: dict[int | str, dict[str, Any]] = {
    404: {"description": "unknown device"},
    409: {"description": "the device is not in a state that allows this, or is yours "
                         "already as another device"},
    410: {"description": "the device's lease ended (idle or revoked) and it was closed"},
    422: {"description": "invalid field (named, with range)"},
    502: {"description": "the device did not answer as the protocol says"},
    504: {"description": "the device did not answer in time"},
}
RUN_ERRORS: dict[int | str, dict[str, Any]] = {404: {"description": "unknown run"}}


def _check_lease(svc: HardwareService, dev: DeviceSession, who: Holder,
                 body_lease: str | None, header: str | None) -> None:
    svc.check_control(dev, who, body_lease or header)


@router.get("/api/hardware/ports")
async def ports(request: Request, who: MaybeHolderDep) -> list[dict[str, Any]]:
    """Serial ports (Arduino Due marked) and the ``virtual:<plant>`` pseudo-ports; no login
    needed (``in_use`` names the device to its holder and to instructors only)."""
    # looked up at call time: a test replaces the enumeration (no serial port in CI)
    serial = await asyncio.to_thread(hw_service.list_serial_ports)
    return _svc(request).ports(who, serial)


@router.post("/api/hardware/connect",
             responses={401: {"description": "not logged in"},
                        403: {"description": "bench closed, or in use by another user"},
                        404: {"description": "not a port of this server"}})
async def connect(request: Request, body: ConnectRequest, who: HolderDep) -> JSONResponse:
    """Open a port, handshake (protocol version checked); the caller gets the lease."""
    idle = get_settings(request).hardware_lease_idle
    try:
        dev = await _svc(request).connect(body.port, body.speed, body.options, holder=who,
                                          lease_idle=idle if idle > 0 else None)
    except DeviceError as exc:
        return _error(exc)
    hello = dev.hello
    assert hello is not None
    return JSONResponse({
        "device": dev.id, "lease": dev.lease, "lease_idle": dev.lease_idle,
        "port": body.port, "path": dev.port,
        "firmware": hello.firmware, "protocol": hello.protocol_version,
        "dt_min_us": hello.dt_min_us, "dt_max_us": hello.dt_max_us,
        "controllers": [{"name": n, "id": c[0], "min_params": c[1], "max_params": c[2]}
                        for n, c in hello.controllers.items()],
        # protocol v3/v4: what the board is wired to and the limits a run can only narrow
        "apparatus": hello.apparatus, "sensors": hello.sensors,
        "polarity": "unipolar" if hello.polarity == pr.UNIPOLAR else "bipolar",
        "ceilings": clean({"u_max": hello.u_max_ceiling, "u_fault": hello.u_fault_ceiling,
                           "max_run_s": hello.max_run_s,
                           "windows": [list(w) for w in hello.windows]}),
        "watchdog_ms": {"min": hello.watchdog_min_ms, "max": hello.watchdog_max_ms},
        "virtual": dev.virtual is not None, "plant": dev.kind, "speed": dev.speed,
        "state": dev.state,
    })


def _bench_courses(db: Database, who: Holder) -> list[tuple[int, str, str]]:
    return [e for e in _enrolments(db, who.user_id) if not who.instructor or e[2] ==
            "instructor"]


def _bench_state(svc: HardwareService, db: Database, who: Holder) -> dict[str, Any]:
    out = []
    for course_id, code, _ in _bench_courses(db, who):
        b = svc.benches.get(course_id)
        entry: dict[str, Any] = {"course": code, "open": b is not None}
        if who.instructor and b is not None:
            entry.update(opened_by=b["opened_by"], opened_at=b["opened_at"])
        out.append(entry)
    return {"benches": out, "instructor": who.instructor,
            "real_devices": who.instructor or any(b["open"] for b in out)}


@router.get("/api/hardware/bench")
async def bench(request: Request, who: HolderDep, db: DbDep) -> dict[str, Any]:
    """The bench of each of your courses (open: its students may use real devices)."""
    return await asyncio.to_thread(_bench_state, _svc(request), db, who)


@router.post("/api/hardware/bench", responses={403: {"description": "not your course"}})
async def set_bench(request: Request, body: BenchRequest, user: InstructorDep,
                    db: DbDep) -> dict[str, Any]:
    """Open or close the bench of a course you teach (default: your first). Closing it
    ends its students' leases on real devices (runs stop, output 0). Kept in memory: a
    restart of the server closes every bench."""
    who = await asyncio.to_thread(_holder, user, db)
    taught = await asyncio.to_thread(_bench_courses, db, who)
    code = (body.course or (taught[0][1] if taught else "")).strip().upper()
    course = next((c for c in taught if c[1] == code), None)
    if course is None:
        raise HTTPException(403, "you are not an instructor of that course")
    svc = _svc(request)
    await svc.set_bench(course[0], body.open, user.username)
    return await asyncio.to_thread(_bench_state, svc, db, who)


def _run_for(meta: dict[str, Any], who: Holder) -> dict[str, Any]:
    """A run as ``who`` sees it: ``mine``; the owner for instructors; another user's
    device id hidden from a student (it would let them watch that device)."""
    out = dict(meta)
    owner = out.pop("owner", None)
    out["mine"] = bool(owner) and owner.get("id") == who.user_id
    if who.instructor:
        out["owner"] = owner
    elif not out["mine"]:
        out["device"] = None
    return out


@router.get("/api/hardware/runs")
async def runs(request: Request, who: HolderDep,
               limit: Annotated[int, Query(ge=1, le=1000)] = 200) -> list[dict[str, Any]]:
    """Recorded runs, newest first."""
    rows = await asyncio.to_thread(_svc(request).store.list_runs, limit)
    return [_run_for(r, who) for r in rows]


@router.get("/api/hardware/runs/{run_id}.csv", responses=RUN_ERRORS)
async def run_csv(request: Request, run_id: str, who: HolderDep) -> Response:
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


@router.get("/api/hardware/runs/{run_id}", responses=RUN_ERRORS)
async def run_detail(request: Request, run_id: str, who: HolderDep,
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
        "run": clean(_run_for(meta, who)),
        "n_samples": len(rows),
        "t": np.round(sel[:, 0] * dt, 9).tolist(),
        "signals": {**{name: sel[:, i].tolist() for i, name in enumerate(COLUMNS) if name in
                       ("y", "u", "r")},
                    **{f"y{i}": sel[:, 5 + i].tolist() for i in range(1, sel.shape[1] - 5)}},
        "flags": sel[:, 5].astype(int).tolist(),
        "signal_map": meta.get("signal_map"),
        "simulation": None,
    }
    experiment = runs_experiment(meta["scenario"])
    if experiment:  # a frequency-kind figure's experiment: what the record measured
        try:
            out["frequency_response"] = clean(await asyncio.to_thread(
                recorded_response, meta["scenario"], meta, rows[:, 0] * dt,
                {"y": rows[:, 2], "r": rows[:, 4]}))
        except Exception as exc:  # noqa: BLE001 - e.g. a run too short for one window
            out["frequency_response_error"] = str(exc)
    # an experiment figure: the lecture's identification run on the record itself
    try:
        identified = await asyncio.to_thread(
            recorded_identification, meta["scenario"], meta, rows[:, 0] * dt,
            np.column_stack([rows[:, 2], rows[:, 6:]]) if len(rows) else np.zeros((0, 1)),
            rows[:, 3])
        if identified is not None:
            out["identified"] = clean(identified)
    except Exception as exc:  # noqa: BLE001 - the recording is still worth returning
        out["identification_error"] = str(exc)
    if simulate:
        pool = request.app.state.pool
        try:
            out["simulation"] = await pool.run(meta["scenario"], meta.get("params"),
                                               meta.get("plant"), meta.get("duration"),
                                               max_points, experiment=experiment)
        except Exception as exc:  # noqa: BLE001 - the recording is still worth returning
            out["simulation_error"] = str(exc)
    return JSONResponse(out)


def _describe(dev: DeviceSession, who: Holder) -> dict[str, Any]:
    h = dev.holder
    out = {**dev.describe(), "yours": h is not None and h.user_id == who.user_id}
    if who.instructor:
        out["holder"] = None if h is None else {"username": h.username,
                                                "instructor": h.instructor}
    return clean(out)


@router.post("/api/hardware/estop", responses={404: {"description": "nothing on that port"}})
async def estop_port(request: Request, body: PortEstop, who: HolderDep) -> JSONResponse:
    """Emergency stop of whatever device is connected on a port (for those who see the
    port in use but not its device id): any logged-in user, no lease."""
    try:
        dev = _svc(request).by_port(body.port)
        await dev.estop()
    except DeviceError as exc:
        return _error(exc)
    return JSONResponse({"port": body.port, "state": dev.state})


@router.get("/api/hardware/{device}", responses=DEVICE_ERRORS)
async def device_state(request: Request, device: str, who: HolderDep) -> JSONResponse:
    """State (in words, ja/en), current run, faults, link counters."""
    try:
        return JSONResponse(_describe(_device(_svc(request), device), who))
    except DeviceError as exc:
        return _error(exc)


@router.post("/api/hardware/{device}/run", responses=DEVICE_ERRORS)
async def run(request: Request, device: str, body: RunBody, who: HolderDep,
              x_lease: Annotated[str | None, Header()] = None) -> JSONResponse:
    """Upload the scenario's controller, reference and limits; ARM; START."""
    svc = _svc(request)
    try:
        dev = _device(svc, device)
        _check_lease(svc, dev, who, body.lease, x_lease)
        if dev.hello is None:
            raise DeviceError(409, "device not ready")
        try:
            upload = build_upload(body.scenario, body.params, body.plant, body.duration,
                                  dev.hello, virtual_kind=dev.kind, virtual_realism=dev.realism,
                                  cascade=body.cascade,
                                  limits=body.limits.model_dump(exclude_none=True)
                                  if body.limits is not None else None)
        except KeyError:
            return JSONResponse({"detail": f"unknown scenario {body.scenario!r}"}, 404)
        except ParamError as exc:
            return JSONResponse({"detail": exc.errors}, 422)
        except LimitError as exc:  # one entry per bad field, as every 422 of the app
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


async def _control(request: Request, device: str, who: Holder, body: LeaseBody | None,
                   x_lease: str | None, action: str, need_lease: bool = True) -> JSONResponse:
    svc = _svc(request)
    try:
        dev = _device(svc, device)
        if need_lease:
            _check_lease(svc, dev, who, body.lease if body else None, x_lease)
        await getattr(dev, action)()
    except DeviceError as exc:
        return _error(exc)
    return JSONResponse(_describe(dev, who))


@router.post("/api/hardware/{device}/stop", responses=DEVICE_ERRORS)
async def stop(request: Request, device: str, who: HolderDep,
               body: Annotated[LeaseBody | None, Body()] = None,
               x_lease: Annotated[str | None, Header()] = None) -> JSONResponse:
    """STOP the run (output 0, DISARMED)."""
    return await _control(request, device, who, body, x_lease, "stop")


@router.post("/api/hardware/{device}/estop", responses=DEVICE_ERRORS)
async def estop(request: Request, device: str, who: HolderDep) -> JSONResponse:
    """Emergency stop: any logged-in user, no lease; the firmware zeroes the output and
    latches. The session and CSRF token are required all the same: a cross-site form
    must not be able to stop (or probe) a run."""
    return await _control(request, device, who, None, None, "estop", need_lease=False)


@router.post("/api/hardware/{device}/arm", responses=DEVICE_ERRORS)
async def arm(request: Request, device: str, who: HolderDep,
              body: Annotated[LeaseBody | None, Body()] = None,
              x_lease: Annotated[str | None, Header()] = None) -> JSONResponse:
    """Re-arm after an e-stop or a fault (ARMED; a run then starts it)."""
    return await _control(request, device, who, body, x_lease, "arm")


@router.post("/api/hardware/{device}/disconnect", responses=DEVICE_ERRORS)
async def disconnect(request: Request, device: str, who: HolderDep,
                     body: Annotated[LeaseBody | None, Body()] = None,
                     x_lease: Annotated[str | None, Header()] = None) -> JSONResponse:
    """Stop any run, close the port (and the virtual device); the lease ends."""
    svc = _svc(request)
    try:
        dev = _device(svc, device)
        _check_lease(svc, dev, who, body.lease if body else None, x_lease)
        await svc.disconnect(device)
    except DeviceError as exc:
        return _error(exc)
    return JSONResponse({"device": device, "state": "closed"})


@router.post("/api/hardware/{device}/revoke",
             responses={**DEVICE_ERRORS, 403: {"description": "instructors"}})
async def revoke(request: Request, device: str, user: InstructorDep) -> JSONResponse:
    """End anyone's lease (instructors): any run stops (output 0, the run ends
    ``aborted``/``revoked``), the port and the virtual device close."""
    svc = _svc(request)
    try:
        _device(svc, device)
        await svc.end_lease(device, "revoked")
    except DeviceError as exc:
        return _error(exc)
    return JSONResponse({"device": device, "state": "closed", "reason": "revoked"})


def _same_origin(ws: WebSocket) -> bool:
    """A browser's handshake from another site (cross-site WebSocket hijacking) is
    refused: its ``Origin`` must be this host."""
    if ws.headers.get("sec-fetch-site", "") == "cross-site":
        return False
    origin = ws.headers.get("origin")
    if origin is None:  # not a browser (scripts, the tests)
        return True
    return origin != "null" and urlsplit(origin).netloc.lower() == \
        ws.headers.get("host", "").lower()


def _ws_user(ws: WebSocket) -> CurrentUser | None:
    token = ws.cookies.get(SESSION_COOKIE)
    return accounts.session_user(ws.app.state.db, token) if token else None


@router.websocket("/ws/hardware/{device}")
async def watch(ws: WebSocket, device: str) -> None:
    """Telemetry (batched, ≤ 50 messages/s), state, fault, run_end and lease_end
    messages; for logged-in users (closed with 4401 otherwise, 4403 cross-site)."""
    svc: HardwareService = ws.app.state.hardware
    user = await asyncio.to_thread(_ws_user, ws)
    await ws.accept()
    if not _same_origin(ws):
        await ws.send_json({"type": "error", "detail": "cross-site request refused"})
        await ws.close(code=4403)
        return
    if user is None:
        await ws.send_json({"type": "error", "detail": "not logged in", "status": 401})
        await ws.close(code=4401)
        return
    dev = svc.devices.get(device)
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
