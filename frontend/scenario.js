// Scenario page: parameters → live simulation → plots, metrics, design, lecture facts.
//
// Slider feel: a change marks the page dirty and one request per animation frame is built
// from the newest values; the transport (tune.js) keeps at most one request in flight and
// sends the newest queued one the moment an answer arrives. An answer is drawn in the next
// animation frame, plots in place and only those that changed (plots.js, lab/plotkit.js).
// The lecture reference is asked for once per plant setting and reused.
import { getLang, t, tr } from "./i18n.js";
import { h, fmt, fmtPoles, fmtValue, fetchJSON, setupLang, fmtShort } from "./common.js";
import { makeControl, choiceLabel } from "./controls.js";
import { Plots, PIN_GLYPHS, stepMarks } from "./plots.js";
import { FrequencyView, renderMarginsTable, marginsOf } from "./freq.js";
import { Tuner } from "./tune.js";
import { renderRich, texNode, numberTex, matrixTex, isNumericArray } from "./lab/tex.js";
import { metricLabel, metricDisplay, metricNote, designLabel, designUnit, designHidden, designSimulated, presetLabel, presetNote, methodLabel } from "./lab/labels.js";
import { renderFacts } from "./lab/facts.js";
import { HistorySync, readQuery } from "./lab/urlstate.js";
import { tracesCsv } from "./lab/csv.js";
import { figureSvg, figurePng, saveBlob, forget, isNarrow } from "./lab/plotkit.js";
import { PoleEditor } from "./lab/poles.js";
import { CartPendulum } from "./lab/apparatus.js";

// samples per signal: about one per pixel of the widest plot (1500 on a desktop), fewer on a phone
const MAX_POINTS = Math.max(500, Math.min(1500, Math.round(1.5 * (window.innerWidth || 1000))));
// while a control is dragged (live input) a run comes back with fewer points: the frames of
// a drag need the curve's shape, not every sample, and a class of 60 dragging at once then
// costs the server a quarter of the bytes; the release asks for the full run
const DRAG_POINTS = 400;
const MAX_PINS = 6;
const TABLES_EVERY_MS = 400; // during a drag the tables follow at this pace, the plots every frame
const METRIC_ORDER = ["stable", "overshoot_pct", "undershoot_pct", "rise_time", "settling_time",
  "steady_state_error", "max_abs_error", "iae", "ise", "max_abs_u", "saturated_fraction",
  "disturbance_peak", "disturbance_peak_signed", "recovery_time", "final_error", "gain_margin", "phase_margin_deg"];
const DESIGN_ORDER = { closed_loop_poles: 1, zeros: 2, sampled_closed_loop_poles: 3, transfer_function: 4, margins: 5 };
// flat copies of the margins (fig. 3.4's (3.18) values) when the margins table shows them
const MARGIN_COPIES = new Set(["margins", "G_M", "omega_P", "omega_Q", "phi_M_deg"]);

const state = {
  id: null,
  detail: null,
  params: [],          // controls
  plant: [],           // controls
  preset: "ideal",
  seq: 0,              // last sent
  live: false,         // the last change was a slider being dragged (DRAG_POINTS)
  coarseSent: false,   // the last request asked for DRAG_POINTS
  drawnSeq: -1,        // last drawn
  result: null,        // last drawn result
  latest: null,        // newest answer not drawn yet
  transport: "connecting",
  status: "loading",
  tuner: null,
  plots: null,
  freq: null,
  dirty: false,
  runFrame: 0,
  paintFrame: 0,
  painting: null,
  refCache: new Map(), // plant request key → the lecture reference of that plant
  sentRefKey: new Map(), // seq → plant key of the request
  pins: [],
  pinSeq: 0,
  history: null,
  tablesAt: 0,
  tablesTimer: null,
  tablesSeq: -1,
  timing: { lastInput: 0, paints: 0 },
  poleEditor: null,    // the s-plane editor of a scenario with a poles parameter
  anim: null,          // the apparatus animation of a pendulum scenario
  animLinked: new WeakSet(), // plot divs whose hover drives the animation
};

const $ = (id) => document.getElementById(id);

// ---------------------------------------------------------------- status

function setStatus(s) {
  state.status = s;
  paintStatus();
}

function paintStatus() {
  const el = $("status");
  const sig = `${state.status}|${state.transport}|${getLang()}`;
  if (el.dataset.sig === sig) return;
  el.dataset.sig = sig;
  el.dataset.state = state.status;
  el.dataset.transport = state.transport;
  let text = t(`status.${state.status === "loading" ? "connecting" : state.status}`);
  if (state.transport === "http" && state.status !== "offline") text += ` ${t("status.http")}`;
  el.replaceChildren(h("span", { class: "dot", "aria-hidden": "true" }), h("span", { class: "status-text" }, text));
  el.title = text;
  el.className = `status status-${state.status}`;
}

// ---------------------------------------------------------------- requests

function presetBase() {
  const base = {};
  for (const c of state.plant) base[c.name] = c.lecture;
  const preset = state.preset !== "ideal" ? (state.detail.presets || {})[state.preset] || {} : {};
  return { ...base, ...preset };
}

function plantRequest() {
  const plant = { preset: state.preset };
  for (const c of state.plant) if (c.isChanged()) plant[c.name] = c.value;
  return plant;
}

function refKey(plant) {
  return JSON.stringify(plant);
}

function buildRequest() {
  const params = {};
  for (const c of state.params) if (c.isChanged()) params[c.name] = c.value;
  const plant = plantRequest();
  const key = refKey(plant);
  const seq = ++state.seq;
  state.sentRefKey.set(seq, key);
  const withReference = !state.refCache.has(key);
  // the reference is cached by the page: it always comes at full resolution
  const points = state.live && !withReference ? Math.min(DRAG_POINTS, MAX_POINTS) : MAX_POINTS;
  state.coarseSent = points < MAX_POINTS;
  return { type: "run", seq, scenario: state.id, params, plant, with_reference: withReference, max_points: points };
}

/**
 * Ask for a run with the newest values. Nothing in flight: sent at once. A request in flight:
 * the newest values are taken once per animation frame and wait as the one queued request
 * (tune.js sends it when the answer arrives).
 */
function scheduleRun() {
  state.dirty = true;
  setStatus("computing");
  if (!state.tuner.busy() && !state.runFrame) {
    state.dirty = false;
    state.tuner.send(buildRequest());
    return;
  }
  if (state.runFrame) return;
  state.runFrame = requestAnimationFrame(() => {
    state.runFrame = 0;
    if (!state.dirty) return;
    state.dirty = false;
    state.tuner.send(buildRequest());
  });
}

function requestRun() {
  scheduleRun();
}

function onControlChange(ctl, ev = {}) {
  // a pending client-side error elsewhere does not block the rest: invalid fields are not sent
  state.live = !!ev.drag;
  if (!ev.repeat) {
    state.timing.lastInput = performance.now();
    scheduleRun();
  } else if (!ev.drag && state.coarseSent) {
    scheduleRun(); // the release of a drag: the same values at full resolution
  }
  writeUrl(!!ev.commit);
}

// ---------------------------------------------------------------- URL

function changedValues(controls) {
  const out = {};
  for (const c of controls) if (c.isChanged() && !c.err.textContent) out[c.name] = c.value;
  return out;
}

const URL_QUIET_MS = 400; // history.replaceState is not free: written once a drag pauses

function writeUrl(commit = false) {
  if (!state.history) return;
  const write = () => {
    state.urlTimer = null;
    state.urlAt = performance.now();
    state.history.write({ id: state.id, params: changedValues(state.params), preset: state.preset,
      plant: changedValues(state.plant) }, { commit: state.urlCommit });
    state.urlCommit = false;
    // the link now holds the page's values: the ignored ones are gone from it
    if (state.urlBad && state.urlBad.length) showUrlWarning([]);
  };
  state.urlCommit = state.urlCommit || commit;
  clearTimeout(state.urlTimer);
  if (commit) { write(); return; }
  state.urlTimer = setTimeout(write, URL_QUIET_MS);
}

/** Set the controls from a query string; returns the names that could not be used. */
function applyQuery(search) {
  const d = state.detail;
  const q = readQuery(search, d.params || [], d.plant_params || [], d.presets || {});
  state.preset = q.preset;
  $("preset").value = state.preset;
  const base = presetBase();
  for (const c of state.plant) { c.setBase(base[c.name]); c.set(base[c.name]); }
  for (const c of state.params) c.set(c.lecture);
  const bad = [...q.bad];
  const put = (c, v) => {
    const s = c.spec;
    if ((s.kind === "float" || s.kind === "int") && ((Number.isFinite(s.min) && v < s.min) || (Number.isFinite(s.max) && v > s.max))) {
      bad.push(c.group === "plant" ? `plant.${c.name}` : c.name);
      return;
    }
    c.set(v);
  };
  for (const c of state.params) if (c.name in q.params) put(c, q.params[c.name]);
  for (const c of state.plant) if (c.name in q.plant) put(c, q.plant[c.name]);
  renderPresetNote();
  return bad;
}

function onPopState(search) {
  const bad = applyQuery(search);
  showUrlWarning(bad);
  requestRun();
}

/**
 * Say which values of the link were not used (out of range, not a value of the parameter):
 * each by its label and as written in the link. Shown until the URL is written again.
 */
function showUrlWarning(bad) {
  const box = $("url-warning");
  state.urlBad = bad;
  box.hidden = !bad.length;
  if (!bad.length) { box.replaceChildren(); return; }
  const q = new URLSearchParams(location.search);
  const items = bad.map((key) => {
    const plant = key.startsWith("plant.");
    const name = plant ? key.slice(6) : key;
    const c = (plant ? state.plant : state.params).find((x) => x.name === name);
    const label = key === "plant.preset" ? t("plant.preset") : c ? tr(c.spec.label) || name : name;
    return h("li", { "data-bad": key }, renderRich(h("span"), label), " ",
      h("span", { class: "url-bad" }, `(${key}=${q.get(key) ?? ""})`));
  });
  box.replaceChildren(h("strong", {}, `${t("url.ignored")}:`), h("ul", { class: "notes" }, ...items));
}

// ---------------------------------------------------------------- messages

function onMessage(msg) {
  if (msg.type === "result") {
    if (typeof msg.seq === "number" && msg.seq < state.drawnSeq) return; // older than what is shown
    const key = state.sentRefKey.get(msg.seq);
    for (const s of state.sentRefKey.keys()) if (s <= msg.seq) state.sentRefKey.delete(s);
    if (msg.reference) {
      if (key !== undefined) state.refCache.set(key, msg.reference);
    } else if (key !== undefined && state.refCache.has(key)) {
      msg.reference = state.refCache.get(key);
    }
    state.latest = msg;
    schedulePaint();
  } else if (msg.type === "superseded") {
    // a newer request is on its way; nothing to draw
  } else if (msg.type === "error") {
    if (typeof msg.seq === "number" && msg.seq < state.seq) return; // a newer request is pending
    if (msg.network) { setStatus("offline"); return; }
    showServerErrors(msg.detail);
    setStatus("error");
  }
}

/** Draw the newest answer: now when nothing was drawn in this frame, else in the next frame. */
function schedulePaint() {
  if (state.paintFrame) return;
  if (!state.painting && performance.now() - (state.paintedAt || 0) > 12) {
    paint();
    return;
  }
  state.paintFrame = requestAnimationFrame(() => {
    state.paintFrame = 0;
    paint();
  });
}

async function paint() {
  if (state.painting) { await state.painting; }
  const r = state.latest;
  if (!r) return;
  state.latest = null;
  state.drawnSeq = typeof r.seq === "number" ? r.seq : state.drawnSeq;
  state.result = r;
  clearServerErrors();
  const job = (async () => {
    try {
      await renderResult(r, { tables: "auto" });
      state.timing.paints += 1;
      maybeReady();
    } catch (e) {
      showGeneralError([String(e && e.stack ? e.message : e)]);
      setStatus("error");
    }
  })();
  state.painting = job;
  await job;
  state.painting = null;
  state.paintedAt = performance.now();
  if (state.latest) schedulePaint();
}

function controlFor(loc, field) {
  const group = Array.isArray(loc) && loc.length ? loc[0] : null;
  const name = field ?? (Array.isArray(loc) ? loc[loc.length - 1] : null);
  const pools = group === "plant" ? [state.plant] : group === "params" ? [state.params] : [state.params, state.plant];
  for (const pool of pools) {
    const c = pool.find((x) => x.name === name);
    if (c) return c;
  }
  return null;
}

function errorText(d, ctl) {
  const a = d.allowed || {};
  if (a.min !== undefined && a.max !== undefined) {
    const range = t("params.outOfRange", { min: fmt(a.min, 4, true), max: fmt(a.max, 4, true), unit: a.unit || (ctl ? ctl.spec.unit : "") || "" }).trim();
    return getLang() === "ja" ? range : `${range} (${d.msg || ""})`;
  }
  if (a.choices) return `${getLang() === "ja" ? t("params.badChoice") : d.msg || ""} — ${t("allowed")}: ${a.choices.join(", ")}`;
  return d.msg || JSON.stringify(d);
}

function showServerErrors(detail) {
  clearServerErrors();
  const general = [];
  const list = Array.isArray(detail) ? detail : [detail];
  for (const d of list) {
    if (d && typeof d === "object") {
      const ctl = controlFor(d.loc, d.field);
      if (ctl) { ctl.setError(errorText(d, ctl)); ctl.serverError = true; }
      else general.push(errorText(d, null));
    } else {
      general.push(String(d));
    }
  }
  if (general.length) showGeneralError(general);
}

function clearServerErrors() {
  for (const c of [...state.params, ...state.plant]) if (c.serverError) c.setError(null);
  $("general-error").hidden = true;
}

function showGeneralError(lines) {
  const box = $("general-error");
  const retry = h("button", { type: "button", class: "small-btn", "data-testid": "retry" }, t("error.retry"));
  retry.addEventListener("click", () => requestRun());
  box.replaceChildren(h("strong", {}, `${t("error.server")}: `), ...lines.map((l) => h("div", {}, l)), retry);
  box.hidden = false;
}

// ---------------------------------------------------------------- rendering

/**
 * Draw a run. opts.tables: "auto" (now, or shortly when the next answer is already being
 * computed — a drag), true (now), false (not).
 */
async function renderResult(r, opts = { tables: true }) {
  if (!r) return;
  renderBanner(r);
  const seq = state.drawnSeq;
  const now = performance.now();
  const dragging = state.tuner.busy() || state.dirty || now - state.timing.lastInput < 250;
  const fast = opts.tables === "auto" && dragging;
  const plotsJob = Promise.all([state.plots.draw(r, seq, { fast }), state.freq.draw(r, seq)]);
  // after a drag, every plot moved in place is redrawn in full (axes fitted, hover up to date)
  clearTimeout(state.settleTimer);
  if (fast) state.settleTimer = setTimeout(settlePlots, 300);
  if (opts.tables === true) {
    renderTables(r);
  } else if (opts.tables === "auto") {
    // the plot first: the tables follow once its frame is out (during a drag, at a slower pace)
    clearTimeout(state.tablesTimer);
    const wait = dragging ? Math.max(0, TABLES_EVERY_MS - (now - state.tablesAt)) : 0;
    requestAnimationFrame(() => {
      state.tablesTimer = setTimeout(() => { if (state.result) renderTables(state.result); }, wait);
    });
  }
  await plotsJob;
  renderKey(r);
  renderPoleResult(r);
  renderAnimation(r);
}

// ---------------------------------------------------------------- state feedback

/** The poles controls: the design's (`poles`) and the observer's, if any. */
function poleControls() {
  const all = state.params.filter((c) => c.spec.kind === "poles");
  // with Q/R weights the design's poles are the LQR's: the only poles control is the observer's
  const weights = state.params.some((c) => c.spec.kind === "diag");
  const design = all.find((c) => c.name === "poles") || (weights ? null : all[0]) || null;
  return { design, observer: all.find((c) => c !== design) || null };
}

/** Whether the design's poles are a result of weights (Q/R: the LQR), not set directly. */
function polesFromWeights() {
  return !poleControls().design && state.params.some((c) => c.spec.kind === "diag");
}

/** What the ● of a Q/R design are (the scenario's label of its closed-loop poles) and whether
 * observer poles can be dragged. */
function weightsHint(withObserver) {
  const info = (state.detail.design_info || {}).closed_loop_poles;
  const what = info && info.label ? tr(info.label) : t("pole.closedLoop");
  return t(withObserver ? "pole.fromWeightsObserver" : "pole.fromWeights", { what });
}

/**
 * The s-plane editor: dragging or typing a pole sets its control and re-runs live. For a
 * Q/R scenario the closed-loop poles are the run's (the Riccati solution), drawn as results;
 * the observer's stay editable.
 */
function buildPoleEditor() {
  const { design, observer } = poleControls();
  const fromWeights = polesFromWeights();
  if (!design && !fromWeights) return;
  $("statefb").hidden = false;
  $("pole-panel").hidden = false;
  $("pole-hint").textContent = fromWeights ? weightsHint(!!observer) : t("pole.drag");
  const box = $("pole-box");
  const width = Math.max(260, Math.min(440, (box.clientWidth || 420) - 4));
  const r = state.result;
  const resultPoles = (x) => ((x && x.design && x.design.closed_loop_poles) || []);
  state.poleEditor = new PoleEditor(box, {
    poles: design ? design.value : resultPoles(r),
    observer: observer ? observer.value : [],
    lecture: design ? design.lecture : resultPoles(r && r.reference),
    designEditable: !!design, observerEditable: !!observer, width, height: Math.round(width * 0.72),
    onChange: (poles, { which, final }) => {
      const ctl = which === "observer" ? observer : design;
      if (ctl) ctl.edit(poles, !final);
    },
  });
  if (design) design.onSet = (v) => state.poleEditor.setPoles(v, "design");
  if (observer) observer.onSet = (v) => state.poleEditor.setPoles(v, "observer");
  if (r) renderPoleResult(r);
}

/** The run's gains beside the editor (F or F_a, K) and, for Q/R, its closed-loop poles. */
function renderPoleResult(r) {
  if (!state.poleEditor || !r || !r.design) return;
  if (polesFromWeights()) {
    state.poleEditor.setPoles(r.design.closed_loop_poles || [], "design");
    if (r.reference && r.reference.design) state.poleEditor.setLecture(r.reference.design.closed_loop_poles || []);
  }
  const info = state.detail.design_info || {};
  const keys = ["F_a", "F", "K"].filter((k) => isNumericArray(r.design[k]) && !(k === "F" && r.design.F_a));
  const lines = keys.map((k) => {
    const sym = (info[k] && info[k].tex) || k;
    return h("div", { class: "pole-gain", "data-testid": `pole-gain-${k}` },
      texNode(`${sym} = ${matrixTex(r.design[k])}`, `${k} = ${r.design[k].map((x) => fmt(x, 4)).join(", ")}`));
  });
  $("pole-gains").replaceChildren(...lines);
}

/** The cart and pendulum drawn from the run (r_cart, theta), its time cursor on the plots. */
function renderAnimation(r) {
  const sig = r.signals || {};
  const plant = state.detail.plant;
  const wheels = plant === "two_wheel";
  const beam = plant === "ball_beam";
  const crane = plant === "crane";
  const parallel = plant === "parallel_rotary";
  const rotary = plant === "rotary_pendulum" || parallel;
  const x = wheels ? sig.r_wheel : beam || crane ? sig.r : rotary ? sig.phi : sig.r_cart;
  const theta = parallel ? sig.theta_1 : sig.theta;
  if (!(plant === "cart_pendulum" || wheels || beam || crane || rotary) || !x || !theta || !r.t || !r.t.length) return;
  if (crane && !sig.L) return;
  const traj = { t: r.t, x, theta, theta2: sig.theta_2, rope: sig.L };
  // the pendulum drawn at its equivalent length: L (7.5), or L_0 (16.12) of the robot
  const d = r.design || {};
  const length = typeof d.L === "number" ? d.L : typeof d.L0 === "number" ? d.L0 : 0.25;
  if (!state.anim) {
    $("statefb").hidden = false;
    $("anim-panel").hidden = false;
    const box = $("anim-box");
    const width = Math.max(260, Math.min(520, (box.clientWidth || 520) - 4));
    state.anim = new CartPendulum(box, { trajectory: traj, length, width, height: Math.round(width * 0.45),
      track: wheels ? [-1, 1] : crane ? [-0.3, 0.3] : [-0.5, 0.5],
      body: wheels ? "wheels" : beam ? "beam" : crane ? "crane" : parallel ? "parallel" : rotary ? "rotary" : "cart" });
  } else {
    state.anim.length = length;
    state.anim.setTrajectory(traj);
  }
  const fresh = [...document.querySelectorAll("#plots .js-plotly-plot")].filter((d) => !state.animLinked.has(d));
  if (fresh.length) {
    for (const d of fresh) state.animLinked.add(d);
    state.anim.linkPlots(fresh);
  }
}

/** Rebuild the language-dependent drawings of the state-feedback panels. */
function repaintStateFeedback() {
  if (state.poleEditor) buildPoleEditor();
  if (state.anim) {
    const time = state.anim.time;
    state.anim = null;
    state.animLinked = new WeakSet();
    if (state.result) renderAnimation(state.result);
    if (state.anim) state.anim.setTime(time, { silent: true });
  }
}

function settlePlots() {
  const busy = state.tuner.busy() || state.dirty || performance.now() - state.timing.lastInput < 250;
  if (busy) { state.settleTimer = setTimeout(settlePlots, 200); return; }
  if (state.result && state.plots.stale()) state.plots.draw(state.result, state.drawnSeq).catch(() => {});
}

/** "ready" once the newest answer is drawn, plots and tables, and nothing more is coming. */
function maybeReady() {
  if (state.drawnSeq >= state.seq && state.tablesSeq >= state.drawnSeq && !state.dirty && !state.tuner.busy()
      && state.status !== "ready") setStatus("ready");
}

function renderTables(r) {
  state.tablesAt = performance.now();
  state.tablesSeq = typeof r.seq === "number" ? r.seq : state.tablesSeq;
  clearTimeout(state.tablesTimer);
  renderMetrics(r);
  const margins = renderMarginsTable($("margins-panel"), $("margins-table"), r);
  renderDesign(r, margins);
  renderFacts($("facts"), state.detail, r, { preset: state.preset, plantChanged: state.plant.some((c) => c.isChanged()), onPreset: selectPreset });
  maybeReady();
}

function renderBanner(r) {
  const el = $("diverged");
  if (r.diverged_at !== null && r.diverged_at !== undefined) {
    el.textContent = `\u26a0 ${t("diverged", { t: fmt(r.diverged_at, 4, true) })}`;
    el.hidden = false;
  } else if (r.metrics && r.metrics.stable === false) {
    el.textContent = `\u26a0 ${t("unstable.banner")}`;
    el.hidden = false;
  } else {
    el.hidden = true;
  }
}

/** The key of the lines (what width, dash and colour mean), also used by the exports. */
function keyItems(r) {
  const d = state.detail;
  const items = [
    { id: "current", label: t("plots.key.current"), color: "#333", width: 2.2 },
    { id: "reference", label: t("plots.key.reference"), color: "#333", width: 7, opacity: 0.25 },
  ];
  if (d.kind === "time" && d.reference_signal) items.push({ id: "r", label: t("plots.key.r"), color: "#333", width: 2, dash: "dot" });
  if (d.kind === "time") {
    // the lecture's own solid/dashed meaning (two controllers in one figure, model outputs),
    // said for the panels where both are drawn
    const info = (d.signal_info || []).filter((s) => s.name !== d.reference_signal);
    const panels = new Map();
    for (const s of info) {
      if (s.style !== "solid" && s.style !== "dashed") continue;
      const p = s.panel || "main";
      if (!panels.has(p)) panels.set(p, { solid: [], dashed: [] });
      panels.get(p)[s.style].push(s);
    }
    const both = [...panels.values()].filter((p) => p.solid.length && p.dashed.length);
    if (both.length) {
      const names = (list) => [...new Set(list.map((s) => tr(s.label)))].slice(0, 4).join(", ");
      items.push({ id: "solid", label: t("plots.key.solid", { what: names(both.flatMap((p) => p.solid)) }), color: "#555", width: 2 });
      items.push({ id: "dashed", label: t("plots.key.dashed", { what: names(both.flatMap((p) => p.dashed)) }), color: "#555", width: 2, dash: "dash" });
    }
  }
  if (r && stepMarks(r, d).length) {
    items.push({ id: "rise", label: t("plots.mark.rise"), marker: "\u25c7", color: "#333" });
    items.push({ id: "settle", label: t("plots.mark.settle"), marker: "|", color: "#333" });
  }
  return items;
}

function keySwatch(k) {
  if (k.marker) return h("span", { class: "key-marker", "aria-hidden": "true" }, k.marker);
  const ns = "http://www.w3.org/2000/svg";
  const svg = document.createElementNS(ns, "svg");
  svg.setAttribute("width", "34"); svg.setAttribute("height", "12"); svg.setAttribute("aria-hidden", "true");
  const line = document.createElementNS(ns, "line");
  for (const [a, v] of [["x1", 1], ["y1", 6], ["x2", 33], ["y2", 6], ["stroke", k.color], ["stroke-width", k.width], ["opacity", k.opacity ?? 1]]) line.setAttribute(a, String(v));
  if (k.dash === "dash") line.setAttribute("stroke-dasharray", "7 4");
  if (k.dash === "dot") line.setAttribute("stroke-dasharray", "1.5 3");
  svg.append(line);
  return svg;
}

function renderKey(r) {
  const box = $("line-key");
  const items = keyItems(r);
  const sig = `${getLang()}|${items.map((k) => k.label).join("|")}`;
  if (box.dataset.sig === sig) return;
  box.dataset.sig = sig;
  box.replaceChildren(...items.map((k) => renderRich(h("span", { class: "key-label" }), k.label))
    .map((lab, i) => h("span", { class: "key-item", "data-key": items[i].id }, keySwatch(items[i]), lab)),
  h("span", { class: "key-note" }, t(items.some((k) => k.id === "solid") ? "plots.key.noteTwo" : "plots.key.note")));
}

// ---------------------------------------------------------------- metrics

/** A note of a metric cell: a footnote mark (the text once under the table). */
function noteMark(td, note, marks) {
  if (!note) return;
  td.title = note;
  if (!marks) { td.append(h("div", { class: "note" }, note)); return; }
  if (!marks.has(note)) marks.set(note, marks.size + 1);
  td.append(h("sup", { class: "note-mark", "aria-hidden": "true" }, ` ※${marks.get(note)}`));
}

function metricCell(key, value, note, testid, marks = null) {
  const td = h("td", { "data-testid": testid, class: "num" });
  if (key === "stable") {
    if (value === true) td.append(h("span", { class: "badge badge-ok" }, t("stable.yes")));
    else if (value === false) td.append(h("span", { class: "badge badge-bad" }, t("stable.no")));
    else td.append("—");
    noteMark(td, note, marks);
    return td;
  }
  if (typeof value === "boolean") {
    td.append(h("span", { class: `badge ${value ? "badge-ok" : "badge-warn"}` }, value ? t("yes") : t("no")));
    noteMark(td, note, marks);
    return td;
  }
  if (value === null || value === undefined || typeof value !== "number") {
    td.append(h("span", { class: "none" }, t("metrics.none")));
    noteMark(td, note, marks);
    return td;
  }
  const { scale, unit } = metricDisplay(state.detail, key);
  td.append(`${fmt(value * scale)}${unit ? (unit === "°" ? unit : ` ${unit}`) : ""}`);
  return td;
}

function differs(a, b) {
  if (typeof a !== "number" || typeof b !== "number") return a !== b;
  const scale = Math.max(Math.abs(a), Math.abs(b));
  return scale > 1e-9 && Math.abs(a - b) > 0.01 * scale;
}

function renderMetrics(r) {
  const table = $("metrics-table");
  // a fit to the lecture's data (static kind) has no response to measure
  table.closest("section").hidden = state.detail.kind === "static";
  const cur = r.metrics || {};
  const ref = (r.reference && r.reference.metrics) || {};
  const notes = r.metric_notes || {};
  const keys = [...new Set([...Object.keys(cur), ...Object.keys(ref)])];
  keys.sort((a, b) => {
    const ia = METRIC_ORDER.indexOf(a); const ib = METRIC_ORDER.indexOf(b);
    return (ia < 0 ? 99 : ia) - (ib < 0 ? 99 : ib) || a.localeCompare(b);
  });
  const pins = state.pins;
  const thead = h("thead", {}, h("tr", {},
    h("th", { scope: "col" }, t("metrics.name")),
    h("th", { scope: "col", class: "num" }, t("metrics.current")),
    h("th", { scope: "col", class: "num" }, t("metrics.lecture")),
    ...pins.map((p) => h("th", { scope: "col", class: "num pin-col" }, `${PIN_GLYPHS[p.n % PIN_GLYPHS.length]} ${p.label}`))));
  const tbody = h("tbody");
  const marks = new Map(); // note text → footnote number
  for (const k of keys) {
    tbody.append(h("tr", { "data-metric": k, class: differs(cur[k], ref[k]) ? "differs" : "" },
      renderRich(h("th", { scope: "row" }), metricLabel(state.detail, k)),
      metricCell(k, cur[k], notes[k] ? metricNote(r, k) : "", `metric-${k}-current`, marks),
      metricCell(k, ref[k], null, `metric-${k}-lecture`),
      ...pins.map((p) => metricCell(k, (p.run.metrics || {})[k], null, `metric-${k}-pin${p.id}`))));
  }
  table.replaceChildren(thead, tbody);
  // notes that belong to no row (e.g. the last step cut short)
  const extra = Object.keys(notes).filter((k) => !keys.includes(k));
  const ul = $("metric-notes");
  ul.replaceChildren(
    ...[...marks.entries()].map(([text, n]) => h("li", { "data-note-mark": String(n) }, renderRich(h("span"), `※${n} ${text}`))),
    ...extra.map((k) => h("li", { "data-note": k }, renderRich(h("span"), `${metricLabel(state.detail, k)}: ${metricNote(r, k)}`))));
  ul.hidden = !(extra.length || marks.size);
}

// ---------------------------------------------------------------- design

function polyTex(coefs) {
  const n = coefs.length - 1;
  const terms = [];
  coefs.forEach((c, i) => {
    if (c === 0 || c === null) return;
    const p = n - i;
    const ac = Math.abs(c);
    const coef = p > 0 && Math.abs(ac - 1) < 1e-12 ? "" : numberTex(ac);
    const pow = p === 0 ? "" : p === 1 ? "s" : `s^{${p}}`;
    terms.push({ neg: c < 0, body: `${coef}${coef && pow ? "\\," : ""}${pow}` });
  });
  if (!terms.length) return "0";
  return terms.map((tm, i) => (i === 0 ? (tm.neg ? "-" : "") + tm.body : `${tm.neg ? " - " : " + "}${tm.body}`)).join("");
}

function designValue(key, v, unit, run) {
  if (v === undefined) return h("span", { class: "none" }, "—");
  const kind = ((state.detail && state.detail.design_info) || {})[key]?.kind;
  if (kind === "int" && Number.isInteger(v)) return h("span", {}, String(v)); // a count, not 13.0
  if ((key.endsWith("poles") || key === "zeros" || key.endsWith("_zeros")) && Array.isArray(v) && v.every((p) => Array.isArray(p) && p.length === 2)) {
    const items = fmtPoles(v, key.startsWith("sampled") ? 5 : 3);
    return h("span", { class: "poles" }, ...items.map((p, i) => h("span", { class: "pole" }, p + (i < items.length - 1 ? "," : ""))));
  }
  if (v && typeof v === "object" && Array.isArray(v.num) && Array.isArray(v.den)) {
    return texNode(`\\dfrac{${polyTex(v.num)}}{${polyTex(v.den)}}`, `(${v.num.join(", ")}) / (${v.den.join(", ")})`);
  }
  if (key === "margins" && v && typeof v === "object") {
    const parts = [];
    if (v.gain_margin !== undefined) parts.push(`${t("margin.gain_margin")} ${fmt(v.gain_margin)}${typeof v.gain_margin === "number" && v.gain_margin > 0 ? ` (${fmt(20 * Math.log10(v.gain_margin))} dB)` : ""}`);
    if (v.phase_margin_deg !== undefined) parts.push(`${t("margin.phase_margin_deg")} ${fmt(v.phase_margin_deg)}°`);
    if (v.w_gain_crossover !== undefined) parts.push(`${t("margin.w_gain_crossover")} ${fmt(v.w_gain_crossover)} rad/s`);
    if (v.w_phase_crossover !== undefined) parts.push(`${t("margin.w_phase_crossover")} ${fmt(v.w_phase_crossover)} rad/s`);
    return renderRich(h("span"), parts.join(", "));
  }
  if (typeof v === "boolean") return h("span", {}, v ? t("yes") : t("no"));
  if (isNumericArray(v)) {
    if (v.length === 1 && typeof v[0] === "number") return h("span", {}, `${fmt(v[0])}${unit ? ` ${unit}` : ""}`);
    return texNode(matrixTex(v), fmtValue(v));
  }
  if (v && typeof v === "object" && !Array.isArray(v)) {
    // notes ({key: English} with an _i18n sibling) or a small record
    const i18n = run && run.design && run.design[`${key}_i18n`];
    const entries = Object.entries(v);
    if (!entries.length) return h("span", { class: "none" }, "—");
    return h("ul", { class: "design-notes" }, ...entries.map(([k, x]) => {
      const text = i18n && i18n[k] ? tr(i18n[k]) : typeof x === "string" ? x : fmtValue(x);
      return h("li", {}, renderRich(h("span"), i18n && i18n[k] ? text : `${k}: ${text}`));
    }));
  }
  if (typeof v === "number") return h("span", {}, `${fmt(v)}${unit ? (unit === "°" ? unit : ` ${unit}`) : ""}`);
  return h("span", {}, fmtValue(v));
}

function designName(key) {
  const lab = designLabel(state.detail, key);
  const th = h("th", { scope: "row" });
  if (!lab) { th.append(key); return th; }
  // the label names the symbol in its text; the symbol alone only when there is no text
  if (lab.text) renderRich(th, lab.text);
  else if (lab.tex) th.append(texNode(lab.tex, key));
  return th;
}

function renderDesign(r, marginsShown = false) {
  const table = $("design-table");
  const cur = r.design || {};
  const ref = (r.reference && r.reference.design) || {};
  const keys = [...new Set([...Object.keys(cur), ...Object.keys(ref)])]
    .filter((k) => !designHidden(state.detail, k, cur[k] ?? ref[k]) && !(marginsShown && MARGIN_COPIES.has(k)));
  keys.sort((a, b) => (DESIGN_ORDER[a] || 0) - (DESIGN_ORDER[b] || 0));
  const thead = h("thead", {}, h("tr", {},
    h("th", { scope: "col" }, t("design.name")),
    h("th", { scope: "col" }, t("metrics.current")),
    h("th", { scope: "col" }, t("metrics.lecture"))));
  const tbody = h("tbody");
  for (const k of keys) {
    const unit = designUnit(state.detail, k);
    const changed = JSON.stringify(cur[k]) !== JSON.stringify(ref[k]);
    // a value read off the simulated response means nothing when the run is unstable
    const void_ = r.metrics && r.metrics.stable === false && designSimulated(state.detail, k);
    tbody.append(h("tr", { "data-design": k, class: changed ? "differs" : "" },
      designName(k),
      h("td", { "data-testid": `design-${k}-current`, title: void_ ? t("design.unstableVoid") : null },
        void_ ? h("span", { class: "none" }, `— (${t("design.unstableShort")})`) : designValue(k, cur[k], unit, r)),
      h("td", { "data-testid": `design-${k}-lecture` }, designValue(k, ref[k], unit, r.reference))));
  }
  table.replaceChildren(thead, tbody);
}

// ---------------------------------------------------------------- header, presets

function figureText() {
  const d = state.detail;
  return (d.figures && d.figures.length ? d.figures : [d.id]).map((f) => (/^\d/.test(f) ? t("figure", { id: f }) : f)).join(", ");
}

function renderHeader() {
  const d = state.detail;
  const figs = figureText();
  const title = $("title");
  const method = methodLabel(d);
  title.replaceChildren(h("span", { class: "fig-id" }, figs), " ", renderRich(h("span", { class: "title-text" }), tr(d.title)),
    method ? h("span", { class: "tag method-tag", "data-testid": "method" }, method) : "");
  renderRich($("description"), tr(d.description));
  document.title = `${figs} ${tr(d.title)} — Control Lab`;
  requestAnimationFrame(fitDescription);
}

function fitDescription() {
  const p = $("description");
  const btn = $("description-more");
  const expanded = p.classList.contains("expanded");
  p.classList.toggle("clamped", !expanded);
  const overflow = p.scrollHeight > p.clientHeight + 2;
  btn.hidden = !(overflow || expanded) || !isNarrow();
  btn.textContent = t(expanded ? "description.less" : "description.more");
  btn.setAttribute("aria-expanded", String(expanded));
}

function renderPresets() {
  const sel = $("preset");
  sel.replaceChildren();
  for (const name of ["ideal", ...Object.keys(state.detail.presets || {})]) {
    sel.append(h("option", { value: name }, presetLabel(state.detail, name)));
  }
  sel.value = state.preset;
  renderPresetNote();
}

function renderPresetNote() {
  const el = $("preset-note");
  const note = state.preset !== "ideal" ? presetNote(state.detail, state.preset) : "";
  const fallback = state.preset !== "ideal" && !note ? t("preset.noteDefault") : "";
  renderRich(el, note || fallback);
  el.hidden = !(note || fallback);
}

function selectPreset(name) {
  state.preset = name;
  $("preset").value = name;
  const base = presetBase();
  for (const c of state.plant) { c.setBase(base[c.name]); c.set(base[c.name]); }
  renderPresetNote();
  requestRun();
  writeUrl(true);
}

function repaintLanguage() {
  renderHeader();
  renderPresets();
  for (const c of [...state.params, ...state.plant]) c.refreshLang();
  repaintStateFeedback();
  paintStatus();
  renderPins();
  $("line-key").dataset.sig = "";
  if (state.result) {
    for (const div of document.querySelectorAll(".js-plotly-plot")) forget(div);
    renderResult(state.result, { tables: true }).catch(() => {});
  }
}

// ---------------------------------------------------------------- pins

// a parameter name that is the lecture's symbol (T_f, K_P, a0, omega_n): shown as the symbol
const SYMBOL_NAME = /^(?:[A-Za-z]|alpha|beta|gamma|delta|zeta|theta|lambda|mu|rho|sigma|tau|phi|omega)(?:_[A-Za-z0-9]{1,3}|[0-9]{1,2})?$/;

/** What a pin changed: "T_f = 2 s" for a symbol, "label: choice" for a choice or a switch. */
function paramSummary(run) {
  const parts = [];
  const params = (run && run.params) || {};
  for (const c of state.params) {
    const v = params[c.name];
    if (v === undefined || JSON.stringify(v) === JSON.stringify(c.lecture)) continue;
    const unit = c.spec.unit ? ` ${c.spec.unit}` : "";
    if (c.spec.kind === "diag" && Array.isArray(v)) {
      // the weights that moved, by their symbols: "q_1 = 0.0901"
      const sym = c.name.toLowerCase();
      v.forEach((x, i) => { if (x !== (c.lecture || [])[i]) parts.push(`${sym}_${i + 1} = ${fmtShort(x)}`); });
      continue;
    }
    if (typeof v === "number" && SYMBOL_NAME.test(c.name)) {
      parts.push(`${c.name.replace(/^([A-Za-z]+)([0-9]+)$/, "$1_$2")} = ${fmtShort(v)}${unit}`);
      continue;
    }
    // a name that is not a symbol (u_before, T_I_rule): the parameter's label
    const shown = typeof v === "number" ? `${fmtShort(v)}${unit}` : typeof v === "boolean" ? (v ? t("params.on") : t("params.off"))
      : c.spec.kind === "choice" ? choiceLabel(c.spec, v) : fmtValue(v);
    parts.push(`${tr(c.spec.label) || c.name}: ${shown}`);
  }
  const preset = run && run.plant && run.plant.preset;
  if (preset && preset !== "ideal") parts.push(presetLabel(state.detail, preset));
  return parts.length ? parts.join(", ") : t("pins.lectureValues");
}

function pinCurrent() {
  const r = state.result;
  if (!r) return;
  const id = ++state.pinSeq;
  const used = new Set(state.pins.map((p) => p.n));
  let n = 0;
  while (used.has(n)) n += 1;
  state.pins.push({ id, n, label: t("pins.label", { n: id }), summary: paramSummary(r),
    run: { t: r.t, signals: r.signals, metrics: r.metrics, params: r.params, plant: r.plant } });
  if (state.pins.length > MAX_PINS) state.pins.shift();
  afterPins();
}

function unpin(id) {
  state.pins = state.pins.filter((p) => p.id !== id);
  afterPins();
}

function afterPins() {
  renderPins();
  if (state.result) renderResult(state.result, { tables: true }).catch(() => {});
}

function renderPins() {
  const box = $("pins");
  box.hidden = !state.pins.length;
  const chips = state.pins.map((p) => {
    const rm = h("button", { type: "button", class: "pin-remove", "data-testid": `unpin-${p.id}`, "aria-label": t("pins.remove", { name: p.label }), title: t("pins.remove", { name: p.label }) }, "\u00d7");
    rm.addEventListener("click", () => unpin(p.id));
    return h("span", { class: "pin-chip", "data-testid": `pin-${p.id}` },
      h("span", { class: "pin-glyph", "aria-hidden": "true" }, PIN_GLYPHS[p.n % PIN_GLYPHS.length]),
      renderRich(h("span", { class: "pin-text" }), `${p.label}: ${p.summary}`), rm);
  });
  const clear = h("button", { type: "button", class: "small-btn", "data-testid": "unpin-all" }, t("pins.clear"));
  clear.addEventListener("click", () => { state.pins = []; afterPins(); });
  box.replaceChildren(...chips, state.pins.length > 1 ? clear : "");
}

// ---------------------------------------------------------------- exports

function paramLines(r) {
  const params = (r && r.params) || {};
  const items = state.params.map((c) => {
    const v = params[c.name] ?? c.value;
    const shown = typeof v === "number" ? fmtShort(v) : typeof v === "boolean" ? (v ? t("params.on") : t("params.off")) : typeof v === "string" ? v : JSON.stringify(v);
    const changed = JSON.stringify(v) !== JSON.stringify(c.lecture);
    return `${c.name} = ${shown}${typeof v === "number" && c.spec.unit ? ` ${c.spec.unit}` : ""}${changed ? " *" : ""}`;
  });
  const lines = [`${t("export.params")}: ${items.join(", ")}`];
  const preset = (r && r.plant && r.plant.preset) || state.preset;
  lines.push(`${t("plant.preset")}: ${presetLabel(state.detail, preset)}${state.plant.some((c) => c.isChanged()) ? ` (${t("export.plantEdited")})` : ""}${items.some((x) => x.endsWith("*")) ? ` · * ${t("export.changed")}` : ""}`);
  for (const p of state.pins) lines.push(`${PIN_GLYPHS[p.n % PIN_GLYPHS.length]} ${p.label}: ${p.summary}`);
  lines.push({ text: `Control Lab · ${new Date().toISOString().slice(0, 16).replace("T", " ")} · ${location.href}`, plain: true });
  return lines;
}

function exportSpec() {
  const r = state.result;
  const plots = state.plots.plotDivs();
  if (!state.freq.section.hidden) {
    for (const div of [state.freq.bode, state.freq.nyquist]) plots.push({ div, height: div.layout ? div.layout.height : 430 });
  }
  const key = keyItems(r);
  for (const p of state.pins) key.push({ label: p.label, marker: PIN_GLYPHS[p.n % PIN_GLYPHS.length], color: "#333" });
  return { plots, title: `${figureText()} ${tr(state.detail.title)}`, lines: paramLines(r), key, width: 1000 };
}

function fileStem() {
  const stamp = new Date().toISOString().slice(0, 19).replace(/[-:]/g, "").replace("T", "-");
  return `${state.id}_${stamp}`;
}

async function exportSvgText() {
  return (await figureSvg(exportSpec())).svg;
}

async function exportFigure(format) {
  try {
    if (format === "svg") saveBlob(new Blob([await exportSvgText()], { type: "image/svg+xml" }), `${fileStem()}.svg`);
    // one figure pixel per device pixel: as sharp as the page on this screen
    else saveBlob(await figurePng(exportSpec(), window.devicePixelRatio || 1), `${fileStem()}.png`);
  } catch (e) {
    showGeneralError([`${t("export.failed")} (${e.message || e})`]);
  }
}

function csvText() {
  const r = state.result;
  if (!r) return "";
  const groups = [{ prefix: "", t: r.t, signals: r.signals }];
  if (r.reference && r.reference.t) groups.push({ prefix: "lecture:", t: r.reference.t, signals: r.reference.signals });
  for (const p of state.pins) groups.push({ prefix: `pin${p.id}:`, t: p.run.t, signals: p.run.signals });
  const units = Object.fromEntries((state.detail.signal_info || []).map((s) => [s.name, s.unit || ""]));
  const meta = [["scenario", state.id], ["figure", (state.detail.figures || []).join(", ")], ["title", tr(state.detail.title)],
    ["params", r.params], ["plant", r.plant], ["lecture params", r.reference ? r.reference.params : null],
    ...state.pins.map((p) => [`pin${p.id} params`, p.run.params]),
    ["url", location.href], ["generated", new Date().toISOString()]];
  return tracesCsv(groups, meta, units);
}

function exportCsv() {
  const text = csvText();
  if (text) saveBlob(new Blob([text], { type: "text/csv;charset=utf-8" }), `${fileStem()}.csv`);
}

async function copyLink() {
  const btn = $("copy-link");
  try {
    await navigator.clipboard.writeText(location.href);
    btn.textContent = t("plots.copied");
  } catch (_) {
    btn.textContent = t("plots.copyFailed");
  }
  setTimeout(() => { btn.textContent = t("plots.copyLink"); }, 1800);
}

// ---------------------------------------------------------------- setup

/** A control of controls.js wired to this page. */
function pageControl(spec, group) {
  return makeControl(spec, group, onControlChange);
}

function buildControls() {
  const d = state.detail;
  const box = $("params");
  state.params = (d.params || []).map((spec) => pageControl(spec, "params"));
  box.replaceChildren(...state.params.map((c) => c.el));
  const pbox = $("plant-params");
  state.plant = (d.plant_params || []).map((spec) => pageControl(spec, "plant"));
  pbox.replaceChildren(...state.plant.map((c) => c.el));
  if (!state.plant.length && !Object.keys(d.presets || {}).length) $("plant-panel").hidden = true;

  renderPresets();
  $("preset").addEventListener("change", () => selectPreset($("preset").value));
  $("reset-all").addEventListener("click", () => {
    for (const c of state.params) c.set(c.lecture);
    requestRun();
    writeUrl(true);
  });
}

function wireTools() {
  $("pin-btn").addEventListener("click", pinCurrent);
  $("zoom-reset").addEventListener("click", () => state.plots.resetZoom());
  $("export-png").addEventListener("click", () => exportFigure("png"));
  $("export-svg").addEventListener("click", () => exportFigure("svg"));
  $("export-csv").addEventListener("click", exportCsv);
  $("copy-link").addEventListener("click", copyLink);
  for (const [id, key] of [["export-png", "plots.exportPng"], ["export-svg", "plots.exportSvg"], ["export-csv", "plots.exportCsv"]]) {
    $(id).dataset.i18nTitle = key;
  }
  const stick = $("stick-btn");
  stick.addEventListener("click", () => {
    const on = stick.getAttribute("aria-pressed") !== "true";
    stick.setAttribute("aria-pressed", String(on));
    $("plots-panel").classList.toggle("unstuck", !on);
    measureSticky();
  });
  $("description-more").addEventListener("click", () => {
    $("description").classList.toggle("expanded");
    fitDescription();
  });
}

function paintToolTitles() {
  for (const el of document.querySelectorAll("[data-i18n-title]")) el.title = t(el.dataset.i18nTitle);
}

/** The sticky parts' heights as CSS variables (the plots stick under the top bar on a phone). */
function measureSticky() {
  const bar = document.querySelector(".topbar");
  const root = document.documentElement;
  root.style.setProperty("--topbar-h", `${Math.round(bar.getBoundingClientRect().height)}px`);
  const panel = $("plots-panel");
  const stuck = isNarrow() && !panel.classList.contains("unstuck");
  root.style.setProperty("--sticky-h", stuck ? `${Math.round(panel.getBoundingClientRect().height)}px` : "0px");
}

function fatal(msg) {
  const box = $("fatal");
  box.replaceChildren(h("strong", {}, `${t("error.heading")}: `), msg, " ",
    h("a", { href: "index.html" }, t("nav.back")));
  box.hidden = false;
  setStatus("error");
}

async function main() {
  setupLang(() => { repaintLanguage(); paintToolTitles(); });
  paintStatus();
  const query = new URLSearchParams(location.search);
  const id = query.get("id") || decodeURIComponent(location.hash.replace(/^#/, ""));
  if (!id) { fatal(t("error.noId")); return; }
  state.id = id;
  try {
    state.detail = await fetchJSON(`/api/scenarios/${encodeURIComponent(id)}`);
  } catch (e) {
    fatal(e.status === 404 ? t("error.notFound", { id }) : `${t("error.load")} (${e.message})`);
    return;
  }
  if (!window.Plotly) { fatal(t("error.noPlotly")); return; }
  state.id = state.detail.id || id;
  renderHeader();
  buildControls();
  wireTools();
  $("layout").hidden = false;  // the editor measures its box
  buildPoleEditor();
  paintToolTitles();
  const bad = applyQuery(location.search);
  state.history = new HistorySync(onPopState);
  state.plots = new Plots($("plots"), state.detail, { referenceStyle: "band", markers: true, pins: () => state.pins });
  state.freq = new FrequencyView($("freq-section"), state.detail);
  $("layout").hidden = false;
  measureSticky();
  if (window.ResizeObserver) {
    const ro = new ResizeObserver(() => measureSticky());
    ro.observe(document.querySelector(".topbar"));
    ro.observe($("plots-panel"));
  }
  window.addEventListener("resize", () => requestAnimationFrame(fitDescription));
  showUrlWarning(bad);
  state.tuner = new Tuner(onMessage, (tr_) => { state.transport = tr_; paintStatus(); });
  requestRun();
}

window.addEventListener("error", (e) => {
  // surface unexpected errors to the student instead of failing silently
  if (e && e.message) showGeneralError([e.message]);
});

// for the browser tests and bench/bench_slider.py: read-only views and the exports
window.labScenario = {
  state,
  maxPoints: MAX_POINTS,
  csv: csvText,
  svg: exportSvgText,
  pin: pinCurrent,
  /** Redraw the drawn result from scratch (every plot), resolving to the time it took [ms]. */
  async repaintCached() {
    if (!state.result) return null;
    for (const div of document.querySelectorAll(".js-plotly-plot")) forget(div);
    const t0 = performance.now();
    await renderResult(state.result, { tables: true });
    await new Promise((resolve) => requestAnimationFrame(() => resolve()));
    return performance.now() - t0;
  },
};

main();
