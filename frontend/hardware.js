// Hardware page: connect a device (Arduino Due or virtual:cart|rc|tank), run a lecture
// scenario on its firmware, watch the telemetry live, e-stop, and compare each recorded
// run with the simulation of the same scenario. Contract: docs/hardware-api.md. Only for
// logged-in users (writes carry the CSRF token); a real port needs an instructor or an open
// bench, which an instructor opens or closes here.
import { t, tr } from "./i18n.js";
import { h, fmt, fetchJSON, setupLang } from "./common.js";
import { csrfToken, fetchMe, renderUserBox } from "./auth.js";
import { makeControl } from "./controls.js";
import { LivePlot } from "./hardware-live.js";
import { RunsView, reasonWord } from "./hardware-runs.js";
import { plotlyText } from "./lab/tex.js";

const LEASE_KEY = "controlLab.hwLease";
const MAX_DEFAULT_DURATION = 60;
const ACTIVE = ["armed", "running"]; // device states after a (re-)arm
const PHONE = "(max-width: 760px)";   // as hardware.css

const $ = (id) => document.getElementById(id);

const state = {
  ports: [],
  device: null,        // connect answer (or, watching, the device object)
  lease: null,         // null: watching only
  dev: null,           // last device object (GET /api/hardware/{device} / ws state)
  faultsBefore: -Infinity, // server time of the last fault before the latest (re-)arm
  ws: null,
  wsDevice: null,
  scenarios: null,     // /api/scenarios
  details: new Map(),  // id → Promise<detail>
  scenario: null,      // detail of the picked scenario
  controls: [],
  refused: new Map(),  // scenario id → reason (422) on this device
  run: null,           // {run, dt, ...} of the run the telemetry belongs to
  samples: 0,
  gaps: 0,
  nextSeq: null,
  lastU: null,
  busy: false,
  live: null,
  runs: null,
  user: null,          // the logged-in user (null: the page only says "log in")
  bench: null,         // GET /api/hardware/bench
};

// ---------------------------------------------------------------- helpers

/**
 * What a device runs for a scenario: its detail, or for a frequency-kind figure with an
 * experiment (fig. 4.16's sine sweep) the experiment's params, signals and duration over it
 * (kind "time"; `figure` keeps the figure's own detail).
 */
function deviceDetail(d) {
  if (!d || d.kind === "time" || !d.experiment) return d;
  return { ...d, ...d.experiment, kind: "time", figure: d };
}

function scenarioDetail(id) {
  if (!state.details.has(id)) {
    const p = fetchJSON(`/api/scenarios/${encodeURIComponent(id)}`).then(deviceDetail);
    p.catch(() => state.details.delete(id));
    state.details.set(id, p);
  }
  return state.details.get(id);
}

function errDetail(e) {
  const d = e && e.body && e.body.detail;
  if (d === undefined || d === null) return e ? e.message : "";
  return d;
}

function detailText(d) {
  if (typeof d === "string") return d;
  if (Array.isArray(d)) return d.map((x) => (x && typeof x === "object" ? (x.msg || JSON.stringify(x)) : String(x))).join("; ");
  return JSON.stringify(d);
}

async function api(path, { method = "POST", body, lease = false } = {}) {
  const headers = { "Content-Type": "application/json" };
  if (method !== "GET") headers["X-CSRF-Token"] = csrfToken();
  if (lease && state.lease) headers["X-Lease"] = state.lease;
  return fetchJSON(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
}

/** An API refusal in the page's language where the server names it (`code`), else its
 * detail; a lost session shows the login box. */
function refusal(e) {
  if (e && e.status === 401) showLoginNeeded();
  const code = e && e.body && e.body.code;
  if (code) return t(`hw.err.${code}`);
  if (e && e.status === 401) return t("hw.login.title");
  return detailText(errDetail(e));
}

function showLoginNeeded() {
  $("login-needed").hidden = false;
}

function showBox(id, content) {
  const box = $(id);
  if (content === null || content === undefined || content === "") { box.hidden = true; box.replaceChildren(); return; }
  box.replaceChildren(...(Array.isArray(content) ? content : [content]));
  box.hidden = false;
}

function figName(id) {
  return /^fig/.test(id) ? t("figure", { id: id.slice(3) }) : id;
}

function portLabel(p) {
  if (p.kind === "virtual") return `${p.port} — ${t("hw.virtual")}: ${tr(p.description)}`;
  const tag = p.kind === "arduino_due_native" ? ` — ${t("hw.kind.due")}`
    : p.kind === "arduino_due_programming" ? ` — ${t("hw.kind.dueProg")}` : "";
  const desc = p.description && p.description !== "n/a" ? ` (${p.description})` : "";
  return `${p.port}${desc}${tag}`;
}

// ---------------------------------------------------------------- ports

async function loadPorts() {
  try {
    state.ports = await fetchJSON("/api/hardware/ports");
  } catch (e) {
    showBox("conn-error", `${t("hw.ports.error")} (${e.message})`);
    return;
  }
  renderPorts();
}

function renderPorts() {
  const sel = $("port-select");
  const keep = sel.value || (state.device && state.device.port);
  sel.replaceChildren();
  const real = state.ports.filter((p) => p.kind !== "virtual");
  const virt = state.ports.filter((p) => p.kind === "virtual");
  const group = (label, items) => {
    if (!items.length) return;
    const g = h("optgroup", { label });
    for (const p of items) {
      g.append(h("option", { value: p.port, "data-kind": p.kind, "data-in-use": p.in_use || "" },
        portLabel(p) + (p.in_use ? ` [${t("hw.inUse")}]` : "")));
    }
    sel.append(g);
  };
  // the recommended Due first, then the other real ports, then the virtual devices
  real.sort((a, b) => Number(!!b.recommended) - Number(!!a.recommended));
  group(t("hw.ports.real"), real);
  group(t("hw.ports.virtual"), virt);
  if (!real.length) sel.prepend(h("option", { disabled: true, value: "" }, t("hw.ports.noReal")));
  const pick = state.ports.find((p) => p.port === keep) || real.find((p) => p.recommended) || virt[0] || real[0];
  if (pick) sel.value = pick.port;
  renderPortNote();
}

function selectedPort() {
  return state.ports.find((p) => p.port === $("port-select").value) || null;
}

function renderPortNote() {
  const p = selectedPort();
  const note = [];
  if (p) {
    if (p.note) note.push(tr(p.note));
    if (p.kind === "arduino_due_programming") note.push(t("hw.kind.dueProgNote"));
    // in_use: the device id for its holder and instructors, `true` for everyone else
    if (p.in_use === true) note.push(t("hw.inUseOther"));
    else if (p.in_use && !(state.device && state.device.device === p.in_use)) note.push(t("hw.inUseNote", { device: p.in_use }));
  }
  $("port-note").textContent = note.join(" ");
  $("speed-row").hidden = !(p && p.kind === "virtual");
  if (state.live) paintDevice(); // the e-stop of a port in use by another user
}

// ---------------------------------------------------------------- bench

async function loadBench() {
  try { state.bench = await api("/api/hardware/bench", { method: "GET" }); } catch (_) { state.bench = null; }
  renderBench();
}

function renderBench() {
  const b = state.bench;
  const first = b && b.benches && b.benches[0];
  $("bench").hidden = !first;
  if (!first) return;
  $("bench").dataset.open = first.open ? "1" : "";
  const btn = $("bench-toggle");
  btn.hidden = !b.instructor;
  if (b.instructor) {
    $("bench-state").textContent = `${t("hw.bench.label", { course: first.course })}: ${t(first.open ? "hw.bench.open" : "hw.bench.closed")}`;
    btn.textContent = t(first.open ? "hw.bench.closeBtn" : "hw.bench.openBtn");
  } else {
    $("bench-state").textContent = t(b.real_devices ? "hw.bench.studentOpen" : "hw.bench.studentClosed");
  }
}

async function toggleBench() {
  const first = state.bench && state.bench.benches[0];
  if (!first) return;
  try {
    state.bench = await api("/api/hardware/bench", { body: { open: !first.open, course: first.course } });
  } catch (e) {
    showBox("conn-error", [h("strong", {}, `${t("hw.bench.error")} (${e.status || ""}): `), refusal(e)]);
  }
  renderBench();
  loadPorts();
}

// ---------------------------------------------------------------- connect

async function connect() {
  showBox("conn-error", null);
  setBusy(true);
  await loadPorts(); // fresh in_use
  const p = selectedPort();
  if (!p) { setBusy(false); return; }
  if (p.in_use === true) { // another user's: nothing to watch (its id is theirs)
    showBox("conn-error", t("hw.err.in_use"));
    setBusy(false);
    return;
  }
  if (p.in_use) {
    // another client holds it: watch only (connect would answer 409)
    try { await watch(p.in_use, p); } finally { setBusy(false); }
    return;
  }
  try {
    const body = { port: p.port };
    if (p.kind === "virtual") body.speed = Number($("speed").value) || 1;
    const res = await api("/api/hardware/connect", { body });
    state.lease = res.lease;
    try { sessionStorage.setItem(LEASE_KEY, JSON.stringify({ device: res.device, lease: res.lease, port: res.port })); } catch (_) { /* ignore */ }
    await attach(res, p);
  } catch (e) {
    const d = errDetail(e);
    const m = e.status === 409 && /device ([0-9a-f]+)/.exec(String(d));
    if (m) {
      // somebody else controls it: watch only
      await watch(m[1], p);
    } else {
      showBox("conn-error", [h("strong", {}, `${t("hw.connect.error")} (${e.status || ""}): `), refusal(e)]);
    }
  } finally {
    setBusy(false);
    loadPorts();
  }
}

async function watch(deviceId, port) {
  let dev;
  try {
    dev = await fetchJSON(`/api/hardware/${deviceId}`);
  } catch (e) {
    showBox("conn-error", [h("strong", {}, `${t("hw.connect.error")} (${e.status || ""}): `), refusal(e)]);
    return;
  }
  state.lease = null;
  await attach({ device: dev.device, port: dev.port, firmware: dev.firmware, virtual: dev.virtual, plant: dev.plant, controllers: null }, port);
  takeDevice(dev);
  paintDevice();
}

async function attach(info, port) {
  state.device = info;
  state.refused.clear();
  state.portInfo = port || state.ports.find((p) => p.port === info.port) || null;
  $("device-info").hidden = false;
  $("firmware").textContent = `${info.firmware || "—"}${info.protocol ? ` (${t("hw.protocol")} v${info.protocol})` : ""}`;
  $("controllers").textContent = info.controllers ? info.controllers.map((c) => c.name).join(", ") : t("hw.controllers.unknown");
  $("dt-range").textContent = info.dt_min_us ? `${fmt(info.dt_min_us / 1000)} – ${fmt(info.dt_max_us / 1000)} ms` : "—";
  $("device-name").textContent = `${info.port}${info.virtual ? ` (${t("hw.virtual")})` : ""} · ${info.device}`;
  openSocket(info.device);
  await fillScenarios();
  paintDevice();
}

function detach() {
  if (state.ws) { state.ws.onclose = null; state.ws.close(); }
  state.ws = null;
  state.device = null;
  state.lease = null;
  state.dev = null;
  state.faultsBefore = -Infinity;
  try { sessionStorage.removeItem(LEASE_KEY); } catch (_) { /* ignore */ }
  $("device-info").hidden = true;
  $("device-name").textContent = "";
  $("scenario-select").disabled = true;
  paintDevice();
}

async function disconnect() {
  if (!state.device) return;
  setBusy(true);
  try {
    if (state.lease) await api(`/api/hardware/${state.device.device}/disconnect`, { lease: true, body: {} });
  } catch (e) {
    if (e.status !== 404 && e.status !== 410) showBox("conn-error", `${t("hw.disconnect.error")}: ${refusal(e)}`);
  } finally {
    setBusy(false);
    detach();
    loadPorts();
  }
}

async function resume() {
  let saved = null;
  try { saved = JSON.parse(sessionStorage.getItem(LEASE_KEY) || "null"); } catch (_) { saved = null; }
  if (!saved) return;
  const port = state.ports.find((p) => p.in_use === saved.device);
  if (!port) { try { sessionStorage.removeItem(LEASE_KEY); } catch (_) { /* ignore */ } return; }
  $("port-select").value = port.port;
  await watch(saved.device, port);
  state.lease = saved.lease; // ours again: the lease survives a reload of the page
  paintDevice();
}

// ---------------------------------------------------------------- websocket

function openSocket(deviceId) {
  if (state.ws) { state.ws.onclose = null; state.ws.close(); }
  const proto = location.protocol === "https:" ? "wss" : "ws";
  const ws = new WebSocket(`${proto}://${location.host}/ws/hardware/${deviceId}`);
  state.ws = ws;
  state.wsDevice = deviceId;
  ws.onmessage = (ev) => {
    let msg;
    try { msg = JSON.parse(ev.data); } catch (_) { return; }
    onMessage(msg);
  };
  ws.onclose = () => {
    if (state.ws !== ws || !state.device) return;
    // reconnect while the device is ours to watch (server restart, slow client dropped)
    setTimeout(() => { if (state.device && state.device.device === deviceId && state.ws === ws) openSocket(deviceId); }, 1000);
  };
}

function onMessage(msg) {
  switch (msg.type) {
    case "telemetry": onTelemetry(msg); break;
    case "state": takeDevice(msg); paintDevice(); break;
    case "fault": addFault(msg); break;
    case "run_end": onRunEnd(msg); break;
    case "lease_end": // expired, revoked or the bench closed: the device closes next
      showBox("conn-error", tr(msg.message));
      detach();
      loadPorts();
      break;
    case "error":
      if (msg.status === 401) showLoginNeeded();
      showBox("conn-error", msg.status === 401 ? t("hw.login.title") : detailText(msg.detail));
      detach();
      break;
    default: break;
  }
}

/** Labels and units of the device signals: the run's signal map (the server's: y, y1, … are
 * the measured signals by their scenario names), else the scenario's output/input. */
function deviceLabels(scn, cascade, signalMap) {
  const map = signalMap ? { ...signalMap }
    : { y: scn.output_signal || "y", r: scn.reference_signal || "r", u: cascade ? "u" : (scn.input_signal || "u") };
  const info = new Map((scn.signal_info || []).map((s) => [s.name, s]));
  const labels = {}; const units = {};
  for (const [k, name] of Object.entries(map)) {
    const s = info.get(name);
    labels[k] = plotlyText(s ? tr(s.label) : name); // r_0 → r₀, as the scenario page's plots
    units[k] = s ? s.unit : "";
  }
  const extra = Object.keys(map).filter((k) => /^y\d+$/.test(k)).sort();
  return { labels, units, extra };
}

/** The telemetry of run runId starts: fresh plot and counters (once per run). */
function ensureRun(runId, info) {
  if (state.run && state.run.run === runId) return state.run.ready;
  const r = { run: runId, ...info, ended: false, queue: [], isReady: false };
  state.run = r;
  state.samples = 0;
  state.gaps = 0;
  state.nextSeq = null;
  state.lastU = null;
  paintCounters();
  r.ready = (async () => {
    let lab = { labels: { y: "y", r: "r", u: "u" }, units: { y: "", u: "" } };
    if (r.scenario) {
      try {
        const scn = await scenarioDetail(r.scenario);
        lab = deviceLabels(scn, r.cascade, r.signal_map);
        if (!r.dt) r.dt = scn.dt;
        if (!r.duration) r.duration = r.n_samples ? (r.n_samples - 1) * r.dt : scn.duration;
      } catch (_) { /* plain labels */ }
    }
    if (state.run !== r) return;
    await state.live.reset({ dt: r.dt || 0.001, duration: r.duration || 20, ...lab });
    $("live-info").textContent = `${r.scenario ? figName(r.scenario) : ""} · ${t("hw.live.window")}`;
    r.isReady = true;
    const q = r.queue;
    r.queue = [];
    for (const m of q) consume(m);
  })();
  return r.ready;
}

function runContext(runId) {
  if (state.expecting) return { ...state.expecting };
  const cur = state.dev && state.dev.run && state.dev.run.run === runId ? state.dev.run : null;
  if (cur) return { scenario: cur.scenario, n_samples: cur.n_target, signal_map: cur.signal_map };
  return { scenario: state.scenario ? state.scenario.id : null };
}

function onTelemetry(msg) {
  if (!state.run || state.run.run !== msg.run) {
    ensureRun(msg.run, { ...runContext(msg.run), signal_map: msg.signal_map || undefined });
  }
  if (!state.run.isReady) { state.run.queue.push(msg); return; }
  consume(msg);
}

function consume(msg) {
  if (state.nextSeq !== null && msg.seq_first !== state.nextSeq) state.gaps += 1;
  state.nextSeq = msg.seq_first + msg.n;
  state.samples += msg.n;
  if (msg.signals.u.length) state.lastU = msg.signals.u[msg.signals.u.length - 1];
  state.live.push(msg);
  paintCountersSoon();
}

let countersFrame = 0;
function paintCountersSoon() {
  if (!countersFrame) countersFrame = requestAnimationFrame(() => { countersFrame = 0; paintCounters(); });
}

function paintCounters() {
  $("samples-received").textContent = String(state.samples);
  $("samples-received").dataset.value = String(state.samples);
  const gaps = $("seq-gaps");
  gaps.textContent = String(state.gaps);
  gaps.dataset.value = String(state.gaps);
  gaps.classList.toggle("bad", state.gaps > 0);
  const running = state.dev && state.dev.state === "running";
  const out = $("output-now");
  // the firmware's output is 0 in every state but RUNNING
  const u = running ? state.lastU : (state.device ? 0 : null);
  const unit = state.live && state.live.units ? state.live.units.u : "";
  out.textContent = u === null || u === undefined ? "—" : `${fmt(u)}${unit ? ` ${unit}` : ""}`;
  out.dataset.value = u === null || u === undefined ? "" : String(u);
  if (state.runs) state.runs.paintLive();
}

/** Samples of run runId received so far, while it is this page's (or the device's) run. */
function liveSamples(runId) {
  if (state.run && state.run.run === runId) return state.samples;
  const cur = state.dev && state.dev.run;
  return cur && cur.run === runId ? cur.samples : null;
}

async function onRunEnd(msg) {
  const mine = state.run && state.run.run === msg.run;
  if (mine && !state.run.ended) {
    state.run.ended = true;
    await state.run.ready;
    const key = msg.reason === "estop" ? "hw.mark.estop" : msg.status === "completed" ? "hw.mark.end" : "hw.mark.stop";
    await state.live.end(key, state.run.dt || 0.001);
    $("live-info").textContent = `${figName(state.run.scenario)} · ${t(`hw.runStatus.${msg.status}`)}${msg.reason && msg.reason !== msg.status ? ` (${reasonWord(msg.reason)})` : ""}`;
  }
  state.lastU = 0;
  paintCounters();
  await state.runs.refresh();
  if (mine && msg.samples > 0) await state.runs.open(msg.run).catch(() => {});
}

// ---------------------------------------------------------------- device state

/**
 * Take a device object (a state message or an answer). Armed or running again after a
 * fault or an e-stop: the faults listed so far belong to the runs before (their records
 * keep them), so the fault box forgets them; a fault of this run shows again.
 */
function takeDevice(dev) {
  const was = state.dev ? state.dev.state : null;
  if (ACTIVE.includes(dev.state) && !ACTIVE.includes(was)) {
    const times = (dev.faults || []).map((f) => f.time).filter((x) => typeof x === "number");
    state.faultsBefore = Math.max(state.faultsBefore, ...times);
  }
  state.dev = dev;
}

function addFault(msg) {
  if (!state.dev) return;
  // a fault message has no server time: it is newer than every listed fault
  state.dev.faults = [...(state.dev.faults || []), msg].slice(-10);
  paintFaults();
}

function currentFaults() {
  const all = (state.dev && state.dev.faults) || [];
  return all.filter((f) => typeof f.time !== "number" || f.time > state.faultsBefore);
}

function paintFaults() {
  const faults = currentFaults();
  const box = $("fault");
  if (!faults.length) { box.hidden = true; box.replaceChildren(); delete box.dataset.code; return; }
  // the code in words (the message); the code itself only when there are no words for it
  const items = faults.slice(-4).reverse().map((f, i) => h("li", { class: i === 0 ? "latest" : "", "data-code": f.code },
    h("strong", {}, f.message ? tr(f.message) : reasonWord(`fault:${f.code}`)),
    typeof f.sample === "number" ? h("span", { class: "muted small" }, ` (${t("hw.fault.sample", { n: f.sample })})`) : null));
  box.replaceChildren(h("div", { class: "fault-title" }, t("hw.fault.heading")), h("ul", {}, ...items));
  box.dataset.code = faults[faults.length - 1].code;
  box.hidden = false;
}

function paintDevice() {
  const el = $("device-state");
  const dev = state.dev;
  const s = dev ? dev.state : state.device ? "connecting" : "none";
  el.dataset.state = s;
  el.className = `hw-state hw-state-${s}`;
  el.textContent = dev && dev.state_words ? tr(dev.state_words) : state.device ? t("hw.state.connecting") : t("hw.state.none");
  const connected = !!state.device;
  const ours = connected && !!state.lease;
  const busy = state.busy;
  const port = selectedPort();
  const othersPort = !connected && !!state.user && !!port && port.in_use === true;
  $("connect").disabled = connected || busy || !state.user;
  $("port-select").disabled = connected || busy;
  $("speed").disabled = connected || busy;
  $("disconnect").disabled = !connected || busy;
  $("disconnect").textContent = ours || !connected ? t("hw.disconnect") : t("hw.unwatch");
  // another user's port: its e-stop too (by port: its device id is not ours to know)
  $("estop").disabled = othersPort ? false : !connected || ["closed", "lost"].includes(s);
  const startable = ours && !busy && ["disarmed", "armed", "fault"].includes(s) && !!state.scenario;
  $("start").disabled = !startable;
  $("stop").disabled = !ours || busy || s !== "running";
  $("rearm").disabled = !ours || busy || !["estopped", "fault"].includes(s);
  $("rearm-hint").hidden = s !== "estopped";
  $("scenario-select").disabled = !ours || s === "running";
  for (const c of state.controls) { if (c.input) c.input.disabled = !ours; if (c.slider) c.slider.disabled = !ours; }
  document.body.classList.toggle("hw-estopped", s === "estopped");
  document.body.classList.toggle("hw-running", s === "running");
  const instructor = !!(state.user && state.user.role === "instructor");
  const warn = connected && !ours ? [h("strong", {}, t("hw.watching.title")), " ", t("hw.watching.text", { device: state.device.device }),
    instructor && !(state.dev && state.dev.yours) ? h("button", { type: "button", class: "small-btn hw-revoke", "data-testid": "revoke", onclick: revoke }, t("hw.revoke")) : null] : null;
  showBox("watch-warning", warn);
  paintFaults();
  paintCounters();
}

function setBusy(b) {
  state.busy = b;
  paintDevice();
}

// ---------------------------------------------------------------- scenarios and parameters

/** Whether the connected device runs scenario `s` (at its default parameters): the
 * server's `hardware` field of the scenario list (hardware/upload.py) — a virtual device
 * by its port, a real one by the firmware this app ships. */
function deviceRuns(s) {
  const hw = s.hardware || {};
  const port = state.portInfo;
  const name = state.device ? state.device.port : port && port.port;
  const virtual = port ? port.kind === "virtual" : !!(state.device && state.device.virtual);
  return virtual ? (hw.virtual || []).includes(name) : !!hw.runnable;
}

async function fillScenarios() {
  if (!state.scenarios) {
    try { state.scenarios = await fetchJSON("/api/scenarios"); } catch (e) { showBox("run-error", `${t("error.load")} (${e.message})`); return; }
  }
  const port = state.portInfo;
  const list = state.scenarios.filter(deviceRuns);
  const sel = $("scenario-select");
  const keep = state.scenario ? state.scenario.id : (port && port.scenario) || null;
  sel.replaceChildren(...list.map((s) => h("option", { value: s.id, "data-refused": state.refused.has(s.id) ? "1" : null },
    `${figName(s.id)} ${tr(s.title)}${state.refused.has(s.id) ? ` — ${t("hw.scenario.refused")}` : ""}`)));
  if (list.some((s) => s.id === keep)) sel.value = keep;
  if (!list.length) { $("scenario-note").textContent = t("hw.scenario.none"); return; }
  await pickScenario(sel.value);
}

async function pickScenario(id) {
  let d;
  try { d = await scenarioDetail(id); } catch (e) { showBox("run-error", `${t("error.load")} (${e.message})`); return; }
  state.scenario = d;
  const box = $("params");
  state.controls = (d.params || []).map((spec) => makeControl(spec, "params", () => {}));
  box.replaceChildren(...state.controls.map((c) => c.el));
  const dur = $("duration");
  const max = d.max_duration || d.duration;
  dur.max = String(max);
  dur.value = String(Math.min(d.duration, MAX_DEFAULT_DURATION));
  $("duration-hint").textContent = durationHint(d);
  paintScenarioNote();
  paintScenarioLinks();
  showBox("run-error", null);
  paintDevice();
}

/** The duration's hint: the lecture figure's (or, for an experiment the lecture does not
 * run, the experiment's default) and the longest run allowed. */
function durationHint(d) {
  const vars = { lecture: fmt(d.duration, 4, true), max: fmt(d.max_duration || d.duration, 4, true) };
  return t(d.figure ? "hw.duration.hintExperiment" : "hw.duration.hint", vars);
}

function paintScenarioNote() {
  const d = state.scenario;
  if (!d) return;
  const why = state.refused.get(d.id);
  const desc = tr(d.description);
  $("scenario-note").textContent = why ? `${t("hw.scenario.refusedWhy")}: ${why}`
    : desc.length > 150 ? `${desc.slice(0, 150)}…` : desc;
  $("scenario-note").title = why ? "" : desc;
  $("scenario-note").classList.toggle("param-error", !!why);
}

/** Links from the picked scenario to its simulation and to its chapter's exercises. */
function paintScenarioLinks() {
  const d = state.scenario;
  $("scenario-links").hidden = !d;
  if (!d) return;
  const sim = $("open-scenario");
  sim.href = `scenario.html?id=${encodeURIComponent(d.id)}`;
  sim.textContent = t("hw.link.scenario", { fig: figName(d.id) });
  const ex = $("open-exercises");
  // a paper's scenarios (parallel-…, smc-…) have no chapter: their paper's exercises
  const paper = typeof d.chapter === "number" ? null : (/^(parallel|smc)-/.exec(d.id) || [])[1];
  ex.hidden = typeof d.chapter !== "number" && !paper;
  ex.href = paper ? `exercises.html?paper=${paper}&from=${encodeURIComponent(d.id)}#paper-${paper}`
    : `exercises.html?chapter=${d.chapter}&from=${encodeURIComponent(d.id)}`;
  ex.textContent = paper ? t("hw.link.paperExercises") : t("hw.link.exercises", { n: d.chapter });
}

function controlFor(loc, field) {
  const name = field ?? (Array.isArray(loc) ? loc[loc.length - 1] : null);
  return state.controls.find((c) => c.name === name) || null;
}

function showRunError(status, detail) {
  for (const c of state.controls) c.setError(null);
  const general = [];
  for (const d of Array.isArray(detail) ? detail : [detail]) {
    if (d && typeof d === "object") {
      const ctl = controlFor(d.loc, d.field);
      const a = d.allowed || {};
      const range = a.min !== undefined && a.max !== undefined ? ` (${fmt(a.min, 4, true)} – ${fmt(a.max, 4, true)})` : "";
      if (ctl) ctl.setError(`${d.msg || ""}${range}`);
      else general.push(`${d.msg || JSON.stringify(d)}${range}`);
    } else general.push(String(d));
  }
  if (!general.length) general.push(t("hw.run.badParams"));
  showBox("run-error", [h("strong", {}, `${t("hw.run.refused")} (${status}): `), ...general.map((g) => h("div", {}, g))]);
}

// ---------------------------------------------------------------- run control

async function start() {
  if (!state.device || !state.scenario || !state.lease) return;
  const dur = Number($("duration").value);
  if (!Number.isFinite(dur) || dur <= 0) { showRunError(422, t("hw.duration.bad")); return; }
  const params = {};
  let bad = false;
  for (const c of state.controls) {
    if (!c.err.hidden) bad = true;
    if (c.isChanged()) params[c.name] = c.value;
  }
  if (bad) { showRunError(422, t("hw.run.badParams")); return; }
  showBox("run-error", null);
  setBusy(true);
  const scenario = state.scenario.id;
  state.expecting = { scenario, duration: dur };
  try {
    const res = await api(`/api/hardware/${state.device.device}/run`, { lease: true, body: { scenario, params, duration: dur } });
    state.refused.delete(scenario);
    // on a phone the live plot is below the parameters: bring it under the e-stop bar
    if (matchMedia(PHONE).matches) $("live-panel").scrollIntoView({ block: "start" });
    state.runs.refresh(); // the new run is listed (running) at once
    const had = state.run && state.run.run === res.run; // its telemetry came first
    await ensureRun(res.run, { scenario, duration: dur, dt: res.dt, cascade: res.cascade, n_samples: res.n_samples,
      signal_map: res.signal_map });
    if (had && res.cascade) {
      state.run.cascade = res.cascade;
      const scn = await scenarioDetail(scenario);
      state.live.relabel(deviceLabels(scn, res.cascade, res.signal_map).labels);
    }
  } catch (e) {
    const d = errDetail(e);
    if (e.status === 422 && typeof d === "string") {
      state.refused.set(scenario, d);
      const opt = $("scenario-select").querySelector(`option[value="${CSS.escape(scenario)}"]`);
      if (opt && !opt.dataset.refused) { opt.dataset.refused = "1"; opt.textContent += ` — ${t("hw.scenario.refused")}`; }
      paintScenarioNote();
    }
    if (e.status === 403) state.lease = null;
    if (e.status === 410) { showBox("conn-error", refusal(e)); detach(); loadPorts(); return; }
    showRunError(e.status || "", e.body && e.body.code ? refusal(e) : d);
  } finally {
    state.expecting = null;
    setBusy(false);
  }
}

async function control(action) {
  if (!state.device) return;
  setBusy(true);
  try {
    takeDevice(await api(`/api/hardware/${state.device.device}/${action}`, { lease: action !== "estop", body: action === "estop" ? undefined : {} }));
    showBox("run-error", null);
  } catch (e) {
    showBox("run-error", [h("strong", {}, `${t(`hw.${action}.error`)} (${e.status || ""}): `), refusal(e)]);
    if (e.status === 410) { detach(); loadPorts(); }
  } finally {
    setBusy(false);
  }
}

/** Instructors: end the lease of the device watched (its run stops, output 0). */
async function revoke() {
  if (!state.device) return;
  try {
    await api(`/api/hardware/${state.device.device}/revoke`);
  } catch (e) {
    showBox("conn-error", [h("strong", {}, `${t("hw.revoke.error")} (${e.status || ""}): `), refusal(e)]);
  }
}

function estop() {
  const port = selectedPort();
  if (!state.device && !(port && port.in_use === true)) return;
  // no busy gate: the e-stop goes out whatever else is pending
  const btn = $("estop");
  btn.classList.add("pressed");
  const sent = state.device ? api(`/api/hardware/${state.device.device}/estop`)
    : api("/api/hardware/estop", { body: { port: port.port } }).then(() => null);
  sent
    .then((dev) => { if (dev) { takeDevice(dev); paintDevice(); } })
    .catch((e) => showBox("run-error", [h("strong", {}, `${t("hw.estop.error")} (${e.status || ""}): `), detailText(errDetail(e))]))
    .finally(() => setTimeout(() => btn.classList.remove("pressed"), 300));
}

function isTyping(el) {
  if (!el) return false;
  if (el.isContentEditable || el.tagName === "TEXTAREA") return true;
  return el.tagName === "INPUT" && ["text", "search", "email", "password", "url"].includes(el.type);
}

function hookKeys() {
  // Esc always, Space unless typing text: the e-stop. Captured before any focused button
  // (a focused Start must not be "clicked" by the Space that means stop).
  window.addEventListener("keydown", (ev) => {
    const space = ev.key === " " || ev.code === "Space";
    if (ev.key !== "Escape" && !(space && !isTyping(document.activeElement))) return;
    if (!state.device) return;
    ev.preventDefault();
    ev.stopPropagation();
    if (!ev.repeat) estop();
  }, true);
  window.addEventListener("keyup", (ev) => {
    if ((ev.key === " " || ev.code === "Space") && state.device && !isTyping(document.activeElement)) {
      ev.preventDefault();
      ev.stopPropagation();
    }
  }, true);
}

// ---------------------------------------------------------------- language

function labelsNow() {
  if (!state.run || !state.scenario) return null;
  const cached = state.details.get(state.run.scenario);
  return cached || null;
}

async function repaintLanguage() {
  renderPorts();
  renderBench();
  if (state.scenarios && state.device) {
    const sel = $("scenario-select");
    for (const opt of sel.options) {
      const s = state.scenarios.find((x) => x.id === opt.value);
      if (s) opt.textContent = `${figName(s.id)} ${tr(s.title)}${state.refused.has(s.id) ? ` — ${t("hw.scenario.refused")}` : ""}`;
    }
  }
  for (const c of state.controls) c.refreshLang();
  if (state.scenario) {
    const d = state.scenario;
    $("duration-hint").textContent = durationHint(d);
    paintScenarioNote();
    paintScenarioLinks();
  }
  if (state.device) {
    const info = state.device;
    $("device-name").textContent = `${info.port}${info.virtual ? ` (${t("hw.virtual")})` : ""} · ${info.device}`;
    if (!info.controllers) $("controllers").textContent = t("hw.controllers.unknown");
  }
  const p = labelsNow();
  if (p) {
    const scn = await p;
    state.live.relabel(deviceLabels(scn, state.run.cascade, state.run.signal_map).labels);
  } else state.live.relabel();
  paintDevice();
  state.runs.repaint();
}

// ---------------------------------------------------------------- main

/**
 * The sticky bars' heights as CSS variables (--topbar-h, --hwbar-h): the e-stop bar sits
 * under the top bar and the side column under both, whatever the language and the
 * window width make of their rows.
 */
function trackBarHeights() {
  const root = document.documentElement.style;
  const bars = [["--topbar-h", $("topbar")], ["--hwbar-h", $("hw-bar")]];
  const measure = () => { for (const [name, el] of bars) root.setProperty(name, `${el.offsetHeight}px`); };
  measure();
  if (window.ResizeObserver) {
    const ro = new ResizeObserver(measure);
    for (const [, el] of bars) ro.observe(el);
  }
}

async function main() {
  setupLang(() => { renderUserBox(); repaintLanguage().catch(() => {}); });
  renderUserBox(); // the page links at once; who is logged in when /api/auth/me answers
  const me = await fetchMe().catch(() => null);
  state.user = me ? me.user : null;
  renderUserBox();
  trackBarHeights();
  if (!window.Plotly) {
    showBox("fatal", t("hw.noPlotly"));
    return;
  }
  state.live = new LivePlot($("plot-live"));
  await state.live.reset({ duration: 20 });
  state.runs = new RunsView({ list: $("runs-list"), plot: $("plot-run"), info: $("run-info"), csv: $("run-csv"),
    empty: $("runs-empty"), error: $("runs-error"), simNote: $("sim-note"),
    freq: $("plot-run-frequency"), freqHead: $("run-frequency-head"),
    ident: $("run-identified"), identHead: $("run-identified-head") }, scenarioDetail, liveSamples);
  hookKeys();
  $("port-select").addEventListener("change", renderPortNote);
  $("refresh-ports").addEventListener("click", loadPorts);
  $("connect").addEventListener("click", connect);
  $("disconnect").addEventListener("click", disconnect);
  $("scenario-select").addEventListener("change", () => pickScenario($("scenario-select").value));
  $("reset-all").addEventListener("click", () => { for (const c of state.controls) c.set(c.lecture); });
  $("start").addEventListener("click", start);
  $("stop").addEventListener("click", () => control("stop"));
  $("rearm").addEventListener("click", () => control("arm"));
  $("estop").addEventListener("click", estop);
  $("refresh-runs").addEventListener("click", () => state.runs.refresh());
  $("bench-toggle").addEventListener("click", toggleBench);
  paintDevice();
  if (!state.user) { // the ports are public; controlling, watching and the runs are not
    showLoginNeeded();
    await loadPorts();
    return;
  }
  await Promise.all([loadPorts(), state.runs.refresh(), loadBench()]);
  await resume();
}

main().catch((e) => showBox("fatal", `${t("error.heading")}: ${e && e.message ? e.message : e}`));
