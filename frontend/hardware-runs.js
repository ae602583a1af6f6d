// Recorded runs of the hardware page: the list (newest first) and one run drawn as the
// lecture's figures draw an experiment: recording solid, simulation of the same scenario
// and parameters dashed. The figure itself is plots.js's Plots (recording = "current",
// simulation = "reference"), relabelled.
import { t, tr } from "./i18n.js";
import { h, fmt, fetchJSON } from "./common.js";
import { Plots } from "./plots.js";
import { isNarrow } from "./lab/plotkit.js";
import { parseFactKey } from "./lab/facts.js";

const RUN_POINTS = 4000;

/**
 * Plots with the recording as the solid curve and the simulation as the dashed one.
 * options.modelCurves: curves of a frequency response that come from the design, not the
 * record (fig. 4.16's 1/s (4.17)): drawn once, grey and dotted, without a suffix.
 */
export class RunPlots extends Plots {
  traces(result, panel) {
    const model = new Set(this.options.modelCurves || []);
    // a Bode plot's phase shares the gain's curves: one legend, above the gain
    const legend = !(this.frequency && panel.key !== "main");
    return super.traces(result, panel).flatMap((tr0) => {
      const tr_ = legend ? tr0 : { ...tr0, showlegend: false };
      const m = tr_.meta || {};
      const label = this.label(m.signal);
      if (model.has(m.signal)) {
        return m.role === "reference" ? [] : [{ ...tr_, name: label, line: { color: "#666", dash: "dot", width: 2 },
          meta: { ...m, role: "model" } }];
      }
      const x = this.frequency ? "ω=%{x:.3g} rad/s" : "t=%{x:.3f} s";
      if (m.role === "reference") {
        return { ...tr_, name: `${label}${t("hw.run.simSuffix")}`, showlegend: legend, opacity: 0.8,
          meta: { ...m, role: "simulation" },
          hovertemplate: `${label}${t("hw.run.simSuffix")}<br>${x}<br>%{y:.4g}<extra></extra>` };
      }
      return { ...tr_, name: `${label}${t("hw.run.recSuffix")}`, meta: { ...m, role: "recorded" },
        hovertemplate: `${label}${t("hw.run.recSuffix")}<br>${x}<br>%{y:.4g}<extra></extra>` };
    });
  }

  /** Room above each panel for its legend (recording and simulation double the entries):
   * a row per entry on a phone, two entries a row on a wide screen. */
  layout(result, panel, isLast) {
    const l = super.layout(result, panel, isLast);
    const traces = this.traces(result, panel);
    const entries = traces.filter((x) => x.showlegend !== false).length;
    const rows = isNarrow() ? entries : Math.ceil(entries / 2);
    const extra = Math.max(0, rows - 1) * 19;
    return { ...l, height: l.height + extra, margin: { ...l.margin, t: l.margin.t + extra },
      yaxis: { ...l.yaxis, ...flatRange(traces) } };
  }
}

/**
 * A panel whose curves are one constant (an open-loop input, recorded in float32 beside
 * its double simulation): a range of ±10 % around it instead of plotly's zoom into the
 * 1e-8 rounding, whose tick labels would be all digits. {} otherwise.
 */
export function flatRange(traces) {
  let lo = Infinity; let hi = -Infinity;
  for (const tr_ of traces) for (const v of tr_.y || []) if (typeof v === "number") { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (!Number.isFinite(lo)) return {};
  const mid = (lo + hi) / 2;
  const scale = Math.max(Math.abs(mid), 1e-12);
  if (hi - lo > 1e-6 * scale) return {};
  const pad = Math.abs(mid) > 0 ? 0.1 * Math.abs(mid) : 1;
  return { range: [mid - pad, mid + pad], autorange: false };
}

/** The run detail (GET /api/hardware/runs/{run}) as a Plots result. */
export function overlayResult(detail) {
  const map = detail.signal_map || { y: "y", u: "u", r: "r" };
  const signals = {};
  for (const [dev, values] of Object.entries(detail.signals || {})) signals[map[dev] || dev] = values;
  const sim = detail.simulation;
  let reference = null;
  if (sim && sim.signals) {
    const refSig = {};
    for (const [dev, name] of Object.entries(map)) {
      if (dev === "r") continue; // the reference is the same generator: drawn once
      if (sim.signals[name]) refSig[name] = sim.signals[name];
    }
    reference = { t: sim.t, signals: refSig };
  }
  return { t: detail.t, signals, reference, diverged_at: null };
}

function when(iso) {
  if (!iso) return "";
  const d = new Date(iso);
  if (Number.isNaN(d.getTime())) return iso;
  const p = (n) => String(n).padStart(2, "0");
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}`;
}

export function statusWord(status) {
  const k = `hw.runStatus.${status}`;
  const s = t(k);
  return s === k ? status : s;
}

export function reasonWord(reason) {
  if (!reason) return "";
  const [head, code] = reason.split(":");
  if (head === "fault" && code) {
    const fk = `hw.faultCode.${code}`;
    return `${t("hw.reason.fault")}: ${t(fk) === fk ? code : t(fk)}`;
  }
  const k = `hw.reason.${reason}`;
  return t(k) === k ? reason : t(k);
}

export class RunsView {
  /**
   * els: {list, plot, info, csv, empty, error}; scenarioDetail(id) → Promise<detail>;
   * liveSamples(id) → samples received so far of a run in progress (null: unknown).
   */
  constructor(els, scenarioDetail, liveSamples = () => null) {
    this.els = els;
    this.scenarioDetail = scenarioDetail;
    this.liveSamples = liveSamples;
    this.runs = [];
    this.selected = null;
    this.detail = null;
    this.plots = null;
    this.plotsFor = null;
    this.loadSeq = 0;
  }

  async refresh() {
    try {
      this.runs = await fetchJSON("/api/hardware/runs?limit=50");
      this.els.error.hidden = true;
    } catch (e) {
      this.els.error.textContent = `${t("hw.runs.loadError")} (${e.message})`;
      this.els.error.hidden = false;
      return;
    }
    this.renderList();
  }

  renderList() {
    const ul = this.els.list;
    ul.replaceChildren();
    this.els.empty.hidden = this.runs.length > 0;
    for (const r of this.runs) {
      const sel = r.run === this.selected;
      const btn = h("button", { type: "button", class: `run-item${sel ? " selected" : ""}`,
        "data-testid": `run-item-${r.run}`, "data-run": r.run, "data-status": r.status,
        "aria-pressed": sel ? "true" : "false" },
      h("span", { class: "run-when" }, when(r.created_at)),
      h("span", { class: "run-scn" }, /^fig/.test(r.scenario) ? t("figure", { id: r.scenario.slice(3) }) : r.scenario),
      h("span", { class: `badge run-status run-${r.status}` }, statusWord(r.status)),
      h("span", { class: "run-meta muted" }, ...[
        r.end_reason && r.end_reason !== r.status ? reasonWord(r.end_reason) : null,
        h("span", { class: "run-samples", "data-testid": `run-samples-${r.run}` }),
        r.virtual ? t("hw.virtualShort") : r.port,
      ].filter(Boolean).flatMap((part, i) => (i ? [" · ", part] : [part]))));
      btn.addEventListener("click", () => this.open(r.run));
      ul.append(h("li", {}, btn));
    }
    this.paintLive();
  }

  /**
   * The sample counts of the list. A run in progress is stored with 0 samples until it
   * ends: it shows "recording…" with the samples received so far instead.
   */
  paintLive() {
    for (const r of this.runs) {
      const el = this.els.list.querySelector(`[data-testid="run-samples-${CSS.escape(r.run)}"]`);
      if (!el) continue;
      const live = r.status === "running" ? this.liveSamples(r.run) : null;
      const n = r.status !== "running" ? r.n_samples : live;
      const text = r.status !== "running" ? t("hw.runs.samples", { n })
        : live === null ? t("hw.runs.recordingNoCount") : t("hw.runs.recording", { n });
      if (el.textContent !== text) el.textContent = text;
      el.dataset.value = n === null ? "" : String(n);
    }
  }

  async open(runId) {
    const seq = ++this.loadSeq;
    this.selected = runId;
    this.renderList();
    this.els.info.textContent = t("hw.runs.loading");
    this.els.plot.dataset.run = "";
    let detail;
    try {
      detail = await fetchJSON(`/api/hardware/runs/${encodeURIComponent(runId)}?max_points=${RUN_POINTS}`);
    } catch (e) {
      if (seq === this.loadSeq) this.els.info.textContent = `${t("hw.runs.loadError")} (${e.message})`;
      return;
    }
    if (seq !== this.loadSeq) return;
    this.detail = detail;
    await this.draw();
  }

  async draw() {
    const d = this.detail;
    if (!d) return;
    const run = d.run;
    const scn = await this.scenarioDetail(run.scenario);
    if (!this.plots || this.plotsFor !== run.scenario) {
      this.plots = new RunPlots(this.els.plot, scn);
      this.plotsFor = run.scenario;
    }
    const parts = [
      `${/^fig/.test(run.scenario) ? t("figure", { id: run.scenario.slice(3) }) : run.scenario} ${tr(scn.title)}`,
      `${statusWord(run.status)}${run.end_reason && run.end_reason !== run.status ? ` (${reasonWord(run.end_reason)})` : ""}`,
      t("hw.runs.samples", { n: d.n_samples }),
      `Δt ${fmt(run.dt * 1000)} ms`,
      `${t("hw.runs.lost")} ${run.lost_frames ?? 0}`,
    ];
    if (run.clamped) parts.push(`${t("hw.runs.clamped")} ${run.clamped}`);
    this.els.info.textContent = parts.join(" · ");
    this.els.simNote.hidden = !!d.simulation;
    if (!d.simulation) this.els.simNote.textContent = `${t("hw.run.noSim")}${d.simulation_error ? ` (${d.simulation_error})` : ""}`;
    this.els.csv.href = `/api/hardware/runs/${encodeURIComponent(run.run)}.csv`;
    this.els.csv.hidden = false;
    await this.plots.draw(overlayResult(d), 0);
    this.els.plot.dataset.run = run.run;
    await this.drawResponse(d, scn);
    this.drawIdentified(d, scn);
  }

  /**
   * An experiment figure (figs. 1.2, 4.7, 6.4, 12.5, 12.6, 14.5): what the lecture's own
   * identification reads off this record, beside the same reading of the simulation and
   * the number the lecture prints.
   */
  drawIdentified(d, scn) {
    const { ident, identHead } = this.els;
    if (!ident) return;
    const rec = d.identified || null;
    const keys = rec ? Object.keys(rec).filter((k) => typeof rec[k] === "number" || rec[k] === null)
      .filter((k) => (scn.design_info || {})[k]) : [];
    const show = keys.length > 0 || !!d.identification_error;
    identHead.hidden = !show;
    ident.hidden = !keys.length;
    ident.replaceChildren();
    ident.dataset.run = "";
    if (!show) return;
    identHead.textContent = keys.length ? t("hw.run.identHead") : `${t("hw.run.identError")} (${d.identification_error})`;
    if (!keys.length) return;
    const sim = d.simulation && d.simulation.design ? d.simulation.design : {};
    // the lecture's numbers are about its own parameters: beside a run at others, none
    const ran = (d.run && d.run.params) || {};
    const atLecture = (scn.params || []).every((p) => ran[p.name] === undefined || ran[p.name] === p.value);
    const printed = {};
    for (const f of atLecture ? scn.facts || [] : []) {
      const path = parseFactKey(f.key).paths[0] || "";
      if (path.startsWith("design.") && typeof f.printed === "string") {
        printed[path.slice(7)] = `${f.printed.replace(/^-/, "\u2212")}${f.printed_unit || f.unit ? ` ${f.printed_unit || f.unit}` : ""}`;
      }
    }
    const value = (v, info) => (typeof v === "number" ? `${fmt(v, 4)}${info.unit ? ` ${info.unit}` : ""}` : "\u2014");
    ident.append(h("thead", {}, h("tr", {}, h("th", {}, t("hw.run.identQuantity")), h("th", { class: "num" }, t("hw.run.identRecord")),
      h("th", { class: "num" }, t("hw.run.identSim")), h("th", { class: "num" }, t("hw.run.identLecture")))));
    const body = h("tbody", {});
    for (const k of keys) {
      const info = scn.design_info[k];
      body.append(h("tr", { "data-key": k }, h("th", {}, tr(info.label)),
        h("td", { class: "num", "data-testid": `ident-${k}-record` }, value(rec[k], info)),
        h("td", { class: "num", "data-testid": `ident-${k}-sim` }, value(sim[k], info)),
        h("td", { class: "num", "data-testid": `ident-${k}-lecture` }, printed[k] || "\u2014")));
    }
    ident.append(body);
    ident.dataset.run = d.run.run;
  }

  /**
   * A frequency-kind figure's experiment (fig. 4.16's sweep): the frequency response the
   * server read off the record, beside the same estimate of the simulated run.
   */
  async drawResponse(d, scn) {
    const { freq, freqHead } = this.els;
    if (!freq) return;
    const rec = d.frequency_response;
    const show = !!(scn.figure && (rec || d.frequency_response_error));
    freq.hidden = !show || !rec;
    freqHead.hidden = !show;
    if (!show) { freq.dataset.run = ""; return; }
    freqHead.textContent = rec ? t("hw.run.freqHead") : `${t("hw.run.freqError")} (${d.frequency_response_error})`;
    if (!rec) return;
    const sim = d.simulation && d.simulation.design ? d.simulation.design[scn.response_key] : null;
    if (!this.freqPlots || this.freqFor !== scn.id) {
      const detail = { id: `${scn.id}-response`, kind: "frequency", frequency_info: scn.curves || {}, signal_info: [] };
      this.freqPlots = new RunPlots(freq, detail, { modelCurves: scn.model_curves || [] });
      this.freqFor = scn.id;
    }
    await this.freqPlots.draw({ frequency: rec, reference: sim ? { frequency: sim } : null }, 0);
    freq.dataset.run = d.run.run;
  }

  repaint() {
    this.renderList();
    if (this.detail) this.draw().catch(() => {});
  }
}
