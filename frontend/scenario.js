// Scenario page: parameters → live simulation → plots, metrics, design, lecture facts.
import { getLang, t, tr } from "./i18n.js";
import { h, fmt, fmtPoles, fmtPoly, fmtValue, fetchJSON, setupLang } from "./common.js";
import { makeControl } from "./controls.js";
import { Plots } from "./plots.js";
import { FrequencyView, renderMarginsTable } from "./freq.js";
import { Tuner } from "./tune.js";

const MAX_POINTS = 1500;
const METRIC_ORDER = ["stable", "overshoot_pct", "undershoot_pct", "rise_time", "settling_time",
  "steady_state_error", "max_abs_error", "iae", "ise", "max_abs_u", "saturated_fraction", "gain_margin", "phase_margin_deg"];
const DESIGN_SKIP = new Set([]);

const state = {
  id: null,
  detail: null,
  params: [],          // controls
  plant: [],           // controls
  preset: "ideal",
  seq: 0,              // last sent
  drawnSeq: -1,        // last drawn
  result: null,        // last drawn result
  transport: "connecting",
  status: "loading",
  errorSeq: -1,
  tuner: null,
  plots: null,
  freq: null,
};

const $ = (id) => document.getElementById(id);

// ---------------------------------------------------------------- status

function setStatus(s) {
  state.status = s;
  paintStatus();
}

function paintStatus() {
  const el = $("status");
  el.dataset.state = state.status;
  el.dataset.transport = state.transport;
  let text = t(`status.${state.status === "loading" ? "connecting" : state.status}`);
  if (state.transport === "http" && state.status !== "offline") text += ` ${t("status.http")}`;
  el.replaceChildren(h("span", { class: "dot", "aria-hidden": "true" }), text);
  el.className = `status status-${state.status}`;
}

// ---------------------------------------------------------------- requests

function presetBase() {
  const base = {};
  for (const c of state.plant) base[c.name] = c.lecture;
  const preset = state.preset !== "ideal" ? (state.detail.presets || {})[state.preset] || {} : {};
  return { ...base, ...preset };
}

function buildRequest() {
  const params = {};
  for (const c of state.params) if (c.isChanged()) params[c.name] = c.value;
  const plant = { preset: state.preset };
  for (const c of state.plant) if (c.isChanged()) plant[c.name] = c.value;
  return { type: "run", seq: ++state.seq, scenario: state.id, params, plant, with_reference: true, max_points: MAX_POINTS };
}

function requestRun() {
  const msg = buildRequest();
  setStatus("computing");
  state.tuner.send(msg);
}

function onControlChange() {
  // a pending client-side error elsewhere does not block the rest: invalid fields are not sent
  requestRun();
}

// ---------------------------------------------------------------- messages

function onMessage(msg) {
  if (msg.type === "result") {
    if (typeof msg.seq === "number" && msg.seq < state.drawnSeq) return; // older than what is shown
    state.drawnSeq = typeof msg.seq === "number" ? msg.seq : state.drawnSeq;
    state.result = msg;
    clearServerErrors();
    renderResult().then(() => {
      if (state.drawnSeq >= state.seq) setStatus("ready");
    }).catch((e) => { showGeneralError([String(e)]); setStatus("error"); });
  } else if (msg.type === "superseded") {
    // a newer request is on its way; nothing to draw
  } else if (msg.type === "error") {
    if (typeof msg.seq === "number" && msg.seq < state.seq) return; // a newer request is pending
    if (msg.network) { setStatus("offline"); return; }
    state.errorSeq = msg.seq;
    showServerErrors(msg.detail);
    setStatus("error");
  }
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
    return `${t("params.outOfRange", { min: fmt(a.min, 4, true), max: fmt(a.max, 4, true), unit: a.unit || (ctl ? ctl.spec.unit : "") || "" }).trim()} (${d.msg || ""})`;
  }
  if (a.choices) return `${d.msg || ""} — ${t("allowed")}: ${a.choices.join(", ")}`;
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

async function renderResult() {
  const r = state.result;
  if (!r) return;
  renderBanner(r);
  renderMetrics(r);
  const margins = renderMarginsTable($("margins-panel"), $("margins-table"), r);
  renderDesign(r, margins);
  renderFacts(r);
  const seq = state.drawnSeq;
  await Promise.all([state.plots.draw(r, seq), state.freq.draw(r, seq)]);
}

function renderBanner(r) {
  const el = $("diverged");
  if (r.diverged_at !== null && r.diverged_at !== undefined) {
    el.textContent = `\u26a0 ${t("diverged", { t: fmt(r.diverged_at, 4, true) })}`;
    el.hidden = false;
  } else {
    el.hidden = true;
  }
}

function unitOfSignal(name) {
  const s = (state.detail.signal_info || []).find((x) => x.name === name);
  return s ? s.unit : "";
}

function metricUnit(key) {
  const y = unitOfSignal(state.detail.output_signal);
  const u = unitOfSignal(state.detail.input_signal);
  switch (key) {
    case "overshoot_pct": case "undershoot_pct": case "saturated_fraction": return "%";
    case "rise_time": case "settling_time": return "s";
    case "steady_state_error": case "max_abs_error": return y;
    case "iae": return y ? `${y}·s` : "";
    case "ise": return y ? `${y}²·s` : "";
    case "max_abs_u": return u;
    case "phase_margin_deg": return "deg";
    default: return key.endsWith("_deg") ? "deg" : key.startsWith("w_") ? "rad/s" : "";
  }
}

function metricLabel(k) {
  if (t(`metric.${k}`) !== `metric.${k}`) return t(`metric.${k}`);
  const cond = /^condition_(\d+)_(\d+)$/.exec(k);
  if (cond) return t("metric.condition", { eq: `(${cond[1]}.${cond[2]})` });
  return k;
}

function metricCell(key, value, note, testid) {
  const td = h("td", { "data-testid": testid, class: "num" });
  if (key === "stable") {
    if (value === true) td.append(h("span", { class: "badge badge-ok" }, t("stable.yes")));
    else if (value === false) td.append(h("span", { class: "badge badge-bad" }, t("stable.no")));
    else td.append("—");
    if (note) { td.append(h("div", { class: "note" }, note)); td.title = note; }
    return td;
  }
  if (typeof value === "boolean") {
    td.append(h("span", { class: `badge ${value ? "badge-ok" : "badge-warn"}` }, value ? t("yes") : t("no")));
    if (note) { td.title = note; td.append(h("div", { class: "note" }, note)); }
    return td;
  }
  if (value === null || value === undefined || typeof value !== "number") {
    td.append(h("span", { class: "none" }, t("metrics.none")));
    if (note) { td.title = note; td.append(h("div", { class: "note" }, note)); }
    return td;
  }
  const v = key === "saturated_fraction" ? value * 100 : value;
  const unit = metricUnit(key);
  td.append(`${fmt(v)}${unit ? ` ${unit}` : ""}`);
  return td;
}

function differs(a, b) {
  if (typeof a !== "number" || typeof b !== "number") return a !== b;
  const scale = Math.max(Math.abs(a), Math.abs(b));
  return scale > 1e-9 && Math.abs(a - b) > 0.01 * scale;
}

function renderMetrics(r) {
  const table = $("metrics-table");
  const cur = r.metrics || {};
  const ref = (r.reference && r.reference.metrics) || {};
  const notes = r.metric_notes || {};
  const keys = [...new Set([...Object.keys(cur), ...Object.keys(ref)])];
  keys.sort((a, b) => {
    const ia = METRIC_ORDER.indexOf(a); const ib = METRIC_ORDER.indexOf(b);
    return (ia < 0 ? 99 : ia) - (ib < 0 ? 99 : ib) || a.localeCompare(b);
  });
  const thead = h("thead", {}, h("tr", {},
    h("th", { scope: "col" }, t("metrics.name")),
    h("th", { scope: "col", class: "num" }, t("metrics.current")),
    h("th", { scope: "col", class: "num" }, t("metrics.lecture"))));
  const tbody = h("tbody");
  for (const k of keys) {
    const label = metricLabel(k);
    const tr_ = h("tr", { "data-metric": k, class: differs(cur[k], ref[k]) ? "differs" : "" },
      h("th", { scope: "row" }, label),
      metricCell(k, cur[k], notes[k], `metric-${k}-current`),
      metricCell(k, ref[k], null, `metric-${k}-lecture`));
    tbody.append(tr_);
  }
  const extra = Object.entries(notes).filter(([k]) => !keys.includes(k));
  const parts = [thead, tbody];
  if (extra.length) {
    parts.push(h("tfoot", {}, ...extra.map(([k, n]) => h("tr", {}, h("td", { colspan: 3, class: "note" }, `${k}: ${n}`)))));
  }
  table.replaceChildren(...parts);
}

function symbol(name) {
  // "F_1" → F<sub>1</sub>, "omega_n" → ω<sub>n</sub>
  const greek = { omega: "ω", zeta: "ζ", rho: "ρ", alpha: "α", beta: "β", gamma: "γ", lambda: "λ", tau: "τ", theta: "θ", phi: "φ", sigma: "σ" };
  const i = name.indexOf("_");
  const main = i < 0 ? name : name.slice(0, i);
  const sub = i < 0 ? "" : name.slice(i + 1);
  return h("span", { class: "sym" }, greek[main] || main, sub ? h("sub", {}, sub) : null);
}

function designValue(key, v) {
  if (v === undefined) return h("span", { class: "none" }, "—");
  if ((key.endsWith("poles") || key === "zeros" || key.endsWith("_zeros")) && Array.isArray(v) && v.every((p) => Array.isArray(p) && p.length === 2)) {
    const items = fmtPoles(v, key.startsWith("sampled") ? 5 : 3);
    return h("span", { class: "poles" }, ...items.map((p, i) => h("span", { class: "pole" }, p + (i < items.length - 1 ? "," : ""))));
  }
  if (v && typeof v === "object" && Array.isArray(v.num) && Array.isArray(v.den)) {
    return h("span", { class: "tf" }, h("span", { class: "tf-num" }, fmtPoly(v.num)), h("span", { class: "tf-den" }, fmtPoly(v.den)));
  }
  if (key === "margins" && v && typeof v === "object") {
    const parts = [];
    if (v.gain_margin !== undefined) parts.push(`GM ${fmt(v.gain_margin)}${typeof v.gain_margin === "number" && v.gain_margin > 0 ? ` (${fmt(20 * Math.log10(v.gain_margin))} dB)` : ""}`);
    if (v.phase_margin_deg !== undefined) parts.push(`PM ${fmt(v.phase_margin_deg)}°`);
    if (v.w_gain_crossover !== undefined) parts.push(`ω_gc ${fmt(v.w_gain_crossover)} rad/s`);
    if (v.w_phase_crossover !== undefined) parts.push(`ω_pc ${fmt(v.w_phase_crossover)} rad/s`);
    return h("span", {}, parts.join(", "));
  }
  return h("span", {}, fmtValue(v));
}

function renderDesign(r, marginsShown = false) {
  const table = $("design-table");
  const cur = r.design || {};
  const ref = (r.reference && r.reference.design) || {};
  const keys = [...new Set([...Object.keys(cur), ...Object.keys(ref)])]
    .filter((k) => !DESIGN_SKIP.has(k) && !(marginsShown && k === "margins"));
  const order = (k) => ({ closed_loop_poles: 1, zeros: 2, sampled_closed_loop_poles: 3, transfer_function: 4, margins: 5 }[k] || 0);
  keys.sort((a, b) => order(a) - order(b));
  const thead = h("thead", {}, h("tr", {},
    h("th", { scope: "col" }, t("design.name")),
    h("th", { scope: "col" }, t("metrics.current")),
    h("th", { scope: "col" }, t("metrics.lecture"))));
  const tbody = h("tbody");
  for (const k of keys) {
    const named = t(`design.${k}`) !== `design.${k}` ? t(`design.${k}`) : null;
    const changed = JSON.stringify(cur[k]) !== JSON.stringify(ref[k]);
    tbody.append(h("tr", { "data-design": k, class: changed ? "differs" : "" },
      h("th", { scope: "row" }, named ? named : symbol(k)),
      h("td", { "data-testid": `design-${k}-current` }, designValue(k, cur[k])),
      h("td", { "data-testid": `design-${k}-lecture` }, designValue(k, ref[k]))));
  }
  table.replaceChildren(thead, tbody);
}

function lookup(obj, path) {
  return path.split(".").reduce((o, k) => (o && typeof o === "object" ? o[k] : undefined), obj);
}

// fact keys (sims/facts.py): abs(inner) | inner; inner = path[/path][@preset]
function parseFactKey(key) {
  let inner = (key || "").trim();
  let absolute = false;
  if (inner.startsWith("abs(") && inner.endsWith(")")) { inner = inner.slice(4, -1); absolute = true; }
  const [body, preset] = inner.split("@");
  return { paths: body.split("/").map((p) => p.trim()).filter(Boolean), preset: (preset || "").trim(), absolute };
}

function factComputed(r, parsed) {
  const values = parsed.paths.map((p) => lookup(r, p));
  if (values.some((v) => v === undefined)) return undefined;
  let v = values[0];
  if (values.length === 2) {
    if (values.some((x) => typeof x !== "number")) return null;
    v = values[1] !== 0 ? values[0] / values[1] : null;
  }
  if (parsed.absolute) v = typeof v === "number" ? Math.abs(v) : null;
  return v;
}

const FACT_EDGE = 1e-12; // as sims/facts.py: a float at the very edge of its tolerance holds

function factHolds(f, now) {
  const tol = typeof f.tolerance === "number" ? f.tolerance : 0;
  const slack = tol + FACT_EDGE * Math.max(1, Math.abs(f.value));
  if (f.relation === "\u220b") {
    if (!Array.isArray(now)) return false;
    return now.some((z) => {
      const [re, im] = Array.isArray(z) ? z : [z, 0];
      return typeof re === "number" && Math.hypot(re - f.value, (im || 0)) <= slack;
    });
  }
  if (typeof now !== "number" || !Number.isFinite(now)) return false;
  switch (f.relation) {
    case "<=": return now <= f.value;
    case ">=": return now >= f.value;
    case "<": return now < f.value;
    case ">": return now > f.value;
    default: return Math.abs(now - f.value) <= slack;
  }
}

function factShown(now) {
  if (Array.isArray(now) && now.length && now.every((z) => Array.isArray(z) && z.length === 2)) {
    return `{${fmtPoles(now).join(", ")}}`;
  }
  return typeof now === "number" ? fmt(now) : fmtValue(now);
}

// one digit more than the lecture prints, at least the usual three
function factDigits(printed) {
  if (typeof printed !== "string") return 3;
  const digits = printed.replace(/[^0-9]/g, "").replace(/^0+/, "");
  return Math.min(8, Math.max(3, digits.length + 1));
}

const UNIT_SHOWN = { deg: "\u00b0" };

// a source such as "(5.12), fig. 5.6" in the page's language
function factSource(src) {
  if (getLang() !== "ja") return src;
  return src.replace(/\bfigs?\. /g, "\u56f3 ")
    .replace(/\bch\. (\d+)\.(\d+)/g, "$1.$2 \u7bc0")
    .replace(/\bch\. (\d+)/g, "\u7b2c $1 \u7ae0")
    .replace(/\bA\.(\d+)/g, "\u4ed8\u9332 A.$1");
}

const REL_KEY = { "\u2248": "approx", "<=": "le", ">=": "ge", "<": "lt", ">": "gt", "\u220b": "contains" };

function renderFacts(r) {
  const ul = $("facts");
  ul.replaceChildren();
  for (const f of state.detail.facts || []) {
    const li = h("li", { "data-fact": f.id });
    li.append(h("span", { class: "fact-text" }, tr(f.text)));
    if (f.value !== undefined && f.value !== null) {
      // the lecture's number as printed, in the unit it is printed in; or the criterion
      const scale = typeof f.printed_scale === "number" ? f.printed_scale : 1;
      const rawUnit = f.printed_unit || f.unit || "";
      const shownUnit = UNIT_SHOWN[rawUnit] || rawUnit;
      const unit = shownUnit ? ` ${shownUnit}` : "";
      const rel = t(`facts.rel.${REL_KEY[f.relation] || "approx"}`, {
        v: f.printed !== undefined ? `${f.printed.replace(/^-/, "\u2212")}${unit}` : `${fmt(f.value / scale)}${unit}` });
      if (f.criterion) {
        li.append(h("span", { class: "fact-value", "data-testid": `fact-${f.id}-criterion` }, tr(f.criterion)));
      } else {
        const tol = typeof f.tolerance === "number" && f.relation === "\u2248"
          ? ` (${t("facts.tolerance", { tol: `${fmt(f.tolerance / scale)}${unit}` })})` : "";
        li.append(h("span", { class: "fact-value", "data-testid": `fact-${f.id}-lecture` }, `${t("facts.lecture")}: ${rel}${tol}`));
      }
      const parsed = parseFactKey(f.key);
      if (r && parsed.paths.length && parsed.preset && parsed.preset !== state.preset) {
        const pk = `preset.${parsed.preset}`;
        li.append(h("span", { class: "fact-hint" }, t("facts.withPreset", { preset: t(pk) === pk ? parsed.preset : t(pk) })));
      } else if (r && parsed.paths.length) {
        const now = factComputed(r, parsed);
        if (now !== undefined) {
          const shown = typeof now === "number" ? `${fmt(now / scale, factDigits(f.printed))}${unit}` : `${factShown(now)}${f.relation === "\u220b" ? unit : ""}`;
          li.append(h("span", { class: "fact-value", "data-testid": `fact-${f.id}-now` }, `${t("facts.now")}: ${shown}`));
          const ok = now !== null && factHolds(f, now);
          const label = f.criterion ? (ok ? t("facts.criterionOk") : t("facts.criterionNg")) : (ok ? t("facts.ok") : t("facts.ng"));
          li.append(h("span", { class: `badge ${ok ? "badge-ok" : "badge-warn"}`, "data-testid": `fact-${f.id}-verdict` }, label));
        }
      }
      if (f.known_gap) {
        li.append(h("span", { class: "fact-hint", "data-testid": `fact-${f.id}-gap` }, `${t("facts.knownGap")}: ${tr(f.known_gap)}`));
      }
    } else if (r && f.key) {
      // a stated formula or quantity without a number to compare: show what the product computes
      const parsed = parseFactKey(f.key);
      if (!parsed.preset || parsed.preset === state.preset) {
        const now = factComputed(r, parsed);
        const u = UNIT_SHOWN[f.unit] || f.unit;
        if (now !== undefined) li.append(h("span", { class: "fact-value", "data-testid": `fact-${f.id}-now` }, `${t("facts.now")}: ${factShown(now)}${u ? ` ${u}` : ""}`));
      }
    }
    if (f.source) li.append(h("span", { class: "fact-source" }, factSource(f.source)));
    ul.append(li);
  }
}

function renderHeader() {
  const d = state.detail;
  const figs = (d.figures && d.figures.length ? d.figures : [d.id]).map((f) => (/^\d/.test(f) ? t("figure", { id: f }) : f)).join(", ");
  $("title").replaceChildren(h("span", { class: "fig-id" }, figs), " ", tr(d.title));
  $("description").textContent = tr(d.description);
  document.title = `${figs} ${tr(d.title)} — Control Lab`;
}

function renderPresets() {
  const sel = $("preset");
  sel.replaceChildren();
  for (const name of ["ideal", ...Object.keys(state.detail.presets || {})]) {
    const key = `preset.${name}`;
    sel.append(h("option", { value: name }, t(key) === key ? name : t(key)));
  }
  sel.value = state.preset;
}

function repaintLanguage() {
  renderHeader();
  renderPresets();
  for (const c of [...state.params, ...state.plant]) c.refreshLang();
  paintStatus();
  if (state.result) renderResult().catch(() => {});
}

// ---------------------------------------------------------------- setup

function buildControls() {
  const d = state.detail;
  const box = $("params");
  state.params = (d.params || []).map((spec) => makeControl(spec, "params", onControlChange));
  box.replaceChildren(...state.params.map((c) => c.el));
  const pbox = $("plant-params");
  state.plant = (d.plant_params || []).map((spec) => makeControl(spec, "plant", onControlChange));
  pbox.replaceChildren(...state.plant.map((c) => c.el));
  if (!state.plant.length && !Object.keys(d.presets || {}).length) $("plant-panel").hidden = true;

  renderPresets();
  $("preset").addEventListener("change", () => {
    state.preset = $("preset").value;
    const base = presetBase();
    for (const c of state.plant) { c.setBase(base[c.name]); c.set(base[c.name]); }
    requestRun();
  });
  $("reset-all").addEventListener("click", () => {
    for (const c of state.params) c.set(c.lecture);
    requestRun();
  });
}

function fatal(msg) {
  const box = $("fatal");
  box.replaceChildren(h("strong", {}, `${t("error.heading")}: `), msg, " ",
    h("a", { href: "index.html" }, t("nav.back")));
  box.hidden = false;
  setStatus("error");
}

async function main() {
  setupLang(() => repaintLanguage());
  paintStatus();
  const id = new URLSearchParams(location.search).get("id") || decodeURIComponent(location.hash.replace(/^#/, ""));
  if (!id) { fatal(t("error.noId")); return; }
  state.id = id;
  try {
    state.detail = await fetchJSON(`/api/scenarios/${encodeURIComponent(id)}`);
  } catch (e) {
    fatal(e.status === 404 ? t("error.notFound", { id }) : `${t("error.load")} (${e.message})`);
    return;
  }
  if (!window.Plotly) { fatal("plotly.js could not be loaded (/vendor/plotly.min.js)"); return; }
  state.id = state.detail.id || id;
  renderHeader();
  buildControls();
  state.plots = new Plots($("plots"), state.detail);
  state.freq = new FrequencyView($("freq-section"), state.detail);
  if (state.detail.kind === "frequency" || !state.detail.reference_signal) $("key-r").hidden = true;
  $("layout").hidden = false;
  state.tuner = new Tuner(onMessage, (tr_) => { state.transport = tr_; paintStatus(); });
  requestRun();
}

window.addEventListener("error", (e) => {
  // surface unexpected errors to the student instead of failing silently
  if (e && e.message) showGeneralError([e.message]);
});

main();
